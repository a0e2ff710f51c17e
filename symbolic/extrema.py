"""Exact extrema of a piecewise polynomial v(x): the v_max, v_min and their abscissae of section 3.2.

The pieces of v are polynomials with rational (or δ-dependent) coefficients on intervals; the
candidates are the interval ends and the real roots of v' inside each piece, compared exactly
(rationals, algebraic numbers by their minimal polynomials, or closed forms in the symbol δ
decided at a probe value). Main entry points: :class:`Extremum` and the helpers used by
:mod:`symbolic.modeling_error`.
"""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from .errors import InputError
from .expressions import delta, x

_t = sp.Symbol("t", real=True)


@dataclass(frozen=True)
class Extremum:
    """An extreme value, its leftmost location ``x`` and the set where it is attained."""

    value: sp.Expr
    x: sp.Expr
    where: sp.Set


def sign_of(d: sp.Expr) -> int:
    if d.is_Rational:
        return int(sp.sign(d))
    approx = sp.N(d, 60)
    if abs(approx) > sp.Float("1e-45", 60):
        return 1 if approx > 0 else -1
    if sp.minimal_polynomial(d, _t) == _t:
        return 0
    raise ArithmeticError(f"cannot decide the sign of {d}")


def value_at(poly: sp.Poly, r: sp.Expr) -> sp.Expr:
    if r.is_Rational:
        return poly.eval(r)
    mp = sp.minimal_polynomial(r, x, polys=True)
    return sp.expand(poly.rem(mp).as_expr().subs(x, r))


def candidates(pieces):
    """(value, set, kind) for every piece end, interior critical point and plateau."""
    out = []
    for i, (lo, hi, v) in enumerate(pieces):
        poly = sp.Poly(v, x)
        dpoly = poly.diff(x)
        if dpoly.is_zero:
            out.append((poly.eval(lo), sp.Interval(lo, hi), ("plateau", i, None)))
            continue
        out.append((poly.eval(lo), sp.FiniteSet(lo), ("end", i, "lo")))
        out.append((poly.eval(hi), sp.FiniteSet(hi), ("end", i, "hi")))
        for r in dict.fromkeys(dpoly.real_roots()):
            if lo < r < hi:
                out.append((value_at(poly, r), sp.FiniteSet(r), ("root", i, r)))
    return out


def best(pieces, sense: int):
    """Exact extremum (sense = 1: max, -1: min) of numeric pieces, with the kinds attaining it."""
    best, ties = None, []
    for value, where, kind in candidates(pieces):
        c = 1 if best is None else sense * sign_of(value - best)
        if c > 0:
            best, ties = value, [(where, kind)]
        elif c == 0:
            ties.append((where, kind))
    where = sp.Union(*[w for w, _ in ties])
    leftmost = min((w.start if isinstance(w, sp.Interval) else min(w, key=lambda r: sp.N(r, 30))
                    for w, _ in ties), key=lambda r: sp.N(r, 30))
    return Extremum(best, leftmost, where), [k for _, k in ties]


def at_delta(pieces, value):
    return [(lo.subs(delta, value), hi.subs(delta, value), v.subs(delta, value)) for lo, hi, v in pieces]


def symbolic_best(pieces, sense: int, probe):
    """Closed form in δ: the extremum's kind is found at a small exact δ (δ → 0+) and carried over."""
    kinds = best(at_delta(pieces, probe), sense)[1]
    sets, found = [], []
    for kind, i, extra in kinds:
        lo, hi, v = pieces[i]
        if kind == "plateau":
            found.append((sp.expand(v.subs(x, lo)), lo))
            sets.append(sp.Interval(lo, hi))
            continue
        if kind == "end":
            at = lo if extra == "lo" else hi
        else:
            at = root_branch(sp.diff(v, x), extra, probe)
        found.append((sp.expand(v.subs(x, at)), at))
        sets.append(sp.FiniteSet(at))
    value, at = min(found, key=lambda f: sp.N(f[1].subs(delta, probe), 30))
    return Extremum(value, at, union(sets))


def union(sets) -> sp.Set:
    """Union that also joins intervals with symbolic endpoints meeting at a point (b - δ/2 .. b .. ℓ)."""
    spans = [(s.start, s.end) for s in sets if isinstance(s, sp.Interval)]
    changed = True
    while changed:
        changed = False
        for i, j in ((i, j) for i in range(len(spans)) for j in range(len(spans)) if i != j):
            if sp.expand(spans[i][1] - spans[j][0]) == 0:
                spans[i] = (spans[i][0], spans[j][1])
                del spans[j]
                changed = True
                break
    points = [p for s in sets if isinstance(s, sp.FiniteSet) for p in s
              if not any(sp.expand(p - lo) == 0 or sp.expand(p - hi) == 0 for lo, hi in spans)]
    return sp.Union(*[sp.Interval(lo, hi) for lo, hi in spans], sp.FiniteSet(*points))


def root_branch(dv: sp.Expr, numeric_root, probe) -> sp.Expr:
    poly = sp.Poly(dv, x)
    if poly.degree() > 2:
        raise InputError("--delta", f"no closed form in delta offered: v' = 0 has degree {poly.degree()} on "
                         "the piece holding the extremum (radicals only up to degree 2); give delta as a number")
    target = complex(sp.N(numeric_root, 30))
    root = min(sp.roots(poly, multiple=True),
               key=lambda r: abs(complex(sp.N(r.subs(delta, probe), 30)) - target))
    return sp.expand(root) if root.is_polynomial(delta) else root
