"""Cost of the exact (python-flint, fractions) and mpmath solves: measured, then fitted.

Each point runs :func:`pdcouple.api.solve` (the code of ``pdcouple solve --arithmetic exact
--json``) in a fresh child process and records its ``total`` time, the unknowns N, the
nodes P of the peridynamic region [a − δ, b + δ] (P = (b − a)/h + 2m + 1) and m. The points vary
P at fixed m (δ = m h with 1/h doubling), m at fixed P, and N at fixed P and m (longer bars:
ℓ = 3, 9, 17 with a = 1, b = 2), so the three dependences can be told apart.

The model, fitted per backend by least squares on the relative error:

    t ≈ (c_pd · (P / 1000)^α · m^β + c_n · (N / 1000)) · (1 + digits / d₀)

(the digits factor for mpmath only: every mpmath operation, in either kind of row, costs more at
more digits). Rational elimination across the peridynamic region costs
m² operations per column on numbers whose size grows linearly with the number of elimination
steps, hence α ≈ 2; the finite-difference rows add a cost linear in N. A series stops when one
point exceeds ``--cap`` seconds. The fitted constants are printed as the Python table that
``pdcouple/limits.py`` holds (COST_MODEL) and written to ``exact_cost.json``.

    python benchmarks/bench_exact_cost.py            # ~10 min on 2 cores
    python benchmarks/bench_exact_cost.py --quick    # seconds, in-process, a smoke test
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from fractions import Fraction
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import add_common_args, markdown_table, peak_rss_mb, run_child, write_results  # noqa: E402

BACKENDS = ("flint", "fraction", "mpmath")
SECONDS_VARIABLE = "PDCOUPLE_MAX_SECONDS"
# (m, 1/h values) per series: P doubles at fixed m; the series stop at the first slow point.
SERIES = {
    "flint": [(2, (64, 128, 256, 512, 1024, 2048, 4096)), (4, (64, 128, 256, 512, 1024, 2048)),
              (8, (64, 128, 256, 512, 1024, 2048)), (16, (64, 128, 256, 512, 1024)), (32, (128, 256, 512))],
    "fraction": [(2, (64, 128, 256, 512, 1024)), (4, (64, 128, 256, 512)), (8, (64, 128, 256, 512)),
                 (16, (64, 128, 256))],
    "mpmath": [(2, (256, 512, 1024, 2048, 4096)), (8, (256, 512, 1024, 2048)), (32, (256, 512, 1024))],
}
LENGTHS = (3, 9, 17)          # bars for the N dependence (a = 1, b = 2), at 1/h = 256, m = 4
DIGITS = (50, 400, 2000)      # mpmath digits for the digits factor, at 1/h = 512, m = 4
QUICK = [("flint", 2, 32, 3, 50), ("fraction", 2, 32, 3, 50), ("mpmath", 2, 32, 3, 50), ("flint", 2, 32, 9, 50)]


def _no_flint() -> None:
    """Make the exact solve take the ``fractions.Fraction`` path (python-flint reported missing)."""
    for name, module in list(sys.modules.items()):
        if name.startswith("pdcouple.numeric") and hasattr(module, "have_flint"):
            module.have_flint = lambda: False


def bands(method: str, m: int) -> tuple[int, int]:
    """(lower, upper) of the generated kernel, read from its source (``LOWER, UPPER = l, u``)."""
    from pdcouple import api
    line = next(ln for ln in api.kernel_source(method=method, m=m).splitlines() if ln.startswith("LOWER"))
    lower, upper = line.split("=")[1].split(",")
    return int(lower), int(upper)


def measure(backend: str, m: int, inv_h: int, length: int, digits: int) -> dict:
    """One solve through the Python API (as ``pdcouple solve --json``): time, N, P, bands, peak RSS."""
    from pdcouple import api
    h = Fraction(1, inv_h)
    arithmetic = "exact" if backend != "mpmath" else f"mpmath:{digits}"
    case = api.case(method="MSCM", delta=str(m * h), m=m, length=length, a=1, b=2, arithmetic=arithmetic)
    api.solve(method="MSCM", delta="1/4", m=2, arithmetic=arithmetic)      # imports, lambdify
    lower, upper = bands("MSCM", m)
    if backend == "fraction":
        _no_flint()
    start = time.perf_counter()
    result = api.solve(case)
    elapsed = time.perf_counter() - start
    return {"backend": backend, "m": m, "inv_h": inv_h, "length": length, "digits": digits if backend == "mpmath" else 0,
            "N": result.dofs, "P": inv_h + 2 * m + 1, "lower": lower, "upper": upper,
            "total_s": elapsed, "solve_s": result.timings.get("solve"), "peak_rss_mb": peak_rss_mb()}


def model(row: dict, alpha: float, beta: float, d0: float | None) -> tuple[float, float]:
    """The two regressors of the cost model (peridynamic term, unknowns term) for one point."""
    digits = 1.0 + row["digits"] / d0 if d0 else 1.0
    return (row["P"] / 1000.0) ** alpha * row["m"] ** beta * digits, row["N"] / 1000.0 * digits


def _fit_linear(rows, alpha, beta, d0):
    """Nonnegative (c_pd, c_n) minimising the squared relative error, and that error."""
    best = None
    xs = [model(r, alpha, beta, d0) for r in rows]
    ts = [r["total_s"] for r in rows]
    s11 = sum((a / t) ** 2 for (a, _), t in zip(xs, ts))
    s22 = sum((b / t) ** 2 for (_, b), t in zip(xs, ts))
    s12 = sum(a * b / t ** 2 for (a, b), t in zip(xs, ts))
    y1 = sum(a / t for (a, _), t in zip(xs, ts))
    y2 = sum(b / t for (_, b), t in zip(xs, ts))
    det = s11 * s22 - s12 ** 2
    candidates = [(y1 / s11, 0.0), (0.0, y2 / s22)]
    if det > 0:
        candidates.append(((y1 * s22 - y2 * s12) / det, (y2 * s11 - y1 * s12) / det))
    for c1, c2 in candidates:
        if c1 < 0 or c2 < 0:
            continue
        err = sum(((c1 * a + c2 * b) / t - 1) ** 2 for (a, b), t in zip(xs, ts))
        if best is None or err < best[2]:
            best = (c1, c2, err)
    return best


def fit(rows: list[dict], with_digits: bool) -> dict:
    """Grid search over α, β (and d₀), linear least squares for c_pd, c_n at each."""
    best = None
    d0s = (25.0, 50.0, 100.0, 200.0, 300.0, 400.0, 600.0, 800.0, 1600.0, 3200.0, 1e9) if with_digits else (None,)
    for d0 in d0s:
        for i in range(0, 301, 2):
            alpha = 0.5 + i / 100
            for j in range(0, 401, 2):
                beta = j / 100
                got = _fit_linear(rows, alpha, beta, d0)
                if got and (best is None or got[2] < best[-1]):
                    best = (alpha, beta, d0, got[0], got[1], got[2])
    alpha, beta, d0, c_pd, c_n, err = best
    worst = max(abs(sum(c * x for c, x in zip((c_pd, c_n), model(r, alpha, beta, d0))) / r["total_s"] - 1)
                for r in rows)
    return {"alpha": alpha, "beta": beta, "digits_scale": d0 if with_digits and d0 < 1e9 else None,
            "c_pd": c_pd, "c_n": c_n, "rms_relative_error": math.sqrt(err / len(rows)),
            "max_relative_error": worst, "points": len(rows)}


def plan(backend: str):
    """The points of one backend, series by series (stop rule applied by the caller)."""
    for m, inv_hs in SERIES[backend]:
        yield [(backend, m, inv_h, 3, 50) for inv_h in inv_hs]
    if backend != "mpmath":
        yield [(backend, 4, 256, length, 50) for length in LENGTHS]
    else:
        yield [(backend, 4, 512, 3, digits) for digits in DIGITS]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    add_common_args(parser)
    parser.add_argument("--backends", nargs="+", default=list(BACKENDS), choices=BACKENDS)
    parser.add_argument("--cap", type=float, default=40.0, help="a series stops after a point slower than this (s)")
    parser.add_argument("--refit", type=Path, help="fit the rows of an earlier exact_cost.json instead of measuring")
    args = parser.parse_args(argv)
    if args.child is not None:
        backend, m, inv_h, length, digits = args.child
        print(json.dumps(measure(backend, int(m), int(inv_h), int(length), int(digits))))
        return 0
    os.environ.setdefault(SECONDS_VARIABLE, "1000000")    # the children measure; they must not refuse
    rows = json.loads(args.refit.read_text())["rows"] if args.refit else []
    if args.refit:
        series = []
    elif args.quick:
        series = [[point] for point in QUICK if point[0] in args.backends]
    else:
        series = [s for backend in args.backends for s in plan(backend)]
    for points in series:
        for point in points:
            if args.quick:
                r = measure(*point) | {"status": "ok (in-process)"}
            else:
                r = run_child(Path(__file__), [str(p) for p in point], args.timeout)
                r |= dict(zip(("backend", "m", "inv_h", "length", "digits"), point))
            rows.append(r)
            print(f"  {point}: {r.get('total_s', float('nan')):.3f} s {r.get('status')}", file=sys.stderr, flush=True)
            if not r.get("status", "").startswith("ok") or r["total_s"] > args.cap:
                break
    fits = {}
    for backend in args.backends:
        usable = [r for r in rows if r["backend"] == backend and r.get("status", "").startswith("ok")
                  and r["total_s"] >= (0.0 if args.quick else 0.05)]
        if len(usable) >= 2:
            fits[backend] = fit(usable, backend == "mpmath" and not args.quick)
    cols = ["backend", "m", "inv_h", "length", "digits", "N", "P", "total_s", "peak_rss_mb", "status"]
    print("## Exact and mpmath solve time (one api.solve: reference and coupled solve)\n")
    print(markdown_table(rows, cols, ["backend", "m", "1/h", "ℓ", "digits", "N", "P", "total s", "peak RSS MB",
                                      "status"]))
    print("\n## Fitted cost model t ≈ (c_pd (P/1000)^α m^β + c_n (N/1000)) (1 + digits/d₀)\n")
    print(markdown_table([{"backend": b} | f for b, f in fits.items()],
                         ["backend", "alpha", "beta", "digits_scale", "c_pd", "c_n", "rms_relative_error",
                          "max_relative_error", "points"]))
    print("\nCOST_MODEL = {")
    for b, f in fits.items():
        print(f'    "{b}": CostModel(c_pd={f["c_pd"]:.4g}, alpha={f["alpha"]:.2f}, beta={f["beta"]:.2f}, '
              f'c_n={f["c_n"]:.4g}, digits_scale={f["digits_scale"]}),')
    print("}")
    name = "exact_cost_quick" if args.quick else "exact_cost"
    if args.refit and args.refit.resolve() == (args.out / f"{name}.json").resolve():
        name += "_refit"
    csv_path, json_path = write_results(name, rows, args.out, {"command": " ".join(sys.argv), "fits": fits})
    print(f"\nwrote {csv_path} and {json_path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
