"""Banded Gaussian elimination on sparse rows, for exact rationals and for mpmath numbers.

* exact: banded Gaussian elimination with row interchanges over python-flint's ``fmpq`` when it is
  installed, over ``fractions.Fraction`` otherwise (:func:`eliminate_exact`), eliminating from
  both ends of the peridynamic region (:func:`eliminate` with ``split``, :func:`exact_split`) to
  halve the growth of the rationals. Same algorithm, exact result.
* mpmath: the same elimination over ``mpmath.mpf`` with partial pivoting (``pivot_key=abs``) at
  the caller's working precision.

The rows are dicts {column: value} of the nonzeros (:func:`banded_rows`), so exact zeros cost
nothing. Long exact solves report how far they are: ``progress(done_rows, total_rows)`` is called
each time about another hundredth of the rows has been eliminated, and once with
(total_rows, total_rows) when the solution is complete — at most :data:`PROGRESS_CALLS` times.
python-flint is imported only inside :func:`eliminate_exact`.

Main entry points: :func:`eliminate`, :func:`eliminate_exact`.
"""
from __future__ import annotations

from fractions import Fraction

import numpy as np

from .segmented import narrow_rows

PROGRESS_CALLS = 100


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


class _Progress:
    """Counts eliminated rows and calls ``report(done, total)`` every ``total / PROGRESS_CALLS``
    rows (never with done = total before the back substitution is over), then once at the end."""

    def __init__(self, report, total: int):
        self.report, self.total, self.done = report, total, 0
        self.every = max(1, -(-total // PROGRESS_CALLS))

    def row(self) -> None:
        self.done += 1
        if self.done % self.every == 0 and self.done < self.total:
            self.report(self.done, self.total)

    def finish(self) -> None:
        self.report(self.total, self.total)


def _forward(rows: list[dict], rhs: list, lower: int, stop: int, pivot_key=None, tick=None) -> None:
    """Gaussian elimination of columns 0 .. stop-1 in place (row interchanges within the band);
    ``tick()``, if given, after each column."""
    n = len(rows)
    for j in range(stop):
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
        for i in range(j + 1, min(n, j + lower + 1)):
            rows[i].pop(j, None)    # an exact zero left by earlier fill: column j is eliminated below j
        if tick is not None:
            tick()


def _back(rows: list[dict], rhs: list, stop: int, out: list) -> None:
    """Back substitution for rows stop-1 .. 0 of an upper-triangular part; fills ``out``."""
    for j in range(stop - 1, -1, -1):
        row = rows[j]
        acc = rhs[j]
        for col, value in row.items():
            if col > j:
                acc = acc - value * out[col]
        out[j] = acc / row[j]


def _solve(rows: list[dict], rhs: list, lower: int, pivot_key, split: int | None, tick) -> list:
    """:func:`eliminate` on rows and right-hand side it may overwrite."""
    n = len(rows)
    out = [None] * n
    if split is None or not 0 < split < n - 1:
        _forward(rows, rhs, lower, n, pivot_key, tick)
        _back(rows, rhs, n, out)
        return out
    _forward(rows, rhs, lower, split, pivot_key, tick)
    # The rest: rows split..n-1 now hold only columns ≥ split. Reverse rows and columns; row
    # interchanges above may have brought fill up to lower + upper, hence the wider window.
    last = n - 1
    tail = [{last - c: v for c, v in rows[i].items()} for i in range(last, split - 1, -1)]
    tail_rhs = [rhs[i] for i in range(last, split - 1, -1)]
    width = max((max(r) - min(r) for r in tail if r), default=0)
    tail_x = _solve(tail, tail_rhs, width, pivot_key, None, tick)
    for k, value in enumerate(tail_x):
        out[last - k] = value
    _back(rows, rhs, split, out)
    return out


def eliminate(rows: list[dict], rhs: list, lower: int, pivot_key=None, split: int | None = None,
              progress=None) -> list:
    """Gaussian elimination with row interchanges on sparse rows of a banded matrix.

    Entries left of the diagonal that were never stored as nonzero (exact zeros) are ignored.

    ``pivot_key`` picks among the candidate rows j..j+lower the one maximising it (partial
    pivoting, for inexact numbers); with None the first nonzero is taken (exact numbers).

    ``split`` = k eliminates from both ends: columns 0..k-1 top-down, then the remaining block
    (rows and columns k..n-1, reversed, still banded) bottom-up, and meets at k. In rationals the
    entries grow with the number of elimination steps across the peridynamic region (the pivots
    are ratios of leading minors), and the cost of an operation with them, so splitting that
    region in the middle roughly halves the exact solve. The result is the same exact solution.

    ``progress``, if given, is called as ``progress(done_rows, total_rows)`` (module docstring).
    """
    ticker = _Progress(progress, len(rows)) if progress is not None else None
    out = _solve([dict(r) for r in rows], list(rhs), lower, pivot_key, split,
                 ticker.row if ticker is not None else None)
    if ticker is not None:
        ticker.finish()
    return out


def exact_split(ab: np.ndarray, lower: int, upper: int) -> int | None:
    """Where to meet when eliminating from both ends: the middle of the rows wider than tridiagonal."""
    wide = np.flatnonzero(~narrow_rows(ab, lower, upper))
    if wide.size < 4:
        return None
    return int(wide[wide.size // 2])


def eliminate_exact(rows: list[dict], rhs: list, lower: int, split: int | None = None,
                    use_flint: bool = True, progress=None) -> list[Fraction]:
    """:func:`eliminate` of Fraction rows in exact arithmetic, over python-flint's ``fmpq`` or over
    the Fractions themselves; the solution as Fractions either way."""
    if use_flint:
        import flint
        conv = lambda v: flint.fmpq(v.numerator, v.denominator) if not isinstance(v, int) else flint.fmpq(v)
        rows = [{c: conv(v) for c, v in r.items()} for r in rows]
        result = eliminate(rows, [conv(v) for v in rhs], lower, split=split, progress=progress)
        return [Fraction(int(v.p), int(v.q)) for v in result]
    return eliminate(rows, rhs, lower, split=split, progress=progress)
