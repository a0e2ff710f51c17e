"""Manufactured solutions: from u(x) derive f_b = -E u'' (eq. 1) and g = E u'(ℓ) (eq. 3) exactly.

The Dirichlet data u(0) and u(ℓ) are taken from u. :class:`Manufactured` hands the numeric layer
plain callables: numpy (float64), mpmath (any precision, irrational constants such as √3 evaluated
at that precision) and exact rational evaluation for rational functions with rational
coefficients (Horner's rule on Fractions). Polynomials are differentiated as ``sympy.Poly``.

:func:`manufactured` refuses, before anything is expanded, what cannot be computed: degree and
size bombs (:func:`symbolic.cost.check_cost`) and, given the bar length, data that are not
finite, real and continuous with u' and u'' on the closed bar [0, ℓ], or (float64) whose u,
E u' or f_b exceed 1e300 there (:func:`symbolic.regularity.check_data`). Main entry point:
:func:`manufactured`.
"""
from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from functools import cached_property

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


@dataclass(frozen=True)
class Manufactured:
    text: str
    u: sp.Expr
    E: sp.Rational

    @cached_property
    def _poly(self):
        return polynomial(self.u)

    @cached_property
    def du(self) -> sp.Expr:
        return self._poly.diff(x).as_expr() if self._poly is not None else sp.diff(self.u, x)

    @cached_property
    def fb(self) -> sp.Expr:
        """Body force f_b = -E u'' (eq. 1), expanded for a polynomial u."""
        if self._poly is not None:
            return (-self.E * self._poly.diff((x, 2))).as_expr()
        return -self.E * sp.diff(self.u, x, 2)

    def traction(self, length) -> sp.Expr:
        """g = E u'(ℓ) (eq. 3)."""
        return self.E * self.du.subs(x, sp.Rational(length))

    @property
    def is_polynomial(self) -> bool:
        return self.u.is_polynomial(x)

    def degree(self) -> int | None:
        return self._poly.degree() if self._poly is not None else None

    @property
    def has_modeling_error(self) -> bool:
        """Whether v_max has a closed form (:mod:`symbolic.modeling_error`): a polynomial u with
        rational coefficients of degree at most :data:`symbolic.cost.MAX_VMAX_DEGREE`."""
        p = self._poly
        return p is not None and p.domain in (sp.ZZ, sp.QQ) and p.degree() <= MAX_VMAX_DEGREE

    def numpy(self, expr: sp.Expr):
        """A float64 vectorised callable of x."""
        f = sp.lambdify(x, expr, modules="numpy")
        import numpy as np
        return lambda t: np.broadcast_to(np.asarray(f(t), dtype=float), np.shape(t)).copy()

    def mpmath(self, expr: sp.Expr):
        return sp.lambdify(x, expr, modules="mpmath")

    def exact(self, expr: sp.Expr, argument: str = "--arithmetic"):
        """Exact evaluation at rational points, for rational functions with rational coefficients."""
        pair = rational_function(expr)
        if pair is None:
            raise InputError(argument, f"exact arithmetic needs a solution whose derivatives are rational functions "
                                       f"with rational coefficients; {self.text!r} is not (use mpmath:50)")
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


def manufactured(text: str, E=1, argument: str = "--solution", length=None, arithmetic: str | None = None) -> Manufactured:
    """Parse u, refuse degree/size bombs and, with ``length``, data that are not regular on [0, ℓ].

    ``arithmetic`` ('float64', 'exact', 'mpmath') adds the float64 magnitude bound when it is
    'float64'. Without ``length`` only the cost is checked (the bar is not known yet).
    """
    E = sp.Rational(Fraction(E).numerator, Fraction(E).denominator)
    man = Manufactured(text, parse_expression(text, argument), E)
    cost = check_cost(man.u, argument)
    if length is not None:
        check_data(man.u, length, argument=argument, derivatives=2)
        if arithmetic == "float64":
            # The unexpanded derivatives give tighter interval bounds than the expanded f_b.
            small = man.is_polynomial and cost.nodes[2] <= MAX_DERIVATIVE_NODES
            du, fb = (sp.diff(man.u, x), -E * sp.diff(man.u, x, 2)) if small else (man.du, man.fb)
            check_magnitude({"u": man.u, "E u'": E * du, "f_b": fb}, length, argument)
    return man
