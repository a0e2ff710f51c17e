"""The product kinds of the graph (figures register theirs in :mod:`pdcouple.figures`).

==================  ========================================================  ==========================
kind                parameters                                                needs
==================  ========================================================  ==========================
reference           bc, solution, h, arithmetic, reference, m (PD only)       –  (FDM or PD solve, shared)
solve               method, variant, bc, solution, delta, m, arithmetic,      reference
                    delta_method, kappa_factor
v_max               bc, solution, delta, horizon                              –  (symbolic only)
relative_error      the solve parameters                                      solve, v_max (if any)
system              method, variant, bc, delta, m                             –  (float64 assembly)
condition_number    method, variant, bc, delta, m                             system
condition_study     bc, m                                                     condition_number ×(method, δ)
delta_convergence   method, variant, bc, solution, m                          solve ×δ
m_convergence       method, bc, solution, delta                               solve ×m, v_max
kappa_study         method, variant, bc, solution, delta, m                   solve ×c
generated_code      method, variant, bc, m                                    –
==================  ========================================================  ==========================

A relative_error product is the pair (solve, v_max) a case record is built from; for FDM and for
solutions without a closed-form v_max it needs the solve only and E_r is null.
"""
from __future__ import annotations

from fractions import Fraction

from . import studies
from .products import key, register


def _solved_reference(k, ctx):
    return [ctx.reference_key(k["bc"], k["solution"], k["delta"] / k["m"], k["m"])]


@register("reference", weight=lambda k, ctx: float(ctx.scene.length / k["h"]))
def _reference(k, ctx, values):
    from .pipeline import solve_reference
    return solve_reference(ctx.scene.problem(k["bc"], k["solution"]), k["h"], ctx.scene.options, ctx.progress,
                           k["m"])


def _solve_weight(k, ctx):
    return float(ctx.scene.problem(k["bc"], k["solution"]).length / (k["delta"] / k["m"]))


@register("solve", needs=_solved_reference, weight=_solve_weight)
def _solve(k, ctx, values):
    from .pipeline import run
    reference = values[ctx.needs(k)[0]]
    solved = run(ctx.scene.problem(k["bc"], k["solution"]),
                 ctx.scene.discretization(k["method"], k["delta"], k["m"], k["kappa_factor"]),
                 ctx.scene.options, reference, ctx.progress)
    if not getattr(reference, "claimed", False):   # the first solve on a grid reports the reference's cost
        reference.claimed = True
        solved.timings.update({f"reference_{name}": v for name, v in reference.timings.items()})
        solved.timings["total"] += sum(reference.timings.values())
    return solved


@register("v_max")
def _v_max(k, ctx, values):
    from pdcouple.symbolic.modeling_error import modeling_error, modeling_error_patches
    p = ctx.scene.problem(k["bc"], k["solution"])
    if k["horizon"] == "pd":
        return modeling_error_patches(p.length, (), k["delta"], p.solution, p.bc, "pd", p.E)
    if len(p.patches) > 1:
        return modeling_error_patches(p.length, [(q.a, q.b) for q in p.patches], k["delta"], p.solution, p.bc,
                                      k["horizon"], p.E)
    return modeling_error(p.length, p.patch.a, p.patch.b, k["delta"], p.solution, p.bc, horizon=k["horizon"], E=p.E)


def _case_needs(k, ctx):
    params = dict(k.params)
    problem = ctx.scene.problem(params["bc"], params["solution"])
    solve = ctx.solve_key(params["method"], problem, params["delta"], params["m"])
    vmax = ctx.vmax_key(params["method"], problem, params["delta"])
    return [solve] + ([vmax] if vmax is not None else [])


@register("relative_error", needs=_case_needs)
def _relative_error(k, ctx, values):
    solved, *rest = (values[n] for n in ctx.needs(k))
    return solved, (rest[0] if rest else None)


@register("system")
def _system(k, ctx, values):
    """The float64 stiffness matrix (sparse CSR), rows as the paper writes them; no load needed."""
    import numpy as np
    from pdcouple.numeric.assemble import assemble
    from .kernels import kernel
    from .loads import nodal_modulus
    from .model import SolverOptions, geometry
    s = ctx.scene
    problem = s.problem(k["bc"], s.problems[0].solution)
    disc = s.discretization(k["method"], k["delta"], k["m"])
    geo = geometry(problem, disc)
    E, _ = nodal_modulus(problem, disc.h, geo.n, SolverOptions())
    system = assemble(kernel(disc.method, problem.bc, disc.m, disc.kernel_variant, problem.patch_count(disc.method)),
                      geo.sizes, disc.h, E,
                      np.zeros(geo.n + 1))
    return system.sparse()


@register("condition_number", needs=lambda k, ctx: [key("system", **dict(k.params))],
          weight=lambda k, ctx: float(ctx.scene.length * k["m"] / k["delta"]))
def _condition_number(k, ctx, values):
    import scipy.sparse as sps
    from pdcouple.numeric.conditioning import condition_numbers
    matrix = values[ctx.needs(k)[0]]
    scale = studies.paper_row_scale(k["method"], k["bc"], matrix.shape[0], k["delta"] / k["m"])
    return condition_numbers(sps.diags(scale) @ matrix, ctx.scene.dense_max)


def _condition_pairs(k, ctx):
    return [(method, d) for method in ("FDM",) + tuple(m for m in ctx.scene.methods if m != "FDM")
            for d in ctx.scene.deltas]


@register("condition_study", needs=lambda k, ctx: [
    key("condition_number", **dict(ctx.system_key(method, k["bc"], d, k["m"]).params))
    for method, d in _condition_pairs(k, ctx)])
def _condition_study(k, ctx, values):
    entries = [(method, d, d / k["m"], values[n]) for (method, d), n in zip(_condition_pairs(k, ctx), ctx.needs(k))]
    return studies.condition_study(entries)


@register("delta_convergence", needs=lambda k, ctx: [
    ctx.solve_key(k["method"], ctx.scene.problem(k["bc"], k["solution"]), d, k["m"]) for d in ctx.scene.deltas])
def _delta_convergence(k, ctx, values):
    return studies.delta_convergence([values[n] for n in ctx.needs(k)])


def _m_needs(k, ctx):
    p = ctx.scene.problem(k["bc"], k["solution"])
    vmax = ctx.vmax_key(k["method"], p, k["delta"])
    return [ctx.solve_key(k["method"], p, k["delta"], m) for m in ctx.scene.ms] + ([vmax] if vmax else [])


@register("m_convergence", needs=_m_needs)
def _m_convergence(k, ctx, values):
    items = [values[n] for n in ctx.needs(k)]
    solved = items[:len(ctx.scene.ms)]
    me = items[len(ctx.scene.ms)] if len(items) > len(ctx.scene.ms) else None
    return studies.m_convergence(solved, float(me.v_max) if me is not None else None)


@register("kappa_study", needs=lambda k, ctx: [
    ctx.solve_key(k["method"], ctx.scene.problem(k["bc"], k["solution"]), k["delta"], k["m"],
                  studies.kappa_factor(c, k["delta"])) for c in ctx.kappa_cs()])
def _kappa_study(k, ctx, values):
    return studies.kappa_study(list(zip(ctx.kappa_cs(), (values[n] for n in ctx.needs(k)))), ctx.scene.E)


@register("generated_code")
def _generated_code(k, ctx, values):
    from pdcouple.symbolic.codegen import generate
    return generate(k["method"], k["bc"], k["m"], k["variant"] or "text")


def relative_error(delta_max, v_max) -> dict:
    """E_r = |Δ_max − v_max| / |v_max| (eq. 67): float, and exact when both inputs are exact; None when v_max = 0."""
    from pdcouple.symbolic.modeling_error import relative_error as relative_error_float
    import sympy as sp
    if isinstance(delta_max, Fraction) and sp.sympify(v_max).is_Rational:
        if not v_max:
            return {"value": None, "exact": None}
        value = abs(sp.Rational(delta_max.numerator, delta_max.denominator) - v_max) / abs(v_max)
        return {"value": float(value), "exact": str(value)}
    return {"value": relative_error_float(delta_max, v_max)}
