"""Arithmetic benchmark: float64, mpmath (30 and 50 digits) and exact rationals on the same cases.

Each (case, arithmetic) runs ``pdcouple.pipeline.run`` in a fresh child process (u = x⁴, mixed
BC, the Table-1 bar) and returns its timings and its solution. The exact rational run (python-flint
``fmpq`` elimination) is the reference: for every other arithmetic the script reports the number
of correct significant digits actually achieved,

* ``digits_u``      = −log10(max_k |u_k − u_k*| / max_k |u_k*|)   (the coupled solution),
* ``digits_delta``  = −log10(max_k |Δ_k − Δ_k*| / max_k |Δ_k*|)  (Δ = u_CM − u_FDM, eq. 65),
* ``digits_dmax``   = −log10(|Δ_max − Δ_max*| / |Δ_max*|)        (eq. 66),

computed with mpmath at 120 digits ("exact" when the difference is exactly zero). The exact
solve is timed twice: with python-flint and with the pure-Python ``fractions.Fraction`` fallback.

    python benchmarks/bench_arithmetic.py          # δ = 1/8 m = 2, δ = 1/16 m = 4, δ = 1/64 m = 8
    python benchmarks/bench_arithmetic.py --quick
"""
from __future__ import annotations

import argparse
import json
import sys
from fractions import Fraction
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import (add_common_args, make_case, markdown_table, peak_rss_mb, run_child, solve_case,  # noqa: E402
                     warm_up, write_results)

ARITHMETICS = ("float64:naive", "float64:stable", "mpmath:30", "mpmath:50", "exact:flint", "exact:fraction")
CASES = [("MSCM", Fraction(1, 8), 2), ("MSCM", Fraction(1, 16), 4), ("MSCM", Fraction(1, 64), 8),
         ("VHCM", Fraction(1, 64), 8)]
QUICK_CASES = [("MSCM", Fraction(1, 8), 2)]


def _text(v) -> str:
    if isinstance(v, Fraction):
        return f"{v.numerator}/{v.denominator}"
    if isinstance(v, (float, int)) or type(v).__module__ == "numpy":
        return repr(float(v))
    return str(v)                      # mpf prints all its digits with mpmath's str


def measure(method: str, delta: Fraction, m: int, arithmetic: str) -> dict:
    name, _, option = arithmetic.partition(":")
    if name == "float64":
        case = make_case(method, delta, m, delta_method=option)
    elif name == "mpmath":
        case = make_case(method, delta, m, arithmetic="mpmath", dps=int(option))
    else:
        case = make_case(method, delta, m, arithmetic="exact")
    warm_up(case)
    import pdcouple.numeric.solve as solve_module      # the exact solver's choice of flint or Fraction
    have_flint = solve_module.have_flint
    if option == "fraction":
        solve_module.have_flint = lambda: False         # force the pure-Python fallback
    try:
        res = solve_case(case)
    finally:
        solve_module.have_flint = have_flint
    import mpmath
    with mpmath.workdps(max(case.options.dps, 15) + 10):        # print every digit an mpf carries
        u, d, dmax = [_text(v) for v in res.u_cm], [_text(v) for v in res.delta], _text(res.delta_max)
    t = res.timings
    solve = t.get("reference_solve", 0.0) + t.get("solve", 0.0)
    return {"method": method, "delta": str(delta), "m": m, "arithmetic": arithmetic, "dofs": res.dofs,
            "total_s": t["total"], "solve_s": solve, "assemble_s": t.get("reference_assemble", 0.0) + t["assemble"],
            "loads_s": t.get("reference_loads"), "delta_s": t.get("delta"), "peak_rss_mb": peak_rss_mb(),
            "delta_max": dmax, "u": u, "d": d}


def _mp(text: str):
    import mpmath
    if "/" in text:
        p, q = text.split("/")
        return mpmath.mpf(int(p)) / int(q)
    return mpmath.mpf(text)


def digits(values, exact) -> float | str:
    import mpmath
    with mpmath.workdps(120):
        ref = [_mp(v) for v in exact]
        scale = max(abs(r) for r in ref)
        err = max(abs(_mp(v) - r) for v, r in zip(values, ref))
        if err == 0:
            return "exact"
        return float(-mpmath.log10(err / scale)) if scale else None


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    add_common_args(parser)
    parser.add_argument("--arithmetics", nargs="+", default=list(ARITHMETICS), choices=ARITHMETICS)
    args = parser.parse_args(argv)
    if args.child is not None:
        method, delta, m, arithmetic = args.child
        print(json.dumps(measure(method, Fraction(delta), int(m), arithmetic)))
        return 0
    arithmetics = list(args.arithmetics)
    if "exact:flint" not in arithmetics:
        arithmetics.append("exact:flint")
    rows = []
    for method, delta, m in (QUICK_CASES if args.quick else CASES):
        runs = {}
        for arithmetic in sorted(arithmetics, key=lambda a: a != "exact:flint"):
            if args.quick:
                r = measure(method, delta, m, arithmetic) | {"status": "ok (in-process)"}
            else:
                r = run_child(Path(__file__), [method, str(delta), str(m), arithmetic], args.timeout)
                r |= {"method": method, "delta": str(delta), "m": m, "arithmetic": arithmetic}
            runs[arithmetic] = r
            print(f"  {method} δ={delta} m={m} {arithmetic}: {r.get('total_s', float('nan')):.3f} s {r.get('status')}",
                  file=sys.stderr, flush=True)
        exact = runs["exact:flint"]
        for arithmetic in arithmetics:
            r = runs[arithmetic]
            if "u" in r and "u" in exact:
                r["digits_u"] = digits(r["u"], exact["u"])
                r["digits_delta"] = digits(r["d"], exact["d"])
                r["digits_dmax"] = digits([r["delta_max"]], [exact["delta_max"]])
                r["delta_max_float"] = float(_mp(r["delta_max"]))
            rows.append(r)
        for r in runs.values():
            for key in ("u", "d"):
                r.pop(key, None)
    cols = ["method", "delta", "m", "dofs", "arithmetic", "total_s", "solve_s", "delta_s", "digits_u", "digits_delta",
            "digits_dmax", "delta_max_float", "peak_rss_mb", "status"]
    print("## Arithmetic: time and digits achieved against the exact rational solution\n")
    print(markdown_table(rows, cols, ["method", "δ", "m", "N", "arithmetic", "total s", "solve s", "Δ s", "digits u",
                                      "digits Δ", "digits Δ_max", "Δ_max", "peak RSS MB", "status"]))
    name = "arithmetic_quick" if args.quick else "arithmetic"
    csv_path, json_path = write_results(name, rows, args.out, {"command": " ".join(sys.argv)})
    print(f"\nwrote {csv_path} and {json_path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
