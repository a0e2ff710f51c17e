"""Solve an assembled banded system in its own arithmetic: float64, exact rationals or mpmath.

* float64: ``numeric.segmented`` (tridiagonal runs factored apart, the banded core by LAPACK
  gbtrf/gbtrs with row scaling; small systems by one ``scipy.linalg.solve_banded`` call);
  :func:`solve_flux_float` for callers that read differences of u (finite-difference runs in flux
  form, refinement with the residual in difference form).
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


FLUX_STEPS = 2      # refinement steps of solve_flux_float


def solve_flux_float(system: System) -> tuple:
    """(x, x₁): the float64 solve for callers that read differences of u (the a posteriori
    estimate of ``pdcouple.adapt``), and the iterate before its last refinement step.

    The finite-difference runs are solved in flux form (``numeric.segmented._FluxChain``), the
    banded core by LAPACK with row scaling, then FLUX_STEPS steps of iterative refinement with the
    residual in difference form (:meth:`numeric.segmented.SegmentedLU.refine`): the first brings
    the solve to the accuracy of the cancellation-safe path (at 10⁶ unknowns from errors of 10⁻⁸ to
    10⁻¹⁵), the last tells how much of x is still rounding (x − x₁). The band is read only on the
    stretches the assembly wrote (``system.extents``)."""
    from .segmented import SegmentedLU
    lu = SegmentedLU(system.ab, system.lower, system.upper, system.extents, flux=True)
    x = previous = lu.solve(system.rhs)
    for _ in range(FLUX_STEPS):
        previous, x = x, lu.refine(system.ab, system.rhs, x)
    return x, previous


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
