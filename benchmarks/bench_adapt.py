"""Adaptivity benchmark: the adaptive loop plus its final coupled solve against one fine (PD) solve.

The bar ℓ = 3, mixed BC, no body force and traction g = 1, one localized stiffness drop

    E(x) = 1 − (3/5) exp(−K (x − 17/10)²),   K = 400 000 (width 1/√(2K) ≈ 1.1·10⁻³),

m = 8, h = 1/p with p a multiple of 20 and 3p ≈ N (10⁶ unknowns: h ≈ 3·10⁻⁶, δ = 8h ≈ 2.4·10⁻⁵).
Without patches the local model's error ‖u_FDM − u_PD‖∞ is about 10 τ at the default τ, so patches
are needed. Four cases, each in a fresh child process:

* ``adapt`` (A): ``pdcouple.adapt.adapt(problem, "MSCM", δ, 8, τ)`` without verification: the
  indicator, the placements, their coupled solves and a-posteriori estimates; the accepted
  placement's coupled solution is the final coupled solve. Its ``timings`` and the number of
  coupled solves are reported. Afterwards (untimed) the accepted placement is checked against τ
  with ``pdcouple.adapt.loop.true_error`` (cancellation-safe difference from a PD solve), and the
  error without patches is measured the same way.
* ``coupled_once`` (context): the nodal data and one coupled solve of the placement ``adapt``
  accepts (``pdcouple.adapt.loop.coupled_solution``, as the loop calls it), found by an untimed
  ``adapt`` first: the cost of the final coupled solve alone, so B over it bounds the ratio a loop
  of one solve with no other work could reach.
* ``fine`` (B): what one fine solve costs in float64: the nodal data (``pdcouple.loads.nodal_data``)
  and ``pdcouple.pipeline.solve_on_grid`` with PD on the whole bar (assembly + banded solve). Its
  error against the cancellation-safe PD solution is reported (untimed): about 4·10⁻⁶ here, 400 τ,
  so this solve cannot tell whether τ is met.
* ``fine_refined`` (B′): the same fine solve brought to the accuracy of the loop's coupled solves:
  ``solve_on_grid(..., flux=True)``, the solver the loop uses (``numeric.solve.solve_flux_float``:
  two refinement steps with the residual in difference form), on PD everywhere. Its error is
  reported too. The target is read against B′, a fine solve that can check τ; B/A is printed
  beside it.
* ``fine_stable`` (context, not in the ratio): ``pdcouple.solve`` of PD everywhere with the stable
  Δ against the FDM reference, the end-to-end path of ``pdcouple solve``.

Before the clock starts each child runs the same steps on a bar of about 10⁴ unknowns with the same
E(x) and load (``setup_s``): kernels, the parsed E(x) and load and the symbolic indicator (derived
once per (E, f_b)) are then cached. Times are the best of ``--repeat``. The ratio B/A is the saving
of adaptivity against a float64 solve that cannot resolve τ, B′/A against one that can (target ≥ 5).

    python benchmarks/bench_adapt.py             # 10⁶ unknowns (about a minute, < 1 GB per child)
    python benchmarks/bench_adapt.py --quick     # 10⁴ unknowns, in-process (seconds): adapt_quick.*
    python benchmarks/bench_adapt.py --profile   # also cProfile one more call of each case in its child
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from fractions import Fraction
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import ROOT, add_common_args, fmt, markdown_table, peak_rss_mb, run_child, write_results  # noqa: E402

M = 8
METHOD = "MSCM"
K = 400_000
E_TEXT = f"1 - (3/5)*exp(-{K}*(x - 17/10)**2)"
BODY_FORCE, TRACTION = "0", 1
FULL_N, QUICK_N, WARM_N = 10**6, 10**4, 10**4
TOL_FULL, TOL_QUICK = 1e-8, 1e-4          # the errors without patches: ≈ 9.5e-8 and ≈ 5.8e-4
CASES = ("adapt", "coupled_once", "fine", "fine_refined", "fine_stable")
PROFILE_LINES = 25


def intervals(n_target: int) -> int:
    """p, a multiple of 20, with 3p ≈ n_target."""
    return max(20, 20 * round(n_target / 60))


def problem():
    from pdcouple import model
    return model.make_problem(length=3, bc="mixed", E=E_TEXT, body_force=BODY_FORCE, traction=TRACTION)


def adapt_once(prob, p: int, tol: float):
    from pdcouple.adapt import adapt
    return adapt(prob, METHOD, Fraction(M, p), M, tol)


def fine_once(prob, p: int):
    """u_PD on the grid in float64: nodal data, assembly and banded solve."""
    from pdcouple import model
    from pdcouple.loads import nodal_data
    from pdcouple.pipeline import solve_on_grid
    disc = model.Discretization(method="PD", delta=Fraction(M, p), m=M)
    options = model.SolverOptions(delta_method="naive")
    return solve_on_grid(prob, disc, options, nodal_data(prob, disc.h, 3 * p, options))


def fine_refined_once(prob, p: int):
    """u_PD on the grid as accurate as the loop's coupled solves: nodal data, assembly, banded solve and
    two refinement steps in difference form (``solve_on_grid(..., flux=True)``)."""
    from pdcouple import model
    from pdcouple.loads import nodal_data
    from pdcouple.pipeline import solve_on_grid
    disc = model.Discretization(method="PD", delta=Fraction(M, p), m=M)
    options = model.SolverOptions(delta_method="naive")
    return solve_on_grid(prob, disc, options, nodal_data(prob, disc.h, 3 * p, options), flux=True)[0]


def fine_error(prob, p: int, u) -> float:
    """max |u − u_PD| against the cancellation-safe (double-double refined) PD solution."""
    import numpy as np
    from pdcouple import model
    from pdcouple.pipeline import solve_reference
    reference = solve_reference(prob, Fraction(1, p), model.SolverOptions(reference="PD"), m=M)
    hi, lo = reference.u_dd
    return float(np.max(np.abs((np.asarray(u) - hi) - lo)))


def coupled_setup(prob, p: int, tol: float):
    """The problem with the patches ``adapt`` accepts, and the discretization and options of its solves."""
    from pdcouple import model
    from pdcouple.adapt import loop
    patches = adapt_once(prob, p, tol).patches
    disc = model.make_discretization(method=METHOD, delta=Fraction(M, p), m=M)
    return loop._problem_with(prob, patches), disc, model.SolverOptions(delta_method="naive")


def coupled_once(trial, disc, options, p: int):
    """Nodal data and one coupled solve of a placement, as the adaptive loop does it."""
    from pdcouple.adapt import loop
    from pdcouple.loads import nodal_data
    return loop.coupled_solution(trial, disc, options, nodal_data(trial, disc.h, 3 * p, options))


def fine_stable_once(p: int):
    import pdcouple
    return pdcouple.solve(method="PD", length=3, bc="mixed", E=E_TEXT, body_force=BODY_FORCE, traction=TRACTION,
                          delta=f"{M}/{p}", m=M, delta_method="stable")


def true_error(prob, patches, p: int) -> float:
    """‖u_CM − u_PD‖∞ of a placement (FDM without patches), by the cancellation-safe difference."""
    from pdcouple import model
    from pdcouple.adapt import loop
    disc = model.make_discretization(method=METHOD, delta=Fraction(M, p), m=M)
    return loop.true_error(loop._problem_with(prob, tuple(patches)), disc)[0]


def warm_up(prob) -> float:
    """adapt (τ a quarter of the no-patch error there), the fine solves and pdcouple.solve of PD once on a
    bar of about WARM_N unknowns."""
    t0 = time.perf_counter()
    p = intervals(WARM_N)
    adapt_once(prob, p, true_error(prob, (), p) / 4)
    fine_once(prob, p)
    fine_refined_once(prob, p)
    fine_stable_once(p)
    return time.perf_counter() - t0


def model_unknowns(prob, disc) -> int:
    from pdcouple import model
    return model.geometry(prob, disc).unknowns


def _profile(call) -> list:
    """Top functions of one call by cumulative time: [function, calls, own s, cumulative s]."""
    import cProfile
    import pstats
    prof = cProfile.Profile()
    prof.runcall(call)
    stats = pstats.Stats(prof).stats
    rows = []
    for (path, line, name), (_, calls, own, cum, _) in stats.items():
        short = path.split(f"{ROOT}/")[-1].split("site-packages/")[-1]
        rows.append([f"{short}:{line}({name})", calls, round(own, 4), round(cum, 4)])
    rows.sort(key=lambda r: -r[3])
    return rows[:PROFILE_LINES]


def measure(name: str, n_target: int, repeat: int, tol: float, profile: bool = False) -> dict:
    """Set up on a small bar, then best-of-``repeat`` wall time of the case at full size."""
    prob = problem()
    setup = warm_up(prob)
    p = intervals(n_target)
    row = {"case": name, "m": M, "n_target": n_target, "p": p, "delta": f"{M}/{p}", "tol": tol, "setup_s": setup}
    if name == "coupled_once":
        trial, disc, options = coupled_setup(prob, p, tol)
    runs = {"adapt": lambda: adapt_once(prob, p, tol), "fine": lambda: fine_once(prob, p),
            "fine_refined": lambda: fine_refined_once(prob, p),
            "coupled_once": lambda: coupled_once(trial, disc, options, p), "fine_stable": lambda: fine_stable_once(p)}
    best = result = None
    for _ in range(repeat):
        t = time.perf_counter()
        out = runs[name]()
        wall = time.perf_counter() - t
        if best is None or wall < best:
            best, result = wall, out
    row["time_s"] = best
    if name == "adapt":
        res = result
        from pdcouple import model
        from pdcouple.adapt import loop
        disc = model.make_discretization(method=METHOD, delta=Fraction(M, p), m=M)
        row.update({"dofs": model_unknowns(loop._problem_with(prob, res.patches), disc),
                    "iterations": len(res.iterations), "coupled_solves": len(res.iterations),
                    "timings": {k: v for k, v in res.timings.items()},
                    "patches": [[str(a), str(b)] for a, b in res.patches],
                    "patch_nodes": sum(int((b - a) * p) for a, b in res.patches),
                    "nonlocal_fraction": res.nonlocal_fraction, "met": res.met, "reason": res.reason,
                    "estimated_error": res.estimated_error, "predicted_error": res.predicted_error,
                    "history": res.iterations})
        for key in ("indicator", "placement", "solves", "estimates"):
            row[f"{key}_s"] = res.timings.get(key)
        t = time.perf_counter()
        true = true_error(prob, res.patches, p)
        row.update({"true_error": true, "verified_met": true <= tol,
                    "effectivity": res.estimated_error / true if true else None,
                    "no_patch_error": true_error(prob, (), p), "verify_s": time.perf_counter() - t})
        if res.u is not None:                   # the plain float64 difference, for comparison
            import numpy as np
            row["naive_difference"] = float(np.max(np.abs(np.asarray(res.u) - fine_once(prob, p))))
        if profile:
            row["profile"] = _profile(lambda: adapt_once(prob, p, tol))
    elif name in ("fine", "fine_refined", "coupled_once"):
        row["dofs"] = int(result.size) if name != "coupled_once" else model_unknowns(trial, disc)
        if name != "coupled_once":
            row["error_vs_stable_pd"] = fine_error(prob, p, result)
        if name == "coupled_once":
            row["patches"] = [[str(pa.a), str(pa.b)] for pa in trial.patches]
            row["patch_nodes"] = sum(int((pa.b - pa.a) * p) for pa in trial.patches)
        if profile:
            row["profile"] = _profile(runs[name])
    else:
        row.update({"dofs": result.dofs, "timings": dict(result.timings), "converged": result.converged,
                    "max_abs_delta": float(result.max_abs_delta)})
    row["peak_rss_mb"] = peak_rss_mb()
    return row


def commit() -> str | None:
    """The repository's HEAD (with "+changes" when the work tree differs from it)."""
    import subprocess
    root = ROOT
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=root, capture_output=True, text=True,
                              timeout=10).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=root,
                               capture_output=True, text=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return None
    return (head + ("+changes" if dirty else "")) or None


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    add_common_args(parser)
    parser.add_argument("--unknowns", type=float, default=None, help=f"default {FULL_N:.0e} ({QUICK_N:.0e} with --quick)")
    parser.add_argument("--tol", type=float, default=None, help=f"τ (default {TOL_FULL:g}; {TOL_QUICK:g} with --quick)")
    parser.add_argument("--repeat", type=int, default=3, help="best of R runs per case")
    parser.add_argument("--profile", action="store_true", help="cProfile one more call of each case in its child (stderr, and the rows)")
    parser.add_argument("--no-context", action="store_true", help="skip the fine_stable case")
    args = parser.parse_args(argv)
    if args.child is not None:
        name, n, rep, tol, prof = args.child
        print(json.dumps(measure(name, int(float(n)), int(rep), float(tol), prof == "1"), default=str))
        return 0
    n = int(args.unknowns or (QUICK_N if args.quick else FULL_N))
    tol = args.tol or (TOL_QUICK if args.quick else TOL_FULL)
    rows = []
    for name in CASES:
        if name == "fine_stable" and args.no_context:
            continue
        if args.quick:
            row = measure(name, n, 1, tol, args.profile) | {"status": "ok (in-process)"}
        else:
            row = run_child(Path(__file__), [name, str(n), str(args.repeat), repr(tol), "1" if args.profile else "0"],
                            args.timeout) | {"case": name}
        rows.append(row)
        print(f"  {name:11s} N={n:.0e}  {fmt(row.get('time_s'))} s  {row.get('status')}", file=sys.stderr, flush=True)
    by = {r["case"]: r for r in rows}
    a, b, b2 = by["adapt"].get("time_s"), by["fine"].get("time_s"), by["fine_refined"].get("time_s")
    ratio = b / a if a and b else None
    ratio_refined = b2 / a if a and b2 else None
    ad = by["adapt"]
    for r in rows:
        r["fine_over_this"] = b / r["time_s"] if b and r.get("time_s") else None
        r["refined_over_this"] = b2 / r["time_s"] if b2 and r.get("time_s") else None
    print(f"## Adaptivity cost (MSCM, m = 8, E(x) = {E_TEXT}, τ = {tol:g})\n")
    print(markdown_table(rows, ["case", "dofs", "time_s", "fine_over_this", "refined_over_this", "error_vs_stable_pd",
                                "coupled_solves", "indicator_s", "placement_s", "solves_s",
                                "estimates_s", "patch_nodes", "setup_s", "peak_rss_mb", "status"],
                         ["case", "N", "time s", "B / case", "B′ / case", "error of u_PD", "coupled solves", "indicator s",
                          "placement s", "solves s", "estimates s", "patch nodes", "setup s", "peak RSS MB", "status"]))
    if "true_error" in ad:
        print(f"\nτ = {tol:g}; without patches ‖u_FDM − u_PD‖∞ = {ad['no_patch_error']:.3g}; accepted patches "
              f"{ad['patches']} (nonlocal fraction {ad['nonlocal_fraction']:.2e}); estimated {ad['estimated_error']:.3g}, "
              f"true (cancellation-safe) {ad['true_error']:.3g}: tolerance {'met' if ad['verified_met'] else 'NOT met'}; "
              f"the plain float64 difference of the two solutions is {fmt(ad.get('naive_difference'))}")
    print(f"\nratio B′/A (fine PD solve to the loop's accuracy over adapt + final coupled solve): {ratio_refined:.2f} "
          f"(target ≥ 5)" if ratio_refined else "\nratio B′/A: n/a")
    print(f"ratio B/A (plain float64 fine PD solve, which cannot resolve τ, over the same): {ratio:.2f}"
          if ratio else "ratio B/A: n/a")
    once = by.get("coupled_once", {}).get("time_s")
    ceiling = b / once if b and once else None
    if ceiling:
        print(f"B over one coupled solve of the accepted placement (a loop of one solve, nothing else): {ceiling:.2f}")
    for r in rows:
        if r.get("profile"):
            print(f"\nprofile of one more `{r['case']}` call (cumulative s):", file=sys.stderr)
            for fn, calls, own, cum in r["profile"]:
                print(f"  {cum:8.3f} {own:8.3f} {calls:6d}  {fn}", file=sys.stderr)
    meta = {"unknowns": n, "m": M, "method": METHOD, "E": E_TEXT, "body_force": BODY_FORCE, "traction": TRACTION,
            "tol": tol, "ratio_fine_over_adapt": ratio, "ratio_refined_fine_over_adapt": ratio_refined,
            "ratio_fine_over_one_coupled_solve": ceiling, "target": 5, "target_read_against": "fine_refined",
            "commit": commit(), "quick": args.quick, "repeat": args.repeat,
            "tolerance_verified": ad.get("verified_met")}
    csv_path, json_path = write_results("adapt_quick" if args.quick else "adapt", rows, args.out, meta)
    print(f"\nwrote {csv_path} and {json_path}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
