"""Manufactured solutions and given loads, with a modulus E that may vary along the bar.

From u(x) derive f_b = −(E u′)′ (eq. 1; −E u″ for constant E) and g = E(ℓ) u′(ℓ) (eq. 3) exactly
(docs/discretization.md); the Dirichlet data u(0) and u(ℓ) are taken from u. A given load (docs/discretization.md)
is f_b(x) itself, with no solution. :func:`modulus` parses E(x) and checks it positive and finite
on the closed bar. :class:`Manufactured` and :class:`Load` hand the numeric layer plain callables:
numpy (float64), mpmath (any precision, irrational constants such as √3 evaluated at that
precision) and exact rational evaluation for rational functions with rational coefficients
(Horner's rule on Fractions). Polynomials are differentiated as ``sympy.Poly``.

Each entry point refuses, before anything is expanded, what cannot be computed: degree and size
bombs (:func:`symbolic.cost.check_cost`) and, given the bar length, data that are not finite,
real and continuous on the closed bar [0, ℓ] — u with u′ and u″, E with E′ (and E > 0), f_b —
or (float64) whose u, E u′ or f_b exceed 1e300 there (:func:`symbolic.regularity.check_data`).
Main entry points: :func:`manufactured`, :func:`given_load`, :func:`modulus`.
"""
from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from functools import cached_property, lru_cache

import sympy as sp

from .cost import MAX_DERIVATIVE_NODES, MAX_VMAX_DEGREE, check_cost, polynomial, rational_function
from .errors import InputError
from .expressions import parse_expression, x
from .regularity import check_data, check_magnitude


def _fraction(value: sp.Rational) -> Fraction:
    return Fraction(int(value.p), int(value.q))


def _horner(coeffs: list[Fraction]):
    def evaluate(t):
        acc = Fraction(0)
        for c in coeffs:
            acc = acc * t + c
        return acc
    return evaluate


@lru_cache(maxsize=256)
def _lambdified(expr: sp.Expr):
    """The numpy function of x of an expression, generated once per expression."""
    return sp.lambdify(x, expr, modules="numpy")


def numpy_callable(expr: sp.Expr):
    """A float64 vectorised callable of x: a new array of the shape of its argument (a constant is
    broadcast, and an expression that is x itself does not hand back its argument)."""
    import numpy as np
    f = _lambdified(expr)

    def evaluate(t):
        value = np.asarray(f(t), dtype=float)
        if value is t or value.shape != np.shape(t):
            return np.broadcast_to(value, np.shape(t)).copy()
        return value
    return evaluate


class _Evaluators:
    """Callables of x for an expression: float64 (numpy), mpmath and exact rational."""

    text: str

    def numpy(self, expr: sp.Expr):
        """A float64 vectorised callable of x (:func:`numpy_callable`)."""
        return numpy_callable(expr)

    def mpmath(self, expr: sp.Expr):
        return sp.lambdify(x, expr, modules="mpmath")

    def exact(self, expr: sp.Expr, argument: str = "--arithmetic"):
        """Exact evaluation at rational points, for rational functions with rational coefficients."""
        pair = rational_function(expr)
        if pair is None:
            raise InputError(argument, f"exact arithmetic needs a solution, load and modulus that (with their "
                                       f"derivatives) are rational functions with rational coefficients; "
                                       f"{self.text!r} is not (use mpmath:50)")
        pn, pd = pair
        fn, fd = _horner([_fraction(c) for c in pn.all_coeffs()]), _horner([_fraction(c) for c in pd.all_coeffs()])

        def evaluate(t):
            d = fd(Fraction(t))
            if d == 0:
                raise InputError("--solution", f"{self.text!r} is singular at x = {t}")
            return fn(Fraction(t)) / d
        return evaluate

    def value(self, expr: sp.Expr, at) -> sp.Expr:
        return expr.subs(x, sp.Rational(at))


@dataclass(frozen=True)
class Manufactured(_Evaluators):
    text: str
    u: sp.Expr
    E: sp.Expr

    @property
    def constant_modulus(self) -> bool:
        return not self.E.has(x)

    @cached_property
    def _poly(self):
        return polynomial(self.u)

    @cached_property
    def du(self) -> sp.Expr:
        return self._poly.diff(x).as_expr() if self._poly is not None else sp.diff(self.u, x)

    @cached_property
    def flux(self) -> sp.Expr:
        """The stress E u′ (E(x) u′(x) for a variable modulus)."""
        return self.E * self.du

    @cached_property
    def fb(self) -> sp.Expr:
        """Body force f_b = −(E u′)′ (eq. 1, docs/discretization.md): −E u″ for constant E."""
        if self.constant_modulus:
            if self._poly is not None:
                return (-self.E * self._poly.diff((x, 2))).as_expr()
            return -self.E * sp.diff(self.u, x, 2)
        return -sp.diff(self.flux, x)

    def traction(self, length) -> sp.Expr:
        """g = E(ℓ) u′(ℓ) (eq. 3)."""
        return self.flux.subs(x, sp.Rational(length))

    @property
    def is_polynomial(self) -> bool:
        return self.u.is_polynomial(x)

    def degree(self) -> int | None:
        return self._poly.degree() if self._poly is not None else None

    @property
    def has_modeling_error(self) -> bool:
        """Whether v_max has a closed form (:mod:`symbolic.modeling_error`): constant E and a polynomial u
        with rational coefficients of degree at most :data:`symbolic.cost.MAX_VMAX_DEGREE`."""
        p = self._poly
        return (self.constant_modulus and p is not None and p.domain in (sp.ZZ, sp.QQ)
                and p.degree() <= MAX_VMAX_DEGREE)


@dataclass(frozen=True)
class Load(_Evaluators):
    """A given body force f_b(x) (docs/discretization.md): no solution, u(0) = 0 and, for Dirichlet, u(ℓ) = 0."""

    text: str
    fb: sp.Expr


def _modulus_expr(E) -> sp.Expr:
    if isinstance(E, str):
        return parse_expression(E, "E")
    E = Fraction(E)
    return sp.Rational(E.numerator, E.denominator)


def modulus(text: str, length, argument: str = "E") -> sp.Expr:
    """E(x) parsed safely; InputError unless E and E′ are finite, real and continuous and E > 0 on the
    closed bar [0, ℓ] (:func:`symbolic.regularity.check_data`)."""
    expr = parse_expression(text, argument)
    check_cost(expr, argument, derivatives=1, name="E")
    check_data(expr, length, argument=argument, derivatives=1, positive=True, name="E")
    return expr


def manufactured(text: str, E=1, argument: str = "--solution", length=None,
                 arithmetic: str | None = None) -> Manufactured:
    """u(x) with its data; ``E`` a positive rational or an expression of x (checked by :func:`modulus`).

    The cost is always checked; with ``length``, u, u′ and u″ must be regular on [0, ℓ], and with
    ``arithmetic = "float64"`` u, E u′ and f_b must stay within the float64 range there.
    """
    man = Manufactured(text, parse_expression(text, argument), _modulus_expr(E))
    cost = check_cost(man.u, argument)
    if length is not None:
        check_data(man.u, length, argument=argument, derivatives=2)
        if arithmetic == "float64":
            # The unexpanded derivatives give tighter interval bounds than the expanded f_b.
            small = man.is_polynomial and man.constant_modulus and cost.nodes[2] <= MAX_DERIVATIVE_NODES
            du, fb = (sp.diff(man.u, x), -man.E * sp.diff(man.u, x, 2)) if small else (man.du, man.fb)
            check_magnitude({"u": man.u, "E u'": man.E * du, "f_b": fb}, length, argument)
    return man


def given_load(text: str, argument: str = "body_force", length=None, arithmetic: str | None = None) -> Load:
    """A given body force f_b(x): the cost checked; with ``length``, f_b regular on [0, ℓ] (and within
    the float64 range with ``arithmetic = "float64"``)."""
    load = Load(text, parse_expression(text, argument))
    check_cost(load.fb, argument, derivatives=0, name="f_b")
    if length is not None:
        check_data(load.fb, length, argument=argument, derivatives=0, name="f_b")
        if arithmetic == "float64":
            check_magnitude({"f_b": load.fb}, length, argument)
    return load
