"""The paper's configurations (section 6) as :class:`pdcouple.model.Case` factories, shared by the tests.

:func:`paper_case` builds a case on the bar of Tables 1–2 (ℓ = 3, a = 1, b = 2, the quartic
solution of each BC) without checking its geometry, so that a test can check a refusal itself;
:func:`changed` rebuilds a case with some fields changed (any field of the problem, the
discretization or the options, by name); :func:`solve`, :func:`reference`, :func:`grid_sizes`,
:func:`nodal` and :func:`system` are the pipeline's stages on a case.
"""
from __future__ import annotations

from dataclasses import fields
from fractions import Fraction

from pdcouple import pipeline
from pdcouple.loads import nodal_data
from pdcouple.model import (Case, Discretization, Problem, SolverOptions, geometry, make_discretization,
                            make_options, make_problem)

PAPER = dict(length=Fraction(3), a=Fraction(1), b=Fraction(2))
QUARTIC = {"mixed": "x**4", "dirichlet": "16/81*x**2*(3-x)**2"}


def paper_case(method: str, bc: str, delta, m: int, variant: str = "text", *, length=PAPER["length"],
               a=PAPER["a"], b=PAPER["b"], solution: str | None = None, E=1, arithmetic: str = "float64",
               delta_method: str = "stable", kappa_factor=1) -> Case:
    """A case on the paper's bar (geometry not checked: :func:`grid_sizes` checks it)."""
    problem = make_problem(length=length, bc=bc, E=E, solution=solution or QUARTIC[bc], a=a, b=b)
    disc = make_discretization(method=method, delta=delta, m=m, variant=variant, kappa_factor=kappa_factor)
    return Case(problem=problem, disc=disc, options=make_options(arithmetic=arithmetic, delta_method=delta_method))


_PROBLEM = {f.name for f in fields(Problem)} | {"a", "b"}
_DISC = {f.name for f in fields(Discretization)}
_OPTIONS = {f.name for f in fields(SolverOptions)}


def changed(case: Case, **changes) -> Case:
    """``case`` with fields changed, each routed to the problem, discretization or options and
    checked by the model's builder (``arithmetic="mpmath:40"`` or ``arithmetic="mpmath", dps=40``)."""
    unknown = set(changes) - _PROBLEM - _DISC - _OPTIONS
    assert not unknown, f"no such field: {unknown}"
    p, d, o = case.problem, case.disc, case.options
    problem_kw = dict(length=p.length, bc=p.bc, E=p.E, solution=p.solution,
                      a=p.patch.a if p.patches else None, b=p.patch.b if p.patches else None)
    problem_kw.update({k: v for k, v in changes.items() if k in _PROBLEM})
    if "patches" in problem_kw:
        problem_kw.pop("a"), problem_kw.pop("b")
    disc_kw = dict(method=d.method, delta=d.delta, m=d.m, variant=d.variant, kappa_factor=d.kappa_factor)
    disc_kw.update({k: v for k, v in changes.items() if k in _DISC})
    arithmetic = changes.get("arithmetic", o.arithmetic)
    if "dps" in changes or (arithmetic == "mpmath" and ":" not in arithmetic):
        arithmetic = f"{arithmetic}:{changes.get('dps', o.dps)}"
    options = make_options(arithmetic=arithmetic, delta_method=changes.get("delta_method", o.delta_method))
    return Case(problem=make_problem(**problem_kw), disc=make_discretization(**disc_kw), options=options)


def grid_sizes(case: Case) -> tuple[int, int, int]:
    """(n1, nd, n2) of eq. (30), after every check of :func:`pdcouple.model.geometry`."""
    return geometry(case.problem, case.disc, case.options).sizes


def reference(case: Case) -> pipeline.Reference:
    """The FDM reference on the case's grid."""
    return pipeline.solve_reference(case.problem, case.disc.h, case.options)


def solve(case: Case, reference: pipeline.Reference | None = None) -> pipeline.Solved:
    return pipeline.run(case.problem, case.disc, case.options, reference)


def nodal(case: Case):
    """The nodal data (f_b, g, u(0), u(ℓ), u) on the case's whole grid."""
    n = geometry(case.problem, changed(case, method="FDM").disc, case.options).n
    return nodal_data(case.problem, case.disc.h, n, case.options)


def system(case: Case, data=None):
    """The assembled banded system of the case's method (with the case's nodal data unless given)."""
    geo = geometry(case.problem, case.disc, case.options)
    return pipeline._assemble(case.problem, case.disc, geo, nodal(case) if data is None else data, case.options)
