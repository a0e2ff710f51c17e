"""``pdcouple solve``: run every (method, δ, m) combination and print JSON Lines or a table.

The FDM reference is solved once per grid and shared by the methods on it. With ``--arithmetic
exact`` the exact Δ_max and error are printed as exact strings beside the floats. ``v_max`` and
``relative_error`` (eq. 67) use the horizon profile that matches the method (constant for MDCM
and MSCM, the variable horizon of eq. 26 for VHCM).
"""
from __future__ import annotations

import json
from functools import lru_cache

from pdcouple.symbolic.numbers import fraction_str

from .cases import Case, grid_sizes, manufactured_solution, run_case, solve_reference
from .options import SOLVE_OPTIONS


def parse_solve_args(args) -> tuple[list[Case], dict]:
    raw = {opt.name.lstrip("-").replace("-", "_"): opt.parse(getattr(args, opt.name.lstrip("-").replace("-", "_")))
           for opt in SOLVE_OPTIONS}
    arithmetic, dps = raw["arithmetic"]
    man = manufactured_solution(raw["solution"], raw["E"])
    if arithmetic == "exact":
        man.exact(man.fb)
    cases = []
    for delta in raw["delta"]:
        for m in raw["m"]:
            for method in raw["method"]:
                case = Case(method, raw["bc"], raw["length"], raw["a"], raw["b"], delta, m, raw["solution"], raw["E"],
                            raw["variant"], arithmetic, dps or 50, delta_method=raw["delta_method"])
                grid_sizes(case)
                cases.append(case)
    return cases, raw


def modeling_error_fields(case: Case, delta_max: float) -> dict:
    """v_max of the matching horizon profile and E_r = |Δ_max − v_max| / |v_max| (eq. 67).

    The closed form needs a polynomial solution; for others (and FDM) both fields are null.
    """
    if case.method == "FDM" or not manufactured_solution(case.solution, case.E).is_polynomial:
        return {"v_max": None, "relative_error": None}
    from pdcouple.symbolic.modeling_error import horizon_of, relative_error
    exact_v = _v_max(case.length, case.a, case.b, case.delta, case.solution, case.bc, horizon_of(case.method), case.E)
    return {"v_max": float(exact_v), "v_max_exact": str(exact_v), "relative_error": relative_error(delta_max, exact_v)}


@lru_cache(maxsize=256)
def _v_max(length, a, b, delta, solution, bc, horizon, E):
    """Exact v_max (section 3.2), once per configuration: it does not depend on m."""
    from pdcouple.symbolic.modeling_error import modeling_error
    return modeling_error(length, a, b, delta, solution, bc, horizon=horizon, E=E).v_max


def result_record(result, with_vmax: bool = True) -> dict:
    case = result.case
    exact = case.arithmetic == "exact"
    record = {
        "method": case.method, "bc": case.bc, "variant": case.variant,
        "delta": fraction_str(case.delta), "m": case.m, "h": float(case.h), "h_exact": fraction_str(case.h),
        "length": fraction_str(case.length), "a": fraction_str(case.a), "b": fraction_str(case.b),
        "E": fraction_str(case.E), "solution": case.solution,
        "arithmetic": case.arithmetic if case.arithmetic != "mpmath" else f"mpmath:{case.dps}",
        "dofs": result.dofs,
        "delta_max": float(result.delta_max),
        "x_at_delta_max": float(result.x_at_delta_max),
        "x_at_delta_max_exact": fraction_str(result.x_at_delta_max),
        "max_error_vs_solution": float(result.max_error),
        "timings": {k: result.timings[k] for k in ("assemble", "solve", "total")}
                   | {k: v for k, v in result.timings.items() if k not in ("assemble", "solve", "total")},
    }
    if result.refinement is not None:
        record["delta_method"] = case.delta_method
        record["refinement_converged"] = bool(result.refinement.get("converged", False))
    elif case.arithmetic == "float64":
        record["delta_method"] = case.delta_method
    if exact:
        record["delta_max_exact"] = fraction_str(result.delta_max)
        record["max_error_vs_solution_exact"] = fraction_str(result.max_error)
    if with_vmax:
        record.update(modeling_error_fields(case, record["delta_max"]))
    return record


def _table(records: list[dict]) -> str:
    cols = ("method", "bc", "variant", "delta", "m", "dofs", "delta_max", "x_at_delta_max", "v_max",
            "relative_error", "max_error_vs_solution")
    fmt = lambda v: "" if v is None else (f"{v:.7g}" if isinstance(v, float) else str(v))
    rows = [[fmt(r.get(c)) for c in cols] for r in records]
    widths = [max(len(c), *(len(r[i]) for r in rows)) for i, c in enumerate(cols)]
    line = lambda cells: "| " + " | ".join(c.ljust(w) for c, w in zip(cells, widths)) + " |"
    return "\n".join([line(cols), "|" + "|".join("-" * (w + 2) for w in widths) + "|", *map(line, rows)])


def run_solve(args) -> int:
    cases, _ = parse_solve_args(args)
    references = {}
    records = []
    for case in cases:
        key = (case.h, case.arithmetic)      # the reference depends on the grid only, not on δ or m
        fresh = key not in references
        if fresh:
            references[key] = solve_reference(case)
        result = run_case(case, references[key])
        if fresh:
            ref = references[key].timings
            result.timings.update({f"reference_{k}": v for k, v in ref.items()})
            result.timings["total"] += sum(ref.values())
        record = result_record(result)
        if args.json:
            print(json.dumps(record), flush=True)
        records.append(record)
    if not args.json:
        print(_table(records))
    return 0
