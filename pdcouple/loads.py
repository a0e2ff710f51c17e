"""The data of a problem at the grid nodes: f_b, g, u(0), u(ℓ) and u, in the run's arithmetic.

The manufactured solution u(x) is parsed and differentiated once (:func:`manufactured_solution`,
cached; f_b = −E u″ and g = E u′(ℓ), eqs. 1–3, from :mod:`pdcouple.symbolic.manufactured`) and
evaluated at the nodes x_k = k h in float64, exact rationals or mpmath (:func:`nodal_data`).
Values that are not finite real numbers at the nodes are refused with one
:class:`~pdcouple.symbolic.errors.InputError` naming the ``solution`` field; floating-point
warnings are silenced while evaluating, since the check reports them.
"""
from __future__ import annotations

from contextlib import nullcontext
from dataclasses import dataclass
from fractions import Fraction
from functools import lru_cache

import numpy as np

from pdcouple.symbolic.errors import InputError

from .model import Problem, SolverOptions


@lru_cache(maxsize=64)
def manufactured_solution(solution: str, E: Fraction, length: Fraction | None = None, arithmetic: str | None = None):
    """The parsed manufactured solution with f_b and g (symbolic.manufactured), cached.

    With the bar length, u, u′ and u″ must be finite, real and continuous on the closed bar
    [0, ℓ] (symbolic.regularity; in float64 also within the float64 range). Failures inside sympy
    on extreme literals (e.g. ``1e99999``) and complex-valued solutions become one InputError.
    """
    from pdcouple.symbolic.manufactured import manufactured
    import sympy
    try:
        man = manufactured(solution, E, "solution", length=length, arithmetic=arithmetic)
        complex_valued = man.u.has(sympy.I)
    except InputError:
        raise
    except (ValueError, OverflowError, RecursionError, MemoryError, TypeError) as exc:
        raise InputError("solution", f"cannot be handled: {type(exc).__name__}: {str(exc)[:120]}") from None
    if complex_valued:
        raise InputError("solution", f"{solution!r} is complex-valued; the displacement must be real")
    return man


def precision(options: SolverOptions):
    """The mpmath working precision of the run (a no-op context in float64 and exact arithmetic)."""
    if options.arithmetic != "mpmath":
        return nullcontext()
    import mpmath
    return mpmath.workdps(options.dps)


@dataclass
class NodalData:
    """Nodes, f_b at the nodes, g, u(0), u(ℓ) and u at the nodes, in the run's arithmetic."""

    x: np.ndarray
    fb: np.ndarray
    g: object
    u0: object
    ul: object
    u: np.ndarray


def nodal_data(problem: Problem, h: Fraction, n: int, options: SolverOptions) -> NodalData:
    """f_b, g, u(0), u(ℓ) and u at the nodes 0..n, checked finite."""
    try:
        with np.errstate(all="ignore"):
            return _finite(problem, options, _evaluate(problem, h, n, options))
    except InputError:
        raise
    except (ZeroDivisionError, OverflowError, ValueError, TypeError) as exc:
        detail = f": {str(exc)[:120]}" if str(exc) else ""
        raise InputError("solution", f"{problem.solution!r} cannot be evaluated at the nodes "
                                     f"({type(exc).__name__}{detail})") from None


def _finite(problem: Problem, options: SolverOptions, data: NodalData) -> NodalData:
    """Refuse data that are not finite real numbers at the nodes (e.g. 1/x at 0, exp(1000 x))."""
    if options.arithmetic == "float64":
        values = np.concatenate((data.fb, data.u, [data.g, data.u0, data.ul]))
        bad = ~np.isfinite(values)
        if bad.any():
            raise InputError("solution", f"{problem.solution!r} gives non-finite values in float64 at "
                                         f"{int(bad.sum())} of the nodes or boundary data "
                                         "(try arithmetic mpmath:50 or another solution)")
    elif options.arithmetic == "mpmath":
        import mpmath
        for value in (*data.fb, *data.u, data.g, data.u0, data.ul):
            if not (isinstance(value, mpmath.mpf) and mpmath.isfinite(value)):
                raise InputError("solution", f"{problem.solution!r} is not a finite real number at every node")
    return data


def _evaluate(problem: Problem, h: Fraction, n: int, options: SolverOptions) -> NodalData:
    man = manufactured_solution(problem.solution, problem.E, problem.length, options.arithmetic)
    E, length = problem.E, problem.length
    if options.arithmetic == "float64":
        xs = np.arange(n + 1) * float(h)
        fu, ff, fd = man.numpy(man.u), man.numpy(man.fb), man.numpy(man.du)
        ends = np.array([0.0, float(length)])
        u_ends = fu(ends)
        return NodalData(xs, ff(xs), float(E) * float(fd(ends[1:])[0]), float(u_ends[0]), float(u_ends[1]), fu(xs))
    if options.arithmetic == "exact":
        fu, ff, fd = man.exact(man.u), man.exact(man.fb), man.exact(man.du)
        conv = lambda t: t
    else:
        import mpmath
        fu, ff, fd = man.mpmath(man.u), man.mpmath(man.fb), man.mpmath(man.du)
        conv = lambda t: mpmath.mpf(t.numerator) / t.denominator
    xs = np.array([conv(k * h) for k in range(n + 1)], dtype=object)
    L = conv(length)
    return NodalData(xs, np.array([ff(t) for t in xs], dtype=object), conv(E) * fd(L), fu(conv(Fraction(0))), fu(L),
                     np.array([fu(t) for t in xs], dtype=object))
