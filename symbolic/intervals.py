"""Verified interval enclosures of expressions in x, for the regularity checks of the data.

:func:`enclosure` compiles a sympy expression once into a function of an mpmath interval
(``mpmath.iv``) that returns an interval containing every value of the expression on it, or
raises :class:`Undecided` where it cannot (a logarithm or a root of an interval reaching below 0,
an unsupported head). Outward rounding makes the enclosure rigorous, so "0 is not in the
enclosure" proves "no zero on this piece". Growth is guarded so that no evaluation runs long:
``exp`` of an argument above :data:`HUGE` is enclosed by [exp(lower), +inf] and a sine of an
argument beyond it by [-1, 1], instead of computing numbers with billions of digits.
:func:`point` and :func:`piece` build the intervals for an exact rational point and for a piece
[p, q] of the bar. This module imports sympy only for the node types it compiles.
"""
from __future__ import annotations

from fractions import Fraction

import sympy as sp
from mpmath import iv, mp

HUGE = 2 ** 30


class Undecided(Exception):
    """No enclosure on this interval (outside a function's domain, or an unsupported head)."""


def _const(value: sp.Rational):
    return iv.mpf(int(value.p)) / iv.mpf(int(value.q))


def point(t: Fraction):
    return iv.mpf(t.numerator) / iv.mpf(t.denominator)


def piece(p: Fraction, q: Fraction):
    lo, hi = point(p), point(q)
    return iv.mpf([lo.a, hi.b])


def _monotone(fn, increasing=True, lower=None, upper=None):
    """An enclosure of a monotone function from its end values, widened by a few ulps."""
    def evaluate(v):
        if (lower is not None and v.a < lower) or (upper is not None and v.b > upper):
            raise Undecided
        a, b = (fn(v.a), fn(v.b)) if increasing else (fn(v.b), fn(v.a))
        return iv.mpf([a - abs(a) * mp.mpf(2) ** -45, b + abs(b) * mp.mpf(2) ** -45])
    return evaluate


def _exp(v):
    if v.b > HUGE:
        return iv.mpf([iv.exp(iv.mpf(min(v.a, HUGE))).a, "inf"])
    return iv.exp(v)


def _periodic(fn):
    def evaluate(v):
        if v.b - v.a >= 7 or abs(v.a) > HUGE or abs(v.b) > HUGE:
            return iv.mpf([-1, 1])
        return fn(v)
    return evaluate


def _tan(v):
    if v.b - v.a >= 4 or abs(v.a) > HUGE or abs(v.b) > HUGE:
        raise Undecided
    return iv.tan(v)


def _log(v):
    if v.a < 0:
        raise Undecided
    return iv.log(v)


def _sqrt(v):
    if v.a < 0:
        raise Undecided
    return iv.sqrt(v)


def _cosh(v):
    if v.a >= 0:
        return (_exp(v) + _exp(-v)) / 2
    if v.b <= 0:
        return _cosh(-v)
    return iv.mpf([1, ((_exp(iv.mpf([0, max(-v.a, v.b)])) + 1) / 2).b]) if max(-v.a, v.b) <= HUGE else iv.mpf([1, "inf"])


def _sinh(v):
    return iv.mpf([((_exp(iv.mpf(v.a)) - _exp(iv.mpf(-v.a))) / 2).a, ((_exp(iv.mpf(v.b)) - _exp(iv.mpf(-v.b))) / 2).b])


def _abs(v):
    if v.a >= 0:
        return v
    if v.b <= 0:
        return -v
    return iv.mpf([0, max(-v.a, v.b)])


def _sign(v):
    if v.a > 0:
        return iv.mpf(1)
    if v.b < 0:
        return iv.mpf(-1)
    return iv.mpf([-1, 1])


FUNCTIONS = {
    sp.sin: _periodic(iv.sin), sp.cos: _periodic(iv.cos), sp.tan: _tan, sp.exp: _exp, sp.log: _log,
    sp.sinh: _sinh, sp.cosh: _cosh, sp.tanh: _monotone(mp.tanh),
    sp.asin: _monotone(mp.asin, lower=-1, upper=1), sp.acos: _monotone(mp.acos, False, lower=-1, upper=1),
    sp.atan: _monotone(mp.atan), sp.Abs: _abs, sp.sign: _sign,
}


def _power(base, exponent: sp.Expr, table: dict):
    if exponent.is_Integer:
        n = int(exponent)
        if n < 0:
            def evaluate(v, memo):
                b = base(v, memo)
                if b.a <= 0 <= b.b:
                    raise Undecided
                return b ** n
            return evaluate
        return lambda v, memo: base(v, memo) ** n
    if exponent == sp.Rational(1, 2):
        return lambda v, memo: _sqrt(base(v, memo))
    e = _const(exponent) if exponent.is_Rational else _compile(exponent, None, {})(None, {})

    def evaluate(v, memo):
        b = base(v, memo)
        if b.a < 0 or (b.a == 0 and e.a < 0):
            raise Undecided
        if b.b == 0:
            return iv.mpf(0)
        return _exp(e * _log(b))
    return evaluate


def _shared(fn):
    """Evaluate a compiled node once per call (derivative trees repeat subexpressions many times)."""
    def evaluate(v, memo):
        key = id(evaluate)
        if key not in memo:
            memo[key] = fn(v, memo)
        return memo[key]
    return evaluate


def _compile(expr: sp.Expr, variable, table: dict):
    if expr in table:
        return table[expr]
    if expr == variable:
        compiled = lambda v, memo: v
    elif expr.is_Rational:
        c = _const(expr)
        compiled = lambda v, memo: c
    elif expr is sp.pi:
        compiled = lambda v, memo: iv.pi
    elif expr is sp.E:
        compiled = lambda v, memo: iv.e
    elif expr.is_Add or expr.is_Mul:
        parts = [_compile(a, variable, table) for a in expr.args]
        add = expr.is_Add

        def compiled(v, memo):
            total = parts[0](v, memo)
            for f in parts[1:]:
                total = total + f(v, memo) if add else total * f(v, memo)
            return total
    elif expr.is_Pow:
        compiled = _power(_compile(expr.base, variable, table), expr.exp, table)
    elif isinstance(expr, sp.Function) and expr.func in FUNCTIONS and len(expr.args) == 1:
        inner, fn = _compile(expr.args[0], variable, table), FUNCTIONS[expr.func]
        compiled = lambda v, memo: fn(inner(v, memo))
    else:
        raise Undecided(f"no interval enclosure for {type(expr).__name__}")
    table[expr] = compiled = _shared(compiled) if expr.args else compiled
    return compiled


def enclosure(expr: sp.Expr, variable: sp.Symbol):
    """A function v ↦ interval containing expr(t) for every t in the mpmath interval v.

    Raises :class:`Undecided` at compile time for heads it does not know and at evaluation time
    where the enclosure would leave a function's real domain.
    """
    compiled = _compile(expr, variable, {})

    def evaluate(v):
        try:
            value = compiled(v, {})
        except (ZeroDivisionError, ValueError, OverflowError):
            raise Undecided from None
        if value.a != value.a or value.b != value.b:
            raise Undecided
        return value
    return evaluate
