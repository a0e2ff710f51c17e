"""Accuracy against time: the front a user chooses from, across method, δ, m and arithmetic.

Two problems on the Table-1 bar (ℓ = 3, a = 1, b = 2, E = 1, mixed BC):

* ``x**4`` — the modeling-error problem of section 6.2.1; error = |Δ_max − v_max|, v_max the
  closed form of ``symbolic.modeling_error`` for the horizon profile of the method (constant for
  MDCM/MSCM, variable, eq. 26, for VHCM). The relative E_r of eq. (67) is reported
  beside it; it does not go to zero with δ at fixed m, so a front on E_r would only pick
  coincidences such as MDCM δ = 1/8, m = 4.
* ``sin(x)`` — a non-polynomial solution; error = max_k |u_CM(x_k) − u(x_k)| (FDM included).

Each point is one ``pdcouple.pipeline.run`` (its own FDM reference included) timed end to end
(wall clock of the call). Arithmetics: float64 with the naive and the stable Δ path, mpmath at 30
digits and exact rationals (python-flint) on the grids where they take seconds, not hours.

    python benchmarks/bench_accuracy.py --docs     # writes docs/img/accuracy_vs_time.png and the
                                                   # table in docs/performance.md (one command)
    python benchmarks/bench_accuracy.py --quick    # seconds; plot and data under --out only
"""
from __future__ import annotations

import argparse
import math
import re
import sys
import time
from fractions import Fraction
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import (A, B, LENGTH, ROOT, add_common_args, make_case, markdown_table, solve_case,  # noqa: E402
                     write_results)

METHODS = ("FDM", "MDCM", "MSCM", "VHCM")
PROBLEMS = ("x**4", "sin(x)")
DELTAS = [Fraction(1, 2 ** k) for k in range(3, 13)]          # 1/8 … 1/4096
MS = (2, 4, 8)
ARITHMETICS = ("float64:naive", "float64:stable", "mpmath:30", "exact")
SLOW_LIMIT = 900               # unknowns at most for mpmath and exact (seconds per run)
DOCS_PNG = ROOT / "docs" / "img" / "accuracy_vs_time.png"
DOCS_PAGE = ROOT / "docs" / "performance.md"
BEGIN, END = "<!-- accuracy-table:begin -->", "<!-- accuracy-table:end -->"


def v_max(method: str, delta: Fraction) -> float:
    """v_max of eq. (20)/(70) for u = x⁴ with the method's horizon profile (symbolic.modeling_error)."""
    from pdcouple.symbolic.modeling_error import modeling_error
    from pdcouple.symbolic.vocabulary import horizon_of
    return float(modeling_error(LENGTH, A, B, delta, "x**4", "mixed", horizon=horizon_of(method)).v_max)


def run_point(method: str, problem: str, delta: Fraction, m: int, arithmetic: str) -> dict:
    name, _, option = arithmetic.partition(":")
    if name == "float64":
        case = make_case(method, delta, m, solution=problem, delta_method=option)
    elif name == "mpmath":
        case = make_case(method, delta, m, solution=problem, arithmetic="mpmath", dps=int(option))
    else:
        case = make_case(method, delta, m, solution=problem, arithmetic="exact")
    t0 = time.perf_counter()
    res = solve_case(case)
    wall = time.perf_counter() - t0
    row = {"method": method, "problem": problem, "delta": str(delta), "m": m, "arithmetic": arithmetic,
           "dofs": res.dofs, "time_s": wall}
    if problem == "x**4":
        from pdcouple.symbolic.modeling_error import relative_error
        v = v_max(method, delta)
        row |= {"delta_max": float(res.delta_max), "v_max": v, "error": abs(float(res.delta_max) - v),
                "E_r": relative_error(res.delta_max, v), "error_kind": "|Δmax − vmax|"}
    else:
        row |= {"error": float(res.max_error), "error_kind": "max|u_CM − u|"}
    return row


def grid(quick: bool):
    deltas = DELTAS[:1] if quick else DELTAS
    ms = (2,) if quick else MS
    arithmetics = ("float64:naive", "exact") if quick else ARITHMETICS
    for problem in PROBLEMS:
        for method in METHODS:
            if problem == "x**4" and method == "FDM":
                continue
            for delta in deltas:
                for m in ms:
                    for arithmetic in arithmetics:
                        if arithmetic == "exact" and problem != "x**4":
                            continue                  # sin(x) has no exact rational f_b
                        if method == "FDM" and arithmetic == "float64:stable":
                            continue
                        n = 3 * m / delta
                        if not arithmetic.startswith("float64") and n > SLOW_LIMIT:
                            continue
                        if method == "FDM" and m != ms[0]:
                            continue
                        yield method, problem, delta, m, arithmetic


def flag_roundoff(rows: list[dict], tolerance: float = 1e-3) -> None:
    """Mark float64:naive points whose error differs from the stable path's on the same case by
    more than ``tolerance`` (relative): their error is round-off, not the method's (a lucky
    cancellation can make it look small). They are plotted hollow and left out of the front."""
    stable = {(r["method"], r["problem"], r["delta"], r["m"]): r["error"] for r in rows
              if r["arithmetic"] == "float64:stable"}
    for r in rows:
        ref = stable.get((r["method"], r["problem"], r["delta"], r["m"]))
        r["roundoff"] = (r["arithmetic"] == "float64:naive" and ref is not None
                         and abs(r["error"] - ref) > tolerance * abs(ref))


def pareto(rows: list[dict]) -> list[dict]:
    """Points no other point beats in both time and error (sorted by time); round-off points excluded."""
    front, best = [], math.inf
    rows = [r for r in rows if not r.get("roundoff")]
    for r in sorted(rows, key=lambda r: (r["time_s"], r["error"])):
        if r["error"] < best * (1 - 1e-6):        # equal errors (float vs exact) do not re-enter
            front.append(r)
            best = r["error"]
    return front


def plot(rows: list[dict], path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    colors = {"FDM": "black", "MDCM": "tab:blue", "MSCM": "tab:orange", "VHCM": "tab:green"}
    markers = {"float64:naive": "o", "float64:stable": "s", "mpmath:30": "^", "exact": "D"}
    fig, axes = plt.subplots(1, 2, figsize=(12, 5))
    for ax, problem in zip(axes, PROBLEMS):
        sel = [r for r in rows if r["problem"] == problem and r["error"] > 0]
        for method in METHODS:
            for arithmetic, marker in markers.items():
                for hollow in (False, True):
                    pts = [r for r in sel if r["method"] == method and r["arithmetic"] == arithmetic
                           and bool(r.get("roundoff")) == hollow]
                    if pts:
                        ax.scatter([r["time_s"] for r in pts], [r["error"] for r in pts], marker=marker,
                                   s=[14 + 5 * r["m"] for r in pts], alpha=0.75,
                                   facecolors="none" if hollow else colors[method],
                                   edgecolors=colors[method] if hollow else "none")
        front = pareto(sel)
        if front:
            ax.step([r["time_s"] for r in front], [r["error"] for r in front], where="post", color="gray", lw=1,
                    ls="--", label="front")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("wall time of one case [s] (FDM reference included)")
        ax.set_ylabel("|Δ_max − v_max|" if problem == "x**4" else "max |u_CM − u|")
        ax.set_title("u = x⁴: Δ_max against the closed-form v_max" if problem == "x**4"
                     else "u = sin(x): error against the exact solution")
        ax.grid(True, which="both", alpha=0.3)
    from matplotlib.lines import Line2D
    handles = [Line2D([], [], color=c, marker="o", ls="", label=k) for k, c in colors.items()]
    handles += [Line2D([], [], color="gray", marker=mk, ls="", label=k) for k, mk in markers.items()]
    handles += [Line2D([], [], color="gray", marker="o", mfc="none", ls="", label="naive Δ, round-off")]
    handles += [Line2D([], [], color="gray", ls="--", label="front (no point better in both)")]
    fig.legend(handles=handles, loc="lower center", ncol=10, fontsize=8, frameon=False)
    fig.suptitle("Accuracy against time (mixed BC, ℓ = 3, a = 1, b = 2; marker size ∝ m)")
    fig.tight_layout(rect=(0, 0.06, 1, 0.96))
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def front_table(rows: list[dict]) -> str:
    parts = []
    cols = ["method", "delta", "m", "arithmetic", "dofs", "time_s", "error", "E_r"]
    heads = ["method", "δ", "m", "arithmetic", "N", "time s", "error", "E_r (eq. 67)"]
    for problem in PROBLEMS:
        sel = [r for r in rows if r["problem"] == problem and r["error"] > 0]
        kind = sel[0]["error_kind"] if sel else ""
        parts.append(f"**u = {problem}** — error = {kind}; the front (no other point is both faster and more "
                     f"accurate):\n\n" + markdown_table(pareto(sel), cols, heads))
    return "\n\n".join(parts)


def update_docs(table: str, command: str) -> bool:
    if not DOCS_PAGE.exists():
        return False
    text = DOCS_PAGE.read_text()
    if BEGIN not in text or END not in text:
        return False
    block = f"{BEGIN}\n<!-- generated by `{command}`; do not edit by hand -->\n\n{table}\n\n{END}"
    DOCS_PAGE.write_text(re.sub(re.escape(BEGIN) + ".*?" + re.escape(END), lambda _: block, text, flags=re.S))
    return True


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    add_common_args(parser)
    parser.add_argument("--docs", action="store_true",
                        help=f"write {DOCS_PNG.relative_to(ROOT)} and the front table in {DOCS_PAGE.relative_to(ROOT)}")
    args = parser.parse_args(argv)
    from pdcouple.kernels import kernel
    for method in METHODS:                     # kernels generated/imported before any clock starts
        for m in MS:
            kernel(method, "mixed", m)
    rows = []
    for point in grid(args.quick):
        rows.append(run_point(*point))
        r = rows[-1]
        print(f"  {r['problem']:7s} {r['method']:4s} δ={r['delta']:7s} m={r['m']} {r['arithmetic']:15s} "
              f"N={r['dofs']:<7d} {r['time_s']:.3g} s  error={r['error']:.3g}", file=sys.stderr, flush=True)
    flag_roundoff(rows)
    name = "accuracy_quick" if args.quick else "accuracy"
    command = "python benchmarks/bench_accuracy.py --docs"
    csv_path, json_path = write_results(name, rows, args.out, {"command": " ".join(sys.argv)})
    png = DOCS_PNG if args.docs else args.out / f"{name}.png"
    plot(rows, png)
    cols = ["problem", "method", "delta", "m", "arithmetic", "dofs", "time_s", "error", "E_r", "roundoff"]
    full = markdown_table(rows, cols, ["problem", "method", "δ", "m", "arithmetic", "N", "time s", "error", "E_r",
                                       "round-off"])
    table = front_table(rows)
    (args.out / f"{name}.md").write_text(f"# Accuracy against time (all points)\n\n{full}\n\n# Front\n\n{table}\n")
    print("## Accuracy against time: the front\n")
    print(table)
    if args.docs:
        print(f"\ndocs table updated: {update_docs(table, command)}")
    print(f"\nwrote {csv_path}, {json_path}, {args.out / (name + '.md')} and {png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
