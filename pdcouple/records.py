"""Records: the one JSON schema of a solved case, and the one Markdown table printer.

:func:`case_record` builds the record of one (problem, discretization, options) for both front
ends — ``pdcouple solve --json`` prints it, ``pdcouple run`` lists it under the outputs
``delta_max``, ``relative_error``, ``delta`` and ``solution``. Every key is present in every
record; a key that does not apply is null (``variant`` for methods without variants, the exact
strings outside exact arithmetic, v_max and E_r where no closed form exists or none was asked
for; ``a``, ``b`` and ``patches`` (a list of [a, b] exact strings) for FDM and PD, which have no
patch: ``patches`` is then the empty list). A problem given by its load (``body_force``, with
``traction``) has no exact solution: ``solution``, the errors against it, v_max and E_r are null. ``delta`` is always the horizon δ as an exact string; the Δ(x) profile, when asked for,
is ``profile`` beside the grid ``x``.

Validity: ``converged`` is true only when every iterative refinement the Δ depends on (the FDM
reference's and the correction's, docs/stability.md) converged; null when Δ was not refined
(naive Δ, exact or mpmath arithmetic). ``refinement_converged`` is the same flag under its older
name. Tables mark a result that did not converge.

Every number in a record is finite: :func:`check_finite` refuses a result that float64 cannot
represent with one :class:`~pdcouple.symbolic.errors.InputError`, so ``--json`` output is always
valid JSON.
"""
from __future__ import annotations

import math
from fractions import Fraction

from pdcouple.symbolic.errors import InputError
from pdcouple.symbolic.numbers import fraction_str
from pdcouple.symbolic.vocabulary import WHOLE_BAR


def _exact(value) -> str | None:
    return fraction_str(value) if isinstance(value, Fraction) else None


def _float(value) -> float | None:
    return None if value is None else float(value)


def case_record(solved, me=None, relative=None, profile: str | None = None) -> dict:
    """The record of a solved case; ``me`` is its modeling error (or None), ``relative`` its E_r dict.

    ``profile``: None, ``"delta"`` (Δ(x) as ``profile``) or ``"solution"`` (u_CM as ``u``), beside ``x``.
    """
    p, d, o = solved.problem, solved.disc, solved.options
    exact = o.arithmetic == "exact"
    patches = [] if d.method in WHOLE_BAR else [[fraction_str(q.a), fraction_str(q.b)] for q in p.patches]
    record = {
        "method": d.method, "bc": p.bc, "right": p.right, "variant": d.variant,
        "delta": fraction_str(d.delta), "m": d.m, "h": float(d.h), "h_exact": fraction_str(d.h),
        "length": fraction_str(p.length), "a": patches[0][0] if patches else None,
        "b": patches[0][1] if patches else None, "patches": patches,
        "E": fraction_str(p.E) if isinstance(p.E, Fraction) else p.E, "solution": p.solution, "arithmetic": o.name,
        "delta_method": o.delta_method if o.arithmetic == "float64" else None,
        "kappa_factor": fraction_str(d.kappa_factor), "reference": o.reference,
        "dofs": solved.dofs,
        "delta_max": _float(solved.delta_max),
        "x_at_delta_max": float(solved.x_at_delta_max),
        "x_at_delta_max_exact": fraction_str(solved.x_at_delta_max),
        "max_abs_delta": _float(solved.max_abs_delta),
        "max_error_vs_solution": _float(solved.max_error),
        "max_error": _float(solved.max_error),
        "body_force": p.body_force, "traction": fraction_str(p.traction) if p.given_load else None,
        "delta_max_exact": _exact(solved.delta_max) if exact else None,
        "max_error_vs_solution_exact": _exact(solved.max_error) if exact and solved.max_error is not None else None,
        "max_error_exact": _exact(solved.max_error) if exact and solved.max_error is not None else None,
        "converged": solved.converged,
        "refinement_converged": solved.converged,
        "v_max": float(me.v_max) if me is not None else None,
        "v_max_exact": str(me.v_max) if me is not None else None,
        "relative_error": (relative or {}).get("value"),
        "relative_error_exact": (relative or {}).get("exact"),
        "timings": _timings(solved.timings),
    }
    if profile is not None:
        record["x"] = [float(t) for t in solved.x]
        if profile == "delta":
            record["profile"] = [float(t) for t in solved.delta]
        else:
            record["u"] = [float(t) for t in solved.u_cm]
    return check_finite(record)


def _timings(timings: dict) -> dict:
    first = ("assemble", "solve", "total")
    return {k: timings[k] for k in first if k in timings} | {k: v for k, v in timings.items() if k not in first}


def check_finite(record: dict, where: str = "") -> dict:
    """``record`` unchanged if every number in it is finite; else InputError naming the first one."""
    def walk(value, path):
        if isinstance(value, float) and not math.isfinite(value):
            raise InputError("solution", f"the result {path} = {value} is not finite in float64 "
                                         "(the data or the solution grow beyond the float64 range on this bar)")
        if isinstance(value, dict):
            for k, v in value.items():
                walk(v, f"{path}.{k}" if path else k)
        elif isinstance(value, (list, tuple)):
            for i, v in enumerate(value):
                walk(v, f"{path}[{i}]")
    walk(record, where)
    return record


def fmt(value) -> str:
    """One way to print a number in a table: 7 decimals in [1e-6, 1e3), else 4 significant digits."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return "yes" if value else "NO"
    if isinstance(value, float):
        return f"{value:.7f}" if 1e-6 <= abs(value) < 1e3 or value == 0 else f"{value:.4e}"
    return str(value)


def markdown(header: list[str], rows: list[list]) -> str:
    """A Markdown table; every table the toolkit prints goes through here."""
    cells = [[fmt(c) for c in row] for row in rows]
    line = lambda r: "| " + " | ".join(r) + " |"
    return "\n".join([line(header), "|" + "|".join("---" for _ in header) + "|"] + [line(r) for r in cells])


CASE_COLUMNS = ("method", "bc", "variant", "delta", "m", "dofs", "delta_max", "x_at_delta_max", "v_max",
                "relative_error", "max_error_vs_solution", "converged")


def case_table(records: list[dict]) -> str:
    """The table of case records, with a note under it when a Δ did not converge."""
    text = markdown(list(CASE_COLUMNS), [[r.get(c) for c in CASE_COLUMNS] for r in records])
    return text + validity_note(records)


def validity_note(records: list[dict]) -> str:
    bad = [r for r in records if r.get("converged") is False]
    if not bad:
        return ""
    names = ", ".join(f"{r['method']} δ = {r['delta']} m = {r['m']}" for r in bad)
    return (f"\n\nNOT CONVERGED: the refinement of Δ did not converge for {names}; these Δ may be inaccurate "
            "(rerun with arithmetic mpmath:50 or exact).")
