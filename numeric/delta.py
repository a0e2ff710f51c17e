"""Δ(x) = u_CM − u_FDM on the grid nodes (eq. 65), its signed maximum Δ_max (eq. 66), and the
cancellation-safe way to compute it in floating point.

Δ_max is the signed maximum of Δ over the grid, not max |Δ| (discretization notes); the node where
it is attained is the first one in the grid order. :func:`delta`, :func:`signed_max` and
:func:`max_abs` work for float arrays and for object arrays of Fractions or mpf.

Why a plain float solve is not enough. Δ is the difference of two solutions of size |u| that
agree to about δ²|u''''|/24 (eq. 16): at δ = 1/2048 Δ ≈ 1e-7 |u|, while each float64 solve carries
an error of up to eps·cond(A)·|u| with cond(A) ~ h^-2.5 … h^-3.5 (section 6.4, Figure 15). The
subtraction then returns round-off instead of modeling error.

The stable path (:func:`stable_delta`) never subtracts two large solutions:

1. The FDM reference ``u_F`` is solved by mixed-precision iterative refinement
   (:func:`refine`): the float64 LU factors of the matrix are computed once (LAPACK ``gbtrf``);
   each step evaluates the residual ``r = b − A x`` in double-double arithmetic (error-free
   transformations, about 106 significant bits) with the *exact* matrix entries (each entry is a
   small rational times E/h, E/h², K/h or K/h², rounded to a double-double from its exact
   Fraction value) and adds the float correction ``A⁻¹ r`` to the double-double iterate.
   ``u_F`` is then known to ~1e-30 relative, not to eps·cond.
2. The coupled solution is written ``U = P u_F + D``, where ``P`` copies ``u_F`` onto every
   copy of the displacement (the overlaps hold two copies, eq. 32). ``D`` solves
   ``A D = b − A P u_F``; that residual is small (it vanishes on every finite-difference row and on
   the displacement-matching rows, is ``E (pd − d2) u_F = O(δ²)`` on the peridynamic rows and
   O(h³) on the stress-matching rows), and
   it is computed in double-double, so its relative accuracy survives the cancellation. ``D`` is
   refined the same way, and ``Δ = to_grid(D)`` exactly, because ``to_grid(P u_F) = u_F``.

The error of Δ is then of the order eps·|Δ| plus the effect of rounding the data f_b(x_k), which
is common to both models and enters Δ only through (S_CM − S_FDM) δf = O(eps·(δ² + h²)·|f|).
Refinement converges while eps times the row-equilibrated (Skeel) condition number is ≪ 1, not
the raw 2-norm one: MDCM at δ = 1/2048, m = 8 has cond₂ = 2.7e15 but 3.6e9 after equilibration,
and converges in 5 + 6 steps. :class:`Refinement` records the history and ``converged`` so a
caller can fall back to exact or mpmath arithmetic.

Main entry points: :func:`delta` (naive), :func:`stable_delta`, :func:`refine`, :func:`dd_matrix`.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np
import scipy.linalg.lapack as lapack

DELTA_METHODS = ("stable", "naive")
# The correction D only needs its own float digits: stop at 2^-70 |D| (u_FDM goes to 2^-100 |u|).
CORRECTION_TOL = 2.0 ** -70


def delta(u_cm: np.ndarray, u_fdm: np.ndarray) -> np.ndarray:
    """Naive Δ = u_CM − u_FDM (eq. 65): exact for Fractions, round-off dominated for small δ in floats."""
    return u_cm - u_fdm


PLATEAU_TOLERANCE = 1e-12


def signed_max(values: np.ndarray) -> tuple[object, int]:
    """(max value, first index attaining it).

    For floats, "attaining" allows a relative round-off of PLATEAU_TOLERANCE · max |Δ|: on a
    plateau (Δ constant on [b, ℓ] with a Neumann end, eq. 18) the first node of the plateau is
    reported, as in exact arithmetic, not whichever node round-off happens to favour. Near a
    smooth maximum, neighbouring nodes differ by O(h²) relative, far more than this tolerance.
    """
    if values.dtype == object:
        best = max(range(len(values)), key=lambda i: (values[i], -i))
        return values[best], best
    top = float(np.max(values))
    tol = PLATEAU_TOLERANCE * float(np.max(np.abs(values)))
    return top, int(np.argmax(values >= top - tol))


def max_abs(values: np.ndarray):
    if values.dtype == object:
        return max(abs(v) for v in values)
    return float(np.max(np.abs(values)))


# --- double-double arithmetic by error-free transformations (Dekker 1971, Knuth TAOCP 4.2.2) ---
_SPLITTER = 134217729.0  # 2**27 + 1


def two_sum(a, b):
    """s + e == a + b exactly, s = fl(a + b)."""
    s = a + b
    bb = s - a
    return s, (a - (s - bb)) + (b - bb)


def _quick_two_sum(a, b):
    s = a + b
    return s, b - (s - a)


def _split(a):
    t = _SPLITTER * a
    hi = t - (t - a)
    return hi, a - hi


def two_prod(a, b):
    """p + e == a · b exactly, p = fl(a · b) (no overflow for |a|, |b| < 2**996)."""
    p = a * b
    ah, al = _split(a)
    bh, bl = _split(b)
    return p, ((ah * bh - p) + ah * bl + al * bh) + al * bl


def dd_add(ah, al, bh, bl):
    s, e = two_sum(ah, bh)
    t, f = two_sum(al, bl)
    s, e = _quick_two_sum(s, e + t)
    return _quick_two_sum(s, e + f)


def dd_mul(ah, al, bh, bl):
    p, e = two_prod(ah, bh)
    return _quick_two_sum(p, e + (ah * bl + al * bh))


def dd_from_fraction(value) -> tuple[float, float]:
    """The double-double nearest to an exact rational (error ≤ 2**-106 relative)."""
    value = Fraction(value)
    hi = float(value)
    return hi, float(value - Fraction(hi))


def dd_from_values(values) -> tuple[np.ndarray, np.ndarray]:
    """Arrays (hi, lo) from a sequence of Fractions (or ints / floats)."""
    pairs = [dd_from_fraction(v) for v in values]
    return np.array([p[0] for p in pairs], dtype=float), np.array([p[1] for p in pairs], dtype=float)


@dataclass
class DDBanded:
    """A banded matrix in double-double, solve_banded layout ``ab[upper + i - j, j] = A[i, j]``."""

    hi: np.ndarray
    lo: np.ndarray
    lower: int
    upper: int
    _split: tuple | None = field(default=None, repr=False)

    @property
    def size(self) -> int:
        return self.hi.shape[1]

    def matvec(self, xh: np.ndarray, xl: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """A · (xh + xl) in double-double, vectorised along each diagonal (Dekker's product with the
        splits of x and of the band computed once)."""
        n = self.size
        if self._split is None:
            self._split = _split(self.hi)
        sh, sl = self._split
        xsh, xsl = _split(xh)
        acc_h, acc_l = np.zeros(n), np.zeros(n)
        for d in range(self.lower + self.upper + 1):
            shift = d - self.upper
            j0, j1 = max(0, -shift), min(n, n - shift)
            if j0 >= j1 or not self.hi[d, j0:j1].any():
                continue
            cols = slice(j0, j1)
            a, b = self.hi[d, cols], xh[cols]
            p = a * b
            ah, al, bh, bl = sh[d, cols], sl[d, cols], xsh[cols], xsl[cols]
            e = ((ah * bh - p) + ah * bl + al * bh) + al * bl + (a * xl[cols] + self.lo[d, cols] * b)
            ph, pl = _quick_two_sum(p, e)
            rows = slice(j0 + shift, j1 + shift)
            acc_h[rows], acc_l[rows] = dd_add(acc_h[rows], acc_l[rows], ph, pl)
        return acc_h, acc_l


def dd_matrix(kernel, n1: int, nd: int, n2: int, h, E, K) -> DDBanded:
    """The kernel's matrix with its exact entries (``values(..., exact=Fraction)``) as double-doubles.

    ``h``, ``E`` and ``K`` = κδ²/2 are exact rationals; only the few distinct entry values are
    handled as Fractions, the band itself is filled by the kernel's vectorised ``banded``.
    """
    one, h, E, K = Fraction(1), Fraction(h), Fraction(E), Fraction(K)
    hi, lo = dd_from_values(kernel.values(one, E, h, K, Fraction))
    lower, upper = kernel.bands(n1, nd, n2)
    shape = (lower + upper + 1, kernel.size(n1, nd, n2))
    ab_hi, ab_lo = np.zeros(shape), np.zeros(shape)
    kernel.banded(n1, nd, n2, hi, ab_hi)
    kernel.banded(n1, nd, n2, lo, ab_lo)
    return DDBanded(ab_hi, ab_lo, lower, upper)


def dd_rhs(kernel, n1: int, nd: int, n2: int, fb, g, u0, ul) -> tuple[np.ndarray, np.ndarray]:
    """The load vector in double-double; ``fb`` is a float array or a pair (hi, lo) of arrays, the
    scalars are floats, Fractions or (hi, lo) pairs."""
    def pair(v):
        if isinstance(v, tuple):
            return v
        return dd_from_fraction(v) if isinstance(v, (Fraction, int)) else (float(v), 0.0)
    fb_h, fb_l = fb if isinstance(fb, tuple) else (np.asarray(fb, dtype=float), np.zeros(len(fb)))
    scalars = [pair(v) for v in (g, u0, ul)]
    size = kernel.size(n1, nd, n2)
    out_h, out_l = np.zeros(size), np.zeros(size)
    kernel.rhs(n1, nd, n2, fb_h, *(s[0] for s in scalars), out_h)
    kernel.rhs(n1, nd, n2, fb_l, *(s[1] for s in scalars), out_l)
    return out_h, out_l


def copy_nodes(kernel, n1: int, nd: int, n2: int) -> np.ndarray:
    """Grid node of every unknown (the map P of the copies, eqs. 32 and 49).

    Every layout stores its copies as consecutive node ranges: FDM one copy of 0..n; the coupled
    methods u_L on 0..a, u_P on a − o .. b + o (o = δ for MDCM/MSCM, 0 for VHCM) and u_R on b..ℓ.
    The ranges are read off the kernel's ``to_grid`` applied to the unknown indices.
    """
    size, n = kernel.size(n1, nd, n2), n1 + nd + n2
    picked = np.asarray(kernel.to_grid(n1, nd, n2, np.arange(size)))
    if size == n + 1:
        return picked.copy()
    nodes = np.empty(size, dtype=np.int64)
    p_start, r_start = n1 + 1, int(picked[n1 + nd + 1]) - 1
    nodes[:p_start] = np.arange(p_start)
    nodes[p_start:r_start] = np.arange(p_start, r_start) - (int(picked[n1]) - n1)
    nodes[r_start:] = np.arange(size - r_start) + n1 + nd
    return nodes


class BandedLU:
    """float64 LU factors of a banded matrix (LAPACK dgbtrf), reused for every refinement step."""

    def __init__(self, ab: np.ndarray, lower: int, upper: int):
        self.lower, self.upper = lower, upper
        work = np.zeros((2 * lower + upper + 1, ab.shape[1]))
        work[lower:, :] = np.asarray(ab, dtype=float)
        self.lu, self.piv, info = lapack.dgbtrf(work, lower, upper)
        if info > 0:
            raise np.linalg.LinAlgError(f"singular matrix: zero pivot in column {info - 1}")

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        x, info = lapack.dgbtrs(self.lu, self.lower, self.upper, rhs, self.piv)
        if info != 0:
            raise np.linalg.LinAlgError(f"dgbtrs failed with info = {info}")
        return x


@dataclass
class Refinement:
    """The refined solution (hi + lo, double-double) and the history of max |correction|."""

    hi: np.ndarray
    lo: np.ndarray
    corrections: list = field(default_factory=list)
    converged: bool = False

    @property
    def iterations(self) -> int:
        return len(self.corrections)

    def info(self) -> dict:
        return {"iterations": self.iterations, "converged": self.converged,
                "last_correction": self.corrections[-1] if self.corrections else None}


def refine(lu: BandedLU, A: DDBanded, b: tuple, offset: tuple | None = None,
           max_iter: int = 12, tol: float = 2.0 ** -100) -> Refinement:
    """Solve A (offset + x) = b for x by iterative refinement with double-double residuals.

    Stops when max|correction| ≤ tol · max|x| (double-double accuracy), or when a correction no
    longer shrinks by half (stagnation: eps·cond(A) too large; ``converged`` is then True only if
    the correction is already below 2^-60 · max|x|, i.e. x is still far more accurate than a
    float64 solve).
    """
    rh, rl = b
    if offset is not None:
        ah, al = A.matvec(*offset)
        rh, rl = dd_add(rh, rl, -ah, -al)
    r0 = (rh, rl)
    xh, xl = np.zeros(A.size), np.zeros(A.size)
    result = Refinement(xh, xl)
    previous = np.inf
    for _ in range(max_iter):
        d = lu.solve(rh + rl)
        if not np.all(np.isfinite(d)):
            raise np.linalg.LinAlgError("refinement produced a non-finite correction")
        xh, xl = dd_add(xh, xl, d, np.zeros_like(d))
        size = float(np.max(np.abs(d), initial=0.0))
        scale = float(np.max(np.abs(xh), initial=0.0))
        result.corrections.append(size)
        if size <= tol * scale or scale == 0.0:
            result.converged = True
            break
        if size > 0.5 * previous:
            result.converged = size <= 2.0 ** -60 * scale
            break
        previous = size
        ah, al = A.matvec(xh, xl)
        rh, rl = dd_add(r0[0], r0[1], -ah, -al)
    result.hi, result.lo = xh, xl
    return result


def refined_solve(kernel, n1: int, nd: int, n2: int, h, E, K, ab_float: np.ndarray,
                  b: tuple, offset: tuple | None = None, tol: float = 2.0 ** -100) -> Refinement:
    """Assemble the double-double matrix, factor the float one, refine (see :func:`refine`)."""
    A = dd_matrix(kernel, n1, nd, n2, h, E, K)
    lu = BandedLU(ab_float, A.lower, A.upper)
    return refine(lu, A, b, offset, tol=tol)


def stable_delta(kernel, sizes: tuple[int, int, int], h, E, K, ab_float: np.ndarray, b: tuple,
                 u_fdm: tuple[np.ndarray, np.ndarray]) -> tuple[np.ndarray, Refinement]:
    """Δ on the grid (float) from the correction D of ``U = P u_F + D`` (module docstring).

    ``u_fdm`` is the refined FDM solution on the grid as (hi, lo); ``b`` the coupled load vector
    in double-double (:func:`dd_rhs`); ``ab_float`` the float64 banded matrix of the method.
    """
    nodes = copy_nodes(kernel, *sizes)
    offset = (u_fdm[0][nodes], u_fdm[1][nodes])
    ref = refined_solve(kernel, *sizes, h, E, K, ab_float, b, offset, tol=CORRECTION_TOL)
    gh = kernel.to_grid(*sizes, ref.hi)
    gl = kernel.to_grid(*sizes, ref.lo)
    return gh + gl, ref
