"""Δ(x) = u_CM − u_FDM on the grid nodes (eq. 65) and its signed maximum Δ_max (eq. 66).

Δ_max is the signed maximum of Δ over the grid, not max |Δ| (discretization notes); the node where
it is attained is the first one in the grid order. Works for float arrays and for object arrays of
Fractions or mpf.
"""
from __future__ import annotations

import numpy as np


def delta(u_cm: np.ndarray, u_fdm: np.ndarray) -> np.ndarray:
    return u_cm - u_fdm


def signed_max(values: np.ndarray) -> tuple[object, int]:
    """(max value, first index attaining it)."""
    if values.dtype == object:
        best = max(range(len(values)), key=lambda i: (values[i], -i))
        return values[best], best
    i = int(np.argmax(values))
    return values[i], i


def max_abs(values: np.ndarray):
    if values.dtype == object:
        return max(abs(v) for v in values)
    return float(np.max(np.abs(values)))
