"""Regenerate the number tables of docs/stability.md from the code, or check that they are current.

Every table of that page sits between two markers, ``<!-- begin: NAME -->`` and
``<!-- end: NAME -->``; this script recomputes each one and rewrites the text between its markers
(``--check``: rewrites nothing, exits 1 when a region differs from what the code gives now or
its markers are missing).

Regions and what they are computed from:

* ``naive-errors`` — Δ_max (eq. 66) and Δ(x) (eq. 65) of MDCM, MSCM and VHCM, both BCs, m = 8,
  δ = 1/64 … 1/2048 on the bar of section 6.2, by ``pdcouple.solve`` with ``delta_method="naive"``
  and ``"stable"``, against an ``arithmetic="mpmath:50"`` reference (the elimination of
  ``pdcouple.numeric.solve`` in 50 digits on exact data; its FDM reference is shared between the
  three methods through ``pdcouple.pipeline.run(..., reference)``). The reference's own error is
  at most about 10⁻⁵⁰ · cond₂ · max|u| (cond₂ ≤ 2.7·10¹⁵, max|u| ≤ 81 here), below 10⁻²⁶ of
  Δ_max in every row.
* ``refinement-steps`` — the steps of the stable path (``Solved.refinement``) at 10⁵, 10⁶ and
  10⁷ unknowns (MSCM, m = 8, mixed BC, u = x⁴).
* ``conditioning-m2``, ``conditioning-m8`` — 2-norm condition numbers of the assembled matrices
  (the rows of section 5) and of their equilibrated forms, by ``pdcouple.numeric.conditioning``
  (dense SVD up to 3000 unknowns, Lanczos beyond), and the exponent p of Cond ≈ C h^p.
* ``cost`` — the end-to-end times, rendered from the data that ``bench_scale.py`` wrote
  (``benchmarks/results/targets/`` for the naive Δ, ``benchmarks/results/stable/`` for the
  stable one); rerun those commands first to measure again.

Usage (from the repository root): ``python benchmarks/docs_numbers.py [--check] [--only NAME ...]``.
The whole run takes 2–3 minutes on the project machine (2 cores), most of it the
mpmath references at δ = 1/1024 and 1/2048; the 10⁷-unknown case needs about 4 GB.
"""
from __future__ import annotations

import argparse
import json
import re
import sys
import time
from fractions import Fraction
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

DOC = ROOT / "docs" / "stability.md"
RESULTS = ROOT / "benchmarks" / "results"
COMMAND = "python benchmarks/docs_numbers.py"
QUARTIC = {"mixed": "x**4", "dirichlet": "16/81*x**2*(3-x)**2"}
BAR = dict(length=3, a=1, b=2)
REFERENCE = "mpmath:50"
NAIVE_DELTAS = (Fraction(1, 64), Fraction(1, 256), Fraction(1, 1024), Fraction(1, 2048))
COND_DELTAS = tuple(Fraction(1, 2 ** k) for k in range(3, 8))
COND_ROWS = (("FDM", None, "FDM"), ("MDCM", None, "MDCM"), ("MSCM", "text", "MSCM (text)"),
             ("MSCM", "published", "MSCM (published)"), ("VHCM", None, "VHCM"))
LANCZOS_TOL = 1e-3          # two printed digits need the extreme eigenvalues to 1e-3 only
SIZES = (10 ** 5, 10 ** 6, 10 ** 7)
POWERS = {10 ** 5: "10⁵", 10 ** 6: "10⁶", 10 ** 7: "10⁷"}


def log(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def sci(value: float, digits: int = 1) -> str:
    """``value`` in e-notation with ``digits`` after the point; an exact zero as 0."""
    return "0" if value == 0 else f"{value:.{digits}e}"


def table(heads: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(heads) + " |", "|" + "---|" * len(heads)]
    return "\n".join(lines + ["| " + " | ".join(row) + " |" for row in rows])


# --- naive vs stable vs the mpmath reference ------------------------------------------------------

def _case(method, bc, delta, m, **options):
    import pdcouple
    return pdcouple.case(method=method, bc=bc, delta=delta, m=m, solution=QUARTIC[bc], **BAR, **options)


def _exact(method, bc, delta, m, references: dict):
    """The mpmath reference of one case, its FDM reference shared per (bc, δ, m)."""
    from pdcouple.pipeline import run, solve_reference
    c = _case(method, bc, delta, m, arithmetic=REFERENCE)
    key = (bc, delta, m)
    if key not in references:
        references[key] = solve_reference(c.problem, c.disc.h, c.options)
    return run(c.problem, c.disc, c.options, references[key])


def _errors(solved, exact) -> tuple[float, float]:
    """(|Δ_max − exact| / |exact|, max_k |Δ_k − Δ_k^exact| / |exact Δ_max|), differences in mpmath."""
    import mpmath
    with mpmath.workdps(50):
        ref = mpmath.mpf(exact.delta_max)
        rel = abs(mpmath.mpf(float(solved.delta_max)) - ref) / abs(ref)
        pointwise = max(abs(mpmath.mpf(float(d)) - e) for d, e in zip(solved.delta, exact.delta)) / abs(ref)
    return float(rel), float(pointwise)


def naive_errors() -> str:
    import pdcouple
    rows, worst = [], {"naive": (0.0, None), "stable": (0.0, None)}
    references: dict = {}
    m = 8
    for method in ("MDCM", "MSCM", "VHCM"):
        for bc in ("mixed", "dirichlet"):
            for delta in NAIVE_DELTAS:
                t0 = time.perf_counter()
                exact = _exact(method, bc, delta, m, references)
                naive = pdcouple.solve(_case(method, bc, delta, m, delta_method="naive"))
                stable = pdcouple.solve(_case(method, bc, delta, m, delta_method="stable"))
                n_rel, n_point = _errors(naive, exact)
                s_rel, s_point = _errors(stable, exact)
                where = f"{method} {bc} δ = {delta}"
                for path, rel in (("naive", n_rel), ("stable", s_rel)):
                    if rel >= worst[path][0]:
                        worst[path] = (rel, where)
                steps = stable.refinement
                rows.append([method, bc, str(delta), str(exact.dofs), f"{float(exact.delta_max):.9e}",
                             f"{float(naive.delta_max):.3e}", sci(n_rel), sci(n_point),
                             f"{float(stable.delta_max):.9e}", sci(s_rel), sci(s_point),
                             f"{steps['reference']['iterations']}+{steps['iterations']}",
                             "yes" if stable.converged else "**no**"])
                log(f"  naive-errors {where}: naive rel {n_rel:.1e}, stable rel {s_rel:.1e} "
                    f"({time.perf_counter() - t0:.1f} s)")
    heads = ["method", "BC", "δ", "N", f"reference Δ_max ({REFERENCE})", "naive Δ_max", "naive rel",
             "naive pointwise", "stable Δ_max", "stable rel", "stable pointwise", "iterations", "converged"]
    summary = (f"Largest naive error: {sci(worst['naive'][0])} relative ({worst['naive'][1]}). "
               f"Largest stable error: {sci(worst['stable'][0])} relative ({worst['stable'][1]}).")
    return table(heads, rows) + "\n\n" + summary


# --- the steps of the stable path at large N ------------------------------------------------------

def refinement_steps() -> str:
    import pdcouple
    rows = []
    for size in SIZES:
        p = size // 3
        t0 = time.perf_counter()
        s = pdcouple.solve(method="MSCM", bc="mixed", delta=Fraction(8, p), m=8, solution="x**4", **BAR)
        ref, cor = s.refinement["reference"], s.refinement
        rows.append([f"{s.dofs:,}", str(ref["iterations"]), sci(ref["last_correction"]), sci(ref["noise"]),
                     str(cor["iterations"]), sci(cor["last_correction"]), sci(ref["error"]),
                     f"{float(s.delta_max):.9e}", "yes" if s.converged else "**no**"])
        log(f"  refinement-steps N = {s.dofs}: {ref['iterations']}+{cor['iterations']} steps "
            f"({time.perf_counter() - t0:.1f} s)")
    heads = ["N", "reference steps", "last reference correction", "noise floor estimate", "correction steps",
             "last correction of D", "reference error (`Refinement.error`)", "Δ_max", "converged"]
    return table(heads, rows)


# --- condition numbers ----------------------------------------------------------------------------

def _matrix(method, variant, bc, delta, m):
    import numpy as np
    from pdcouple.kernels import kernel
    from pdcouple.model import geometry
    from pdcouple.numeric.assemble import assemble
    c = _case(method, bc, delta, m, variant=variant)
    geo = geometry(c.problem, c.disc, c.options)
    mod = kernel(method, bc, m, c.disc.kernel_variant)
    return assemble(mod, geo.sizes, c.disc.h, c.problem.E, np.zeros(geo.n + 1)).sparse()


def _cond(matrix) -> tuple[float, float]:
    from pdcouple.numeric.conditioning import DENSE_MAX, cond2_dense, cond2_estimate, equilibrate
    if matrix.shape[0] <= DENSE_MAX:
        return cond2_dense(matrix), cond2_dense(equilibrate(matrix))
    return cond2_estimate(matrix, LANCZOS_TOL), cond2_estimate(equilibrate(matrix), LANCZOS_TOL)


def conditioning_m2() -> str:
    from pdcouple.numeric.conditioning import loglog_slope
    m, rows = 2, []
    for bc in ("mixed", "dirichlet"):
        for method, variant, label in COND_ROWS:
            numbers = [_cond(_matrix(method, variant, bc, d, m)) for d in COND_DELTAS]
            hs = [float(d / m) for d in COND_DELTAS]
            raw, eq = [n[0] for n in numbers], [n[1] for n in numbers]
            rows.append([label, bc] + [f"{c:.2e}" for c in raw] + [f"{loglog_slope(hs, raw):.2f}",
                        f"{eq[0]:.2e} … {eq[-1]:.2e}", f"{loglog_slope(hs, eq):.2f}"])
            log(f"  conditioning-m2 {label} {bc}")
    heads = ["method", "BC"] + [f"δ = {COND_DELTAS[0]}"] + [str(d) for d in COND_DELTAS[1:]] + [
        "p", f"equilibrated, δ = {COND_DELTAS[0]} … {COND_DELTAS[-1]}", "p (equilibrated)"]
    return table(heads, rows)


def conditioning_m8() -> str:
    m, deltas, rows = 8, (Fraction(1, 256), Fraction(1, 2048)), []
    for method in ("MDCM", "MSCM", "VHCM", "FDM"):
        numbers = [_cond(_matrix(method, None, "mixed", d, m)) for d in deltas]
        rows.append([method] + [f"{n[0]:.1e}" for n in numbers] + [f"{n[1]:.1e}" for n in numbers])
        log(f"  conditioning-m8 {method}")
    heads = ["method"] + [f"cond₂, δ = {d}" for d in deltas] + [f"equilibrated, δ = {d}" for d in deltas]
    return table(heads, rows)


# --- cost, from the benchmark data ----------------------------------------------------------------

def _scale_rows(folder: str) -> tuple[dict, str]:
    data = json.loads((RESULTS / folder / "scale.json").read_text())
    rows = {r["n_target"]: r for r in data["rows"] if r["method"] == "MSCM" and r["m"] == 8 and r["status"] == "ok"}
    return rows, "python " + data["meta"]["command"]


def cost() -> str:
    naive, naive_cmd = _scale_rows("targets")
    stable, stable_cmd = _scale_rows("stable")
    sizes = [n for n in SIZES if n in naive and n in stable]
    lines = [("naive (float solve of FDM and of MSCM, no refinement)", naive, "pipeline_s"),
             ("reference refinement", stable, "ref_refine_s"),
             ("stable correction solve (`refine`)", stable, "refine_s"),
             ("stable total per case", stable, "total_s")]
    rows = []
    for label, data, column in lines:
        cells = [f"{data[n][column]:.2g} s" if data[n][column] < 10 else f"{data[n][column]:.3g} s" for n in sizes]
        if column == "total_s":
            cells[-1] += f" ({data[sizes[-1]]['peak_rss_mb']:,.0f} MB peak RSS)"
        rows.append([label] + cells)
    heads = ["path"] + [f"N = {POWERS[n]}" for n in sizes]
    return (table(heads, rows) + f"\n\nData: `{naive_cmd}` (naive) and `{stable_cmd}` (stable), best of 3.")


SECTIONS = {"naive-errors": naive_errors, "refinement-steps": refinement_steps,
            "conditioning-m2": conditioning_m2, "conditioning-m8": conditioning_m8, "cost": cost}


def region(name: str) -> re.Pattern:
    return re.compile(rf"(<!-- begin: {re.escape(name)} -->\n)(.*?)(<!-- end: {re.escape(name)} -->)", re.S)


def block(body: str) -> str:
    return f"<!-- generated by `{COMMAND}`; do not edit by hand -->\n\n{body}\n\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", action="store_true", help="exit 1 if a region of the page is stale; write nothing")
    parser.add_argument("--only", nargs="+", choices=sorted(SECTIONS), help="regenerate only these regions")
    parser.add_argument("--doc", type=Path, default=DOC, help="the page (default: docs/stability.md)")
    args = parser.parse_args(argv)
    text = args.doc.read_text()
    names = args.only or list(SECTIONS)
    missing = [n for n in names if not region(n).search(text)]
    if missing:
        print(f"docs_numbers: error: {args.doc}: no markers for {', '.join(missing)}", file=sys.stderr)
        return 1 if args.check else 2
    stale, start = [], time.perf_counter()
    for name in names:
        body = block(SECTIONS[name]())
        if region(name).search(text).group(2) != body:
            stale.append(name)
        text = region(name).sub(lambda mt: mt.group(1) + body + mt.group(3), text)
    log(f"computed {len(names)} region(s) in {time.perf_counter() - start:.0f} s")
    if args.check:
        if stale:
            print(f"{args.doc}: stale region(s): {', '.join(stale)} (run {COMMAND})", file=sys.stderr)
            return 1
        print(f"{args.doc}: up to date")
        return 0
    args.doc.write_text(text)
    print(f"{args.doc}: {'rewrote ' + ', '.join(stale) if stale else 'already up to date'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
