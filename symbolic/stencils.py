"""Exact stencils: the finite-difference and peridynamic quadrature stencils of the paper.

A :class:`Stencil` is a small immutable object: grid offsets (in units of h), exact rational
weights, the scale ``h**-derivative``, the derivative it approximates and, computed by Taylor
expansion rather than assumed, its order and leading error term. Weights are derived, never typed:

* :func:`finite_difference` solves the Taylor (Vandermonde) conditions for given offsets; the
  central second difference (eqs. 34, 38) and the one-sided third-order first-derivative stencils
  (eqs. 39, 43, 45, 61, 62) are instances of it.
* :func:`pd_trapezoid` applies the composite trapezoidal rule to the peridynamic integral of eq. (5)
  on the nodes y = x ± j h, j = 1..q, with κ = 2E/(q h)² (eqs. 9, 28): weight h for j < q, h/2 at
  j = q, nothing at y = x. The row of the collocation equation is ``-E * stencil``; q = 2 gives
  eq. (36), q = 1 the three-point Laplacian of eq. (54). For VHCM, node a + k h uses q = min(k, m).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property, lru_cache
from math import factorial

import sympy as sp

from .expressions import x

h = sp.Symbol("h", positive=True)
u = sp.Function("u")

_NAMES = {1: "d1", 2: "d2"}


@dataclass(frozen=True)
class Stencil:
    """sum_i weights[i] * u(x + offsets[i] h) * h**-derivative ≈ u^(derivative)(x)."""

    name: str
    derivative: int
    offsets: tuple[int, ...]
    weights: tuple[sp.Rational, ...]
    horizon: int | None = None
    description: str = field(default="", compare=False)

    def __post_init__(self):
        if len(self.offsets) != len(self.weights):
            raise ValueError("offsets and weights differ in length")
        if any(not isinstance(w, sp.Rational) for w in self.weights):
            raise TypeError("stencil weights must be exact sympy Rationals")

    @property
    def scale(self) -> sp.Expr:
        return h ** -self.derivative

    def moment(self, k: int) -> sp.Rational:
        """sum_i w_i o_i^k / k!: the coefficient of h^(k - derivative) u^(k)(x) in the expansion."""
        return sum((w * sp.Integer(o) ** k for o, w in zip(self.offsets, self.weights)), sp.Integer(0)) / factorial(k)

    @cached_property
    def _leading(self) -> tuple[int, sp.Rational]:
        for k in range(self.derivative):
            if self.moment(k) != 0:
                raise ValueError(f"{self.name} is inconsistent: moment {k} is {self.moment(k)}")
        if self.moment(self.derivative) != 1:
            raise ValueError(f"{self.name} is inconsistent: moment {self.derivative} is {self.moment(self.derivative)}")
        bound = 2 * len(self.offsets) + 4
        for k in range(self.derivative + 1, bound):
            c = self.moment(k)
            if c != 0:
                return k, c
        raise ValueError(f"{self.name}: no error term below order {bound}")

    @property
    def order(self) -> int:
        """Order of accuracy p: the error is O(h^p)."""
        return self._leading[0] - self.derivative

    @property
    def degree_of_precision(self) -> int:
        """Highest polynomial degree reproduced exactly."""
        return self._leading[0] - 1

    @property
    def error(self) -> sp.Expr:
        """Leading Taylor error term, e.g. h**2/12 * Derivative(u(x), (x, 4))."""
        k, c = self._leading
        return c * h ** (k - self.derivative) * sp.Derivative(u(x), (x, k))

    def expansion(self, order: int) -> sp.Expr:
        """The stencil applied to u, expanded about x: all terms up to and including h**order."""
        terms = [self.moment(k) * h ** (k - self.derivative) * sp.Derivative(u(x), (x, k))
                 for k in range(self.derivative + order + 1)]
        return sp.Add(*[t for t in terms if t != 0])

    def apply(self, func: sp.Expr, at: sp.Expr = x, step: sp.Expr = h) -> sp.Expr:
        """The stencil applied exactly to an expression in x, at ``at`` with spacing ``step``."""
        total = sum((w * func.subs(x, at + o * step) for o, w in zip(self.offsets, self.weights)), sp.Integer(0))
        return total * step ** -self.derivative

    def __str__(self) -> str:
        ws = ", ".join(str(w) for w in self.weights)
        hz = f", horizon={self.horizon}h" if self.horizon is not None else ""
        err = sp.sstr(self.error).replace("Derivative(u(x), (x, ", "u^(").replace("))", ")")
        return (f"Stencil({self.name}, offsets={self.offsets}, weights=({ws}), scale={sp.sstr(self.scale)}"
                f"{hz}, order={self.order}, error={err})")

    __repr__ = __str__


@lru_cache(maxsize=None)
def finite_difference(derivative: int, offsets: tuple[int, ...], name: str | None = None) -> Stencil:
    """The unique stencil on ``offsets`` exact for polynomials of degree < len(offsets)."""
    n = len(offsets)
    if n <= derivative or len(set(offsets)) != n:
        raise ValueError("need more distinct offsets than the derivative order")
    vander = sp.Matrix(n, n, lambda k, i: sp.Integer(offsets[i]) ** k)
    rhs = sp.Matrix(n, 1, lambda k, _: sp.Integer(factorial(derivative)) if k == derivative else 0)
    weights = tuple(sp.Rational(w) for w in vander.LUsolve(rhs))
    return Stencil(name or f"{_NAMES.get(derivative, 'd%d' % derivative)}{offsets}", derivative, tuple(offsets), weights)


def central_second() -> Stencil:
    """(u[k-1] - 2 u[k] + u[k+1]) / h² (eqs. 34, 38, 47, 51, 59)."""
    return finite_difference(2, (-1, 0, 1), "d2_central")


def one_sided_first(direction: str) -> Stencil:
    """Third-order one-sided first derivative on four nodes (eqs. 39, 43, 45, 61, 62).

    ``backward``: (-2 u[k-3] + 9 u[k-2] - 18 u[k-1] + 11 u[k]) / (6h);
    ``forward``:  (-11 u[k] + 18 u[k+1] - 9 u[k+2] + 2 u[k+3]) / (6h).
    """
    if direction == "backward":
        return finite_difference(1, (-3, -2, -1, 0), "d1_backward")
    if direction == "forward":
        return finite_difference(1, (0, 1, 2, 3), "d1_forward")
    raise ValueError(f"unknown direction {direction!r}")


def trapezoid_weights(q: int) -> tuple[sp.Rational, ...]:
    """Composite trapezoidal weights, in units of h, of nodes j = 1..q on [0, q h]."""
    return tuple(sp.Rational(1, 2) if j == q else sp.Integer(1) for j in range(1, q + 1))


@lru_cache(maxsize=None)
def pd_trapezoid(q: int) -> Stencil:
    """Trapezoidal collocation of eq. (5) with horizon q h and κ = 2E/(q h)², divided by E.

    ∫ κ (u(y) - u(x))/|y - x| dy ≈ Σ_j ω_j κ (u(x+jh) + u(x-jh) - 2u(x)) / (j h), so the weight of
    u(x ± j h) is 2 ω_j / (q² j) in units of h^-2 and the centre weight balances the sum.
    """
    if q < 1:
        raise ValueError("the horizon must be at least one grid spacing")
    side = [sp.Integer(2) * w / (q * q * j) for j, w in enumerate(trapezoid_weights(q), start=1)]
    offsets = tuple(range(-q, q + 1))
    weights = tuple(side[abs(o) - 1] if o else -2 * sum(side) for o in offsets)
    return Stencil(f"pd_trapezoid(q={q})", 2, offsets, weights, horizon=q)
