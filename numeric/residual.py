"""The coupled and FDM matrices in double-double, and their residuals b − A x in twice the
working precision, for the iterative refinement of the cancellation-safe Δ (``numeric.refine``,
``numeric.delta``).

Each matrix entry is a small rational times E/h, E/h², K/h or K/h² (sections 5.2–5.4); rounded
from its exact Fraction value to a double-double (:func:`dd_matrix`, error ≤ 2⁻¹⁰⁶ relative), it
carries the *exact* matrix into the residual, not the float64 one. With a modulus E(x) that varies
(docs/discretization.md) the entries are the kernel's rational values times the nodal E_k, given as
double-doubles (``pdcouple.loads.nodal_modulus``: in float64 the doubles E_k themselves), multiplied
and added in double-double by the kernel's own ``banded`` (``numeric.dd.DDArray``); such a band has
runs of one value only where E is constant to the last bit, and *segments* elsewhere, evaluated
entry by entry (:func:`run_plan`). :class:`DDBanded` holds the band
in the ``scipy.linalg.solve_banded`` layout and evaluates ``b − A x`` for double-doubles b and x
(:meth:`DDBanded.residual`) with the error-free transformations of ``numeric.dd``, Dot2-style.

The kernels fill each diagonal by slices of a few distinct values, so the band is read once as a
*run plan* (:func:`run_plan`): runs of one constant value along a diagonal, each with the split
of its value precomputed. Where the diagonals +k and −k carry the same value on the same rows (the
symmetric peridynamic and finite-difference stencils) two runs become one pair
(:func:`pair_runs`), one product per row instead of two. :func:`dd_rhs` is the load vector in
double-double.

Main entry points: :func:`dd_matrix`, :meth:`DDBanded.residual`, :func:`dd_rhs`.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np

from .dd import (BLOCK_ROWS, DDArray, DDBand, dd_from_fraction, dd_from_values, dot2_subtract, product_error, split,
                 two_sum_arrays)


MIN_RUN = 64     # shorter runs of one value are evaluated entry by entry (a dense segment)


def run_plan(ab_hi: np.ndarray, ab_lo: np.ndarray | None, lower: int, upper: int, low_of: dict | None = None,
             min_run: int = 1) -> tuple[list, list]:
    """The band as (runs, segments), read off the assembled band once.

    A run is a stretch of one constant nonzero value along a diagonal, at least ``min_run`` long:
    (first row, length, first column, hi, lo, split of hi or None); the split is None where hi is
    ± a power of two (then hi·x is exact in float: the finite-difference rows for binary h and E).
    What is left of a diagonal between its runs, where it is not zero, is a *segment*
    (first row, length, first column, diagonal index) whose entries change too often to be runs
    (a modulus E(x) that varies): it is evaluated entry by entry. With ``ab_lo`` None the low part
    of a run is ``low_of[hi]`` (valid when the high part determines the low one). Both lists are
    sorted by first row."""
    n, plan, segments = ab_hi.shape[1], [], []
    for d in range(lower + upper + 1):
        shift = d - upper
        j0, j1 = max(0, -shift), min(n, n - shift)
        if j0 >= j1:
            continue
        hi = ab_hi[d, j0:j1]
        lo = ab_lo[d, j0:j1] if ab_lo is not None else None
        change = hi[1:] != hi[:-1]
        if lo is not None and lo.any():
            change |= lo[1:] != lo[:-1]
        bounds = np.concatenate(([0], np.flatnonzero(change) + 1, [j1 - j0]))
        starts, lengths = bounds[:-1], np.diff(bounds)
        nonzero = (hi[starts] != 0.0) | (lo[starts] != 0.0 if lo is not None else False)
        long = np.flatnonzero(nonzero & (lengths >= min_run))
        for s, t in zip(starts[long].tolist(), (starts[long] + lengths[long]).tolist()):
            a = float(hi[s])
            low = float(lo[s]) if lo is not None else float(low_of.get(a, 0.0))
            exact = abs(np.frexp(a)[0]) == 0.5
            plan.append((j0 + s + shift, t - s, j0 + s, a, low,
                         None if exact else tuple(float(v) for v in split(a))))
        if min_run > 1:
            taken = (hi != 0.0) if lo is None else (hi != 0.0) | (lo != 0.0)
            for r in long.tolist():
                taken[starts[r]:starts[r] + lengths[r]] = False
            where = np.flatnonzero(taken)
            if where.size:
                gaps = np.flatnonzero(np.diff(where) > 1)
                firsts = np.concatenate(([where[0]], where[gaps + 1]))
                lasts = np.concatenate((where[gaps], [where[-1]]))
                for s, t in zip(firsts.tolist(), (lasts + 1).tolist()):
                    segments.append((j0 + s + shift, t - s, j0 + s, d))
    plan.sort(key=lambda run: run[0])
    segments.sort(key=lambda seg: seg[0])
    return plan, segments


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


def pair_runs(plan: list) -> tuple[list, list]:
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
    min_run: int = 1

    @property
    def size(self) -> int:
        return self.hi.shape[1]

    def _diagonals(self) -> tuple[list, list, list]:
        """The nonzero entries of the band, read off the assembled band once, as (singles, pairs,
        segments): the runs of :func:`run_plan` split by :func:`pair_runs`, and the segments
        evaluated entry by entry. The kernels fill each diagonal by slices of a few distinct values,
        so with a constant modulus a diagonal is a handful of runs (``min_run`` 1, no segments);
        with nodal moduli E_k that vary (``min_run`` :data:`MIN_RUN`) the runs are where E is
        constant to the last bit and the segments where it is not."""
        if self._plan is None:
            runs, segments = run_plan(self.hi, self.lo, self.lower, self.upper, min_run=self.min_run)
            self._plan = (*pair_runs(runs), segments)
        return self._plan

    def residual(self, bh: np.ndarray, bl: np.ndarray, xh: np.ndarray, xl: np.ndarray):
        """b − A · x for double-doubles b = bh + bl and x = xh + xl, vectorised along each run and
        segment of the band; returns an unnormalised pair (s, c), value s + c.

        Each product a·xh is split exactly (Dekker's TwoProduct, with the split of a run's value
        computed once; skipped where a is a power of two, the product being exact; on a segment the
        entries are split one by one); the high parts are
        subtracted with Knuth's TwoSum from one float accumulator and all error terms (and the
        first-order terms a·xl, lo·xh) from a second one: Ogita, Rump and Oishi's Dot2, as
        accurate as if computed in twice the working precision (error ≤ eps·|b − Ax| +
        O(eps²)·(|b| + |A||x|)), at a third of the cost of a double-double add per diagonal.
        """
        acc = np.array(bh, dtype=float)
        comp = np.array(bl, dtype=float)
        singles, pairs, segments = self._diagonals()
        n, chunk = self.size, BLOCK_ROWS
        has_xl = bool(xl.any())         # x = xh exactly (the first step of a refinement): no a·xl terms
        need_split = bool(segments) or any(run[5] is not None for run in singles)
        # Row blocks of BLOCK_ROWS rows, all runs within a block: the temporaries stay in
        # cache (numpy otherwise streams ~20 full-length temporaries per diagonal through memory).
        for c0 in range(0, n, chunk):
            c1 = min(n, c0 + chunk)
            if need_split:              # the split of x on the columns this block of rows touches
                x0 = max(0, c0 - self.lower)
                xsh, xsl = split(xh[x0:min(n, c1 + self.upper)])
            for (r0, length, col, a, lo, parts), i0, i1 in _in_block(singles, c0, c1):
                j0 = col + i0 - r0
                j1 = j0 + i1 - i0
                b = xh[j0:j1]
                e = xl[j0:j1] * a if has_xl else None
                if parts is not None:
                    e = _add(e, product_error(b, a, parts, xsh[j0 - x0:j1 - x0], xsl[j0 - x0:j1 - x0]))
                if lo:
                    e = _add(e, b * lo)
                dot2_subtract(acc[i0:i1], comp[i0:i1], b * a, e)
            for (r0, length, col, d), i0, i1 in _in_block(segments, c0, c1):
                j0 = col + i0 - r0
                j1 = j0 + i1 - i0
                a = self.hi[d, j0:j1]
                b = xh[j0:j1]
                e = product_error(b, a, split(a), xsh[j0 - x0:j1 - x0], xsl[j0 - x0:j1 - x0])
                e += b * self.lo[d, j0:j1]
                if has_xl:
                    e += xl[j0:j1] * a
                dot2_subtract(acc[i0:i1], comp[i0:i1], b * a, e)
            for (r0, length, k, a, lo, parts), i0, i1 in _in_block(pairs, c0, c1):
                up, down = xh[i0 + k:i1 + k], xh[i0 - k:i1 - k]
                b, err = two_sum_arrays(up, down)      # b + err == x[i+k] + x[i-k] exactly
                if has_xl:
                    err += xl[i0 + k:i1 + k]
                    err += xl[i0 - k:i1 - k]
                e = err * a
                if parts is not None:
                    e += product_error(b, a, parts, *split(b))
                if lo:
                    e += b * lo
                dot2_subtract(acc[i0:i1], comp[i0:i1], b * a, e)
        return acc, comp


def dd_matrix(kernel, sizes: tuple[int, ...], h, E, kappa_factor=1, out: np.ndarray | None = None) -> DDBanded:
    """The kernel's matrix with its exact entries (``values(..., exact=Fraction)``) as double-doubles.

    ``h`` and ``kappa_factor`` (K = κδ²/2 = kappa_factor · E) are exact rationals; ``E`` is a constant
    (an exact rational: only the few distinct entry values are handled as Fractions, the band
    itself is filled by the kernel's vectorised ``banded``) or the nodal moduli as double-doubles
    (hi, lo) arrays (:func:`_variable_matrix`).

    ``out``, if given, is a band the same kernel's ``banded`` already filled for the same sizes
    (the float64 matrix, no longer needed once it is factored): the high parts are written over
    it in place (``banded`` assigns every position of the pattern whatever the value, so ``out``
    becomes exactly the ``hi`` band) and no second band is allocated. When moreover every
    distinct high part has one low part, the run plan of :meth:`DDBanded.residual` is read off
    the ``hi`` band alone and the ``lo`` band is not built (``lo`` is then None).
    """
    if isinstance(E, tuple):
        return _variable_matrix(kernel, sizes, h, E, kappa_factor, out)
    one, h, E, kf = Fraction(1), Fraction(h), Fraction(E), Fraction(kappa_factor)
    hi, lo = dd_from_values(kernel.values(one, h, kf, Fraction, E=E))
    ones = np.ones(sum(sizes) + 1)     # E folded into the values: banded is then linear in them, exactly
    lower, upper = kernel.bands(*sizes)
    shape = (lower + upper + 1, kernel.size(*sizes))
    if out is not None:
        if out.shape != shape or out.dtype != np.float64:
            raise ValueError(f"out must be a float64 band of shape {shape}")
        kernel.banded(*sizes, hi, ones, out)
        low_of = {}
        # with E_k = 1 an entry is V[i] (E_k, or the centre's E_k − E_{k+o} = 0 added) or 2·V[i] (a bond's
        # E_k + E_{k+o}); doubling is exact, so both carry their low part along
        for a, b in zip(hi.tolist() + (2 * hi).tolist(), lo.tolist() + (2 * lo).tolist()):
            if low_of.setdefault(a, b) != b and not (a == 0.0 and b == 0.0):
                low_of = None
                break
        if low_of is not None:
            A = DDBanded(out, None, lower, upper)
            A._plan = (*pair_runs(run_plan(out, None, lower, upper, low_of)[0]), [])
            return A
        ab_lo = np.zeros(shape)
        kernel.banded(*sizes, lo, ones, ab_lo)
        return DDBanded(out, ab_lo, lower, upper)
    ab_hi, ab_lo = np.zeros(shape), np.zeros(shape)
    kernel.banded(*sizes, hi, ones, ab_hi)
    kernel.banded(*sizes, lo, ones, ab_lo)
    return DDBanded(ab_hi, ab_lo, lower, upper)


def _variable_matrix(kernel, sizes: tuple[int, ...], h, E: tuple, kappa_factor, out) -> DDBanded:
    """The matrix for nodal moduli E = (hi, lo): the kernel's exact values (without E) as double-doubles,
    times the E_k in double-double arithmetic, by the kernel's ``banded`` on a :class:`DDBand`."""
    values = dd_from_values(kernel.values(Fraction(1), Fraction(h), Fraction(kappa_factor), Fraction))
    lower, upper = kernel.bands(*sizes)
    shape = (lower + upper + 1, kernel.size(*sizes))
    ab_hi = out if out is not None and out.shape == shape and out.dtype == np.float64 else np.zeros(shape)
    band = DDBand(ab_hi, np.zeros(shape))
    kernel.banded(*sizes, DDArray(*values), DDArray(E[0], E[1] if E[1].any() else None), band)
    return DDBanded(band.hi, band.lo, lower, upper, min_run=MIN_RUN)


def dd_rhs(kernel, sizes: tuple[int, ...], fb, g, u0, ul) -> tuple[np.ndarray, np.ndarray]:
    """The load vector in double-double; ``fb`` is a float array or a pair (hi, lo) of arrays, the
    scalars are floats, Fractions or (hi, lo) pairs."""
    def pair(v):
        if isinstance(v, tuple):
            return v
        return dd_from_fraction(v) if isinstance(v, (Fraction, int)) else (float(v), 0.0)
    fb_h, fb_l = fb if isinstance(fb, tuple) else (np.asarray(fb, dtype=float), np.zeros(len(fb)))
    scalars = [pair(v) for v in (g, u0, ul)]
    size = kernel.size(*sizes)
    out_h, out_l = np.zeros(size), np.zeros(size)
    kernel.rhs(*sizes, fb_h, *(s[0] for s in scalars), out_h)
    kernel.rhs(*sizes, fb_l, *(s[1] for s in scalars), out_l)
    return out_h, out_l
