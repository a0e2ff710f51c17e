"""Real-bar benchmark: what a variable modulus, several patches and whole-bar PD cost at 10⁶ unknowns.

Three cases on the bar ℓ = 3, u = x⁴ (manufactured), mixed BC, m = 8, stable Δ, h = 1/p with p a
multiple of 4 and N ≈ 3p unknowns:

* ``a_constant``: MSCM, one patch (1, 2), E = 1 (the case of the scale benchmark);
* ``b_variable``: MSCM, E(x) = 1 − ½ exp(−200 (x − 3/2)²) (a stiffness dip inside the middle patch),
  three patches (1/4, 3/4), (5/4, 7/4), (9/4, 11/4) (extensions §3); FD rows use E_{k±½}, PD rows
  the bond stiffness (E_k + E_l)/δ_k² (docs/discretization.md);
* ``b_everywhere``: as ``b_variable`` with E(x) = 1 + x/3, a modulus that changes at every node (no
  stretch of the band has constant entries; reported, not part of the ratio);
* ``c_pd``: PD on the whole bar (extensions §4), E = 1, node horizon min(k, n − k, m) h.

Each case runs in a fresh child process: ``pdcouple.solve`` on the same case at p = 400 first
(kernels, the parsed E(x) and the manufactured load are then set up, reported as ``setup_s``),
then the wall time of ``pdcouple.solve(case)`` at full size — the FDM reference, the load, the
assembly, the solve and the stable Δ — best of ``--repeat``. The ratio b/a is the cost of a real
bar over today's one-patch constant-E case (target ≤ 2).

    python benchmarks/bench_real_bars.py            # 10⁶ unknowns (a few minutes, ~2 GB per child)
    python benchmarks/bench_real_bars.py --quick    # 10⁴ unknowns, in-process (seconds): real_bars_quick.*
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import add_common_args, markdown_table, peak_rss_mb, run_child, write_results  # noqa: E402

M = 8
E_VARIABLE = "1 - (1/2)*exp(-200*(x - 3/2)**2)"
E_EVERYWHERE = "1 + x/3"
THREE_PATCHES = (("1/4", "3/4"), ("5/4", "7/4"), ("9/4", "11/4"))
CASES = {
    "a_constant": dict(method="MSCM", E=1, a=1, b=2),
    "b_variable": dict(method="MSCM", E=E_VARIABLE, patches=THREE_PATCHES),
    "b_everywhere": dict(method="MSCM", E=E_EVERYWHERE, patches=THREE_PATCHES),
    "c_pd": dict(method="PD", E=1),
}
FULL_N, QUICK_N = 10**6, 10**4


def intervals(n_target: int) -> int:
    """p, a multiple of 4 (the patch ends lie on the grid h = 1/p), with 3p ≈ n_target."""
    return max(4, 4 * round(n_target / 12))


def _case(name: str, p: int):
    import pdcouple
    return pdcouple.case(length=3, bc="mixed", solution="x**4", delta=f"{M}/{p}", m=M, delta_method="stable",
                         **CASES[name])


def measure(name: str, n_target: int, repeat: int) -> dict:
    """Set up on a small bar, then best-of-``repeat`` wall time of ``pdcouple.solve`` at full size."""
    import pdcouple
    t0 = time.perf_counter()
    pdcouple.solve(_case(name, 400))
    setup = time.perf_counter() - t0
    p = intervals(n_target)
    case = _case(name, p)
    best, solved = None, None
    for _ in range(repeat):
        t = time.perf_counter()
        solved = pdcouple.solve(case)
        wall = time.perf_counter() - t
        if best is None or wall < best:
            best, timings = wall, dict(solved.timings)
    return {"case": name, "method": CASES[name]["method"], "E": str(CASES[name]["E"]),
            "patches": 0 if CASES[name]["method"] == "PD" else len(case.problem.patches), "m": M, "n_target": n_target, "dofs": solved.dofs,
            "delta": f"{M}/{p}", "solve_s": best, "setup_s": setup,
            "assemble_s": timings.get("assemble"), "linear_solve_s": timings.get("solve"),
            "delta_s": timings.get("delta"), "loads_s": timings.get("reference_loads"), "reference_s": sum(v for k, v in timings.items()
                                                                if k.startswith("reference_")),
            "delta_max": float(solved.delta_max), "max_abs_delta": float(solved.max_abs_delta),
            "converged": solved.converged, "peak_rss_mb": peak_rss_mb()}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    add_common_args(parser)
    parser.add_argument("--unknowns", type=float, default=None, help=f"default {FULL_N:.0e} ({QUICK_N:.0e} with --quick)")
    parser.add_argument("--repeat", type=int, default=2, help="best of R solves per case")
    args = parser.parse_args(argv)
    if args.child is not None:
        name, n, rep = args.child
        print(json.dumps(measure(name, int(float(n)), int(rep))))
        return 0
    n = int(args.unknowns or (QUICK_N if args.quick else FULL_N))
    rows = []
    for name in CASES:
        if args.quick:
            row = measure(name, n, 1) | {"status": "ok (in-process)"}
        else:
            row = run_child(Path(__file__), [name, str(n), str(args.repeat)], args.timeout) | {"case": name}
        rows.append(row)
        print(f"  {name:11s} N={row.get('dofs', n)}  solve={row.get('solve_s', float('nan')):.3f} s  "
              f"{row.get('status')}", file=sys.stderr, flush=True)
    by = {r["case"]: r for r in rows}
    a, b = by["a_constant"].get("solve_s"), by["b_variable"].get("solve_s")
    ratio = b / a if a and b else None
    print("## Real bars (MSCM and PD, m = 8, stable Δ)\n")
    print(markdown_table(rows, ["case", "method", "patches", "dofs", "solve_s", "reference_s", "assemble_s",
                                "linear_solve_s", "delta_s", "loads_s", "setup_s", "max_abs_delta", "converged",
                                "peak_rss_mb", "status"],
                         ["case", "method", "patches", "N", "pdcouple.solve s", "reference s", "assemble s",
                          "solve s", "Δ s", "loads s", "setup s", "max |Δ|", "converged", "peak RSS MB", "status"]))
    print(f"\nratio b/a (E(x), 3 patches over constant E, 1 patch): {ratio:.2f}" if ratio else "\nratio b/a: n/a")
    meta = {"unknowns": n, "m": M, "E_variable": E_VARIABLE, "E_everywhere": E_EVERYWHERE, "patches_b": THREE_PATCHES, "ratio_b_over_a": ratio,
            "quick": args.quick}
    csv_path, json_path = write_results("real_bars_quick" if args.quick else "real_bars", rows, args.out, meta)
    print(f"\nwrote {csv_path} and {json_path}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
