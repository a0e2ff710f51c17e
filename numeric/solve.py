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


def solve_float(system: System) -> np.ndarray:
    return scipy.linalg.solve_banded((system.lower, system.upper), system.ab, system.rhs,
                                     overwrite_ab=False, check_finite=False)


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
