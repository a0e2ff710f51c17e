"""Plain LAPACK banded LU (dgbtrf/dgbtrs) for the tests: float64 factors of a band, no row
scaling and no tridiagonal runs, so that the exact-residual reference of tests/test_stability.py
does not depend on the factorization under test (``pdcouple.numeric.segmented.SegmentedLU``)."""
from __future__ import annotations

import numpy as np
import scipy.linalg.lapack as lapack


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
