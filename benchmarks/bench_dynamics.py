"""Dynamics benchmark: one central-difference step against one CSR matrix–vector product.

For FDM, the PD model and MDCM, MSCM (text), VHCM with m = 8 on a Dirichlet bar of about N
unknowns (patch in the middle third), this measures in one process

* ``setup_s``: static rows from the kernel, constraint elimination (sparse LU of the constraint
  block) and the spectrum (probe bar, bulk bound) that fixes Δt;
* ``step_ms``: one step of ``pdcouple.dynamics.simulate.Stepper`` (the constraints solved at every
  step), the median over repetitions of 50 steps;
* ``matvec_ms``: one ``scipy.sparse`` CSR product K @ x with the static matrix K of the same system
  (all rows and unknowns), the median over the same number of products;
* ``ratio`` = step / matvec (target ≤ 3).

    python benchmarks/bench_dynamics.py              # N = 10⁶, m = 8 (about a minute)
    python benchmarks/bench_dynamics.py --quick      # N = 10⁴, seconds
    python benchmarks/bench_dynamics.py --plot benchmarks/results/dynamics.json --figure docs/img/dynamics_cost.png
                                                     # the figure of docs/performance.md from saved rows
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import add_common_args, markdown_table, write_results  # noqa: E402

METHODS = (("FDM", None), ("PD", None), ("MDCM", None), ("MSCM", "text"), ("VHCM", None))


def measure(method: str, variant, m: int, n: int, repeats: int, steps: int = 50) -> dict:
    import numpy as np
    from pdcouple.dynamics.simulate import Stepper, prepare, stable_step
    third = n // 3
    sizes = (n, 0, 0) if method in ("FDM", "PD") else (third, n - 2 * third, third)
    t0 = time.perf_counter()
    model = prepare(method, m, sizes, variant=variant)
    dt = stable_step(model)
    stepper = Stepper(model.reduced, dt)
    setup = time.perf_counter() - t0
    rng = np.random.default_rng(1)
    x, old = rng.standard_normal(model.reduced.size), rng.standard_normal(model.reduced.size)
    K = model.reduced.system.K.tocsr()
    v = rng.standard_normal(K.shape[1])
    step_times, matvec_times = [], []
    for _ in range(repeats):
        t = time.perf_counter()
        for _ in range(steps):
            x, old = stepper.step(x, old), x
        step_times.append((time.perf_counter() - t) / steps)
        t = time.perf_counter()
        for _ in range(steps):
            K @ v
        matvec_times.append((time.perf_counter() - t) / steps)
        x /= np.abs(x).max()
        old /= np.abs(old).max()
    step, matvec = statistics.median(step_times), statistics.median(matvec_times)
    return {"method": method, "variant": variant, "m": m, "unknowns": int(K.shape[0]),
            "inertial": model.reduced.size, "nnz": int(K.nnz), "setup_s": setup, "step_ms": 1e3 * step,
            "matvec_ms": 1e3 * matvec, "ratio": step / matvec, "dt": dt,
            "lambda_max": model.spectrum.lambda_max}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_common_args(parser)
    parser.add_argument("--size", type=float, default=1e6, help="unknowns (default 10⁶)")
    parser.add_argument("--m", type=int, default=8)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--plot", default=None, help="draw the figure from these saved rows (JSON) instead of measuring")
    parser.add_argument("--figure", default=None, help="write the figure (PNG, and PDF beside it) here")
    args = parser.parse_args(argv)
    if args.plot:
        import json
        rows = json.loads(Path(args.plot).read_text())["rows"]
        figure(rows, Path(args.figure or "dynamics_cost.png"))
        return 0
    n = 10_000 if args.quick else int(args.size)
    repeats = 3 if args.quick else args.repeats
    rows = [measure(method, variant, args.m, n, repeats) for method, variant in METHODS]
    columns = ["method", "m", "unknowns", "nnz", "setup_s", "step_ms", "matvec_ms", "ratio"]
    print(markdown_table(rows, columns, ["method", "m", "N", "nnz", "setup (s)", "step (ms)", "CSR K·x (ms)",
                                         "step / matvec"]))
    name = "dynamics_quick" if args.quick else "dynamics"
    write_results(name, rows, args.out, {"m": args.m, "size": n, "repeats": repeats})
    if args.figure:
        figure(rows, Path(args.figure))
    return 0


def figure(rows: list[dict], path: Path) -> None:
    """Bars: one step and one CSR product K·x per method, with the ratio printed above each pair."""
    import numpy as np
    from matplotlib.figure import Figure
    labels = [r["method"] + (f"\n({r['variant']})" if r.get("variant") else "") for r in rows]
    fig = Figure(figsize=(3.4, 2.4))
    ax = fig.subplots()
    at = np.arange(len(rows))
    ax.bar(at - 0.2, [r["step_ms"] for r in rows], 0.4, label="one step", color="tab:blue")
    ax.bar(at + 0.2, [r["matvec_ms"] for r in rows], 0.4, label="CSR $K\\,x$", color="tab:gray", hatch="//")
    for i, r in enumerate(rows):
        ax.text(i, max(r["step_ms"], r["matvec_ms"]) * 1.04, f"{r['ratio']:.2f}×", ha="center", fontsize=8)
    ax.set_xticks(at, labels, fontsize=8)
    ax.set_ylabel("time (ms)", fontsize=8)
    ax.set_title(f"N = {rows[0]['unknowns']:,}, m = {rows[0]['m']}", fontsize=8)
    ax.tick_params(labelsize=8)
    ax.legend(fontsize=8, frameon=False)
    ax.set_ylim(0, 1.2 * max(max(r["step_ms"], r["matvec_ms"]) for r in rows))
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=300)
    fig.savefig(path.with_suffix(".pdf"), metadata={"CreationDate": None})


if __name__ == "__main__":
    sys.exit(main())
