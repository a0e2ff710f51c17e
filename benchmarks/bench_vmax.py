"""Time the exact v_max of configurations the paper never treats (target: under 2 s each).

Run from the repository root: ``python benchmarks/bench_vmax.py [--quick]``. Each row is a fresh
configuration (new ℓ, a, b, δ, solution), so sympy's caches do not carry the answer over from a
previous row; the first row also pays sympy's first-use costs. Prints a Markdown table.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from pdcouple.symbolic.modeling_error import vmax_report  # noqa: E402

CONFIGS = [
    # length, a, b, delta, solution, bc, horizon
    ("7/2", "3/5", "23/10", "1/10", "x**4", "dirichlet", "variable"),
    ("7/2", "3/5", "23/10", "delta", "x**4", "dirichlet", "variable"),
    ("5", "1/3", "17/4", "1/12", "x**6 - 4*x**5 + x", "mixed", "variable"),
    ("9/2", "5/4", "2", "1/7", "3*x**5 - x**4", "dirichlet", "constant"),
    ("11/3", "2/3", "3", "delta", "x**5", "dirichlet", "variable"),
    ("4", "1", "5/2", "1/9", "x**8 - x**7", "dirichlet", "variable"),
    ("13/4", "1/2", "9/4", "1/11", "(x - 3/2)**5", "mixed", [("1/2", "0"), ("1", "1/5"), ("9/4", "0")]),
    ("6", "2", "5", "1/13", "x**10", "dirichlet", "constant"),
]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="first two configurations only")
    configs = CONFIGS[:2] if parser.parse_args().quick else CONFIGS
    print("| configuration | v_max | x_max | seconds |\n|---|---|---|---|")
    worst = 0.0
    for length, a, b, d, sol, bc, horizon in configs:
        start = time.perf_counter()
        report = vmax_report(length, a, b, d, sol, bc, horizon)
        elapsed = time.perf_counter() - start
        worst = max(worst, elapsed)
        name = f"ℓ={length} a={a} b={b} δ={d} u={sol} {bc} {horizon if isinstance(horizon, str) else 'profile'}"
        vmax = f"{report['v_max_float']:.10g}" if report["v_max_float"] is not None else report["v_max"]
        xmax = f"{report['x_max_float']:.10g}" if report["x_max_float"] is not None else report["x_max"]
        print(f"| {name} | `{vmax}` | `{xmax}` | {elapsed:.3f} |")
    print(f"\nworst {worst:.3f} s (target < 2 s)")


if __name__ == "__main__":
    main()
