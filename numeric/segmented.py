"""float64 solve of the banded systems: tridiagonal runs factored apart, a banded core by LAPACK.

:func:`solve_banded_segmented`: the tridiagonal runs of rows (the finite-difference regions) are
factored with LAPACK pttrf (LDLᵀ, where a run is symmetric definite) or gttrf and condensed onto
the banded core (the peridynamic region and interface rows), whose rows are scaled by powers of
two and which LAPACK gbtrf/gbtrs then solve with partial pivoting:
O(N_chain + N_core l (l + u)) time, O(N_core (2l + u + 1)) memory beyond ``ab``.
Small systems use ``scipy.linalg.solve_banded`` directly. See docs/performance.md.
:class:`SegmentedLU` keeps the factors for the many solves of iterative refinement
(``numeric.refine``); :func:`narrow_rows` also tells the exact elimination where to split
(``numeric.exact``).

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


def narrow_rows(ab: np.ndarray, lower: int, upper: int, extents=None) -> np.ndarray:
    """Boolean mask of the rows whose nonzeros all lie on the diagonals -1, 0, 1; with the
    ``extents`` of the assembly (``numeric.assemble.System.extents``) from the stretches written on
    the wide diagonals, without reading the band."""
    n = ab.shape[1]
    wide = np.zeros(n, dtype=bool)
    for d in range(lower + upper + 1):
        offset = upper - d                      # ab[d, j] = A[j - offset, j]
        if abs(offset) <= 1:
            continue
        spans = extents[d] if extents is not None else ((0, n),)
        for c0, c1 in spans:
            j0, j1 = max(c0, offset), min(c1, n + offset)
            if j1 > j0:
                wide[j0 - offset:j1 - offset] |= ab[d, j0:j1] != 0
    return ~wide


def _chains(narrow: np.ndarray, ab: np.ndarray, upper: int) -> list[tuple[int, int]]:
    """Maximal runs of tridiagonal rows, each shortened by up to two rows at either end that break
    its symmetry (a Dirichlet row, say, whose only entry is its diagonal), so that a symmetric
    definite interior gets the LDLᵀ factors of :class:`_TridiagonalFactors`; those end rows join
    the core. A run asymmetric further in keeps its rows (and gets LU factors)."""
    edges = np.flatnonzero(np.diff(np.concatenate(([0], narrow.view(np.int8), [0]))))
    above = ab[upper - 1] if upper >= 1 else np.zeros(ab.shape[1])      # above[j] = A[j − 1, j]
    below = ab[upper + 1] if upper + 1 < ab.shape[0] else np.zeros(ab.shape[1])  # below[j] = A[j + 1, j]
    asymmetric = lambda i: above[i + 1] != below[i]                     # A[i, i + 1] ≠ A[i + 1, i]
    chains = []
    for s0, t0 in zip(edges[::2].tolist(), edges[1::2].tolist()):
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
    LU with partial pivoting (gttrf). pttrs costs half of gttrs (no pivots, two arrays)."""

    def __init__(self, dl: np.ndarray, d: np.ndarray, du: np.ndarray):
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


# A run is solved in flux form when each row sum vanishes to this many ulps of the row's diagonal.
FLUX_ROW_SUM_ULPS = 16


class _FluxChain:
    """A finite-difference run s..t−1 solved in flux form, both of its links (s − 1, t) in the core.

    Its rows are flux differences by construction (the generator writes a second-derivative term as
    a sum of bonds, extensions §2): with w_{k+½} = −A[k, k+1] = −A[k+1, k],

        w_{k−½}(u_k − u_{k−1}) − w_{k+½}(u_{k+1} − u_k) = b_k,

    so the flux φ_{k+½} = w_{k+½}(u_{k+1} − u_k) is φ_{s−½} minus a running sum of b, and u a running
    sum of φ/w: three cumulative sums, no elimination. The diagonal is not read: it is the sum of the
    two weights, to rounding (:meth:`of` checks that it is). Eliminating the stored float diagonal
    instead would solve a system whose row sums are that rounding, about eps E/h² per row, which the
    bar's Green's function amplifies by up to N^{3/2} (10⁻⁷ at 10⁶ unknowns); in flux form the run
    keeps its exact structure, the error of u is a few ulps of the running sums, and differences of
    u (stresses, flux defects) keep their relative accuracy. Solves with u_{s−1} = u_t = 0, as
    :class:`SegmentedLU` condenses a run.
    """

    def __init__(self, w: np.ndarray):
        self.w = w                                  # w_{s−½}, ..., w_{t−½}
        self.inv = 1.0 / w
        self.C = np.cumsum(self.inv)                # C_j = Σ_{i ≤ j} 1/w_i

    @classmethod
    def of(cls, dl: np.ndarray, d: np.ndarray, du: np.ndarray, left: float, right: float):
        """The flux form of the run with sub-, main and superdiagonal dl, d, du and the couplings
        A[s, s−1] = ``left``, A[t−1, t] = ``right``, or None when the run is not a chain of flux
        differences (asymmetric, a zero weight, or row sums beyond rounding)."""
        if left == 0 or right == 0 or not np.array_equal(dl, du):
            return None
        w = np.empty(d.size + 1)
        w[0], w[-1] = -left, -right
        np.negative(du, out=w[1:-1])
        if not w.all():
            return None
        defect = d - w[:-1]
        defect -= w[1:]
        if np.any(np.abs(defect) > FLUX_ROW_SUM_ULPS * np.finfo(float).eps * np.abs(d)):
            return None
        return cls(w)

    def links(self) -> np.ndarray:
        """Z = A_CC⁻¹ [A[s, s−1] e_0, A[t−1, t] e_last]: minus the run's response to u_{s−1} = 1 and to
        u_t = 1, λ_j − 1 and −λ_j with λ_j = C_j / C_N. In closed form from the one running sum C,
        so that the two responses add up to −1 to the last bit (the run then holds a constant
        exactly) and their differences along the run are the increments 1/w_i that C summed;
        :meth:`solve` would get each Z_j by cancelling two terms of size j."""
        N = self.w.size - 1
        Z = np.empty((N, 2), order="F")
        np.multiply(self.C[:-1], 1.0 / self.C[-1], out=Z[:, 1])
        np.subtract(Z[:, 1], 1.0, out=Z[:, 0])
        np.negative(Z[:, 1], out=Z[:, 1])
        return Z

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        """y with A_CC y = rhs (u_{s−1} = u_t = 0): y_j = φ_{s−½} C_j − P_j, P_j = Σ_{1 ≤ i ≤ j} R_{i−1}/w_i,
        R the running sum of rhs and φ_{s−½} = P_N / C_N from u_t = 0. A zero rhs gives y = 0 at once."""
        rhs = np.asarray(rhs, dtype=float)
        if rhs.ndim == 2:
            return np.column_stack([self.solve(column) for column in rhs.T])
        if not rhs.any():
            return np.zeros(rhs.size)
        R = np.cumsum(rhs)
        R *= self.inv[1:]
        P = np.cumsum(R, out=R)                     # P_1 .. P_N
        y = self.C[:-1] * (P[-1] / self.C[-1])
        y[1:] -= P[:-1]
        return y


class SegmentedLU:
    """Factors of a banded float64 matrix split into tridiagonal runs and a banded core.

    The coupled systems are banded with the full width l + u only near the interfaces; the
    finite-difference regions are tridiagonal. Each maximal run C = [s, t) of tridiagonal rows is
    factored on its own (:class:`_TridiagonalFactors`: LAPACK pttrf or gttrf; it touches the rest
    only through columns s - 1 and t), and
    its Schur complement (block Gaussian elimination) is added to the banded "core" of the
    remaining rows, which keeps the core's band (l, u): only rows within l (u) of the run touch
    its columns. The core, about a third of the unknowns for the paper's geometry, is factored
    by LAPACK gbtrf with partial pivoting. Factoring costs O(N_chain + N_core l (l + u)); each
    :meth:`solve` O(N_chain + N_core (2l + u)). Memory O(N_core (2l + u + 1) + 7 N_chain) on top
    of ``ab``, which is not modified. Without a long run (or when a run is singular) the whole
    band is factored by gbtrf. Factor once, solve many (iterative refinement).
    """

    def __init__(self, ab: np.ndarray, lower: int, upper: int, extents=None, flux: bool = False):
        n = ab.shape[1]
        self.n, self.lower, self.upper, self.flux = n, lower, upper, flux
        chains = _chains(narrow_rows(ab, lower, upper, extents), ab, upper) \
            if max(lower, upper) < SEGMENT_MIN_CHAIN else []
        self.runs = []
        self._zero_sum = None
        if chains:
            try:
                self._factor_segmented(ab, chains)
                return
            except np.linalg.LinAlgError:
                self.runs = []                  # a singular run (or no core): factor the whole band
        self.core = np.arange(n)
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
        in_core = np.ones(n, dtype=bool)
        for s, t in chains:
            in_core[s:t] = False
        core = np.flatnonzero(in_core)
        if core.size == 0:                   # nothing wider than tridiagonal: factor the band whole
            raise np.linalg.LinAlgError("no banded core")
        pos = np.full(n, -1, dtype=np.int64)
        pos[core] = np.arange(core.size)
        # The core in the padded gbtrf layout: work[l + u + pi - pj, pj] = s_pi A[core[pi], core[pj]],
        # s the row scale. Core intervals are separated by runs longer than the band, so no entry
        # couples two of them and each copies as one block (_copy_scaled, which clears the
        # entries whose row lies outside the block).
        work = np.zeros((2 * lower + upper + 1, core.size), order="F")
        self.scale = np.ones(core.size)
        edges = np.flatnonzero(np.diff(np.concatenate(([0], in_core.view(np.int8), [0]))))
        for c0, c1 in zip(edges[::2].tolist(), edges[1::2].tolist()):
            scale = _row_scale(ab, lower, upper, c0, c1)
            self.scale[pos[c0]:pos[c0] + c1 - c0] = scale
            _copy_scaled(work[lower:, pos[c0]:pos[c0] + c1 - c0], ab, c0, c1, scale, upper)
        for s, t in chains:
            dl, dd, du = (_diagonal(ab, upper, o, s + (o < 0), t - (o > 0)) for o in (-1, 0, 1))
            # The run's couplings A[s, s - 1] e_0 and A[t - 1, t] e_last to the core columns s - 1
            # and t (absent at the ends of the matrix), solved once: Z = A_CC⁻¹ [couplings].
            links = [col for col in (s - 1, t) if 0 <= col < n]
            coupling = {col: _diagonal(ab, upper, -1, s, s + 1)[0] if col < s else _diagonal(ab, upper, 1, t - 1, t)[0]
                        for col in links}
            factors = None
            if self.flux and len(links) == 2:
                factors = _FluxChain.of(dl, dd, du, coupling[s - 1], coupling[t])
            factors = factors or _TridiagonalFactors(dl, dd, du)
            if isinstance(factors, _FluxChain):
                Z = factors.links()
            else:
                rhs = np.zeros((t - s, max(1, len(links))), order="F")
                for c, col in enumerate(links):
                    rhs[0 if col < s else -1, c] = coupling[col]
                Z = factors.solve(rhs)
            # Core rows that touch the run, and the run's columns they touch (A_re).
            rows = np.concatenate((np.arange(max(0, s - upper), s), np.arange(t, min(n, t + lower))))
            rows = rows[in_core[rows]]
            edge = np.unique(np.concatenate((np.arange(s, min(t, s + upper)), np.arange(max(s, t - lower), t))))
            off = edge[None, :] - rows[:, None]                       # column − row
            inside = (off >= -lower) & (off <= upper)
            A_re = np.where(inside, ab[np.clip(upper - off, 0, lower + upper), edge[None, :]], 0.0)
            corr = A_re @ Z[edge - s]                                 # rows × links
            for c, col in enumerate(links):
                work[lower + upper + pos[rows] - pos[col], pos[col]] -= corr[:, c] * self.scale[pos[rows]]
            self.runs.append((s, t, factors, Z, links, pos[rows], edge - s, A_re))
        self.core = core
        self._factor_core(work)

    def solve(self, b: np.ndarray) -> np.ndarray:
        b = np.asarray(b, dtype=float)
        gbtrs, = scipy.linalg.get_lapack_funcs(("gbtrs",), (self.lu,))
        bc = b[self.core]                       # a copy (fancy indexing)
        partial = []
        for s, t, factors, Z, links, prow, redge, A_re in self.runs:
            y = factors.solve(b[s:t])
            bc[prow] -= A_re @ y[redge]
            partial.append(y)
        bc *= self.scale
        xc, info = gbtrs(self.lu, self.lower, self.upper, bc, self.piv)
        if info != 0:
            raise np.linalg.LinAlgError(f"gbtrs failed with info = {info}")
        if not self.runs:
            return xc
        x = np.empty(self.n)
        x[self.core] = xc
        for (s, t, factors, Z, links, prow, redge, A_re), y in zip(self.runs, partial):
            out = x[s:t]
            np.multiply(Z[:, 0], -x[links[0]], out=out) if links else out.fill(0.0)
            for c in range(1, len(links)):
                out -= Z[:, c] * x[links[c]]
            out += y
        return x

    def residual(self, ab: np.ndarray, b: np.ndarray, x: np.ndarray) -> np.ndarray:
        """b − A x in *difference form*, from the band ``ab`` the factors came from.

        A row whose entries sum to zero (to rounding: every equilibrium, stress- and displacement-
        matching row, whose stencils annihilate constants) is evaluated as Σ_{j≠i} a_ij (x_j − x_i),
        which drops the rounding of its diagonal (a spurious spring to the ground of about
        eps·|a_ii| per row) and keeps every term at the size of the differences of x instead of
        |a_ij||x_j|; a run in flux form reads its fluxes w (x_{k+1} − x_k). The stored float rows,
        summed plainly, leave noise of eps·E|u|/h² per row, which iterative refinement turns back
        into an error of up to N^{3/2} eps; in difference form one refinement step brings a coupled
        solve at 10⁶ unknowns to the accuracy of the cancellation-safe path. Other rows (a Dirichlet
        row) are summed plainly."""
        b = np.asarray(b, dtype=float)
        out = b.copy()
        n, lower, upper = self.n, self.lower, self.upper
        rows = self.core
        if self._zero_sum is None:
            total, scale = np.zeros(rows.size), np.zeros(rows.size)
            for d in range(lower + upper + 1):
                cols = rows + upper - d
                ok = (cols >= 0) & (cols < n)
                a = np.where(ok, ab[d, np.clip(cols, 0, n - 1)], 0.0)
                total += a
                scale += np.abs(a)
            self._zero_sum = np.abs(total) <= FLUX_ROW_SUM_ULPS * np.finfo(float).eps * scale
        zero, xr = self._zero_sum, x[rows]
        acc = np.zeros(rows.size)
        for d in range(lower + upper + 1):
            offset = upper - d                  # A[i, i + offset] = ab[d, i + offset]
            cols = rows + offset
            ok = (cols >= 0) & (cols < n)
            a = np.where(ok, ab[d, np.clip(cols, 0, n - 1)], 0.0)
            xc = x[np.clip(cols, 0, n - 1)]
            acc += a * (np.where(zero, xc - xr, xc) if offset else np.where(zero, 0.0, xc))
        out[rows] -= acc
        for s, t, factors, *_ in self.runs:
            if isinstance(factors, _FluxChain):
                phi = factors.w * np.diff(x[s - 1:t + 1])          # w_{k+½} (x_{k+1} − x_k), k = s−1..t−1
                out[s:t] -= phi[:-1] - phi[1:]
            else:
                for o in (-1, 0, 1):
                    i0, i1 = max(s, -o), min(t, n - o)
                    out[i0:i1] -= _diagonal(ab, upper, o, i0, i1) * x[i0 + o:i1 + o]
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
