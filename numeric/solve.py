"""Solve an assembled banded system in its own arithmetic: float64, exact rationals or mpmath.

* float64: ``numeric.segmented`` (tridiagonal runs factored apart, the banded core by LAPACK
  gbtrf/gbtrs with row scaling; small systems by one ``scipy.linalg.solve_banded`` call).
* exact: ``numeric.exact`` banded elimination with row interchanges over python-flint's ``fmpq``
  when it is installed, over ``fractions.Fraction`` otherwise, from both ends of the peridynamic
  region; exact result.
* mpmath: the same elimination over ``mpmath.mpf`` with partial pivoting at the current precision.

The exact and mpmath solves accept ``progress(done_rows, total_rows)``, called at most about a
hundred times per solve (``numeric.exact``).

Main entry point: :func:`solve` (dispatches on the system's arithmetic).
"""
from __future__ import annotations

import numpy as np

from .assemble import System
from .exact import banded_rows, eliminate, eliminate_exact, exact_split, have_flint
from .segmented import solve_banded_segmented


def solve_float(system: System) -> np.ndarray:
    """float64 solve; ``system.ab`` is left intact."""
    return solve_banded_segmented(system.ab, system.lower, system.upper, system.rhs)


def banded_product(ab: np.ndarray, lower: int, upper: int, x: np.ndarray) -> np.ndarray:
    """A x for A in the solve_banded layout ab[upper + i − j, j] = A[i, j], diagonal by diagonal,
    each over the stretch between its first and last nonzero (the wide diagonals of a coupled
    system are nonzero only near its patches)."""
    n = ab.shape[1]
    out = np.zeros(n)
    for d in range(lower + upper + 1):
        shift = d - upper                       # row i = j + shift
        j0, j1 = max(0, -shift), min(n, n - shift)
        if j0 >= j1:
            continue
        mask = ab[d, j0:j1] != 0
        first = int(mask.argmax())
        if mask[first]:
            j0, j1 = j0 + first, j1 - int(mask[::-1].argmax())
            out[j0 + shift:j1 + shift] += ab[d, j0:j1] * x[j0:j1]
    return out


def solve_refined_float(system: System, steps: int = 1, keep_previous: bool = False):
    """float64 solve followed by ``steps`` of iterative refinement with float64 residuals: it does
    not go below eps·cond, but it removes the growth of an unpivoted elimination (the forward error
    of a coupled solve at 10⁶ unknowns drops by about three orders in one step). With
    ``keep_previous`` the pair (refined, the iterate one step before)."""
    from .segmented import SegmentedLU, uses_segmented
    if not uses_segmented(system.ab, system.lower, system.upper):
        x = solve_float(system)
        return (x, x) if keep_previous else x
    lu = SegmentedLU(system.ab, system.lower, system.upper)
    previous = x = lu.solve(system.rhs)
    for _ in range(steps):
        previous, x = x, x + lu.solve(system.rhs - banded_product(system.ab, system.lower, system.upper, x))
    return (x, previous) if keep_previous else x


def solve_exact(system: System, use_flint: bool | None = None, progress=None) -> np.ndarray:
    """Exact solution as an object array of Fractions (python-flint unless ``use_flint`` is False
    or it is not installed)."""
    use_flint = have_flint() if use_flint is None else use_flint
    rows = banded_rows(system.ab, system.lower, system.upper)
    split = exact_split(system.ab, system.lower, system.upper)
    x = eliminate_exact(rows, list(system.rhs), system.lower, split, use_flint, progress)
    return np.array(x, dtype=object)


def solve_mpmath(system: System, progress=None) -> np.ndarray:
    """mpmath solution at the current mpmath precision (set it with mpmath.workdps)."""
    rows = banded_rows(system.ab, system.lower, system.upper)
    return np.array(eliminate(rows, list(system.rhs), system.lower, pivot_key=abs, progress=progress), dtype=object)


def solve(system: System, progress=None) -> np.ndarray:
    """The solution in the system's arithmetic; ``progress`` as in :func:`solve_exact` (the
    float64 solve does not report)."""
    if system.arithmetic == "float64":
        return solve_float(system)
    if system.arithmetic == "exact":
        return solve_exact(system, progress=progress)
    return solve_mpmath(system, progress=progress)
