"""Manufactured solutions and given loads, with a modulus E that may vary along the bar.

From u(x) derive f_b = −(E u′)′ (eq. 1; −E u″ for constant E) and g = E(ℓ) u′(ℓ) (eq. 3) exactly
(extensions §1); the Dirichlet data u(0) and u(ℓ) are taken from u. A given load (extensions §2)
is f_b(x) itself, with no solution. :func:`modulus` parses E(x) and checks it positive and finite
on the closed bar. :class:`Manufactured` and :class:`Load` hand the numeric layer plain callables:
numpy (float64), mpmath (any precision, irrational constants such as √3 evaluated at that
precision) and exact rational evaluation for rational functions with rational coefficients
(Horner's rule on Fractions). Main entry points: :func:`manufactured`, :func:`given_load`,
:func:`modulus`.
"""
from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from functools import cached_property

import sympy as sp

from .errors import InputError
from .expressions import parse_expression, x


def _fraction(value: sp.Rational) -> Fraction:
    return Fraction(int(value.p), int(value.q))


def _horner(coeffs: list[Fraction]):
    def evaluate(t):
        acc = Fraction(0)
        for c in coeffs:
            acc = acc * t + c
        return acc
    return evaluate


class _Evaluators:
    """Callables of x for an expression: float64 (numpy), mpmath and exact rational."""

    text: str

    def numpy(self, expr: sp.Expr):
        """A float64 vectorised callable of x."""
        f = sp.lambdify(x, expr, modules="numpy")
        import numpy as np
        return lambda t: np.broadcast_to(np.asarray(f(t), dtype=float), np.shape(t)).copy()

    def mpmath(self, expr: sp.Expr):
        return sp.lambdify(x, expr, modules="mpmath")

    def exact(self, expr: sp.Expr, argument: str = "--arithmetic"):
        """Exact evaluation at rational points, for rational functions with rational coefficients."""
        num, den = sp.fraction(sp.together(expr))
        try:
            pn, pd = sp.Poly(num, x, domain="QQ"), sp.Poly(den, x, domain="QQ")
        except (sp.PolificationFailed, sp.PolynomialError, sp.CoercionFailed, sp.GeneratorsNeeded, sp.DomainError):
            raise InputError(argument, f"exact arithmetic needs a solution, load and modulus that (with their "
                                       f"derivatives) are rational functions with rational coefficients; "
                                       f"{self.text!r} is not (use mpmath:50)") from None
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
    def du(self) -> sp.Expr:
        return sp.diff(self.u, x)

    @cached_property
    def flux(self) -> sp.Expr:
        """The stress E u′ (E(x) u′(x) for a variable modulus)."""
        return self.E * self.du

    @cached_property
    def fb(self) -> sp.Expr:
        """Body force f_b = −(E u′)′ (eq. 1, extensions §1): −E u″ for constant E."""
        if self.constant_modulus:
            second = -self.E * sp.diff(self.u, x, 2)
            return sp.expand(second) if self.u.is_polynomial(x) else second
        return -sp.diff(self.flux, x)

    def traction(self, length) -> sp.Expr:
        """g = E(ℓ) u′(ℓ) (eq. 3)."""
        return self.flux.subs(x, sp.Rational(length))

    @property
    def is_polynomial(self) -> bool:
        return self.u.is_polynomial(x)

    def degree(self) -> int | None:
        return sp.degree(self.u, x) if self.is_polynomial else None


@dataclass(frozen=True)
class Load(_Evaluators):
    """A given body force f_b(x) (extensions §2): no solution, u(0) = 0 and, for Dirichlet, u(ℓ) = 0."""

    text: str
    fb: sp.Expr


def _modulus_expr(E) -> sp.Expr:
    if isinstance(E, str):
        return parse_expression(E, "E")
    E = Fraction(E)
    return sp.Rational(E.numerator, E.denominator)


def modulus(text: str, length, argument: str = "E", samples: int = 2048) -> sp.Expr:
    """E(x) parsed safely; InputError unless it is real, positive and finite on the closed [0, ℓ].

    Checked at the ends and at ``samples`` equally spaced interior points in 30-digit mpmath (and,
    later, at every node of a grid: :func:`pdcouple.loads.nodal_modulus`)."""
    import mpmath
    expr = parse_expression(text, argument)
    f = sp.lambdify(x, expr, modules="mpmath")
    L = Fraction(length)
    with mpmath.workdps(30):
        for i in range(samples + 1):
            t = mpmath.mpf(L.numerator) * i / (L.denominator * samples)
            try:
                value = f(t)
                value = mpmath.mpf(value) if isinstance(value, (int, float)) else value
            except (ZeroDivisionError, ValueError, OverflowError, TypeError):
                value = None
            if not (isinstance(value, mpmath.mpf) and mpmath.isfinite(value) and value > 0):
                shown = "undefined" if value is None else mpmath.nstr(value, 6)
                raise InputError(argument, f"E(x) = {text} must be positive and finite on the closed bar "
                                           f"[0, {L}]; at x = {mpmath.nstr(t, 8)} it is {shown}")
    return expr


def manufactured(text: str, E=1, argument: str = "--solution") -> Manufactured:
    """u(x) with its data; ``E`` a positive rational or an expression of x (checked by :func:`modulus`)."""
    return Manufactured(text, parse_expression(text, argument), _modulus_expr(E))


def given_load(text: str, argument: str = "body_force") -> Load:
    return Load(text, parse_expression(text, argument))
