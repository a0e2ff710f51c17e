"""Data the method can compute with: finite, real and continuous on the closed bar [0, ℓ].

The rule (for the manufactured solution u, a stiffness E(x) and a body force f_b):

    the expression and every derivative the method uses are finite, real-valued and continuous
    at every point of the CLOSED bar [0, ℓ] (nodes or not): for u that is u, u' and u''
    (f_b = -(E u')', eq. 1, and g = E u'(ℓ), eq. 3); for E(x), E and E' (and E > 0 on [0, ℓ]
    with ``positive=True``); for a given load f_b, f_b itself. A singularity outside [0, ℓ] is
    allowed (tan(x/2) on ℓ = 3), u = 0 is valid. In float64 arithmetic |u|, |u'|, |u''| (and
    |f_b|, |E u'|) must also stay below 1e300 on [0, ℓ] (:data:`FLOAT64_BOUND`, eight decades
    under the float64 overflow for the solver's h^-2 scaling and sums).

How it is decided (:func:`check_data`), without solving anything symbolically that might hang:

1. The cost of the expression is bounded first (:func:`symbolic.cost.check_cost`).
2. Every place where an allowed expression can stop being finite, real or continuous is a
   node of its tree, and the chain rule says which derivatives inherit it. Each gives a
   condition on its argument b over [0, ℓ]: a negative integer power or tan needs b ≠ 0
   (resp. cos b ≠ 0: a pole); log needs b > 0; a fractional power b^c needs b ≥ 0 (real),
   and b > 0 once a used derivative has exponent c - k < 0 (sqrt(x) is fine for u, not for
   u'); asin/acos need |b| ≤ 1 (and < 1 for derivatives); |b| needs b ≠ 0 in derivatives.
   Conditions are collected from the tree of u itself, so the (large) derivatives are not
   built for this check.
3. Each condition is decided on [0, ℓ] by verified interval arithmetic
   (:mod:`symbolic.intervals`) on a partition refined where undecided, with a fixed budget:
   an enclosure that excludes 0 proves the condition on a piece; two points of proven
   opposite sign prove a zero (the pole or the bad point is then located by bisection and
   named exactly when it is a small rational or rational multiple of π); an exact zero at a
   partition point is found by substitution. What intervals leave undecided (tangential zeros
   such as 1/(x - 1)²) is decided exactly by Sturm root counting when b is a rational function
   with rational coefficients, and refused as unverifiable otherwise.

``sympy.calculus.util.continuous_domain`` and ``singularities`` were not used because they
have no time bound and give up (or return conditions) on compositions such as tan(exp(x)).
Main entry point: :func:`check_data`; :func:`check_magnitude` is the float64 bound alone.
"""
from __future__ import annotations

import math
from fractions import Fraction

import mpmath
import sympy as sp

from . import intervals
from .cost import MAX_DERIVATIVE_NODES, check_cost, polynomial, rational_function, short
from .errors import InputError
from .expressions import x

__all__ = ["FLOAT64_BOUND", "check_cost", "check_data", "check_magnitude"]

FLOAT64_BOUND = 1e300
_PIECES, _DEPTH, _BUDGET = 32, 48, 800
_RELATION = {"nonzero": "≠ 0", "positive": "> 0", "nonneg": "≥ 0"}
_ENTIRE = (sp.sin, sp.cos, sp.exp, sp.sinh, sp.cosh, sp.tanh, sp.atan)


def _label(name: str, order: int) -> str:
    return name + "'" * order


def _conditions(expr: sp.Expr, derivatives: int) -> list[tuple[int, str, sp.Expr, str, str]]:
    """(order, kind, b, verb, reason): the first derivative order needing ``b`` checked, post-order."""
    out: list = []

    def walk(node):
        for arg in node.args:
            walk(arg)
        if node.is_Atom or node.is_Add or node.is_Mul:
            return
        if node.is_Pow:
            b, c = node.base, node.exp
            if c.is_Integer:
                if c < 0:
                    out.append((0, "nonzero", b, "has a pole", f"{sp.sstr(b)} = 0"))
                return
            if c > 0:
                out.append((0, "nonneg", b, "is not real", f"{sp.sstr(node)} needs {sp.sstr(b)} ≥ 0"))
            first = 0 if c < 0 else int(math.ceil(float(c)))
            if first == 0:
                out.append((0, "positive", b, "has a pole", f"{sp.sstr(node)} needs {sp.sstr(b)} > 0"))
            elif first <= derivatives:
                out.append((first, "positive", b, "is unbounded",
                            f"it contains {sp.sstr(b ** sp.UnevaluatedExpr(c - first))}, which needs {sp.sstr(b)} > 0"))
            return
        if isinstance(node, sp.Function) and len(node.args) == 1:
            b, name = node.args[0], node.func.__name__
            if node.func in _ENTIRE:
                return
            if node.func == sp.tan:
                out.append((0, "nonzero", sp.cos(b), "has a pole", f"cos({sp.sstr(b)}) = 0"))
                return
            if node.func == sp.log:
                out.append((0, "positive", b, "is not finite and real", f"log needs {sp.sstr(b)} > 0"))
                return
            if node.func in (sp.asin, sp.acos):
                out.append((0, "nonneg", 1 - b ** 2, "is not real", f"{name} needs -1 ≤ {sp.sstr(b)} ≤ 1"))
                if derivatives >= 1:
                    out.append((1, "positive", 1 - b ** 2, "is unbounded", f"{name}' needs -1 < {sp.sstr(b)} < 1"))
                return
            if node.func == sp.Abs:
                if derivatives >= 1:
                    out.append((1, "nonzero", b, "is discontinuous", f"|{sp.sstr(b)}| has a kink where it is 0"))
                return
            if node.func in (sp.sign, sp.Heaviside):
                out.append((0, "nonzero", b, "is discontinuous", f"{name}({sp.sstr(b)}) jumps where it is 0"))
                return
        raise _Unsupported(node)

    walk(expr)
    return list(dict.fromkeys(out))


class _Unsupported(Exception):
    pass


def _exact_zero(b: sp.Expr, t: sp.Expr) -> bool:
    value = b.subs(x, t)
    return value.is_zero is True


def _identify(b: sp.Expr, r: Fraction, lo: Fraction, hi: Fraction):
    """An exact zero of b near r in [lo, hi] (small rational, rational multiple of π, root of a
    quadratic), else None."""
    pair = rational_function(b) if b.is_polynomial(x) or b.is_rational_function(x) else None
    if pair is not None and pair[0].degree() <= 2:
        for root in sp.real_roots(pair[0]):
            if lo <= root <= hi:
                return root
    for cap in (10, 1000, 10 ** 6):
        c = r.limit_denominator(cap)
        if lo <= c <= hi and _exact_zero(b, sp.Rational(c.numerator, c.denominator)):
            return sp.Rational(c.numerator, c.denominator)
    c = Fraction(float(r) / math.pi).limit_denominator(1000)
    near = abs(float(c) * math.pi - float(r)) <= max(float(hi - lo), 1e-12 * abs(float(r)))
    if c and near and _exact_zero(b, sp.Rational(c.numerator, c.denominator) * sp.pi):
        return sp.Rational(c.numerator, c.denominator) * sp.pi
    return None


def _sign(f, t: Fraction):
    """+1 / -1 if proven at the point t, 0 if the enclosure holds 0, None if undecided."""
    try:
        v = f(intervals.point(t))
    except intervals.Undecided:
        return None
    return 1 if v.a > 0 else -1 if v.b < 0 else 0


def _root(f, b, lo: Fraction, hi: Fraction, s_lo: int):
    """Bisect a proven sign change of b on [lo, hi]; an exact location when one is found."""
    for _ in range(60):
        mid = (lo + hi) / 2
        s = _sign(f, mid)
        if s in (0, None):
            break
        lo, hi = (mid, hi) if s == s_lo else (lo, mid)
    mid = (lo + hi) / 2
    return _identify(b, mid, lo, hi) or float(mid)


class _Violation(Exception):
    def __init__(self, at, detail: str = ""):
        super().__init__(detail)
        self.at, self.detail = at, detail


def _point_check(kind, f, b, t: Fraction, signs: dict):
    s = _sign(f, t)
    if s == 0 and _exact_zero(b, sp.Rational(t.numerator, t.denominator)):
        if kind != "nonneg":
            raise _Violation(t, "")
        return
    if s is not None and s < 0 and kind != "nonzero":
        raise _Violation(t, _value_text(b, t))
    if s:
        signs[t] = s


def _value_text(b: sp.Expr, t: Fraction) -> str:
    value = b.subs(x, sp.Rational(t.numerator, t.denominator))
    return f"it is {sp.sstr(value)} there" if value.is_Rational else f"it is {float(value):.6g} there"


def _proven(kind, value) -> bool:
    return value.a > 0 or value.b < 0 if kind == "nonzero" else value.a > 0 if kind == "positive" else value.a >= 0


def _decide(kind: str, b: sp.Expr, length: Fraction) -> None:
    """Return if b (kind) holds on [0, ℓ]; raise _Violation (location, detail) otherwise."""
    f = intervals.enclosure(b, x)
    count = _PIECES if x in b.free_symbols else 1
    points = [length * Fraction(i, count) for i in range(count + 1)]
    signs: dict = {}
    for t in points:
        try:
            _point_check(kind, f, b, t, signs)
        except _Violation as v:
            before = [s for s in points if s < t and signs.get(s) == 1]
            if not before or v.at != t or kind == "nonzero":
                raise
            raise _Violation(_root(f, b, before[-1], t, 1), f"{sp.sstr(b)} < 0 beyond") from None
    _sign_change(kind, f, b, points, signs)
    stack, leaves, budget = [(p, q, 0) for p, q in zip(points, points[1:])], [], _BUDGET
    while stack:
        p, q, depth = stack.pop()
        try:
            if _proven(kind, f(intervals.piece(p, q))):
                continue
        except intervals.Undecided:
            pass
        budget -= 1
        if depth >= _DEPTH or budget <= 0:
            leaves.append((p, q))
            continue
        m = (p + q) / 2
        _point_check(kind, f, b, m, signs)
        _sign_change(kind, f, b, [p, m, q], signs)
        stack += [(p, m, depth + 1), (m, q, depth + 1)]
    for p, q in _runs(leaves):
        _exact(kind, b, p, q)


def _runs(leaves, most: int = 8):
    """Merge adjacent undecided pieces; beyond ``most`` runs, their hull (one exact count)."""
    runs: list = []
    for p, q in sorted(leaves):
        if runs and runs[-1][1] == p:
            runs[-1] = (runs[-1][0], q)
        else:
            runs.append((p, q))
    return runs if len(runs) <= most else [(runs[0][0], runs[-1][1])]


def _sign_change(kind, f, b, points, signs):
    if kind == "positive":
        return
    known = [(t, signs[t]) for t in points if t in signs]
    for (t0, s0), (t1, s1) in zip(known, known[1:]):
        if s0 != s1:
            at = _root(f, b, t0, t1, s0)
            raise _Violation(at, "" if kind == "nonzero" else f"{sp.sstr(b)} < 0 on one side")


def _exact(kind: str, b: sp.Expr, p: Fraction, q: Fraction) -> None:
    """Decide an interval-undecided piece exactly (Sturm counts) for a rational function b."""
    pair = rational_function(b)
    mid = (p + q) / 2
    if pair is None:
        raise _Violation(float(mid), f"cannot verify {sp.sstr(b)} {_RELATION[kind]} near there")
    num, den = pair
    P, Q, M = (sp.Rational(t.numerator, t.denominator) for t in (p, q, mid))
    if kind in ("nonzero", "positive") and num.count_roots(P, Q) > 0:
        raise _Violation(_identify(b, mid, p, q) or float(mid), f"{sp.sstr(b)} = 0 there")
    if kind == "nonzero":
        return
    odd = sp.Poly(1, x, domain="QQ")
    for factor, multiplicity in num.sqf_list()[1]:
        if multiplicity % 2:
            odd = odd * factor
    inside = odd.count_roots(P, Q) - (odd.eval(P) == 0) - (odd.eval(Q) == 0)
    t = M
    while odd.eval(t) == 0 or num.eval(t) == 0:
        t = (t + Q) / 2
    if inside > 0 or num.eval(t) * den.eval(t) < 0:
        raise _Violation(float(mid), f"{sp.sstr(b)} < 0 near there")


def _where(at) -> str:
    if isinstance(at, Fraction):
        return f"x = {at.numerator}/{at.denominator}" if at.denominator != 1 else f"x = {at.numerator}"
    if isinstance(at, sp.Expr):
        return f"x = {sp.sstr(at)}"
    return f"x ≈ {float(at):.10g}"


def _fraction(length) -> Fraction:
    if isinstance(length, Fraction):
        return length
    value = sp.Rational(str(length)) if isinstance(length, str) else sp.sympify(length)
    if not value.is_Rational or value <= 0:
        raise ValueError(f"the bar length must be a positive rational number, got {length!r}")
    return Fraction(int(value.p), int(value.q))


def _needs(name: str, derivatives: int) -> str:
    labels = [_label(name, k) for k in range(derivatives + 1)]
    return (labels[0] if len(labels) == 1 else ", ".join(labels[:-1]) + " and " + labels[-1])


def check_data(expr, length, *, argument: str, derivatives: int, positive: bool = False,
               float64: bool = False, name: str = "u") -> None:
    """Raise ``InputError(argument, rule)`` unless expr and its first ``derivatives`` derivatives
    are finite, real and continuous on [0, length] (and expr > 0 with ``positive``; |·| ≤ 1e300
    with ``float64``). See the module docstring for the rule and how it is decided."""
    expr, L = sp.sympify(expr), _fraction(length)
    bar = f"the bar [0, {L}]"
    rule = f"{_needs(name, derivatives)} must be finite, real and continuous on the closed bar [0, {L}]"
    if not expr.free_symbols <= {x}:
        raise InputError(argument, f"{name} = {short(expr)} may depend on x only")
    if expr.has(sp.I, sp.zoo, sp.oo, -sp.oo, sp.nan) or any(a.is_real is False for a in expr.atoms(sp.Number)):
        raise InputError(argument, f"{name} = {short(expr)} is not real and finite ({rule})")
    cost = check_cost(expr, argument, derivatives=derivatives, name=name)
    try:
        conditions = _conditions(expr, derivatives)
    except _Unsupported as exc:
        raise InputError(argument, f"cannot verify that {name} = {short(expr)} is regular: "
                                   f"{type(exc.args[0]).__name__} is not supported ({rule})") from None
    if positive:
        conditions.append((0, "positive", expr, "is not positive", f"{name} must be > 0"))
    for order, kind, b, verb, reason in conditions:
        try:
            _decide(kind, b, L)
        except _Violation as v:
            raise InputError(argument, _message(name, expr, order, b, verb, reason, v, L, rule)) from None
        except intervals.Undecided:
            raise InputError(argument, f"cannot verify that {sp.sstr(b)} {_RELATION[kind]} on {bar} "
                                       f"({rule})") from None
    if float64:
        check_magnitude({_label(name, k): _derivative(expr, k, cost) for k in range(derivatives + 1)}, L, argument)


def _derivative(expr: sp.Expr, k: int, cost) -> sp.Expr:
    """The k-th derivative, unexpanded (tighter enclosures) unless sympy would build a large tree."""
    if k == 0:
        return expr
    if cost.polynomial and cost.nodes[min(k, 2)] > MAX_DERIVATIVE_NODES:
        return polynomial(expr).diff((x, k)).as_expr()
    return sp.diff(expr, x, k)


def _message(name, expr, order, b, verb, reason, v: _Violation, L: Fraction, rule: str) -> str:
    subject = f"{name} = {short(expr)}" if order == 0 else f"{_label(name, order)} (of {name} = {short(expr)})"
    shown = v.detail and not v.detail.endswith("= 0 there") and (not v.detail.startswith("it is") or
                                                                 sp.sstr(b) in reason)
    detail = f"; {v.detail}" if shown else ""
    return f"{subject} {verb} at {_where(v.at)} in the closed bar [0, {L}] ({reason}{detail}); {rule}"


def check_magnitude(exprs: dict, length, argument: str, bound: float = FLOAT64_BOUND) -> None:
    """Refuse when some |expr| exceeds ``bound`` on [0, length] (float64 data); exprs: {label: expr}."""
    L = _fraction(length)
    for label, expr in exprs.items():
        at = _exceeds(sp.sympify(expr), L, bound)
        if at is not None:
            point, size = at
            if size is None:
                raise InputError(argument, f"{label} = {short(expr)} cannot be bounded by {bound:g} near {_where(point)} "
                                           "by interval arithmetic, as float64 arithmetic needs; use mpmath arithmetic "
                                           "or write the expression in factored form")
            raise InputError(argument, f"{label} = {short(expr)} reaches at least {size} at {_where(point)}, beyond "
                                       f"|·| ≤ {bound:g} for float64 arithmetic on the bar; use mpmath arithmetic or "
                                       "rescale the data")


def _exceeds(expr: sp.Expr, L: Fraction, bound: float):
    """(x, |value|) where |expr| provably exceeds bound, (x, None) if it cannot be bounded, else None."""
    try:
        f = intervals.enclosure(expr, x)
    except intervals.Undecided:
        return 0.0, None
    count = 8 if x in expr.free_symbols else 1
    stack = [(L * Fraction(i, count), L * Fraction(i + 1, count), 0) for i in range(count)]
    budget = _BUDGET
    while stack:
        p, q, depth = stack.pop()
        try:
            v = f(intervals.piece(p, q))
            if max(abs(v.a), abs(v.b)) <= bound:
                continue
        except intervals.Undecided:
            pass
        for t in (q, p, (p + q) / 2):
            try:
                w = f(intervals.point(t))
            except intervals.Undecided:
                continue
            if min(abs(w.a), abs(w.b)) > bound and (w.a > 0 or w.b < 0):
                return t, mpmath.nstr(min(abs(mpmath.mpf(w.a.a)), abs(mpmath.mpf(w.b.b))), 3)
        budget -= 1
        if depth >= _DEPTH or budget <= 0:
            return float((p + q) / 2), None
        m = (p + q) / 2
        stack += [(p, m, depth + 1), (m, q, depth + 1)]
    return None

