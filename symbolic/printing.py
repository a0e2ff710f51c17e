"""The one printer: how an exact coefficient is written into generated code.

Each coefficient is written as the shortest float literal that round-trips (Python's ``repr`` of
the nearest double) and, beside it, its exact value as an integer pair that tests read back with
``fractions.Fraction``. Linear forms in the sizes (n1, nd, n2), or the 2P + 1 sizes of P patches, print as
index expressions.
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


def size_args(count: int) -> tuple[str, ...]:
    """Names of the ``count`` = 2P + 1 sizes: (n1, nd, n2) for one patch; for P patches n1, then per
    patch nd1, ng1, nd2, ng2, ..., ndP (ng_i the finite-difference gap between patches i and i + 1),
    then n2."""
    if count == 3:
        return ("n1", "nd", "n2")
    inner = [f"{'nd' if i % 2 == 0 else 'ng'}{i // 2 + 1}" for i in range(count - 2)]
    return ("n1", *inner, "n2")


def linear_code(form: tuple[int, ...]) -> str:
    """(c1, c2, c3, c0) → 'n1 + nd - 3' style code for c1·n1 + c2·nd + c3·n2 + c0 (any number of sizes,
    named by :func:`size_args`)."""
    *coeffs, c0 = form
    if all(c == 1 for c in coeffs):
        terms, c0_ = [(1, "n")], c0
    else:
        terms, c0_ = [(c, name) for c, name in zip(coeffs, size_args(len(coeffs))) if c], c0
    out = ""
    for c, name in terms:
        mag = name if abs(c) == 1 else f"{abs(c)} * {name}"
        out += (f" {'-' if c < 0 else '+'} {mag}") if out else (f"-{mag}" if c < 0 else mag)
    if c0_:
        out += (f" {'-' if c0_ < 0 else '+'} {abs(c0_)}") if out else str(c0_)
    return out or "0"
