"""Banded against dense: the same assembled float64 system solved both ways, in one run.

For the Table-1 cases (u = x⁴, mixed BC, δ = 1/8 … 1/64, m = 2, 4, 8; the paper's finest is
δ = 1/64, m = 8, about 1600 unknowns) and a few larger grids where a dense matrix still fits,
each coupled system is assembled once; then

* banded: ``numeric.solve.solve_float`` (the path ``pdcouple solve`` takes),
* dense:  ``System.dense()`` (the N × N matrix the paper's code builds) + ``numpy.linalg.solve``,

are timed (best of ``--repeat``), and the ratios dense/banded of the solve alone and of
matrix-build + solve are reported, with the agreement of the two solutions.

    python benchmarks/bench_dense.py             # Table 1 + N ≈ 3·10³, 6·10³
    python benchmarks/bench_dense.py --quick
"""
from __future__ import annotations

import argparse
import sys
import time
from fractions import Fraction
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import add_common_args, make_case, markdown_table, write_results  # noqa: E402

METHODS = ("MDCM", "MSCM", "VHCM")
TABLE1 = [(Fraction(1, d), m) for d in (8, 16, 32, 64) for m in (2, 4, 8)]
EXTRA = [(Fraction(1, 128), 8), (Fraction(1, 256), 8)]       # N ≈ 3·10³ and 6·10³
QUICK = [(Fraction(1, 8), 2), (Fraction(1, 16), 4)]


def best_time(fn, repeat: int):
    best, out = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def system_of(method: str, delta, m: int):
    """The float64 system of the case as ``pdcouple solve`` assembles it (pdcouple.pipeline._assemble)."""
    from pdcouple.loads import nodal_data
    from pdcouple.model import geometry
    from pdcouple.pipeline import _assemble
    case = make_case(method, delta, m)
    problem, disc, options = case.problem, case.disc, case.options
    geo = geometry(problem, disc, options)
    data = nodal_data(problem, disc.h, geo.n, options)
    return _assemble(problem, disc, geo, data, options)


def measure(method: str, delta, m: int, repeat: int) -> dict:
    from pdcouple.numeric.solve import solve_float
    from pdcouple.numeric.assemble import assemble as _  # noqa: F401  (import cost outside the clock)
    t_asm, system = best_time(lambda: system_of(method, delta, m), repeat)
    t_band, x_band = best_time(lambda: solve_float(system), repeat)
    t_build, A = best_time(system.dense, repeat)
    t_dense, x_dense = best_time(lambda: np.linalg.solve(A, system.rhs), repeat)
    scale = float(np.max(np.abs(x_band)))
    return {"method": method, "delta": str(delta), "m": m, "dofs": system.size,
            "bandwidth": f"({system.lower}, {system.upper})", "assemble_s": t_asm,
            "banded_solve_s": t_band, "dense_build_s": t_build, "dense_solve_s": t_dense,
            "ratio_solve": t_dense / t_band, "ratio_build_solve": (t_build + t_dense) / t_band,
            "dense_matrix_mb": A.nbytes / 2**20, "band_mb": system.ab.nbytes / 2**20,
            "rel_diff": float(np.max(np.abs(x_band - x_dense))) / scale if scale else 0.0}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    add_common_args(parser)
    parser.add_argument("--methods", nargs="+", default=list(METHODS), choices=METHODS)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args(argv)
    cases = QUICK if args.quick else TABLE1 + EXTRA
    rows = []
    for method in args.methods:
        for delta, m in cases:
            rep = args.repeat if not args.quick else 2
            if delta < Fraction(1, 64):
                rep = min(rep, 2)
            rows.append(measure(method, delta, m, rep))
            r = rows[-1]
            print(f"  {method} δ={delta} m={m} N={r['dofs']} ratio={r['ratio_solve']:.0f}", file=sys.stderr, flush=True)
    cols = ["method", "delta", "m", "dofs", "bandwidth", "banded_solve_s", "dense_build_s", "dense_solve_s",
            "ratio_solve", "ratio_build_solve", "dense_matrix_mb", "rel_diff"]
    print("## Banded vs dense numpy.linalg.solve (same float64 system)\n")
    print(markdown_table(rows, cols, ["method", "δ", "m", "N", "(l, u)", "banded s", "dense build s", "dense solve s",
                                      "dense/banded (solve)", "dense/banded (build+solve)", "dense MB", "rel. diff"]))
    finest = [r for r in rows if r["delta"] == "1/64" and r["m"] == 8]
    if finest:
        print("\nPaper's finest Table-1 case (δ = 1/64, m = 8): "
              + ", ".join(f"{r['method']} {r['ratio_solve']:.0f}×" for r in finest))
    name = "dense_quick" if args.quick else "dense"
    csv_path, json_path = write_results(name, rows, args.out, {"command": " ".join(sys.argv)})
    print(f"\nwrote {csv_path} and {json_path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
