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


class DDArray:
    """An array of double-doubles hi + lo (a numpy array, or 0-d), with the operations a generated
    kernel's ``banded`` uses: indexing, +, −, * and unary minus.

    The operations are lazy: they build an expression, which :class:`DDBand` evaluates when it is
    assigned, block by block of :data:`BLOCK_ROWS` entries, so that the dozen temporaries of a
    double-double product stay in the CPU cache instead of streaming through memory.
    ``lo`` None means the values are doubles exactly (the nodal moduli E_k): sums and products then
    skip the terms of a zero low part. Results are left unnormalised (|lo| a few ulp of hi at
    most), which the band only uses as the pair hi + lo: a sum is TwoSum plus the low parts, a
    product Dekker's TwoProduct plus the two first-order cross terms, each with error ≤ ~2⁻¹⁰⁴
    relative to the exact result of its operands."""

    __array_priority__ = 100

    def __init__(self, hi, lo=None, *, op: str | None = None, args: tuple = ()):
        self._op, self._args = op, args
        if op is None:
            self._hi = np.asarray(hi, dtype=float)
            self._lo = None if lo is None else np.asarray(lo, dtype=float)
            self.ndim, self._len = self._hi.ndim, (len(self._hi) if self._hi.ndim else 0)
        else:
            self.ndim = max(arg.ndim for arg in args)
            self._len = max(arg._len for arg in args)

    def __len__(self) -> int:
        return self._len

    def __getitem__(self, index) -> "DDArray":
        if self._op is not None:
            return DDArray(*self.value())[index]
        return DDArray(self._hi[index], None if self._lo is None else self._lo[index])

    @staticmethod
    def _of(value) -> "DDArray":
        return value if isinstance(value, DDArray) else DDArray(value)

    def __add__(self, other) -> "DDArray":
        return DDArray(None, op="add", args=(self, self._of(other)))

    __radd__ = __add__

    def __neg__(self) -> "DDArray":
        return DDArray(None, op="neg", args=(self,))

    def __sub__(self, other) -> "DDArray":
        return self + (-self._of(other))

    def __rsub__(self, other) -> "DDArray":
        return self._of(other) + (-self)

    def __mul__(self, other) -> "DDArray":
        return DDArray(None, op="mul", args=(self, self._of(other)))

    __rmul__ = __mul__

    def block(self, c0: int, c1: int) -> tuple:
        """(hi, lo) of the entries c0..c1−1 (the whole value where 0-d); lo None where zero."""
        if self._op is None:
            if not self.ndim:
                return self._hi, self._lo
            return self._hi[c0:c1], None if self._lo is None else self._lo[c0:c1]
        if self._op == "neg":
            hi, lo = self._args[0].block(c0, c1)
            return -hi, None if lo is None else -lo
        (xh, xl), (yh, yl) = (arg.block(c0, c1) for arg in self._args)
        if self._op == "add":
            if np.ndim(xh) == 0 and np.ndim(yh) == 0:
                s, e = two_sum(xh, yh)
            else:
                s, e = two_sum_arrays(*np.broadcast_arrays(xh, yh))
            return s, _plus(e, xl, yl)
        if np.ndim(xh) > np.ndim(yh):
            (xh, xl), (yh, yl) = (yh, yl), (xh, xl)   # x the scalar (a stencil value): its split once
        p = xh * yh
        e = product_error(yh, xh, split(xh), *split(yh))
        return p, _plus(e, None if yl is None else xh * yl, None if xl is None else xl * yh)

    def value(self) -> tuple:
        """(hi, lo) of the whole array, evaluated block by block."""
        if not self.ndim:
            return self.block(0, 0)
        hi, lo = np.empty(self._len), np.zeros(self._len)
        _fill(self, hi, lo)
        return hi, lo


def _fill(value: DDArray, hi: np.ndarray, lo: np.ndarray) -> None:
    """hi, lo (1-D arrays or views) = the value of the expression, block by block."""
    for c0 in range(0, hi.shape[-1], BLOCK_ROWS):
        c1 = min(hi.shape[-1], c0 + BLOCK_ROWS)
        h, l = value.block(c0, c1)
        hi[c0:c1] = h
        lo[c0:c1] = 0.0 if l is None else l


def _plus(e, *lows):
    """e plus the low parts that are not None."""
    for lo in lows:
        if lo is not None:
            e = e + lo
    return e


class DDBand:
    """A band (2-D) of double-doubles that a kernel's ``banded`` fills: item assignment evaluates a
    :class:`DDArray` expression block by block and writes both parts, item access returns a
    :class:`DDArray` of the band's entries (so ``ab[d, cols] += x`` works, block by block too)."""

    def __init__(self, hi: np.ndarray, lo: np.ndarray):
        self.hi, self.lo = hi, lo

    @property
    def shape(self):
        return self.hi.shape

    def __getitem__(self, index) -> DDArray:
        return DDArray(self.hi[index], self.lo[index])

    def __setitem__(self, index, value) -> None:
        value = value if isinstance(value, DDArray) else DDArray(value)
        hi, lo = self.hi[index], self.lo[index]
        if np.ndim(hi) == 1 and hi.base is not None and lo.base is not None:    # views: filled in place
            _fill(value, hi, lo)
            return
        h, l = value.value()
        self.hi[index], self.lo[index] = h, 0.0 if l is None else l
