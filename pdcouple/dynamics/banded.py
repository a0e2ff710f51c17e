"""Small banded complex systems: float64 through LAPACK, any other number type by elimination.

The frequency-domain window of :mod:`pdcouple.dynamics.reflection` is a banded system with a few
hundred unknowns and a bandwidth of about m + 4. In float64 it goes to
``scipy.linalg.solve_banded``; in mpmath (``mpc`` entries at the working precision) the same
band is eliminated here with partial pivoting among the l rows below the diagonal (as LAPACK's gbsv: fill stays
within an upper bandwidth of l + u), at a cost of N · l · (l + u) operations instead of N³ / 3.

Main entry point: :func:`solve_entries`.
"""
from __future__ import annotations

import numpy as np


def bands(entries: dict) -> tuple[int, int]:
    """(lower, upper) bandwidths of a {(row, column): value} matrix."""
    lower = max(max(i - j for i, j in entries), 0)
    upper = max(max(j - i for i, j in entries), 0)
    return lower, upper


def solve_entries(entries: dict, rhs: list, size: int, zero, float64: bool):
    """x with A x = rhs, A given by its nonzero entries; a list of numbers of the entries' type."""
    lower, upper = bands(entries)
    if float64:
        from scipy.linalg import solve_banded
        ab = np.zeros((lower + upper + 1, size), dtype=complex)
        for (i, j), v in entries.items():
            ab[upper + i - j, j] += v
        return list(solve_banded((lower, upper), ab, np.asarray(rhs, dtype=complex)))
    return _eliminate(entries, list(rhs), size, lower, upper, zero)


def _eliminate(entries: dict, b: list, size: int, lower: int, upper: int, zero):
    """Gaussian elimination with partial pivoting on rows of width lower + upper + 1 (generic numbers)."""
    rows = [dict() for _ in range(size)]
    for (i, j), v in entries.items():
        rows[i][j] = rows[i].get(j, zero) + v
    for k in range(size):
        last = min(size - 1, k + lower)
        p = max(range(k, last + 1), key=lambda i: abs(rows[i].get(k, zero)))
        if rows[p].get(k, zero) == 0:
            raise ZeroDivisionError("singular frequency-domain system")
        if p != k:
            rows[k], rows[p] = rows[p], rows[k]
            b[k], b[p] = b[p], b[k]
        pivot_row, pivot = rows[k], rows[k][k]
        for i in range(k + 1, last + 1):
            a = rows[i].pop(k, None)
            if a is None or a == 0:
                continue
            f = a / pivot
            target = rows[i]
            for j, v in pivot_row.items():
                if j > k:
                    target[j] = target.get(j, zero) - f * v
            b[i] = b[i] - f * b[k]
    x = [zero] * size
    for k in range(size - 1, -1, -1):
        s = b[k]
        for j, v in rows[k].items():
            if j > k:
                s = s - v * x[j]
        x[k] = s / rows[k][k]
    return x
