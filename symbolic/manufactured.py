"""Manufactured solutions: from u(x) derive f_b = -E u'' (eq. 1) and g = E u'(ℓ) (eq. 3) exactly.

The Dirichlet data u(0) and u(ℓ) are taken from u. :class:`Manufactured` hands the numeric layer
plain callables: numpy (float64), mpmath (any precision, irrational constants such as √3 evaluated
at that precision) and exact rational evaluation for rational functions with rational
coefficients (Horner's rule on Fractions). Main entry point: :func:`manufactured`.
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


@dataclass(frozen=True)
class Manufactured:
    text: str
    u: sp.Expr
    E: sp.Rational

    @cached_property
    def du(self) -> sp.Expr:
        return sp.diff(self.u, x)

    @cached_property
    def fb(self) -> sp.Expr:
        """Body force f_b = -E u'' (eq. 1)."""
        return sp.expand(-self.E * sp.diff(self.u, x, 2)) if self.u.is_polynomial(x) else -self.E * sp.diff(self.u, x, 2)

    def traction(self, length) -> sp.Expr:
        """g = E u'(ℓ) (eq. 3)."""
        return self.E * self.du.subs(x, sp.Rational(length))

    @property
    def is_polynomial(self) -> bool:
        return self.u.is_polynomial(x)

    def degree(self) -> int | None:
        return sp.degree(self.u, x) if self.is_polynomial else None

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
            raise InputError(argument, f"exact arithmetic needs a solution whose derivatives are rational functions "
                                       f"with rational coefficients; {self.text!r} is not (use mpmath:50)") from None
        fn, fd = _horner([_fraction(c) for c in pn.all_coeffs()]), _horner([_fraction(c) for c in pd.all_coeffs()])

        def evaluate(t):
            d = fd(Fraction(t))
            if d == 0:
                raise InputError("--solution", f"{self.text!r} is singular at x = {t}")
            return fn(Fraction(t)) / d
        return evaluate

    def value(self, expr: sp.Expr, at) -> sp.Expr:
        return expr.subs(x, sp.Rational(at))


def manufactured(text: str, E=1, argument: str = "--solution") -> Manufactured:
    E = sp.Rational(Fraction(E).numerator, Fraction(E).denominator)
    return Manufactured(text, parse_expression(text, argument), E)
