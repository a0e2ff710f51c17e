"""float64 solve of the banded systems: tridiagonal runs factored apart, a banded core by LAPACK.

:func:`solve_banded_segmented`: the tridiagonal runs of rows (the finite-difference regions) are
factored with LAPACK pttrf (LDLᵀ, where a run is symmetric definite) or gttrf and condensed onto
the banded core (the peridynamic region and interface rows), whose rows are scaled by powers of
two and which LAPACK gbtrf/gbtrs then solve with partial pivoting:
O(N_chain + N_core l (l + u)) time, O(N_core (2l + u + 1)) memory beyond ``ab``.
Small systems use ``scipy.linalg.solve_banded`` directly. See docs/performance.md.
:class:`SegmentedLU` keeps the factors for the many solves of iterative refinement
(``numeric.refine``); :func:`narrow_rows` also tells the exact elimination where to split
(``numeric.exact``). With ``flux`` a run of flux differences is solved in flux form instead
(:class:`_FluxChain`: running sums, no factorization) and :meth:`SegmentedLU.refine` takes a
refinement step with the residual in difference form, the solve of ``numeric.solve.solve_flux_float``.

Main entry points: :class:`SegmentedLU`, :func:`solve_banded_segmented`.
"""
from __future__ import annotations

import numpy as np
import scipy.linalg

# Below this many unknowns one LAPACK gbsv call beats the bookkeeping of the segmented solve.
SEGMENT_MIN_SIZE = 2048
# Runs of tridiagonal rows shorter than this stay in the banded core.
SEGMENT_MIN_CHAIN = 64


def _diagonal(ab: np.ndarray, upper: int, offset: int, start: int, stop: int) -> np.ndarray:
    """A[i, i + offset] for i in start..stop-1 (zeros where the offset lies outside the band)."""
    d = upper - offset
    if not 0 <= d < ab.shape[0]:
        return np.zeros(stop - start)
    return np.array(ab[d, start + offset:stop + offset], dtype=float)


def narrow_rows(ab: np.ndarray, lower: int, upper: int) -> np.ndarray:
    """Boolean mask of the rows whose nonzeros all lie on the diagonals -1, 0, 1."""
    n = ab.shape[1]
    narrow = np.ones(n, dtype=bool)
    for s, t in _wide_intervals(ab, lower, upper):
        narrow[s:t] = False
    return narrow


def _wide_intervals(ab: np.ndarray, lower: int, upper: int, extents=None) -> list[tuple[int, int]]:
    """The sorted, merged intervals [s, t) of rows with a nonzero off the diagonals -1, 0, 1; with the
    ``extents`` of the assembly (``numeric.assemble.System.extents``) only the stretches written on
    the wide diagonals are read."""
    n = ab.shape[1]
    found = []
    for d in range(lower + upper + 1):
        offset = upper - d                      # ab[d, j] = A[j - offset, j]
        if abs(offset) <= 1:
            continue
        for c0, c1 in (extents[d] if extents is not None else ((0, n),)):
            j0, j1 = max(c0, offset), min(c1, n + offset)
            if j1 <= j0:
                continue
            nz = np.flatnonzero(ab[d, j0:j1])
            if nz.size:
                cut = np.flatnonzero(np.diff(nz) > 1) + 1
                starts, stops = nz[np.concatenate(([0], cut))], nz[np.concatenate((cut - 1, [nz.size - 1]))]
                row0 = j0 - offset
                found.extend(zip((starts + row0).tolist(), (stops + row0 + 1).tolist()))
    found.sort()
    merged = []
    for s, t in found:
        if merged and s <= merged[-1][1]:
            merged[-1] = (merged[-1][0], max(merged[-1][1], t))
        else:
            merged.append((s, t))
    return merged


def _narrow_intervals(ab: np.ndarray, lower: int, upper: int, extents=None) -> list[tuple[int, int]]:
    """The maximal intervals of rows whose nonzeros all lie on the diagonals -1, 0, 1."""
    out, start = [], 0
    for s, t in _wide_intervals(ab, lower, upper, extents):
        if s > start:
            out.append((start, s))
        start = t
    if start < ab.shape[1]:
        out.append((start, ab.shape[1]))
    return out


def _chains(narrow: list, ab: np.ndarray, upper: int) -> list[tuple[int, int]]:
    """Maximal runs of tridiagonal rows (the intervals ``narrow``), each shortened by up to two rows at
    either end that break its symmetry (a Dirichlet row, say, whose only entry is its diagonal), so
    that a symmetric definite interior gets the LDLᵀ factors of :class:`_TridiagonalFactors`; those
    end rows join the core. A run asymmetric further in keeps its rows (and gets LU factors)."""
    above = ab[upper - 1] if upper >= 1 else np.zeros(ab.shape[1])      # above[j] = A[j − 1, j]
    below = ab[upper + 1] if upper + 1 < ab.shape[0] else np.zeros(ab.shape[1])  # below[j] = A[j + 1, j]
    asymmetric = lambda i: above[i + 1] != below[i]                     # A[i, i + 1] ≠ A[i + 1, i]
    chains = []
    for s0, t0 in narrow:
        if t0 - s0 < SEGMENT_MIN_CHAIN:
            continue
        s, t = s0, t0
        while s - s0 < 2 and asymmetric(s):
            s += 1
        while t0 - t < 2 and asymmetric(t - 2):
            t -= 1
        if asymmetric(s) or asymmetric(t - 2):
            s, t = s0, t0
        if t - s >= SEGMENT_MIN_CHAIN:
            chains.append((s, t))
    return chains


def _row_scale(ab: np.ndarray, lower: int, upper: int, c0: int, c1: int) -> np.ndarray:
    """The powers of two that bring the largest |entry| of the rows c0..c1−1 of a band
    (solve_banded layout, ``ab[upper + i − j, j] = A[i, j]``) into [1, 2); 1 for a zero row.
    Read along the contiguous diagonals of ``ab``."""
    n = ab.shape[1]
    big = np.zeros(c1 - c0)
    for d in range(lower + upper + 1):
        off = upper - d                                # row i has its entry of this diagonal in column i + off
        i0, i1 = max(c0, -off), min(c1, n - off)
        if i1 > i0:
            np.maximum(big[i0 - c0:i1 - c0], np.abs(ab[d, i0 + off:i1 + off]), out=big[i0 - c0:i1 - c0])
    return np.ldexp(1.0, np.where(big > 0, 1 - np.frexp(big)[1], 0))


def _copy_scaled(block: np.ndarray, ab: np.ndarray, c0: int, c1: int, scale: np.ndarray, upper: int,
                 chunk: int = 1 << 13) -> None:
    """block[:, j − c0] = the band's column j, each entry times the scale of its row, for the
    columns j = c0..c1−1; entries whose row lies outside c0..c1−1 become 0. By chunks of columns
    (a C-order product, then one copy into the Fortran-order block)."""
    bands = ab.shape[0]
    pad = bands
    padded = np.zeros(c1 - c0 + 2 * pad)
    padded[pad:pad + c1 - c0] = scale
    for j0 in range(c0, c1, chunk):
        j1 = min(c1, j0 + chunk)
        tmp = np.empty((bands, j1 - j0))
        for d in range(bands):
            first = j0 - (upper - d) - c0 + pad            # the row of ab[d, j0], in padded
            np.multiply(ab[d, j0:j1], padded[first:first + j1 - j0], out=tmp[d])
        block[:, j0 - c0:j1 - c0] = tmp


class _TridiagonalFactors:
    """LAPACK factors of one tridiagonal run: LDLᵀ (pttrf) when the run is symmetric and definite,
    as the finite-difference runs are (E/h² · (1, −2, 1), negated to be positive definite), else
    LU with partial pivoting (gttrf). pttrs costs half of gttrs (no pivots, two arrays).

    As a run of :class:`SegmentedLU` (the protocol :class:`_FluxChain` shares): ``condense`` solves
    for the responses Z to the links, ``particular`` is the solution y with both links at zero,
    ``at`` reads y at some indices, ``fill`` writes y − Z x_links."""

    def __init__(self, dl: np.ndarray, d: np.ndarray, du: np.ndarray):
        self.size = d.size
        self.sign = -1.0 if d.size and d[0] < 0 else 1.0
        if np.array_equal(dl, du):
            pd, pe, info = scipy.linalg.lapack.dpttrf(self.sign * d, self.sign * du)
            if info == 0:
                self.kind, self.factors = "pt", (pd, pe)
                return
        factors = scipy.linalg.lapack.dgttrf(dl, d, du)
        if factors[-1] != 0:
            raise np.linalg.LinAlgError("singular tridiagonal run")
        self.kind, self.factors = "gt", factors[:-1]

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        if self.kind == "pt":
            x, info = scipy.linalg.lapack.dpttrs(*self.factors, self.sign * rhs)
        else:
            x, info = scipy.linalg.lapack.dgttrs(*self.factors, rhs)
        if info != 0:
            raise np.linalg.LinAlgError(f"tridiagonal solve failed with info = {info}")
        return x

    def condense(self, couplings: list, first: list) -> None:
        """Z = A_CC⁻¹ [couplings]: column c is couplings[c] at the run's first (``first[c]``) or last row."""
        rhs = np.zeros((self.size, max(1, len(couplings))), order="F")
        for c, (value, at_first) in enumerate(zip(couplings, first)):
            rhs[0 if at_first else -1, c] = value
        self.Z = self.solve(rhs)

    def links_at(self, j: np.ndarray) -> np.ndarray:
        return self.Z[j]

    def particular(self, b: np.ndarray):
        return self.solve(b)

    @staticmethod
    def at(y, j: np.ndarray) -> np.ndarray:
        return y[j]

    def fill(self, out: np.ndarray, y, x_links: np.ndarray) -> None:
        out[:] = y
        for c in range(x_links.size):
            out -= self.Z[:, c] * x_links[c]


# A run is solved in flux form when each row sum vanishes to this many ulps of the row's diagonal.
FLUX_ROW_SUM_ULPS = 16


class _FluxChain:
    """A finite-difference run s..t−1 solved in flux form, both of its links (s − 1, t) in the core.

    Its rows are flux differences by construction (the generator writes a second-derivative term as
    a sum of bonds, extensions §2): with w_{k+½} = −A[k, k+1] = −A[k+1, k],

        w_{k−½}(u_k − u_{k−1}) − w_{k+½}(u_{k+1} − u_k) = b_k,

    so the flux φ_{k+½} = w_{k+½}(u_{k+1} − u_k) is φ_{s−½} minus a running sum R of b, and u a
    running sum of φ/w: with C_j = Σ_{i ≤ j} 1/w_i and P_j = Σ_{1 ≤ i ≤ j} R_{i−1}/w_i,

        u_{s+j} = u_{s−1} + C_j κ − P_j,   κ = (u_t − u_{s−1} + P_N) / C_N,

    two running sums and no elimination. The diagonal is not read: it is the sum of the two weights,
    to rounding (:meth:`of` checks that it is). Eliminating the stored float diagonal instead would
    solve a system whose row sums are that rounding, about eps E/h² per row, which the bar's
    Green's function amplifies (about 10⁻⁸ in u at 10⁶ unknowns); in flux form the run keeps
    its exact structure. The responses to the links, λ_j − 1 and −λ_j with λ_j = C_j / C_N, come
    from the one running sum C, so they add up to −1 to the last bit and their differences are the
    increments 1/w that C summed; they are kept only where the core reads them (:meth:`links_at`).
    The protocol of :class:`_TridiagonalFactors`, with the particular solution held by P (None
    when the run's right-hand side is zero).
    """

    def __init__(self, w: np.ndarray):
        self.w = w                                  # w_{s−½}, ..., w_{t−½}
        self.inv = 1.0 / w
        self.C = np.cumsum(self.inv)                # C_j, j = 0..N
        self.size = w.size - 1

    @classmethod
    def of(cls, ab: np.ndarray, upper: int, s: int, t: int):
        """The flux form of the rows s..t−1 of the band, whose links s − 1 and t are in the core, or
        None when they are not a chain of flux differences (asymmetric, a zero weight, row sums
        beyond rounding)."""
        d = ab[upper, s:t]
        du = ab[upper - 1, s + 1:t + 1]             # A[k, k + 1], k = s..t−1 (the last one couples t)
        dl = ab[upper + 1, s - 1:t - 1]             # A[k, k − 1], k = s..t−1 (the first one couples s − 1)
        if not np.array_equal(dl[1:], du[:-1]):
            return None
        w = np.empty(t - s + 1)
        w[0] = -dl[0]
        np.negative(du, out=w[1:])
        defect = d - w[:-1]
        defect -= w[1:]
        np.abs(defect, out=defect)
        tol = FLUX_ROW_SUM_ULPS * np.finfo(float).eps
        if defect.max() > tol * np.abs(d).min() and np.any(defect > tol * np.abs(d)):
            return None
        run = cls(w)
        return run if np.isfinite(run.C[-1]) and run.C[-1] != 0 else None      # no zero weight

    def condense(self, couplings: list, first: list) -> None:
        """Nothing to solve: the responses are closed forms (:meth:`links_at`)."""

    def links_at(self, j: np.ndarray) -> np.ndarray:
        lam = self.C[j] / self.C[-1]
        return np.column_stack((lam - 1.0, -lam))

    def particular(self, b: np.ndarray, sums: np.ndarray | None = None):
        """P_0..P_N for the right-hand side b of the run's rows, or given its running sums R."""
        if sums is None:
            if not b.any():
                return None
            sums = np.cumsum(b)
        P = np.empty(self.size + 1)
        P[0] = 0.0
        np.multiply(sums, self.inv[1:], out=P[1:])
        np.cumsum(P[1:], out=P[1:])
        return P

    def at(self, P, j: np.ndarray) -> np.ndarray:
        return np.zeros(j.size) if P is None else self.C[j] * (P[-1] / self.C[-1]) - P[j]

    def fill(self, out: np.ndarray, P, x_links: np.ndarray) -> None:
        """out = the run's values for the link values x_links (module docstring of the class)."""
        left, right = x_links
        kappa = (right - left + (P[-1] if P is not None else 0.0)) / self.C[-1]
        np.multiply(self.C[:-1], kappa, out=out)
        out += left
        if P is not None:
            out -= P[:-1]

    def running_residual(self, x: np.ndarray, b_sums: np.ndarray | None) -> np.ndarray:
        """The running sums of the residual b − A x of the run's rows, telescoped: with the fluxes
        φ of x (x from the link s − 1 to the link t), Σ_{i ≤ j} r_{s+i} = B_j − φ_{s−½} + φ_{s+j+½}."""
        phi = np.diff(x)
        phi *= self.w
        sums = phi[1:] - phi[0]
        if b_sums is not None:
            sums += b_sums
        return sums


class SegmentedLU:
    """Factors of a banded float64 matrix split into tridiagonal runs and a banded core.

    The coupled systems are banded with the full width l + u only near the interfaces; the
    finite-difference regions are tridiagonal. Each maximal run C = [s, t) of tridiagonal rows is
    factored on its own (:class:`_TridiagonalFactors`: LAPACK pttrf or gttrf; with ``flux`` a run
    of flux differences is solved in flux form instead, :class:`_FluxChain`; it touches the rest
    only through columns s - 1 and t), and
    its Schur complement (block Gaussian elimination) is added to the banded "core" of the
    remaining rows, which keeps the core's band (l, u): only rows within l (u) of the run touch
    its columns. The core, about a third of the unknowns for the paper's geometry, is factored
    by LAPACK gbtrf with partial pivoting. Factoring costs O(N_chain + N_core l (l + u)); each
    :meth:`solve` O(N_chain + N_core (2l + u)). Memory O(N_core (2l + u + 1) + 7 N_chain) on top
    of ``ab``, which is not modified. Without a long run (or when a run is singular) the whole
    band is factored by gbtrf. Factor once, solve many (iterative refinement, :meth:`refine`).
    ``extents`` (``numeric.assemble.System.extents``) lets the split skip the zeros of the band.
    """

    def __init__(self, ab: np.ndarray, lower: int, upper: int, extents=None, flux: bool = False):
        n = ab.shape[1]
        self.n, self.lower, self.upper, self.flux = n, lower, upper, flux
        chains = _chains(_narrow_intervals(ab, lower, upper, extents), ab, upper) \
            if max(lower, upper) < SEGMENT_MIN_CHAIN else []
        self.runs = []
        self._zero_sum = None
        if chains:
            try:
                self._factor_segmented(ab, chains)
                return
            except np.linalg.LinAlgError:
                self.runs = []                  # a singular run (or no core): factor the whole band
        self.core, self.intervals = np.arange(n), [(0, n)]
        work = np.zeros((2 * lower + upper + 1, n), order="F")
        self.scale = _row_scale(ab, lower, upper, 0, n)
        _copy_scaled(work[lower:], ab, 0, n, self.scale, upper)
        self._factor_core(work)

    def _factor_core(self, work: np.ndarray) -> None:
        """gbtrf of the core (``work`` in its padded layout), whose rows the callers have scaled by
        powers of two (exact, ``self.scale``) to a largest entry in [1, 2): partial pivoting then
        compares rows on their own scale. Unscaled, MDCM's displacement rows (entries 1) sit
        beside peridynamic rows (E/h²), the factors' backward error is relative to the largest
        rows only, and iterative refinement with them stops contracting near 10⁶ unknowns
        (numeric.refine)."""
        gbtrf, = scipy.linalg.get_lapack_funcs(("gbtrf",), (work,))
        self.lu, self.piv, info = gbtrf(work, self.lower, self.upper, overwrite_ab=True)
        if info > 0:
            raise np.linalg.LinAlgError(f"singular matrix: zero pivot in column {info - 1}")

    def _factor_segmented(self, ab: np.ndarray, chains) -> None:
        n, lower, upper = self.n, self.lower, self.upper
        bounds = [0] + [v for run in chains for v in run] + [n]
        self.intervals = [(c0, c1) for c0, c1 in zip(bounds[::2], bounds[1::2]) if c1 > c0]
        if not self.intervals:               # nothing wider than tridiagonal: factor the band whole
            raise np.linalg.LinAlgError("no banded core")
        core = np.concatenate([np.arange(c0, c1) for c0, c1 in self.intervals])
        position = lambda i: np.searchsorted(core, i)                   # core position of core index i
        # The core in the padded gbtrf layout: work[l + u + pi - pj, pj] = s_pi A[core[pi], core[pj]],
        # s the row scale. Core intervals are separated by runs longer than the band, so no entry
        # couples two of them and each copies as one block (_copy_scaled, which clears the
        # entries whose row lies outside the block).
        work = np.zeros((2 * lower + upper + 1, core.size), order="F")
        self.scale = np.ones(core.size)
        for c0, c1 in self.intervals:
            p0 = int(position(c0))
            scale = _row_scale(ab, lower, upper, c0, c1)
            self.scale[p0:p0 + c1 - c0] = scale
            _copy_scaled(work[lower:, p0:p0 + c1 - c0], ab, c0, c1, scale, upper)
        for s, t in chains:
            # The run's couplings A[s, s - 1] e_0 and A[t - 1, t] e_last to the core columns s - 1
            # and t (absent at the ends of the matrix), solved once: Z = A_CC⁻¹ [couplings].
            links = [col for col in (s - 1, t) if 0 <= col < n]
            factors = _FluxChain.of(ab, upper, s, t) if self.flux and len(links) == 2 else None
            if factors is None:
                dl, dd, du = (_diagonal(ab, upper, o, s + (o < 0), t - (o > 0)) for o in (-1, 0, 1))
                factors = _TridiagonalFactors(dl, dd, du)
                factors.condense([ab[upper + 1, s - 1] if col < s else ab[upper - 1, t] for col in links],
                                 [col < s for col in links])
            # Core rows that touch the run, and the run's columns they touch (A_re).
            rows = np.concatenate((np.arange(max(0, s - upper), s), np.arange(t, min(n, t + lower))))
            rows = rows[core[np.minimum(position(rows), core.size - 1)] == rows]
            edge = np.unique(np.concatenate((np.arange(s, min(t, s + upper)), np.arange(max(s, t - lower), t))))
            off = edge[None, :] - rows[:, None]                       # column − row
            inside = (off >= -lower) & (off <= upper)
            A_re = np.where(inside, ab[np.clip(upper - off, 0, lower + upper), edge[None, :]], 0.0)
            corr = A_re @ factors.links_at(edge - s)                  # rows × links
            prow, plinks = position(rows), position(np.array(links, dtype=np.int64))
            for c, pcol in enumerate(plinks.tolist()):
                work[lower + upper + prow - pcol, pcol] -= corr[:, c] * self.scale[prow]
            self.runs.append((s, t, factors, np.array(links, dtype=np.int64), prow, edge - s, A_re))
        self.core = core
        self._factor_core(work)

    def _solve(self, rc: np.ndarray, states: list) -> tuple:
        """(core values, run states) from the core right-hand side ``rc`` (a copy, modified) and the
        runs' particular states: rc minus what the particular solutions leave on the core rows."""
        for (s, t, factors, links, prow, redge, A_re), state in zip(self.runs, states):
            if state is not None:
                rc[prow] -= A_re @ factors.at(state, redge)
        rc *= self.scale
        gbtrs, = scipy.linalg.get_lapack_funcs(("gbtrs",), (self.lu,))
        xc, info = gbtrs(self.lu, self.lower, self.upper, rc, self.piv)
        if info != 0:
            raise np.linalg.LinAlgError(f"gbtrs failed with info = {info}")
        return xc

    def _expand(self, xc: np.ndarray, states: list, out: np.ndarray) -> np.ndarray:
        """The full vector from the core values and the runs' states."""
        if not self.runs:
            out[:] = xc
            return out
        out[self.core] = xc
        for (s, t, factors, links, prow, redge, A_re), state in zip(self.runs, states):
            factors.fill(out[s:t], state, out[links])
        return out

    def solve(self, b: np.ndarray) -> np.ndarray:
        b = np.asarray(b, dtype=float)
        states = [factors.particular(b[s:t]) for s, t, factors, *_ in self.runs]
        xc = self._solve(b[self.core], states)
        return xc if not self.runs else self._expand(xc, states, np.empty(self.n))

    def _row_sums(self, ab: np.ndarray) -> list:
        """Per core interval, (the sums of its rows, which of them vanish to rounding), read once."""
        if self._zero_sum is None:
            self._zero_sum = []
            for c0, c1 in self.intervals:
                total, scale = np.zeros(c1 - c0), np.zeros(c1 - c0)
                for d, i0, i1 in self._diagonals(c0, c1):
                    a = ab[d, i0 + self.upper - d:i1 + self.upper - d]
                    total[i0 - c0:i1 - c0] += a
                    scale[i0 - c0:i1 - c0] += np.abs(a)
                self._zero_sum.append((total, np.abs(total) <= FLUX_ROW_SUM_ULPS * np.finfo(float).eps * scale))
        return self._zero_sum

    def _diagonals(self, c0: int, c1: int):
        """(diagonal d of ab, first row, end row) of the rows c0..c1−1 whose entry on d is in the matrix."""
        for d in range(self.lower + self.upper + 1):
            o = self.upper - d                  # A[i, i + o] = ab[d, i + o]
            i0, i1 = max(c0, -o), min(c1, self.n - o)
            if i1 > i0:
                yield d, i0, i1

    def residual_core(self, ab: np.ndarray, b: np.ndarray, x: np.ndarray) -> np.ndarray:
        """b − A x on the core rows, in core order, in *difference form*.

        A row whose entries sum to zero (to rounding: every equilibrium, stress- and displacement-
        matching row, whose stencils annihilate constants) is evaluated as Σ_{j≠i} a_ij (x_j − x_i),
        which drops the rounding of its diagonal (a spurious spring to the ground of about
        eps·|a_ii| per row) and keeps every term at the size of the differences of x instead of
        |a_ij||x_j|. The stored float rows, summed plainly, leave noise of eps·E|u|/h² per row,
        which iterative refinement turns back into an error of up to N^{3/2} eps. Other rows (a
        Dirichlet row) are summed plainly."""
        out = np.asarray(b, dtype=float)[self.core]
        p = 0
        for (c0, c1), (total, zero) in zip(self.intervals, self._row_sums(ab)):
            acc = np.zeros(c1 - c0)
            xi = x[c0:c1]
            for d, i0, i1 in self._diagonals(c0, c1):
                o = self.upper - d
                if o:
                    acc[i0 - c0:i1 - c0] += ab[d, i0 + o:i1 + o] * (x[i0 + o:i1 + o] - xi[i0 - c0:i1 - c0])
            if not zero.all():                  # Σ_j a_ij x_j = Σ_{j≠i} a_ij (x_j − x_i) + (Σ_j a_ij) x_i
                acc += np.where(zero, 0.0, total * xi)
            out[p:p + c1 - c0] -= acc
            p += c1 - c0
        return out

    def refine(self, ab: np.ndarray, b: np.ndarray, x: np.ndarray) -> np.ndarray:
        """x + d, d the correction of one step of iterative refinement: the residual of the core rows
        in difference form (:meth:`residual_core`), of a flux run as its telescoped running sums
        (:meth:`_FluxChain.running_residual`), of other runs summed plainly; ``x`` is kept."""
        b = np.asarray(b, dtype=float)
        states = []
        for s, t, factors, *_ in self.runs:
            if isinstance(factors, _FluxChain):
                b_run = b[s:t]
                sums = factors.running_residual(x[s - 1:t + 1], np.cumsum(b_run) if b_run.any() else None)
                states.append(factors.particular(None, sums))
            else:
                r = b[s:t].copy()
                for o in (-1, 0, 1):
                    i0, i1 = max(s, -o), min(t, self.n - o)
                    r[i0 - s:i1 - s] -= _diagonal(ab, self.upper, o, i0, i1) * x[i0 + o:i1 + o]
                states.append(factors.particular(r))
        dc = self._solve(self.residual_core(ab, b, x), states)
        if not self.runs:
            return x + dc
        out = self._expand(dc, states, np.empty(self.n))
        out += x
        return out


def uses_segmented(ab: np.ndarray, lower: int, upper: int) -> bool:
    """Whether :func:`solve_banded_segmented` factors this band with :class:`SegmentedLU`: at least
    SEGMENT_MIN_SIZE unknowns and wider than tridiagonal (else one LAPACK gbsv/gtsv call is faster)."""
    return ab.shape[1] >= SEGMENT_MIN_SIZE and max(lower, upper) > 1


def solve_banded_segmented(ab: np.ndarray, lower: int, upper: int, b: np.ndarray) -> np.ndarray:
    """Solve A x = b, A in the solve_banded layout, with :class:`SegmentedLU`.

    Small systems (< SEGMENT_MIN_SIZE unknowns), tridiagonal ones (scipy calls gtsv) and several
    right-hand sides go to ``scipy.linalg.solve_banded`` directly. ``ab`` is not modified.
    """
    b = np.asarray(b, dtype=float)
    if b.ndim != 1 or not uses_segmented(ab, lower, upper):
        return scipy.linalg.solve_banded((lower, upper), ab, b, check_finite=False)
    return SegmentedLU(ab, lower, upper).solve(b)
