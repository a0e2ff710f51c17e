"""The one printer: how an exact coefficient is written into generated code.

Each coefficient is written as the shortest float literal that round-trips (Python's ``repr`` of
the nearest double) and, beside it, its exact value as an integer pair that tests read back with
``fractions.Fraction``. Linear forms in the sizes (n1, nd, n2) print as index expressions.
"""
from __future__ import annotations

from fractions import Fraction

import sympy as sp


def exact_pair(value: sp.Rational) -> tuple[int, int]:
    value = sp.Rational(value)
    return int(value.p), int(value.q)


def float_literal(value: sp.Rational) -> str:
    """Shortest round-tripping literal of the double nearest to ``value``."""
    p, q = exact_pair(value)
    return repr(float(Fraction(p, q)))


def linear_code(form: tuple[int, int, int, int]) -> str:
    """(c1, c2, c3, c0) → 'n1 + nd - 3' style code for c1·n1 + c2·nd + c3·n2 + c0."""
    c1, c2, c3, c0 = form
    if c1 == c2 == c3 == 1:
        terms, c0_ = [(1, "n")], c0
    else:
        terms, c0_ = [(c, name) for c, name in zip((c1, c2, c3), ("n1", "nd", "n2")) if c], c0
    out = ""
    for c, name in terms:
        mag = name if abs(c) == 1 else f"{abs(c)} * {name}"
        out += (f" {'-' if c < 0 else '+'} {mag}") if out else (f"-{mag}" if c < 0 else mag)
    if c0_:
        out += (f" {'-' if c0_ < 0 else '+'} {abs(c0_)}") if out else str(c0_)
    return out or "0"
