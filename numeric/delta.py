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
   (:func:`refine`): the float64 LU factors of the matrix are computed once
   (``numeric.solve.SegmentedLU``, or any object with ``solve``); each step evaluates the residual
   ``r = b − A x`` in twice the working precision (error-free transformations, Dot2-style
   accumulation, :meth:`DDBanded.residual`) with the *exact* matrix entries (each entry is a
   small rational times E/h, E/h², K/h or K/h², rounded to a double-double from its exact
   Fraction value) and adds the float correction ``A⁻¹ r`` to the double-double iterate.
   ``u_F`` is then known to the noise floor of the residual (:func:`noise_floor`, ~1e-24 … 1e-22
   relative), not to eps·cond.
2. The coupled solution is written ``U = P u_F + D``, where ``P`` copies ``u_F`` onto every
   copy of the displacement (the overlaps hold two copies, eq. 32). ``D`` solves
   ``A D = b − A P u_F``; that residual is small (it vanishes on every finite-difference row and on
   the displacement-matching rows, is ``E (pd − d2) u_F = O(δ²)`` on the peridynamic rows and
   O(h³) on the stress-matching rows), and
   it is computed in double-double, so its relative accuracy survives the cancellation. ``D`` is
   refined the same way to :data:`CORRECTION_TOL` of |D| or to the estimated error of u_F,
   whichever is larger, and ``Δ = to_grid(D)`` exactly, because ``to_grid(P u_F) = u_F``. Both
   refinements stop early when the extrapolated next correction is below their target
   (:func:`refine`).

The error of Δ is then of the order eps·|Δ| plus the double-double noise floor of the
residuals (about 1e-9 of |Δ| at 10⁷ unknowns, far less below) plus the effect of rounding the
data f_b(x_k), which is common to both models and enters Δ only through
(S_CM − S_FDM) δf = O(eps·(δ² + h²)·|f|).
Refinement converges while eps times the row-equilibrated (Skeel) condition number is ≪ 1, not
the raw 2-norm one, since the float factors are computed on row-scaled rows
(``numeric.solve.SegmentedLU``): MDCM at δ = 1/2048, m = 8 has cond₂ = 2.7e15 but 3.6e9 after
equilibration, and converges in 3 + 3 steps. :class:`Refinement` records the history and ``converged`` so a
caller can fall back to exact or mpmath arithmetic.

Main entry points: :func:`delta` (naive), :func:`stable_delta`, :func:`refine`, :func:`dd_matrix`.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np
import scipy.linalg.lapack as lapack

DELTA_METHODS = ("stable", "naive")
# Rows per block of DDBanded.residual (the temporaries of one block stay in the CPU cache).
RESIDUAL_CHUNK = 16384
# The correction D only needs its own float digits: stop at 2^-47 ≈ 7e-15 of |D| ≈ |Δ|, or at the
# reference's error if that is larger. Both stop one step early when the extrapolated next
# correction is below the target.
CORRECTION_TOL = 2.0 ** -47
# The FDM reference goes down to the noise floor of its residual (noise_floor, about 1e-24 … 1e-22
# of |u| from 10⁵ to 10⁷ unknowns): its error enters Δ one to one, and Δ can be 1e-20 of |u|
# (exp(−50x) on the bar). 2^-100 only caps it where the floor lies below double-double precision.
REFERENCE_TOL = 2.0 ** -100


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
EPS = 2.0 ** -53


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


def dd_from_fraction(value) -> tuple[float, float]:
    """The double-double nearest to an exact rational (error ≤ 2**-106 relative)."""
    value = Fraction(value)
    hi = float(value)
    return hi, float(value - Fraction(hi))


def dd_from_values(values) -> tuple[np.ndarray, np.ndarray]:
    """Arrays (hi, lo) from a sequence of Fractions (or ints / floats)."""
    pairs = [dd_from_fraction(v) for v in values]
    return np.array([p[0] for p in pairs], dtype=float), np.array([p[1] for p in pairs], dtype=float)


def _run_plan(ab_hi: np.ndarray, ab_lo: np.ndarray | None, lower: int, upper: int, low_of: dict | None = None) -> list:
    """The runs of :meth:`DDBanded._diagonals`; with ``ab_lo`` None the low part of a run is
    ``low_of[hi]`` (valid when the high part determines the low one)."""
    n, plan = ab_hi.shape[1], []
    for d in range(lower + upper + 1):
        shift = d - upper
        j0, j1 = max(0, -shift), min(n, n - shift)
        if j0 >= j1:
            continue
        hi = ab_hi[d, j0:j1]
        change = hi[1:] != hi[:-1]
        if ab_lo is not None:
            lo = ab_lo[d, j0:j1]
            if lo.any():
                change |= lo[1:] != lo[:-1]
        change = np.flatnonzero(change) + 1
        bounds = np.concatenate(([0], change, [j1 - j0]))
        for s, t in zip(bounds[:-1].tolist(), bounds[1:].tolist()):
            a = float(hi[s])
            if a == 0.0:
                continue
            low = float(ab_lo[d, j0 + s]) if ab_lo is not None else float(low_of.get(a, 0.0))
            exact = abs(np.frexp(a)[0]) == 0.5
            plan.append((j0 + s + shift, t - s, j0 + s, a, low,
                         None if exact else tuple(float(v) for v in _split(a))))
    plan.sort(key=lambda run: run[0])
    return plan


def _in_block(runs: list, c0: int, c1: int):
    """(run, i0, i1) for the runs (sorted by first row) that meet the rows c0..c1−1, and the rows
    i0..i1−1 where they do."""
    for run in runs:
        if run[0] >= c1:
            break
        i0, i1 = max(c0, run[0]), min(c1, run[0] + run[1])
        if i0 < i1:
            yield run, i0, i1


def _add(e, t):
    if e is None:
        return t
    e += t
    return e


def _product_error(b: np.ndarray, a: float, split: tuple, bh: np.ndarray, bl: np.ndarray) -> np.ndarray:
    """a·b − fl(a·b), exactly (Dekker's TwoProduct), from the splits of a and of b = bh + bl."""
    ah, al = split
    t = bh * ah
    t -= b * a
    t += bl * ah
    t += bh * al
    t += bl * al
    return t


def _dot2_subtract(s0: np.ndarray, c0: np.ndarray, p: np.ndarray, e) -> None:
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


def _pair_runs(plan: list) -> tuple[list, list]:
    """Split a run plan into (singles, pairs): where the diagonals +k and −k carry the same value
    on the same rows (the symmetric peridynamic and finite-difference stencils), the two runs
    become one pair (first row, length, k, hi, lo, split), evaluated as a·(x[i+k] + x[i−k]) with
    the sum taken exactly (TwoSum): one product per row instead of two. The rest stay single."""
    pieces = {id(run): [(run[0], run[0] + run[1])] for run in plan}
    pairs = []
    by_key: dict = {}
    for run in plan:
        by_key.setdefault((run[2] - run[0], run[3], run[4]), []).append(run)
    for (shift, a, lo), ups in by_key.items():
        if shift <= 0:
            continue
        for up in ups:
            for down in by_key.get((-shift, a, lo), []):
                r0 = max(up[0], down[0])
                r1 = min(up[0] + up[1], down[0] + down[1])
                if r1 - r0 <= 0:
                    continue
                pairs.append((r0, r1 - r0, shift, a, lo, up[5]))
                for run in (up, down):
                    rest = []
                    for s0, s1 in pieces[id(run)]:
                        rest += [iv for iv in ((s0, min(s1, r0)), (max(s0, r1), s1)) if iv[1] > iv[0]]
                    pieces[id(run)] = rest
    singles = []
    for run in plan:
        shift = run[2] - run[0]
        for s0, s1 in pieces[id(run)]:
            singles.append((s0, s1 - s0, s0 + shift, run[3], run[4], run[5]))
    singles.sort(key=lambda run: run[0])
    pairs.sort(key=lambda run: run[0])
    return singles, pairs


@dataclass
class DDBanded:
    """A banded matrix in double-double, solve_banded layout ``ab[upper + i - j, j] = A[i, j]``."""

    hi: np.ndarray
    lo: np.ndarray
    lower: int
    upper: int
    _plan: tuple | None = field(default=None, repr=False)

    @property
    def size(self) -> int:
        return self.hi.shape[1]

    def _diagonals(self) -> tuple[list, list]:
        """The nonzero entries of the band as runs of one constant value along a diagonal (read
        off the assembled band, computed once): the kernels fill each diagonal by slices of a few
        distinct values, so a diagonal is a handful of runs, each restricted to where it is
        nonzero. A run is (first row, length, first column, hi, lo, split of hi or None); the split
        is None where hi is ± a power of two (then hi·x is exact in float: the finite-difference
        rows for binary h and E). Returned as (singles, pairs) by :func:`_pair_runs`."""
        if self._plan is None:
            self._plan = _pair_runs(_run_plan(self.hi, self.lo, self.lower, self.upper))
        return self._plan

    def residual(self, bh: np.ndarray, bl: np.ndarray, xh: np.ndarray, xl: np.ndarray):
        """b − A · x for double-doubles b = bh + bl and x = xh + xl, vectorised along each diagonal
        over its nonzero extent; returns an unnormalised pair (s, c), value s + c.

        Each product a·xh is split exactly (Dekker's TwoProduct with the split of the band computed
        once; skipped where a is a power of two, the product being exact); the high parts are
        subtracted with Knuth's TwoSum from one float accumulator and all error terms (and the
        first-order terms a·xl, lo·xh) from a second one: Ogita, Rump and Oishi's Dot2, as
        accurate as if computed in twice the working precision (error ≤ eps·|b − Ax| +
        O(eps²)·(|b| + |A||x|)), at a third of the cost of a double-double add per diagonal.
        """
        acc = np.array(bh, dtype=float)
        comp = np.array(bl, dtype=float)
        singles, pairs = self._diagonals()
        n, chunk = self.size, RESIDUAL_CHUNK
        has_xl = bool(xl.any())         # x = xh exactly (the first step of a refinement): no a·xl terms
        need_split = any(run[5] is not None for run in singles)
        # Row blocks of RESIDUAL_CHUNK rows, all runs within a block: the temporaries stay in
        # cache (numpy otherwise streams ~20 full-length temporaries per diagonal through memory).
        for c0 in range(0, n, chunk):
            c1 = min(n, c0 + chunk)
            if need_split:              # the split of x on the columns this block of rows touches
                x0 = max(0, c0 - self.lower)
                xsh, xsl = _split(xh[x0:min(n, c1 + self.upper)])
            for (r0, length, col, a, lo, split), i0, i1 in _in_block(singles, c0, c1):
                j0 = col + i0 - r0
                j1 = j0 + i1 - i0
                b = xh[j0:j1]
                e = xl[j0:j1] * a if has_xl else None
                if split is not None:
                    e = _add(e, _product_error(b, a, split, xsh[j0 - x0:j1 - x0], xsl[j0 - x0:j1 - x0]))
                if lo:
                    e = _add(e, b * lo)
                _dot2_subtract(acc[i0:i1], comp[i0:i1], b * a, e)
            for (r0, length, k, a, lo, split), i0, i1 in _in_block(pairs, c0, c1):
                up, down = xh[i0 + k:i1 + k], xh[i0 - k:i1 - k]
                b = up + down               # TwoSum: b + err == x[i+k] + x[i-k] exactly
                bb = b - up
                err = b - bb
                np.subtract(up, err, out=err)
                np.subtract(down, bb, out=bb)
                err += bb
                if has_xl:
                    err += xl[i0 + k:i1 + k]
                    err += xl[i0 - k:i1 - k]
                e = err * a
                if split is not None:
                    e += _product_error(b, a, split, *_split(b))
                if lo:
                    e += b * lo
                _dot2_subtract(acc[i0:i1], comp[i0:i1], b * a, e)
        return acc, comp


def dd_matrix(kernel, n1: int, nd: int, n2: int, h, E, K, out: np.ndarray | None = None) -> DDBanded:
    """The kernel's matrix with its exact entries (``values(..., exact=Fraction)``) as double-doubles.

    ``h``, ``E`` and ``K`` = κδ²/2 are exact rationals; only the few distinct entry values are
    handled as Fractions, the band itself is filled by the kernel's vectorised ``banded``.

    ``out``, if given, is a band the same kernel's ``banded`` already filled for the same sizes
    (the float64 matrix, no longer needed once it is factored): the high parts are written over
    it in place (``banded`` assigns every position of the pattern whatever the value, so ``out``
    becomes exactly the ``hi`` band) and no second band is allocated. When moreover every
    distinct high part has one low part, the run plan of :meth:`DDBanded.residual` is read off
    the ``hi`` band alone and the ``lo`` band is not built (``lo`` is then None).
    """
    one, h, E, K = Fraction(1), Fraction(h), Fraction(E), Fraction(K)
    hi, lo = dd_from_values(kernel.values(one, E, h, K, Fraction))
    lower, upper = kernel.bands(n1, nd, n2)
    shape = (lower + upper + 1, kernel.size(n1, nd, n2))
    if out is not None:
        if out.shape != shape or out.dtype != np.float64:
            raise ValueError(f"out must be a float64 band of shape {shape}")
        kernel.banded(n1, nd, n2, hi, out)
        low_of = {}
        for a, b in zip(hi.tolist(), lo.tolist()):
            if low_of.setdefault(a, b) != b and not (a == 0.0 and b == 0.0):
                low_of = None
                break
        if low_of is not None:
            A = DDBanded(out, None, lower, upper)
            A._plan = _pair_runs(_run_plan(out, None, lower, upper, low_of))
            return A
        ab_lo = np.zeros(shape)
        kernel.banded(n1, nd, n2, lo, ab_lo)
        return DDBanded(out, ab_lo, lower, upper)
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
    noise: float = 0.0

    @property
    def iterations(self) -> int:
        return len(self.corrections)

    @property
    def error(self) -> float:
        """Estimated remaining absolute error of x (max norm). Converged: the next correction
        extrapolated from the last contraction, or the noise floor if larger. Otherwise (a
        correction that stopped shrinking by half): the last correction."""
        c = self.corrections
        if not c:
            return float("inf")
        if not self.converged:
            return c[-1]
        contraction = min(1.0, c[-1] / c[-2]) if len(c) > 1 and c[-2] > 0 else 1.0
        return max(c[-1] * contraction, self.noise)

    def info(self) -> dict:
        return {"iterations": self.iterations, "converged": self.converged,
                "last_correction": self.corrections[-1] if self.corrections else None,
                "error": self.error, "noise": self.noise}


def _accumulate(xh: np.ndarray, xl: np.ndarray, d: np.ndarray) -> tuple[float, float]:
    """x += d in double-double, in place (TwoSum of the high parts, the error and x's low part
    renormalised by QuickTwoSum), by row blocks that stay in the CPU cache; returns
    (max |d|, max |x_hi|) from the same pass. ``d`` is used as scratch."""
    size = scale = 0.0
    for c0 in range(0, xh.size, RESIDUAL_CHUNK):
        c1 = min(xh.size, c0 + RESIDUAL_CHUNK)
        a, b, lo = xh[c0:c1], d[c0:c1], xl[c0:c1]
        if b.size:
            size = max(size, float(b.max()), -float(b.min()))
        s = a + b
        bb = s - a
        e = s - bb
        np.subtract(a, e, out=e)
        np.subtract(b, bb, out=b)
        e += b
        e += lo
        np.add(s, e, out=a)
        np.subtract(a, s, out=bb)
        np.subtract(e, bb, out=lo)
        if a.size:
            scale = max(scale, float(a.max()), -float(a.min()))
    return size, scale


def noise_floor(lu, low: np.ndarray, seed: int = 0) -> float:
    """How accurately refinement with :meth:`DDBanded.residual` can determine x: max |A⁻¹ n|
    for a noise n_i = ± eps·|c_i| with random signs, c the low accumulator of a residual.

    The residual's error is the rounding of that accumulator (Dot2's eps²·|A||x| term: c holds
    the TwoSum errors, each about eps·|A||x|), independent from row to row; its effect on x is
    A⁻¹ of it, which one float solve of a random-sign instance gives to within a small factor
    (measured: the corrections at the floor are 0.2–5 times this estimate). Deterministic
    (fixed ``seed``)."""
    signs = np.where(np.random.default_rng(seed).random(low.size) < 0.5, -EPS, EPS)
    e = lu.solve(signs * np.abs(low))
    return float(np.max(np.abs(e))) if np.all(np.isfinite(e)) else 0.0


def refine(lu, A: DDBanded, b: tuple, offset: tuple | None = None,
           max_iter: int = 12, tol: float = 2.0 ** -100, x0: np.ndarray | None = None,
           floor: float = 0.0, estimate_noise: bool = False) -> Refinement:
    """Solve A (offset + x) = b for x by iterative refinement with double-double residuals.

    ``lu`` is any factorization with ``solve(rhs)`` (:class:`BandedLU`, ``numeric.solve.SegmentedLU``).
    The target is max(tol · max|x|, floor, noise): ``floor`` is an absolute accuracy below which
    x need not go (for the correction of :func:`stable_delta`, the accuracy of the reference it
    corrects); with ``estimate_noise`` the :func:`noise_floor` of the first residual, below which
    the residual cannot see (it is then ``Refinement.noise``).
    Stops when max|correction| ≤ target, or when the next correction, extrapolated from the
    observed contraction ρ = |d_k| / |d_(k-1)| < 1/2 (refinement converges linearly with
    ρ ≈ eps·cond), would be: ρ·|d_k| ≤ target (then no residual is evaluated for a step
    that could not change x by more than the target). Also stops when a correction no longer shrinks by
    half (stagnation: eps·cond(A) too large; ``converged`` is then True only if the correction is
    already below max(2^-60 · max|x|, floor), i.e. x is still far more accurate than a float64 solve).

    ``x0``, if given, must be ``lu.solve(b_hi + b_lo)`` (the float solve already done by the
    caller with the same factors, offset None): it is taken as the first step instead of solving again.
    """
    rh, rl = b
    if offset is not None:
        rh, rl = A.residual(rh, rl, *offset)
    r0 = (rh, rl)
    xh, xl = np.zeros(A.size), np.zeros(A.size)
    result = Refinement(xh, xl)
    previous = np.inf
    for step in range(max_iter):
        d = lu.solve(rh + rl) if step or x0 is None else np.array(x0, dtype=float)
        del rh, rl
        if not np.all(np.isfinite(d)):
            raise np.linalg.LinAlgError("refinement produced a non-finite correction")
        size, scale = _accumulate(xh, xl, d)
        del d
        result.corrections.append(size)
        target = max(tol * scale, floor, result.noise)
        if size <= target or scale == 0.0:
            result.converged = True
            break
        if size > 0.5 * previous:
            result.converged = size <= max(2.0 ** -60 * scale, floor)
            break
        if previous < np.inf and size * (size / previous) <= target:
            result.converged = True
            break
        previous = size
        rh, rl = A.residual(r0[0], r0[1], xh, xl)
        if estimate_noise and step == 0:
            result.noise = noise_floor(lu, rl)
    result.hi, result.lo = xh, xl
    return result


def refined_solve(kernel, n1: int, nd: int, n2: int, h, E, K, ab_float: np.ndarray,
                  b: tuple, offset: tuple | None = None, tol: float = 2.0 ** -100, lu=None,
                  x0: np.ndarray | None = None, overwrite_ab: bool = False,
                  estimate_noise: bool = False) -> Refinement:
    """Factor the float matrix (unless ``lu`` is given), assemble the double-double one, refine
    (see :func:`refine`). The factors are ``numeric.solve.SegmentedLU`` (tridiagonal runs + banded core).

    ``overwrite_ab=True`` lets the double-double matrix take over ``ab_float`` (filled by the same
    kernel for the same sizes) for its high parts (:func:`dd_matrix` ``out``): no second band is
    allocated; ``ab_float`` then holds the double-double high parts, not the float matrix.
    """
    if lu is None:
        x0 = None                        # x0 is only valid with the caller's factors
        from .solve import SegmentedLU
        lu = SegmentedLU(np.asarray(ab_float, dtype=float), *kernel.bands(n1, nd, n2))
    out = ab_float if overwrite_ab and isinstance(ab_float, np.ndarray) and ab_float.dtype == np.float64 else None
    A = dd_matrix(kernel, n1, nd, n2, h, E, K, out=out)
    return refine(lu, A, b, offset, tol=tol, x0=x0, estimate_noise=estimate_noise)


def stable_delta(kernel, sizes: tuple[int, int, int], h, E, K, ab_float: np.ndarray, b: tuple,
                 u_fdm: tuple[np.ndarray, np.ndarray], lu=None,
                 overwrite_ab: bool = False, reference_error: float = 0.0) -> tuple[np.ndarray, Refinement]:
    """Δ on the grid (float) from the correction D of ``U = P u_F + D`` (module docstring).

    ``u_fdm`` is the refined FDM solution on the grid as (hi, lo); ``b`` the coupled load vector
    in double-double (:func:`dd_rhs`); ``ab_float`` the float64 banded matrix of the method;
    ``lu`` optional float factors of it (reused from the float solve); ``overwrite_ab`` as in
    :func:`refined_solve`. ``reference_error`` is the absolute accuracy of ``u_fdm``
    (:attr:`Refinement.error` of its refinement): Δ = to_grid(D) − (error of u_F), so D is refined
    to max(CORRECTION_TOL · |D|, reference_error) and no further.
    """
    if lu is None:
        from .solve import SegmentedLU
        lu = SegmentedLU(np.asarray(ab_float, dtype=float), *kernel.bands(*sizes))
    out = ab_float if overwrite_ab and isinstance(ab_float, np.ndarray) and ab_float.dtype == np.float64 else None
    A = dd_matrix(kernel, *sizes, h, E, K, out=out)
    nodes = copy_nodes(kernel, *sizes)
    offset = (u_fdm[0][nodes], u_fdm[1][nodes])
    del nodes
    # b − A P u_F here (as refine would with ``offset``), so that b, P u_F and the node map are
    # freed before the refinement's vectors are allocated (peak memory at 10⁷ unknowns).
    r0 = A.residual(b[0], b[1], *offset)
    del offset, b
    # Normalised (|lo| ≤ eps |hi|): unnormalised, both parts are about eps·|A||u_F| and cancel,
    # and every residual of the refinement would add the rounding of that large low part.
    r0 = two_sum(*r0)
    ref = refine(lu, A, r0, None, tol=CORRECTION_TOL, floor=reference_error)
    del r0, A
    gh = kernel.to_grid(*sizes, ref.hi)
    gl = kernel.to_grid(*sizes, ref.lo)
    return gh + gl, ref
