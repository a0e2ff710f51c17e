"""The stiffness-drop study: Δ(x) and the condition number when E dips inside the nonlocal patch.

The modulus dips to a fraction c of its value over a short interval centred in the (first) patch,

    E_c(x) = E₀ · (1 − (1 − c) · exp(−((x − x₀)/w)²)),   x₀ = (a + b)/2,   w = (b − a)/8,

with E₀ the scene's ``[bar] E`` (a constant or an expression of x): E_c(x₀) = c E₀, and the dip has
fallen to e^{−16} of its depth at the interfaces a and b (at x₀ ± 4w). For each c the coupled
systems are those of a variable modulus (docs/discretization.md: FD rows E_{k±½} = (E_k + E_{k±1})/2,
PD rows the bond stiffness (E_k + E_l)/δ_k², stress rows E_k), with the scene's load (a manufactured
solution, f_b = −(E_c u')' of eq. 1, or a given body force, extensions §2) and boundary condition.
The study reports, per (boundary condition, δ, m), for every c and method: Δ(x) = u_method − u_ref
(eq. 65, against the FDM solution unless ``[methods] reference = "PD"``), Δ_max (eq. 66), max |Δ|,
and the 2-norm condition number of the assembled matrix as written and equilibrated
(:func:`pdcouple.numeric.conditioning.condition_numbers`, rows as in Figure 15), FDM included.

A ``[stiffness]`` section (:data:`KEYS`, read by :func:`parse_section`) may give the values
``c`` (default 1/10, 1/2, 9/10; each in (0, 1]) and ``shape``, an expression of x and of the
placeholder ``c`` replacing the default E_c(x) (it must be positive and finite on the closed bar
for every c). Products (registered in :mod:`pdcouple.products`): ``stiffness_reference`` (bc, c, h),
``stiffness_solve`` and ``stiffness_condition`` (method, variant, bc, c, δ, m) and
``stiffness_study`` (bc, δ, m), the output ``stiffness_drop``. Main entry points:
:func:`parse_section`, :func:`drop_of`, :func:`markdown_table`.
"""
from __future__ import annotations

import re
from dataclasses import dataclass, replace
from fractions import Fraction
from pathlib import Path

from pdcouple.symbolic.errors import InputError
from pdcouple.symbolic.numbers import fraction_str, parse_rational

from .products import key, register

KEYS = ("c", "shape")
PLACEHOLDER = "c"
DEFAULT_C = (Fraction(1, 10), Fraction(1, 2), Fraction(9, 10))
_WORD = re.compile(rf"\b{PLACEHOLDER}\b")


@dataclass(frozen=True)
class Drop:
    """The values c and the shape E_c(x) (text with the placeholder ``c``) of one scene."""

    cs: tuple[Fraction, ...]
    shape: str

    def modulus(self, c: Fraction) -> str:
        """The text of E_c(x): the shape with c written as an exact rational."""
        return _WORD.sub(f"({fraction_str(c)})", self.shape)


def default_shape(E, a: Fraction, b: Fraction) -> str:
    """E₀ (1 − (1 − c) exp(−((x − x₀)/w)²)) with x₀ = (a + b)/2 and w = (b − a)/8 (module docstring)."""
    x0, w = fraction_str((a + b) / 2), fraction_str((b - a) / 8)
    dip = f"(1 - (1 - c)*exp(-((x - {x0})/({w}))**2))"
    if E == 1:
        return dip
    return f"({E if isinstance(E, str) else fraction_str(E)})*{dip}"


def _fail(scene, key_name: str, value, rule: str):
    shown = f" = {value}" if value is not None else ""
    raise InputError(Path(scene.path).name, f"[stiffness] {key_name}{shown} {rule}")


def parse_section(scene, raw: dict) -> Drop:
    """The ``[stiffness]`` keys of ``scene`` checked: c in (0, 1], E_c(x) positive and finite for each c."""
    from . import model
    for name in raw:
        if name not in KEYS:
            _fail(scene, name, None, f"is not a known key of [stiffness]; known keys: {', '.join(KEYS)}")
    values = raw.get("c", [fraction_str(c) for c in DEFAULT_C])
    items = values if isinstance(values, list) else [values]
    if not items:
        _fail(scene, "c", values, "needs at least one value")
    cs = []
    for item in items:
        if isinstance(item, float) or not isinstance(item, (str, int)) or isinstance(item, bool):
            _fail(scene, "c", item, "must be an exact rational written as a string, e.g. \"1/10\"")
        try:
            c = parse_rational(item, "c")
        except InputError as exc:
            _fail(scene, "c", item, exc.rule)
        if not 0 < c <= 1:
            _fail(scene, "c", item, "must lie in (0, 1]: E dips to c times its value")
        cs.append(c)
    shape = raw.get("shape", default_shape(scene.E, scene.a, scene.b))
    if not isinstance(shape, str) or not _WORD.search(shape):
        _fail(scene, "shape", shape, f"must be an expression of x and of the placeholder {PLACEHOLDER}")
    drop = Drop(cs=tuple(sorted(set(cs))), shape=shape)
    for c in drop.cs:
        try:
            model.make_problem(length=scene.length, E=drop.modulus(c))
        except InputError as exc:
            _fail(scene, "shape", shape, f"(with c = {fraction_str(c)}): {exc.rule}")
    return drop


def drop_of(ctx) -> Drop:
    """The scene's :class:`Drop`, parsed once per run."""
    if getattr(ctx, "stiffness_drop", None) is None:
        ctx.stiffness_drop = parse_section(ctx.scene, ctx.scene.raw.get("stiffness", {}))
    return ctx.stiffness_drop


def problem_of(ctx, bc: str, c: Fraction):
    """The scene's problem for ``bc`` with the modulus E_c(x)."""
    from . import model
    s = ctx.scene
    base = next((p for p in s.problems if p.bc == bc), s.problems[0])
    return replace(base, E=model.make_problem(length=s.length, E=drop_of(ctx).modulus(c)).E)


def _couplings(scene) -> tuple[str, ...]:
    return tuple(m for m in scene.methods if m != "FDM")


def _case_key(kind, ctx, method, bc, c, delta, m):
    if kind == "stiffness_condition" and method == "FDM":   # the FDM matrix depends on h only
        delta, m = delta / m, 1
    return key(kind, method=method, variant=ctx.scene.variant(method, m), bc=bc, c=c, delta=delta, m=m)


def _reference_key(ctx, bc, c, h, m):
    return key("stiffness_reference", bc=bc, c=c, h=h, m=m if ctx.scene.options.reference == "PD" else 1)


@register("stiffness_reference", weight=lambda k, ctx: float(ctx.scene.length / k["h"]))
def _reference(k, ctx, values):
    from .pipeline import solve_reference
    return solve_reference(problem_of(ctx, k["bc"], k["c"]), k["h"], ctx.scene.options, None, k["m"])


@register("stiffness_solve", needs=lambda k, ctx: [_reference_key(ctx, k["bc"], k["c"], k["delta"] / k["m"], k["m"])],
          weight=lambda k, ctx: float(ctx.scene.length * k["m"] / k["delta"]))
def _solve(k, ctx, values):
    from .pipeline import run
    return run(problem_of(ctx, k["bc"], k["c"]), ctx.scene.discretization(k["method"], k["delta"], k["m"]),
               ctx.scene.options, values[ctx.needs(k)[0]])


@register("stiffness_condition", weight=lambda k, ctx: float(ctx.scene.length * k["m"] / k["delta"]))
def _condition(k, ctx, values):
    """Cond₂ of the float64 matrix assembled with the nodal values E_c(x_k), rows as in Figure 15."""
    import numpy as np
    import scipy.sparse as sps
    from pdcouple.numeric.assemble import assemble
    from pdcouple.numeric.conditioning import condition_numbers
    from . import studies
    from .kernels import kernel
    from .loads import nodal_modulus
    from .model import SolverOptions, geometry
    problem = problem_of(ctx, k["bc"], k["c"])
    disc = ctx.scene.discretization(k["method"], k["delta"], k["m"])
    geo = geometry(problem, disc)
    E, _ = nodal_modulus(problem, disc.h, geo.n, SolverOptions())
    system = assemble(kernel(disc.method, problem.bc, disc.m, disc.kernel_variant, problem.patch_count(disc.method)),
                      geo.sizes, disc.h, E, np.zeros(geo.n + 1))
    matrix = system.sparse()
    scale = studies.paper_row_scale(k["method"], k["bc"], matrix.shape[0], disc.h)
    return condition_numbers(sps.diags(scale) @ matrix, ctx.scene.dense_max)


def _study_needs(k, ctx):
    cs = drop_of(ctx).cs
    solves = [_case_key("stiffness_solve", ctx, method, k["bc"], c, k["delta"], k["m"])
              for c in cs for method in _couplings(ctx.scene)]
    conditions = [_case_key("stiffness_condition", ctx, method, k["bc"], c, k["delta"], k["m"])
                  for c in cs for method in ("FDM",) + _couplings(ctx.scene)]
    return solves + conditions


@register("stiffness_study", needs=_study_needs)
def _study(k, ctx, values):
    drop, couplings = drop_of(ctx), _couplings(ctx.scene)
    needs = [values[n] for n in ctx.needs(k)]
    solved = dict(zip(((c, method) for c in drop.cs for method in couplings), needs))
    conds = dict(zip(((c, method) for c in drop.cs for method in ("FDM",) + couplings), needs[len(solved):]))
    return study(drop, k["bc"], k["delta"], k["m"], solved, conds, ctx.scene.options.reference)


def study(drop: Drop, bc: str, delta: Fraction, m: int, solved: dict, conds: dict, reference: str) -> dict:
    """The JSON-ready record of one (bc, δ, m): rows per (c, method), Δ(x) profiles, and whether
    max |Δ| grows as c decreases for each method (``grows_as_c_drops``)."""
    import numpy as np
    from pdcouple.symbolic.vocabulary import right_end
    rows, profiles, x = [], [], None
    for c in drop.cs:
        for method in ("FDM",) + tuple(mm for cc, mm in solved if cc == c):
            numbers = conds[(c, method)]
            row = {"c": fraction_str(c), "method": method, "dofs": None, "delta_max": None, "x_at_delta_max": None,
                   "max_abs_delta": None, "converged": None, "cond_paper": numbers["paper"],
                   "cond_equilibrated": numbers["equilibrated"], "cond_size": numbers["size"], "cond_how": numbers["how"]}
            if method != "FDM":
                s = solved[(c, method)]
                row |= {"dofs": s.dofs, "delta_max": float(s.delta_max), "x_at_delta_max": float(s.x_at_delta_max),
                        "max_abs_delta": float(s.max_abs_delta), "converged": s.converged}
                profiles.append({"c": fraction_str(c), "method": method,
                                 "profile": [float(v) for v in np.asarray(s.delta, dtype=float)]})
                x = [float(v) for v in np.asarray(s.x, dtype=float)]
            rows.append(row)
    grows = {}
    for method in dict.fromkeys(r["method"] for r in rows if r["method"] != "FDM"):
        ordered = [r["max_abs_delta"] for r in rows if r["method"] == method]    # c increasing
        grows[method] = all(a > b for a, b in zip(ordered, ordered[1:]))
    return {"bc": bc, "right": right_end(bc), "delta": fraction_str(delta), "m": m, "h": float(delta / m),
            "shape": drop.shape, "c": [fraction_str(c) for c in drop.cs], "reference": reference,
            "grows_as_c_drops": grows, "rows": rows, "x": x, "profiles": profiles}


def markdown_table(records: list[dict]) -> str:
    """One table per (bc, δ, m): max |Δ|, Δ_max and the condition numbers per c and method."""
    from .records import markdown
    parts = []
    for rec in records:
        parts.append(f"#### {rec['right']} right end, δ = {rec['delta']}, m = {rec['m']}, E_c(x) = {rec['shape']}, "
                     f"Δ against {rec['reference']}")
        parts.append(markdown(["c", "method", "‖Δ‖∞", "Δ_max", "x at Δ_max", "Cond₂ as written",
                               "Cond₂ equilibrated", "converged"],
                              [[r["c"], r["method"], r["max_abs_delta"], r["delta_max"], r["x_at_delta_max"],
                                r["cond_paper"], r["cond_equilibrated"], r["converged"]] for r in rec["rows"]]))
        grows = ", ".join(f"{m}: {'yes' if g else 'no'}" for m, g in rec["grows_as_c_drops"].items())
        parts.append(f"max |Δ| grows as c drops — {grows}. (Δ(x) profiles: use --json or --out.)")
    return "\n\n".join(parts)
