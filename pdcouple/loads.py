"""The data of a problem at the grid nodes: E, f_b, g, u(0), u(ℓ) and u, in the run's arithmetic.

A manufactured solution u(x) is parsed and differentiated once (:func:`manufactured_solution`,
cached; f_b = −(E u′)′ and g = E(ℓ) u′(ℓ), eqs. 1–3 and docs/discretization.md, from
:mod:`pdcouple.symbolic.manufactured`); a given load (docs/discretization.md) is the body force f_b(x) with
the traction g, u(0) = 0 and u(ℓ) = 0, and no u (:func:`given_load`). Either is evaluated at the
nodes x_k = k h in float64, exact rationals or mpmath (:func:`nodal_data`), with the nodal moduli
E_k = E(x_k) when E varies (:func:`nodal_modulus`; in float64 the doubles E_k are the discrete
problem's data, exact in the refinement's residuals). Values that are not
finite real numbers at the nodes are refused with one :class:`~pdcouple.symbolic.errors.InputError`
naming the field (``solution``, ``body_force`` or ``E``); floating-point warnings are silenced
while evaluating, since the check reports them.
"""
from __future__ import annotations

from contextlib import nullcontext
from dataclasses import dataclass
from fractions import Fraction
from functools import lru_cache

import numpy as np

from pdcouple.symbolic.errors import InputError

from .model import Problem, SolverOptions



def guarded(function, argument: str, *args):
    """``function(*args)``, with failures inside sympy on extreme input (e.g. ``1e99999``: Python's
    limit on integer string conversion) turned into one InputError naming ``argument``."""
    try:
        return function(*args)
    except InputError:
        raise
    except (ValueError, OverflowError, RecursionError, MemoryError, TypeError, ZeroDivisionError) as exc:
        raise InputError(argument, f"cannot be handled: {type(exc).__name__}: {str(exc)[:120]}") from None


@lru_cache(maxsize=64)
def manufactured_solution(solution: str, E: Fraction | str = Fraction(1), length: Fraction | None = None,
                          arithmetic: str | None = None):
    """The parsed manufactured solution with f_b and g (symbolic.manufactured), cached; complex-valued
    solutions (``sqrt(-1)*x``) are refused. With the bar length, u, u′ and u″ must be finite, real and
    continuous on the closed bar (symbolic.regularity; in float64 also within the float64 range)."""
    from pdcouple.symbolic.manufactured import manufactured
    import sympy
    man = guarded(manufactured, "solution", solution, E, "solution", length, arithmetic)
    if man.u.has(sympy.I):
        raise InputError("solution", f"{solution!r} is complex-valued; the displacement must be real")
    return man


@lru_cache(maxsize=64)
def given_load(body_force: str, length: Fraction | None = None, arithmetic: str | None = None):
    """The parsed body force of a given load (symbolic.manufactured.Load), cached; with the bar length,
    f_b must be finite, real and continuous on the closed bar."""
    from pdcouple.symbolic.manufactured import given_load as parse
    import sympy
    load = guarded(parse, "body_force", body_force, "body_force", length, arithmetic)
    if load.fb.has(sympy.I):
        raise InputError("body_force", f"{body_force!r} is complex-valued; the load must be real")
    return load


@lru_cache(maxsize=64)
def _modulus_expr(E: str):
    from pdcouple.symbolic.expressions import parse_expression
    return guarded(parse_expression, "E", E, "E")


def problem_data(problem: Problem, arithmetic: str | None = None):
    """The symbolic data of a problem, checked regular on its bar: its manufactured solution, or its given load."""
    if arithmetic == "float64" and problem.constant_E is None:
        from .model import modulus_in_float_range
        modulus_in_float_range(problem.E, problem.length)        # E itself first: the data depend on it
    if problem.given_load:
        return given_load(problem.body_force, problem.length, arithmetic)
    return manufactured_solution(problem.solution, problem.E, problem.length, arithmetic)


def check_exact(problem: Problem, argument: str = "arithmetic") -> None:
    """InputError(argument) unless the problem's data can be evaluated in exact rationals."""
    data = problem_data(problem)
    data.exact(data.fb, argument)
    if problem.constant_E is None:
        data.exact(_modulus_expr(problem.E), argument)


def precision(options: SolverOptions):
    """The mpmath working precision of the run (a no-op context in float64 and exact arithmetic)."""
    if options.arithmetic != "mpmath":
        return nullcontext()
    import mpmath
    return mpmath.workdps(options.dps)


@dataclass
class NodalData:
    """Nodes, f_b at the nodes, g, u(0), u(ℓ) and u at the nodes (None for a given load), in the run's
    arithmetic; ``E`` the constant modulus (a Fraction) or the nodal E_k, and ``E_dd`` the E_k as
    double-doubles (hi, lo) in float64 when E varies (else None)."""

    x: np.ndarray
    fb: np.ndarray
    g: object
    u0: object
    ul: object
    u: np.ndarray | None
    E: object = Fraction(1)
    E_dd: tuple | None = None


def nodal_modulus(problem: Problem, h: Fraction, n: int, options: SolverOptions, xs: np.ndarray | None = None):
    """(E, E_dd): the constant E (a Fraction) and None, or E_k = E(x_k), k = 0..n, in the run's arithmetic.

    In float64 the nodal values E_k = fl(E(x_k)), evaluated vectorised, *are* the data of the
    discrete problem of both models (the reference and the coupling share them): they are exact
    doubles, so their double-double form has a zero low part and the refinement's residuals use
    exactly the matrix that was factored. Rounding E(x_k) perturbs the data of both models alike;
    like the rounding of f_b(x_k) (numeric/delta.py) it enters Δ only at relative order eps.
    """
    if problem.constant_E is not None:
        return problem.constant_E, None
    from pdcouple.symbolic.manufactured import _Evaluators
    expr = _modulus_expr(problem.E)
    evaluators = _Evaluators()
    evaluators.text = problem.E
    if options.arithmetic == "float64":
        with np.errstate(all="ignore"):
            values = evaluators.numpy(expr)(_nodes(h, n) if xs is None else xs)
        if not (np.isfinite(values).all() and values.min() > 0):
            bad = np.flatnonzero(~(np.isfinite(values) & (values > 0)))
            raise InputError("E", f"E(x) = {problem.E} must be positive and finite at every node in float64; it is "
                                  f"not at x = {int(bad[0]) * h}")
        return values, (values, np.zeros(values.shape))
    if options.arithmetic == "exact":
        f = evaluators.exact(expr, "arithmetic")
        values = np.array([f(k * h) for k in range(n + 1)], dtype=object)
        bad = [k for k, v in enumerate(values) if not v > 0]
    else:
        import mpmath
        f = evaluators.mpmath(expr)
        step = mpmath.mpf(h.numerator) / h.denominator
        values = np.array([_mpf(f(k * step)) for k in range(n + 1)], dtype=object)
        bad = [k for k, v in enumerate(values) if not (isinstance(v, mpmath.mpf) and mpmath.isfinite(v) and v > 0)]
    if bad:
        raise InputError("E", f"E(x) = {problem.E} must be positive and finite at every node; it is not at "
                              f"x = {bad[0] * h}")
    return values, None


def nodal_data(problem: Problem, h: Fraction, n: int, options: SolverOptions) -> NodalData:
    """E, f_b, g, u(0), u(ℓ) and u at the nodes 0..n, checked finite."""
    field = "body_force" if problem.given_load else "solution"
    text = problem.body_force if problem.given_load else problem.solution
    xs = _nodes(h, n) if options.arithmetic == "float64" else None
    E, E_dd = guarded(nodal_modulus, "E", problem, h, n, options, xs)
    try:
        with np.errstate(all="ignore"):
            data = _finite(field, text, options, _evaluate(problem, h, n, options, xs))
    except InputError:
        raise
    except (ZeroDivisionError, OverflowError, ValueError, TypeError) as exc:
        detail = f": {str(exc)[:120]}" if str(exc) else ""
        raise InputError(field, f"{text!r} cannot be evaluated at the nodes "
                                f"({type(exc).__name__}{detail})") from None
    data.E, data.E_dd = E, E_dd
    return data


def _finite(field: str, text: str, options: SolverOptions, data: NodalData) -> NodalData:
    """Refuse data that are not finite real numbers at the nodes (e.g. 1/x at 0, exp(1000 x))."""
    u = data.u if data.u is not None else []
    if options.arithmetic == "float64":
        parts = (np.asarray(data.fb, dtype=float), np.asarray(u, dtype=float), np.array([data.g, data.u0, data.ul], dtype=float))
        if not all(np.isfinite(part).all() for part in parts):
            bad = ~np.isfinite(np.concatenate(parts))
            raise InputError(field, f"{text!r} gives non-finite values in float64 at "
                                    f"{int(bad.sum())} of the nodes or boundary data "
                                    "(try arithmetic mpmath:50 or other data)")
    elif options.arithmetic == "mpmath":
        import mpmath
        for value in (*data.fb, *u, data.g, data.u0, data.ul):
            if not (isinstance(value, mpmath.mpf) and mpmath.isfinite(value)):
                raise InputError(field, f"{text!r} is not a finite real number at every node")
    return data


def _mpf(value):
    """An mpmath callable's value as an mpf (a constant expression evaluates to a Python int); complex
    and other values are left for the finiteness check to refuse."""
    import mpmath
    return mpmath.mpf(value) if isinstance(value, (int, float)) and not isinstance(value, bool) else value


def _as_mpf(f):
    return lambda t: _mpf(f(t))


def _converter(options: SolverOptions):
    if options.arithmetic == "exact":
        return lambda t: t
    import mpmath
    return lambda t: mpmath.mpf(t.numerator) / t.denominator


def _nodes(h: Fraction, n: int) -> np.ndarray:
    """x_k = k h, k = 0..n, in float64."""
    return np.arange(n + 1) * float(h)


def _load(problem: Problem, h: Fraction, n: int, options: SolverOptions, xs: np.ndarray) -> NodalData:
    """A given load: f_b at the nodes, g the traction (mixed), u(0) = u(ℓ) = 0 (docs/discretization.md)."""
    load = given_load(problem.body_force, problem.length, options.arithmetic)
    g = problem.traction if problem.bc == "mixed" else Fraction(0)
    if options.arithmetic == "float64":
        return NodalData(xs, load.numpy(load.fb)(xs), float(g), 0.0, 0.0, None)
    conv = _converter(options)
    ff = load.exact(load.fb) if options.arithmetic == "exact" else _as_mpf(load.mpmath(load.fb))
    xs = np.array([conv(k * h) for k in range(n + 1)], dtype=object)
    return NodalData(xs, np.array([ff(t) for t in xs], dtype=object), conv(g), conv(Fraction(0)),
                     conv(Fraction(0)), None)


def _evaluate(problem: Problem, h: Fraction, n: int, options: SolverOptions, xs: np.ndarray | None) -> NodalData:
    """The load's data at the nodes; ``xs`` the float64 nodes (None in the other arithmetics)."""
    if problem.given_load:
        return _load(problem, h, n, options, xs)
    man = manufactured_solution(problem.solution, problem.E, problem.length, options.arithmetic)
    E, length = problem.constant_E, problem.length
    if options.arithmetic == "float64":
        fu, ff, fd = man.numpy(man.u), man.numpy(man.fb), man.numpy(man.du)
        ends = np.array([0.0, float(length)])
        u_ends = fu(ends)
        g = float(E) * float(fd(ends[1:])[0]) if E is not None else float(man.numpy(man.flux)(ends[1:])[0])
        return NodalData(xs, ff(xs), g, float(u_ends[0]), float(u_ends[1]), fu(xs))
    if options.arithmetic == "exact":
        fu, ff, fd = man.exact(man.u), man.exact(man.fb), man.exact(man.flux)
    else:
        fu, ff, fd = (_as_mpf(man.mpmath(e)) for e in (man.u, man.fb, man.flux))
    conv = _converter(options)
    xs = np.array([conv(k * h) for k in range(n + 1)], dtype=object)
    L = conv(length)
    return NodalData(xs, np.array([ff(t) for t in xs], dtype=object), fd(L), fu(conv(Fraction(0))), fu(L),
                     np.array([fu(t) for t in xs], dtype=object))
