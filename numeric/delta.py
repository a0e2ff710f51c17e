"""Δ(x) = u_CM − u_FDM on the grid nodes (eq. 65), its signed maximum Δ_max (eq. 66), and the
cancellation-safe way to compute it in floating point.

Δ_max is the signed maximum of Δ over the grid, not max |Δ| (docs/discretization.md); the node where
it is attained is the first one in the grid order. :func:`delta`, :func:`signed_max` and
:func:`max_abs` work for float arrays and for object arrays of Fractions or mpf.

Why a plain float solve is not enough. Δ is the difference of two solutions of size |u| that
agree to about δ²|u''''|/24 (eq. 16): at δ = 1/2048 Δ ≈ 1e-7 |u|, while each float64 solve carries
an error of up to eps·cond(A)·|u| with cond(A) ~ h^-2.5 … h^-3.5 (section 6.4, Figure 15). The
subtraction then returns round-off instead of modeling error.

The stable path (:func:`stable_delta`) never subtracts two large solutions:

1. The FDM reference ``u_F`` is solved by mixed-precision iterative refinement
   (``numeric.refine.refined_solve`` to ``REFERENCE_TOL``, on the load vector in
   double-double of ``numeric.residual.dd_rhs``): the float64 LU factors of the matrix are
   computed once (``numeric.segmented.SegmentedLU``); each step evaluates the residual
   ``r = b − A x`` in twice the working precision with the *exact* matrix entries
   (``numeric.residual``) and adds the float correction ``A⁻¹ r`` to the double-double iterate.
   ``u_F`` is then known to the noise floor of the residual (``numeric.refine.noise_floor``,
   ~1e-24 … 1e-22 relative), not to eps·cond.
2. The coupled solution is written ``U = P u_F + D``, where ``P`` copies ``u_F`` onto every
   copy of the displacement (the overlaps hold two copies, eq. 32; :func:`copy_nodes`). ``D``
   solves ``A D = b − A P u_F``; that residual is small (it vanishes on every finite-difference
   row and on the displacement-matching rows, is ``E (pd − d2) u_F = O(δ²)`` on the peridynamic
   rows and O(h³) on the stress-matching rows), and
   it is computed in double-double, so its relative accuracy survives the cancellation. ``D`` is
   refined the same way to :data:`CORRECTION_TOL` of |D| or to the estimated error of u_F,
   whichever is larger, and ``Δ = to_grid(D)`` exactly, because ``to_grid(P u_F) = u_F``. Both
   refinements stop early when the extrapolated next correction is below their target
   (``numeric.refine.refine``).

The error of Δ is then of the order eps·|Δ| plus the double-double noise floor of the
residuals (about 1e-9 of |Δ| at 10⁷ unknowns, far less below) plus the effect of rounding the
data f_b(x_k), which is common to both models and enters Δ only through
(S_CM − S_FDM) δf = O(eps·(δ² + h²)·|f|).
Where refinement stagnates (eps times the row-equilibrated condition number not ≪ 1,
``numeric.refine``), ``Refinement.converged`` is False so a caller can fall back to exact or
mpmath arithmetic.

Main entry points: :func:`delta` (naive), :func:`stable_delta`, :func:`signed_max`.
"""
from __future__ import annotations

import numpy as np

from .dd import two_sum
from .refine import Refinement, factors_and_matrix, refine

DELTA_METHODS = ("stable", "naive")
# The correction D only needs its own float digits: stop at 2^-47 ≈ 7e-15 of |D| ≈ |Δ|, or at the
# reference's error if that is larger. Both stop one step early when the extrapolated next
# correction is below the target.
CORRECTION_TOL = 2.0 ** -47


def delta(u_cm: np.ndarray, u_fdm: np.ndarray) -> np.ndarray:
    """Naive Δ = u_CM − u_FDM (eq. 65): exact for Fractions, round-off dominated for small δ in floats."""
    return u_cm - u_fdm


PLATEAU_TOLERANCE = 1e-12


def signed_max(values: np.ndarray) -> tuple[object, int]:
    """(max value, first index attaining it).

    For floats, "attaining" allows a relative round-off of PLATEAU_TOLERANCE · max |Δ|: on a
    plateau (Δ constant on [b, ℓ] with a Neumann end, eq. 18) the first node of the plateau is
    reported, as in exact arithmetic, not whichever node round-off happens to favour. Near a
    smooth maximum, neighbouring nodes differ by O(h²) relative, far more than this tolerance.
    """
    if values.dtype == object:
        best = max(range(len(values)), key=lambda i: (values[i], -i))
        return values[best], best
    top = float(np.max(values))
    tol = PLATEAU_TOLERANCE * float(np.max(np.abs(values)))
    return top, int(np.argmax(values >= top - tol))


def max_abs(values: np.ndarray):
    if values.dtype == object:
        return max(abs(v) for v in values)
    return float(np.max(np.abs(values)))


def copy_nodes(kernel, sizes: tuple[int, ...]) -> np.ndarray:
    """Grid node of every unknown (the map P of the copies, eqs. 32 and 49), as the kernel states it."""
    return np.asarray(kernel.copy_nodes(*sizes))


def stable_delta(kernel, sizes: tuple[int, ...], h, E, kappa_factor, ab_float: np.ndarray, b: tuple,
                 u_fdm: tuple[np.ndarray, np.ndarray], lu=None,
                 overwrite_ab: bool = False, reference_error: float = 0.0) -> tuple[np.ndarray, Refinement]:
    """Δ on the grid (float) from the correction D of ``U = P u_F + D`` (module docstring).

    ``E``: the constant modulus or the nodal moduli as double-doubles (hi, lo) (``numeric.residual.dd_matrix``).
    ``u_fdm`` is the refined reference solution on the grid as (hi, lo) — FDM, or the whole-bar PD
    solution: P only needs grid values; ``b`` the method's load vector
    in double-double (``numeric.residual.dd_rhs``); ``ab_float`` the float64 banded matrix of the
    method; ``lu`` optional float factors of it (reused from the float solve); ``overwrite_ab`` as
    in ``numeric.refine.factors_and_matrix``. ``reference_error`` is the absolute accuracy of ``u_fdm``
    (``Refinement.error`` of its refinement): Δ = to_grid(D) − (error of u_F), so D is refined
    to max(CORRECTION_TOL · |D|, reference_error) and no further.
    """
    lu, A = factors_and_matrix(kernel, sizes, h, E, kappa_factor, ab_float, lu, overwrite_ab)
    nodes = copy_nodes(kernel, sizes)
    offset = (u_fdm[0][nodes], u_fdm[1][nodes])
    del nodes
    # b − A P u_F here (as refine would with ``offset``), so that b, P u_F and the node map are
    # freed before the refinement's vectors are allocated (peak memory at 10⁷ unknowns).
    r0 = A.residual(b[0], b[1], *offset)
    del offset, b
    # Normalised (|lo| ≤ eps |hi|): unnormalised, both parts are about eps·|A||u_F| and cancel,
    # and every residual of the refinement would add the rounding of that large low part.
    r0 = two_sum(*r0)
    ref = refine(lu, A, r0, None, tol=CORRECTION_TOL, floor=reference_error)
    del r0, A
    gh = kernel.to_grid(*sizes, ref.hi)
    gl = kernel.to_grid(*sizes, ref.lo)
    return gh + gl, ref
