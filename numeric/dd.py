"""Double-double arithmetic by error-free transformations (Dekker 1971, Knuth TAOCP 4.2.2).

A double-double is an unevaluated sum hi + lo of two float64 numbers, |lo| ≤ eps·|hi| when
normalised: about 106 bits of significand. The cancellation-safe Δ (``numeric.delta``) needs it
for the residuals ``b − A x`` of iterative refinement (``numeric.residual``) and for the iterate
itself (``numeric.refine``); nothing here knows about matrices.

* :func:`two_sum`, :func:`quick_two_sum`, :func:`split`: the error-free transformations, for
  floats and numpy arrays alike; :func:`two_sum_arrays` is TwoSum with fewer temporaries.
* :func:`product_error` and :func:`dot2_subtract`: the two steps of Ogita, Rump and Oishi's Dot2
  accumulation (Dekker's TwoProduct error, TwoSum into a second accumulator).
* :func:`accumulate`: x += d in double-double, in place, by row blocks.
* :func:`dd_from_fraction`, :func:`dd_from_values`: the double-double nearest to exact rationals.
* :class:`DDArray`, :class:`DDBand`: arrays of double-doubles with +, −, * and indexing, so that a
  generated kernel's ``banded`` fills a double-double band from nodal moduli E_k that vary
  (docs/discretization.md) exactly as it fills a float one.

Main entry points: :func:`two_sum`, :func:`accumulate`, :func:`dd_from_values`, :class:`DDArray`.
"""
from __future__ import annotations

from fractions import Fraction

import numpy as np

SPLITTER = 134217729.0  # 2**27 + 1
EPS = 2.0 ** -53
# Rows per block of the vectorised double-double loops (accumulate, DDBanded.residual): the
# temporaries of one block stay in the CPU cache.
BLOCK_ROWS = 16384


def two_sum(a, b):
    """s + e == a + b exactly, s = fl(a + b)."""
    s = a + b
    bb = s - a
    return s, (a - (s - bb)) + (b - bb)


def two_sum_arrays(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`two_sum` of two arrays, the same operations on three temporaries instead of five."""
    s = a + b
    bb = s - a
    e = s - bb
    np.subtract(a, e, out=e)
    np.subtract(b, bb, out=bb)
    e += bb
    return s, e


def quick_two_sum(a, b):
    """s + e == a + b exactly, s = fl(a + b), provided |a| ≥ |b| (or a = 0)."""
    s = a + b
    return s, b - (s - a)


def split(a):
    """hi + lo == a with hi holding the upper 26 bits of the significand (Dekker's split)."""
    t = SPLITTER * a
    hi = t - (t - a)
    return hi, a - hi


def dd_from_fraction(value) -> tuple[float, float]:
    """The double-double nearest to an exact rational (error ≤ 2**-106 relative)."""
    value = Fraction(value)
    hi = float(value)
    return hi, float(value - Fraction(hi))


def dd_from_values(values) -> tuple[np.ndarray, np.ndarray]:
    """Arrays (hi, lo) from a sequence of Fractions (or ints / floats)."""
    pairs = [dd_from_fraction(v) for v in values]
    return np.array([p[0] for p in pairs], dtype=float), np.array([p[1] for p in pairs], dtype=float)


def product_error(b: np.ndarray, a: float, parts: tuple, bh: np.ndarray, bl: np.ndarray) -> np.ndarray:
    """a·b − fl(a·b), exactly (Dekker's TwoProduct), from the splits ``parts`` of a and of b = bh + bl."""
    ah, al = parts
    t = bh * ah
    t -= b * a
    t += bl * ah
    t += bh * al
    t += bl * al
    return t


def dot2_subtract(s0: np.ndarray, c0: np.ndarray, p: np.ndarray, e) -> None:
    """s0 + c0 −= p + e in place: TwoSum of s0 − p into s0, its error minus e added to c0."""
    t = s0 - p
    bb = t - s0
    q = t - bb
    np.subtract(s0, q, out=q)
    bb += p
    q -= bb
    if e is not None:
        q -= e
    s0[...] = t
    c0 += q


def accumulate(xh: np.ndarray, xl: np.ndarray, d: np.ndarray) -> tuple[float, float]:
    """x += d in double-double, in place (TwoSum of the high parts, the error and x's low part
    renormalised by QuickTwoSum), by row blocks that stay in the CPU cache; returns
    (max |d|, max |x_hi|) from the same pass. ``d`` is used as scratch."""
    size = scale = 0.0
    for c0 in range(0, xh.size, BLOCK_ROWS):
        c1 = min(xh.size, c0 + BLOCK_ROWS)
        a, b, lo = xh[c0:c1], d[c0:c1], xl[c0:c1]
        if b.size:
            size = max(size, float(b.max()), -float(b.min()))
        s, e = two_sum_arrays(a, b)
        e += lo
        np.add(s, e, out=a)
        np.subtract(a, s, out=b)
        np.subtract(e, b, out=lo)
        if a.size:
            scale = max(scale, float(a.max()), -float(a.min()))
    return size, scale


def two_prod(a, b):
    """p + e == a·b exactly, p = fl(a·b) (Dekker's TwoProduct by splitting; no overflow guard)."""
    p = a * b
    ah, al = split(a)
    bh, bl = split(b)
    return p, ((ah * bh - p) + ah * bl + al * bh) + al * bl


class DDArray:
    """An array of double-doubles hi + lo (numpy arrays of one shape, or 0-d), with the operations a
    generated kernel's ``banded`` uses: indexing, +, −, * (each with error ≤ ~2⁻¹⁰⁴ relative, the
    sloppy double-double add and the Dekker product, renormalised) and unary minus."""

    __array_priority__ = 100

    def __init__(self, hi, lo=None):
        self.hi = np.asarray(hi, dtype=float)
        self.lo = np.zeros_like(self.hi) if lo is None else np.asarray(lo, dtype=float)

    def __len__(self) -> int:
        return len(self.hi)

    def __getitem__(self, index) -> "DDArray":
        return DDArray(self.hi[index], self.lo[index])

    @staticmethod
    def _of(value) -> "DDArray":
        return value if isinstance(value, DDArray) else DDArray(value)

    def __add__(self, other) -> "DDArray":
        other = self._of(other)
        s, e = two_sum(self.hi, other.hi)
        return DDArray(*quick_two_sum(s, e + (self.lo + other.lo)))

    __radd__ = __add__

    def __neg__(self) -> "DDArray":
        return DDArray(-self.hi, -self.lo)

    def __sub__(self, other) -> "DDArray":
        return self + (-self._of(other))

    def __rsub__(self, other) -> "DDArray":
        return self._of(other) + (-self)

    def __mul__(self, other) -> "DDArray":
        other = self._of(other)
        p, e = two_prod(self.hi, other.hi)
        return DDArray(*quick_two_sum(p, e + (self.hi * other.lo + self.lo * other.hi)))

    __rmul__ = __mul__


class DDBand:
    """A band (2-D) of double-doubles that a kernel's ``banded`` fills: item assignment writes both
    parts, item access returns a :class:`DDArray` (so ``ab[d, cols] += x`` works)."""

    def __init__(self, hi: np.ndarray, lo: np.ndarray):
        self.hi, self.lo = hi, lo

    @property
    def shape(self):
        return self.hi.shape

    def __getitem__(self, index) -> DDArray:
        return DDArray(self.hi[index], self.lo[index])

    def __setitem__(self, index, value) -> None:
        value = value if isinstance(value, DDArray) else DDArray(value)
        self.hi[index] = value.hi
        self.lo[index] = value.lo
