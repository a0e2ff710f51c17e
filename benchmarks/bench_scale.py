"""Scale benchmark: FDM, MDCM, MSCM, VHCM from 10³ to 10⁷ unknowns for m = 2, 8, 32.

For every (method, m, N) a fresh child process solves the Table-1 problem (u = x⁴, mixed BC,
ℓ = 3, a = 1, b = 2, δ = m h) through ``pdcouple.pipeline.run`` and reports the stage timings
(loads, FDM reference, assembly, solve, Δ, total) and its peak resident memory. The exponent of
time against N is fitted by least squares on log–log from 10⁵ to 10⁷ unknowns.

``pipeline`` is the end-to-end work of one case on the chosen Δ path: f_b at the nodes, the FDM reference
(assemble + solve), the coupled assembly and solve, and Δ / Δ_max; kernel generation and
imports are done before the clock starts (they are paid once per process, reported as
``setup_s``). ``--delta-method`` picks the Δ path of ``pdcouple.pipeline`` (``naive``: float
subtraction; ``stable``: the double-double refinement of numeric.delta).

    python benchmarks/bench_scale.py --max-gb 10      # full run (~7 min; up to ~5.5 GB per point)
    python benchmarks/bench_scale.py --quick         # seconds, in-process
    python benchmarks/bench_scale.py --methods MSCM --m 8 --sizes 1e5 1e6 1e7
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import (add_common_args, delta_for_unknowns, fit_exponent, make_case,  # noqa: E402
                     markdown_table, peak_rss_mb, reference_of, run_child, solve_case, warm_up, write_results)

METHODS = ("FDM", "MDCM", "MSCM", "VHCM")
FULL_SIZES = (1e3, 1e4, 1e5, 3e5, 1e6, 3e6, 1e7)
FULL_M = (2, 8, 32)
QUICK_SIZES = (1e3, 4e3)
QUICK_M = (8,)
FIT_RANGE = (1e5, 1e7)


def _numeric_pipeline(case, method: str) -> tuple[dict, int]:
    """The naive-Δ path of ``pdcouple.pipeline.run`` stage by stage on the numeric layer (no
    refinement): f_b at the nodes, FDM assemble + solve, coupled assemble + solve, Δ, Δ_max and
    max |u_CM − u|."""
    from pdcouple.kernels import kernel
    from pdcouple.loads import nodal_data
    from pdcouple.model import Discretization, geometry
    from pdcouple.numeric.assemble import assemble
    from pdcouple.numeric.solve import solve
    from pdcouple.numeric.delta import delta as delta_of, max_abs, signed_max
    problem, disc, options = case.problem, case.disc, case.options
    h, E, bc = disc.h, problem.E, problem.bc
    t = {}
    clock = time.perf_counter()

    def lap(name):
        nonlocal clock
        now = time.perf_counter()
        t[name] = now - clock
        clock = now
    sizes_f = geometry(problem, Discretization(method="FDM", delta=h, m=1), options).sizes
    data = nodal_data(problem, h, sum(sizes_f), options)
    lap("loads")
    ref = assemble(kernel("FDM", bc, disc.m), sizes_f, h, E, data.fb, data.g, data.u0, data.ul)
    lap("ref_assemble")
    u_fdm = ref.to_grid(solve(ref))
    del ref
    lap("ref_solve")
    dofs = len(u_fdm)
    if method != "FDM":
        sizes = geometry(problem, disc, options).sizes
        system = assemble(kernel(method, bc, disc.m, disc.kernel_variant), sizes, h, E, data.fb, data.g,
                          data.u0, data.ul, options.arithmetic, disc.kappa_factor)
        lap("assemble")
        u_cm = system.to_grid(solve(system))
        dofs = system.size
        del system
        lap("solve")
        d = delta_of(u_cm, u_fdm)
        signed_max(d)
        max_abs(u_cm - data.u)
        lap("delta")
    return t, dofs


def measure(method: str, m: int, n_target: int, delta_method: str, repeat: int, driver: str = "numeric") -> dict:
    """One case in this process: best-of-``repeat`` stage timings and the peak RSS.

    ``driver = "numeric"``: the naive-Δ path on the numeric layer (:func:`_numeric_pipeline`);
    ``driver = "run"``: ``pdcouple.pipeline.run`` itself, with its own timings.
    """
    t0 = time.perf_counter()
    delta = delta_for_unknowns(n_target, m)
    case = make_case(method, delta, m, delta_method=delta_method)
    warm_up(case)
    setup = time.perf_counter() - t0
    rss0 = peak_rss_mb()
    best = None
    for _ in range(repeat):
        if driver == "numeric":
            t, dofs = _numeric_pipeline(case, method)
            row = {"loads_s": t["loads"], "reference_s": t["ref_assemble"] + t["ref_solve"],
                   "assemble_s": t.get("assemble", t["ref_assemble"]), "solve_s": t.get("solve", t["ref_solve"]),
                   "delta_s": t.get("delta"), "ref_refine_s": None, "refine_s": None}
            row["pipeline_s"] = row["total_s"] = sum(t.values())
            if method == "FDM":
                row["reference_s"] = None
        elif method == "FDM":
            ref = reference_of(case)
            t = dict(ref.timings)
            dofs = len(ref.u)
            row = {"loads_s": t.get("loads"), "reference_s": None, "assemble_s": t.get("assemble"),
                   "solve_s": t.get("solve"), "ref_refine_s": t.get("refine"), "refine_s": None, "delta_s": None,
                   "total_s": sum(v for v in t.values())}
            row["pipeline_s"] = row["total_s"] if delta_method == "stable" else (
                row["loads_s"] + row["assemble_s"] + row["solve_s"])
        else:
            res = solve_case(case)
            t = res.timings
            dofs = res.dofs
            row = {"loads_s": t.get("reference_loads"),
                   "reference_s": t.get("reference_assemble", 0.0) + t.get("reference_solve", 0.0),
                   "ref_refine_s": t.get("reference_refine"),
                   "assemble_s": t.get("assemble"), "solve_s": t.get("solve"), "refine_s": t.get("refine"),
                   "delta_s": t.get("delta"), "total_s": t.get("total")}
            # The work the chosen Δ path needs: loads, FDM reference, assemble, solve, Δ (which holds
            # the coupled refinement on the stable path) and, on the stable path only (the refinement
            # of the reference is lazy), the reference refinement.
            row["pipeline_s"] = (row["loads_s"] + row["reference_s"] + row["assemble_s"] + row["solve_s"]
                                 + row["delta_s"] + ((row["ref_refine_s"] or 0.0) if delta_method == "stable" else 0.0))
        if best is None or row["pipeline_s"] < best["pipeline_s"]:
            best = row
    return {"method": method, "m": m, "n_target": int(n_target), "dofs": dofs, "delta": str(delta),
            "delta_method": delta_method if method != "FDM" else "", "driver": driver, **best,
            "setup_s": setup, "baseline_rss_mb": rss0, "peak_rss_mb": peak_rss_mb()}


def estimated_gb(method: str, m: int, n_target: float) -> float:
    """Rough peak memory: the band (l+u+1)·N, the gbsv copy of the banded core, ~12 vectors of N."""
    from pdcouple.kernels import kernel
    k = kernel(method, "mixed", m)
    lower, upper = k.LOWER, k.UPPER
    core = 1.0 if method == "FDM" else 0.4
    return 8 * n_target * ((lower + upper + 1) + core * (2 * lower + upper + 1) + 12) / 1e9


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    add_common_args(parser)
    parser.add_argument("--methods", nargs="+", default=list(METHODS), choices=METHODS)
    parser.add_argument("--m", nargs="+", type=int, default=None, help=f"default {FULL_M} ({QUICK_M} with --quick)")
    parser.add_argument("--sizes", nargs="+", type=float, default=None, help="target numbers of unknowns")
    parser.add_argument("--delta-method", default="naive", choices=("naive", "stable"))
    parser.add_argument("--repeat", type=int, default=3, help="best of R runs for N ≤ 10⁵")
    parser.add_argument("--repeat-large", type=int, default=1, help="best of R runs for N > 10⁵")
    parser.add_argument("--max-gb", type=float, default=12.0, help="skip cases estimated above this peak memory")
    parser.add_argument("--driver", choices=("numeric", "run"), default=None,
                        help="numeric: the naive-Δ path stage by stage on numeric/ (default for --delta-method naive); "
                             "run: pdcouple.pipeline.run (default for stable)")
    parser.add_argument("--in-process", action="store_true", help="no child processes (RSS is then cumulative)")
    args = parser.parse_args(argv)
    if args.child is not None:
        method, m, n, dm, rep, driver = args.child
        print(json.dumps(measure(method, int(m), int(float(n)), dm, int(rep), driver)))
        return 0
    sizes = args.sizes or (QUICK_SIZES if args.quick else FULL_SIZES)
    ms = args.m or (QUICK_M if args.quick else FULL_M)
    in_process = args.in_process or args.quick
    driver = args.driver or ("numeric" if args.delta_method == "naive" else "run")
    rows = []
    for method in args.methods:
        for m in (ms if method != "FDM" else ms[:1]):
            for n in sizes:
                rep = 1 if args.quick else (args.repeat if n <= 1e5 else args.repeat_large)
                est = estimated_gb(method, m, n)
                if est > args.max_gb:
                    row = {"method": method, "m": m, "n_target": int(n), "status": f"skipped (est. {est:.1f} GB > --max-gb)"}
                elif in_process:
                    row = measure(method, m, int(n), args.delta_method, rep, driver) | {"status": "ok (in-process)"}
                else:
                    row = run_child(Path(__file__), [method, str(m), str(int(n)), args.delta_method, str(rep), driver],
                                    args.timeout) | {"method": method, "m": m, "n_target": int(n)}
                row["estimated_gb"] = est
                rows.append(row)
                print(f"  {method:4s} m={m:<3d} N={int(n):>9d}  pipeline={row.get('pipeline_s', float('nan')):.3f} s  "
                      f"rss={row.get('peak_rss_mb', float('nan')):.0f} MB  {row.get('status')}", file=sys.stderr, flush=True)
    fits = []
    for method in args.methods:
        for m in (ms if method != "FDM" else ms[:1]):
            sel = [r for r in rows if r["method"] == method and r["m"] == m and r.get("total_s")
                   and FIT_RANGE[0] <= r["n_target"] <= FIT_RANGE[1]]
            if len(sel) >= 2:
                fits.append({"method": method, "m": m, "from_N": min(r["dofs"] for r in sel),
                             "to_N": max(r["dofs"] for r in sel), "points": len(sel),
                             "exponent_pipeline": fit_exponent([r["dofs"] for r in sel], [r["pipeline_s"] for r in sel]),
                             "exponent_total": fit_exponent([r["dofs"] for r in sel], [r["total_s"] for r in sel]),
                             "exponent_solve": fit_exponent([r["dofs"] for r in sel], [r["solve_s"] for r in sel])})
    cols = ["method", "m", "dofs", "assemble_s", "solve_s", "delta_s", "reference_s", "loads_s", "pipeline_s",
            "ref_refine_s", "total_s", "peak_rss_mb", "status"]
    print(f"## Scale (Δ path: {args.delta_method}, driver: {driver})\n")
    print(markdown_table(rows, cols, ["method", "m", "N", "assemble s", "solve s", "Δ s", "FDM ref s", "loads s",
                                      "pipeline s", "ref. refine s", "total s", "peak RSS MB", "status"]))
    if fits:
        print(f"\n## Fitted exponent of time vs N ({FIT_RANGE[0]:.0e} to {FIT_RANGE[1]:.0e})\n")
        print(markdown_table(fits, ["method", "m", "from_N", "to_N", "points", "exponent_pipeline", "exponent_total",
                                    "exponent_solve"]))
    name = "scale_quick" if args.quick else "scale"
    csv_path, json_path = write_results(name, rows, args.out, {"delta_method": args.delta_method, "driver": driver, "fits": fits,
                                                               "command": " ".join(sys.argv)})
    if fits:
        write_results(name + "_fits", fits, args.out)
    print(f"\nwrote {csv_path} and {json_path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
