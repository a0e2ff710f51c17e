"""Solve banded systems: float64 (LAPACK gbsv), exact rationals, and mpmath at a chosen precision.

* float64: ``scipy.linalg.solve_banded``: O(N (l + u) l) time, O(N (2l + u)) memory.
* exact: banded Gaussian elimination with row interchanges over python-flint's ``fmpq`` when it is
  installed, over ``fractions.Fraction`` otherwise. Same algorithm, exact result.
* mpmath: the same elimination over ``mpmath.mpf`` with partial pivoting at ``dps`` digits.

Main entry point: :func:`solve` (dispatches on the system's arithmetic).
"""
from __future__ import annotations

from fractions import Fraction

import numpy as np
import scipy.linalg

from .assemble import System


def have_flint() -> bool:
    try:
        import flint  # noqa: F401
    except ImportError:
        return False
    return True


def banded_rows(ab: np.ndarray, lower: int, upper: int) -> list[dict[int, object]]:
    """Rows {column: value} of a matrix stored in the solve_banded layout (nonzeros only)."""
    n = ab.shape[1]
    rows = [dict() for _ in range(n)]
    for d in range(lower + upper + 1):
        offset = upper - d
        for j in range(max(0, offset), min(n, n + offset)):
            value = ab[d, j]
            if value != 0:
                rows[j - offset][j] = value
    return rows


def eliminate(rows: list[dict], rhs: list, lower: int, pivot_key=None) -> list:
    """Gaussian elimination with row interchanges on sparse rows of a banded matrix.

    Entries left of the diagonal that were never stored as nonzero (exact zeros) are ignored.

    ``pivot_key`` picks among the candidate rows j..j+lower the one maximising it (partial
    pivoting, for inexact numbers); with None the first nonzero is taken (exact numbers).
    """
    n = len(rows)
    rows = [dict(r) for r in rows]
    rhs = list(rhs)
    for j in range(n):
        candidates = [i for i in range(j, min(n, j + lower + 1)) if rows[i].get(j, 0) != 0]
        if not candidates:
            raise np.linalg.LinAlgError(f"singular matrix: no pivot in column {j}")
        p = max(candidates, key=lambda i: pivot_key(rows[i][j])) if pivot_key else candidates[0]
        if p != j:
            rows[j], rows[p] = rows[p], rows[j]
            rhs[j], rhs[p] = rhs[p], rhs[j]
        prow, pval, pr = rows[j], rows[j][j], rhs[j]
        for i in candidates:
            if i == j:
                continue
            target = rows[i]
            if target.get(j, 0) == 0:
                continue
            factor = target.pop(j) / pval
            for col, value in prow.items():
                if col > j:
                    target[col] = target.get(col, 0) - factor * value
            rhs[i] = rhs[i] - factor * pr
    out = [None] * n
    for j in range(n - 1, -1, -1):
        row = rows[j]
        acc = rhs[j]
        for col, value in row.items():
            if col > j:
                acc = acc - value * out[col]
        out[j] = acc / row[j]
    return out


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
    wide = np.zeros(n, dtype=bool)
    for d in range(lower + upper + 1):
        offset = upper - d                      # ab[d, j] = A[j - offset, j]
        if abs(offset) <= 1:
            continue
        j0, j1 = max(0, offset), min(n, n + offset)
        if j1 > j0:
            wide[j0 - offset:j1 - offset] |= ab[d, j0:j1] != 0
    return ~wide


def _chains(narrow: np.ndarray) -> list[tuple[int, int]]:
    edges = np.flatnonzero(np.diff(np.concatenate(([0], narrow.view(np.int8), [0]))))
    return [(int(s), int(t)) for s, t in zip(edges[::2], edges[1::2]) if t - s >= SEGMENT_MIN_CHAIN]


def _gbsv(ab: np.ndarray, lower: int, upper: int, b: np.ndarray, copy: bool = True) -> np.ndarray:
    """LAPACK gbsv on the solve_banded layout, or on the padded Fortran layout when copy=False."""
    if copy:
        work = np.zeros((2 * lower + upper + 1, ab.shape[1]), order="F")
        work[lower:] = ab
    else:
        work = ab
    gbsv, = scipy.linalg.get_lapack_funcs(("gbsv",), (work,))
    _, _, x, info = gbsv(lower, upper, work, b, overwrite_ab=True, overwrite_b=True)
    if info > 0:
        raise np.linalg.LinAlgError(f"singular matrix: zero pivot in column {info - 1}")
    if info < 0:
        raise ValueError(f"illegal argument {-info} to gbsv")
    return x


def solve_banded_segmented(ab: np.ndarray, lower: int, upper: int, b: np.ndarray) -> np.ndarray:
    """Solve A x = b, A in the solve_banded layout, splitting off the tridiagonal runs of rows.

    The coupled systems are banded with the full width l + u only near the interfaces; the
    finite-difference regions are tridiagonal. Each maximal run C = [s, t) of tridiagonal rows is
    factored on its own (LAPACK gttrf/gttrs; it touches the rest only through columns s - 1 and
    t), and its Schur complement (block Gaussian elimination) is added to the banded "core" of
    the remaining rows, which keeps the core's band (l, u): only rows within l (u) of the run
    touch its columns. The core, about a third of the unknowns for the paper's geometry, goes
    to LAPACK gbsv with partial pivoting. Time O(N_chain + N_core l (l + u)), memory
    O(N_core (2l + u + 1)) on top of ``ab``, which is not modified. Falls back to one gbsv call
    when there is no long run or a run is singular.
    """
    n = ab.shape[1]
    b = np.asarray(b, dtype=float)
    if n < SEGMENT_MIN_SIZE or b.ndim != 1 or max(lower, upper) <= 1 or max(lower, upper) >= SEGMENT_MIN_CHAIN:
        # small, tridiagonal (scipy calls gtsv) or too wide a band to split
        return scipy.linalg.solve_banded((lower, upper), ab, b, check_finite=False)
    chains = _chains(narrow_rows(ab, lower, upper))
    if not chains:
        return _gbsv(ab, lower, upper, b.copy())
    in_core = np.ones(n, dtype=bool)
    for s, t in chains:
        in_core[s:t] = False
    core = np.flatnonzero(in_core)
    pos = np.full(n, -1, dtype=np.int64)
    pos[core] = np.arange(core.size)
    nc = core.size
    # The core in the padded gbsv layout: work[l + u + pi - pj, pj] = A[core[pi], core[pj]].
    work = np.zeros((2 * lower + upper + 1, nc), order="F")
    bc = b[core].copy()
    # Core intervals are separated by runs longer than the band, so no entry couples two of them
    # and each copies as one block; entries whose row lies outside the interval are cleared.
    edges = np.flatnonzero(np.diff(np.concatenate(([0], in_core.view(np.int8), [0]))))
    for c0, c1 in zip(edges[::2], edges[1::2]):
        p0 = pos[c0]
        block = work[lower:, p0:p0 + c1 - c0]
        block[:] = ab[:, c0:c1]
        for d in range(lower + upper + 1):
            offset = upper - d                  # row = column - offset
            if offset > 0:
                block[d, :min(offset, c1 - c0)] = 0.0
            elif offset < 0:
                block[d, max(0, c1 - c0 + offset):] = 0.0
    eliminated = []
    gttrf, gttrs = scipy.linalg.get_lapack_funcs(("gttrf", "gttrs"), (work,))
    for s, t in chains:
        dl, dd, du = (_diagonal(ab, upper, o, s + (o < 0), t - (o > 0)) for o in (-1, 0, 1))
        dl, dd, du, du2, ipiv, info = gttrf(dl, dd, du)
        if info != 0:                                   # singular run: solve everything at once
            return _gbsv(ab, lower, upper, b.copy())
        rhs = np.zeros((t - s, 3), order="F")
        rhs[:, 0] = b[s:t]
        if s > 0:
            rhs[0, 1] = _diagonal(ab, upper, -1, s, s + 1)[0]          # A[s, s - 1]
        if t < n:
            rhs[-1, 2] = _diagonal(ab, upper, 1, t - 1, t)[0]          # A[t - 1, t]
        Y, info = gttrs(dl, dd, du, du2, ipiv, rhs)
        # Core rows that touch the run, and the run's columns they touch.
        rows = np.concatenate((np.arange(max(0, s - upper), s), np.arange(t, min(n, t + lower))))
        rows = rows[in_core[rows]]
        edge = np.unique(np.concatenate((np.arange(s, min(t, s + upper)), np.arange(max(s, t - lower), t))))
        off = edge[None, :] - rows[:, None]                           # column − row
        inside = (off >= -lower) & (off <= upper)
        A_re = np.where(inside, ab[np.clip(upper - off, 0, lower + upper), edge[None, :]], 0.0)
        corr = A_re @ Y[edge - s]                                     # rows × 3
        bc[pos[rows]] -= corr[:, 0]
        for k, col in ((1, s - 1), (2, t)):
            if 0 <= col < n:
                pc = pos[col]
                work[lower + upper + pos[rows] - pc, pc] -= corr[:, k]
        eliminated.append((s, t, Y))
    xc = _gbsv(work, lower, upper, bc, copy=False) if nc else bc
    x = np.empty(n)
    x[core] = xc
    for s, t, Y in eliminated:
        xs = Y[:, 0].copy()
        if s > 0:
            xs -= Y[:, 1] * x[s - 1]
        if t < n:
            xs -= Y[:, 2] * x[t]
        x[s:t] = xs
    return x


def solve_float(system: System) -> np.ndarray:
    """float64 solve; ``system.ab`` is left intact."""
    return solve_banded_segmented(system.ab, system.lower, system.upper, system.rhs)


def solve_exact(system: System, use_flint: bool | None = None) -> np.ndarray:
    """Exact solution as an object array of Fractions."""
    use_flint = have_flint() if use_flint is None else use_flint
    rows = banded_rows(system.ab, system.lower, system.upper)
    rhs = list(system.rhs)
    if use_flint:
        import flint
        conv = lambda v: flint.fmpq(v.numerator, v.denominator) if not isinstance(v, int) else flint.fmpq(v)
        rows = [{c: conv(v) for c, v in r.items()} for r in rows]
        result = eliminate(rows, [conv(v) for v in rhs], system.lower)
        return np.array([Fraction(int(v.p), int(v.q)) for v in result], dtype=object)
    return np.array(eliminate(rows, rhs, system.lower), dtype=object)


def solve_mpmath(system: System) -> np.ndarray:
    """mpmath solution at the current mpmath precision (set it with mpmath.workdps)."""
    rows = banded_rows(system.ab, system.lower, system.upper)
    return np.array(eliminate(rows, list(system.rhs), system.lower, pivot_key=abs), dtype=object)


def solve(system: System) -> np.ndarray:
    if system.arithmetic == "float64":
        return solve_float(system)
    if system.arithmetic == "exact":
        return solve_exact(system)
    return solve_mpmath(system)
