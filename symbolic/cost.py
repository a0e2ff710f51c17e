"""What an expression costs before any expansion: refusing degree and size bombs up front.

``'(((x+1)**64)**64)**64'`` parses instantly (sympy folds the powers into (x+1)**262144) but
expanding, differentiating or root-isolating it never finishes. :func:`measure` reads the parsed
tree once, without expanding, and bounds

* the polynomial degree (powers multiply it, products add it; a function application such as
  sin(x) or a fractional power counts as one new variable, and its argument is bounded too);
* the size of the coefficients once expanded, in digits (a bound on the 1-norm of the
  numerators times the common denominator);
* the node count of the expression and of its first and second derivatives as sympy's product
  and chain rules build them (n factors give about n² terms in the second derivative).

:func:`check_cost` refuses, with an :class:`InputError` that states the bound and the limit, what
would not finish within a few seconds. The limits were measured on this code (sympy 1.14):

* degree 512 for the solve path (f_b, g and exact evaluation of (x+1)^512 take < 1 s; at 1024
  the float evaluators overflow on the expanded coefficients), :data:`MAX_DEGREE`;
* degree 64 for the closed-form modeling error v_max (about 4 s for a dense degree-64 u on the
  slowest path, the closed form in δ or the discrete prediction; 12-24 s at degree 96),
  :data:`MAX_VMAX_DEGREE`;
* 3600 digits per coefficient (the float and mpmath evaluators print coefficients as integer
  literals, which Python refuses beyond 4300 digits; exact root counting of a degree-256
  polynomial with 2200-digit coefficients takes about 1 s), :data:`MAX_COEFFICIENT_DIGITS`;
* 20000 nodes for the derivatives of a non-polynomial u (sympy takes about 0.1 ms per node:
  a product of 20 factors sin(x + k) already gives ~30000 nodes and 1.7 s), :data:`MAX_DERIVATIVE_NODES`.

:func:`rational_function` turns a rational function with rational coefficients into a pair of
``sympy.Poly`` (numerator, denominator) by polynomial arithmetic on the tree (repeated squaring
for powers), much faster than ``together`` + ``Poly`` on nested powers. Main entry point:
:func:`check_cost`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import sympy as sp

from .errors import InputError
from .expressions import x

MAX_DEGREE = 512
MAX_VMAX_DEGREE = 64
MAX_COEFFICIENT_DIGITS = 3600
MAX_DERIVATIVE_NODES = 20000
_LOG2_10 = math.log2(10)


@dataclass(frozen=True)
class Cost:
    """Bounds read off the tree: degree, coefficient digits, nodes of u, u', u''."""

    degree: int
    digits: int
    nodes: tuple[int, int, int]
    polynomial: bool


def _bits(n: int) -> int:
    return abs(int(n)).bit_length()


def _measure(expr: sp.Expr, variable) -> tuple[int, float, tuple[int, int, int], bool]:
    if expr == variable:
        return 1, 0.0, (1, 1, 1), True
    if expr.is_Rational:
        return 0, float(max(_bits(expr.p) + _bits(expr.q) - 2, 0)), (1, 1, 1), True
    if expr.is_Atom or variable not in expr.free_symbols:
        return 0, 0.0, (1, 1, 1), True
    parts = [_measure(a, variable) for a in expr.args]
    polynomial = all(p[3] for p in parts)
    if expr.is_Add:
        nodes = tuple(sum(p[2][k] for p in parts) for k in range(3))
        return max(p[0] for p in parts), sum(p[1] for p in parts) + math.log2(len(parts)), nodes, polynomial
    if expr.is_Mul:
        n, s0 = len(parts), sum(p[2][0] for p in parts)
        s1 = sum(p[2][1] for p in parts)
        nodes = (s0, s1 + (n - 1) * s0,
                 sum(p[2][2] for p in parts) + 2 * (n - 1) * s1 + (n - 1) * (n - 1) * s0)
        return sum(p[0] for p in parts), sum(p[1] for p in parts), nodes, polynomial
    if expr.is_Pow and expr.exp.is_Integer:
        (degree, bits, (s0, s1, s2), polynomial), n = parts[0], abs(int(expr.exp))
        return (n * degree, n * bits, (s0 + 1, s0 + s1 + 3, 2 * s0 + 2 * s1 + s2 + 6),
                polynomial and expr.exp >= 0)
    inner = max(parts, key=lambda p: p[0])
    s0, s1, s2 = (sum(p[2][k] for p in parts) for k in range(3))
    return 1, inner[1], (s0 + 1, 2 * s0 + s1 + 3, 3 * s0 + 2 * s1 + s2 + 6), False


def _largest_inner_degree(expr: sp.Expr, variable) -> int:
    """The largest degree bound of an argument of a function or of a fractional power."""
    best = 0
    for node in sp.preorder_traversal(expr):
        if isinstance(node, sp.Function) or (node.is_Pow and not node.exp.is_Integer):
            for arg in node.args:
                best = max(best, _measure(arg, variable)[0])
    return best


def measure(expr: sp.Expr, variable=x) -> Cost:
    """Degree, coefficient digits and derivative sizes of ``expr``, read off its tree."""
    degree, bits, nodes, polynomial = _measure(sp.sympify(expr), variable)
    degree = max(degree, _largest_inner_degree(expr, variable))
    return Cost(int(degree), int(math.ceil(bits / _LOG2_10)), tuple(int(n) for n in nodes), polynomial)


def short(expr) -> str:
    """The expression as text, cut to 60 characters for error messages."""
    text = sp.sstr(expr)
    return text if len(text) <= 60 else text[:57] + "..."


def check_cost(expr: sp.Expr, argument: str, *, max_degree: int = MAX_DEGREE, derivatives: int = 2,
               name: str = "u", purpose: str = "") -> Cost:
    """Refuse ``expr`` when its degree, coefficients or derivatives are too large to handle quickly.

    ``derivatives`` is the highest derivative the caller forms with sympy (2 for u, whose f_b is
    -E u''); polynomials are differentiated as ``Poly`` and skip that bound. ``purpose`` names
    what the limit is for (e.g. "for the closed-form modeling error v_max"). Returns the
    :class:`Cost`.
    """
    cost = measure(expr)
    where = f" {purpose}" if purpose else ""
    if cost.degree > max_degree:
        raise InputError(argument, f"{name} = {short(expr)} has polynomial degree up to {cost.degree} (powers "
                                   f"multiply degrees; functions such as sin(x) count as one variable), which "
                                   f"exceeds {max_degree}{where}; give an expression of degree at most {max_degree}")
    if cost.digits > MAX_COEFFICIENT_DIGITS:
        raise InputError(argument, f"{name} = {short(expr)} may need coefficients of up to {cost.digits} digits "
                                   f"once expanded, which exceeds {MAX_COEFFICIENT_DIGITS}; use smaller numbers "
                                   "or a lower degree")
    size = cost.nodes[min(max(derivatives, 0), 2)]
    if not cost.polynomial and size > MAX_DERIVATIVE_NODES:
        raise InputError(argument, f"the derivatives of {name} = {short(expr)} up to order {derivatives} would have "
                                   f"about {size} terms, which exceeds {MAX_DERIVATIVE_NODES}; write the expression "
                                   "with fewer factors")
    return cost


def rational_function(expr: sp.Expr, variable=x, rational: bool = True):
    """``(numerator, denominator)`` as ``Poly`` in ``variable``, or None if expr is not a rational function.

    With ``rational`` (the default) the coefficients must be rational numbers (domain QQ);
    otherwise any constants are allowed (sympy picks the domain, e.g. QQ<sqrt(2)> or ZZ[pi]).
    Built by polynomial arithmetic on the tree, without expanding expressions; no cancellation.
    """
    if variable not in expr.free_symbols:
        if rational and not expr.is_Rational:
            return None
        return sp.Poly(expr, variable, domain="QQ" if expr.is_Rational else None), sp.Poly(1, variable, domain="QQ")
    if expr == variable:
        return sp.Poly(variable, variable, domain="QQ"), sp.Poly(1, variable, domain="QQ")
    if expr.is_Add or expr.is_Mul:
        parts = [rational_function(a, variable, rational) for a in expr.args]
        if any(p is None for p in parts):
            return None
        num, den = parts[0]
        for n, d in parts[1:]:
            if expr.is_Add:
                num, den = (num + n, den) if d == den else (num * d + n * den, den * d)
            else:
                num, den = num * n, den * d
        return num, den
    if expr.is_Pow and expr.exp.is_Integer:
        base = rational_function(expr.base, variable, rational)
        if base is None:
            return None
        n = int(expr.exp)
        num, den = base if n >= 0 else base[::-1]
        return num ** abs(n), den ** abs(n)
    return None


def polynomial(expr: sp.Expr, variable=x):
    """``expr`` as a ``Poly`` in ``variable`` (any constant coefficients), or None if it is not a polynomial."""
    pair = rational_function(expr, variable, rational=False)
    if pair is None or not pair[1].is_ground:
        return None
    return pair[0] * (1 / pair[1].LC())
