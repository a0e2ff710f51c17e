"""Mixed-precision iterative refinement with double-double residuals: a banded system solved to
far below eps·cond(A) with float64 factors.

The float64 LU factors of the matrix are computed once (``numeric.segmented.SegmentedLU``, or any
object with ``solve``); each step evaluates the residual ``r = b − A x`` in twice the working
precision (error-free transformations, Dot2-style accumulation, ``numeric.residual.DDBanded``)
with the *exact* matrix entries (each entry is a small rational times E/h, E/h², K/h or K/h²,
rounded to a double-double from its exact Fraction value; with nodal moduli E_k that vary, the
rational times the double-double E_k) and adds the float correction
``A⁻¹ r`` to the double-double iterate (``numeric.dd.accumulate``). The solution is then known to
the noise floor of the residual (:func:`noise_floor`, ~1e-24 … 1e-22 relative), not to eps·cond.

Refinement converges while eps times the row-equilibrated (Skeel) condition number is ≪ 1, not
the raw 2-norm one, since the float factors are computed on row-scaled rows
(``numeric.segmented.SegmentedLU``): MDCM at δ = 1/2048, m = 8 has cond₂ = 2.7e15 but 3.6e9 after
equilibration, and converges in 3 + 2 steps (reference and correction of ``numeric.delta``).
:class:`Refinement` records the history and ``converged`` so a caller can fall back to exact or
mpmath arithmetic.

Main entry points: :func:`refined_solve` (factor, assemble in double-double, refine),
:func:`refine` (with given factors and matrix).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .dd import EPS, accumulate
from .residual import DDBanded, dd_matrix
from .segmented import SegmentedLU

# The FDM reference of numeric.delta goes down to the noise floor of its residual (noise_floor,
# about 1e-24 … 1e-22 of |u| from 10⁵ to 10⁷ unknowns): its error enters Δ one to one, and Δ can
# be 1e-20 of |u| (exp(−50x) on the bar). 2^-100 only caps it where the floor lies below
# double-double precision. The default target of every refinement here.
REFERENCE_TOL = 2.0 ** -100

@dataclass
class Refinement:
    """The refined solution (hi + lo, double-double) and the history of max |correction|."""

    hi: np.ndarray
    lo: np.ndarray
    corrections: list = field(default_factory=list)
    converged: bool = False
    noise: float = 0.0

    @property
    def iterations(self) -> int:
        return len(self.corrections)

    @property
    def error(self) -> float:
        """Estimated remaining absolute error of x (max norm). Converged: the next correction
        extrapolated from the last contraction, or the noise floor if larger. Otherwise (a
        correction that stopped shrinking by half): the last correction."""
        c = self.corrections
        if not c:
            return float("inf")
        if not self.converged:
            return c[-1]
        contraction = min(1.0, c[-1] / c[-2]) if len(c) > 1 and c[-2] > 0 else 1.0
        return max(c[-1] * contraction, self.noise)

    def info(self) -> dict:
        return {"iterations": self.iterations, "converged": self.converged,
                "last_correction": self.corrections[-1] if self.corrections else None,
                "error": self.error, "noise": self.noise}


def noise_floor(lu, low: np.ndarray, seed: int = 0) -> float:
    """How accurately refinement with :meth:`DDBanded.residual` can determine x: max |A⁻¹ n|
    for a noise n_i = ± eps·|c_i| with random signs, c the low accumulator of a residual.

    The residual's error is the rounding of that accumulator (Dot2's eps²·|A||x| term: c holds
    the TwoSum errors, each about eps·|A||x|), independent from row to row; its effect on x is
    A⁻¹ of it, which one float solve of a random-sign instance gives to within a small factor
    (measured: the corrections at the floor are 0.2–5 times this estimate). Deterministic
    (fixed ``seed``)."""
    signs = np.where(np.random.default_rng(seed).random(low.size) < 0.5, -EPS, EPS)
    e = lu.solve(signs * np.abs(low))
    return float(np.max(np.abs(e))) if np.all(np.isfinite(e)) else 0.0


def refine(lu, A: DDBanded, b: tuple, offset: tuple | None = None,
           max_iter: int = 12, tol: float = REFERENCE_TOL, x0: np.ndarray | None = None,
           floor: float = 0.0, estimate_noise: bool = False) -> Refinement:
    """Solve A (offset + x) = b for x by iterative refinement with double-double residuals.

    ``lu`` is any factorization with ``solve(rhs)`` (``numeric.segmented.SegmentedLU``, LAPACK
    gbtrf factors). The target is max(tol · max|x|, floor, noise): ``floor`` is an absolute
    accuracy below which x need not go (for the correction of ``numeric.delta.stable_delta``, the
    accuracy of the reference it corrects); with ``estimate_noise`` the :func:`noise_floor` of the
    first residual, below which the residual cannot see (it is then ``Refinement.noise``).
    Stops when max|correction| ≤ target, or when the next correction, extrapolated from the
    observed contraction ρ = |d_k| / |d_(k-1)| < 1/2 (refinement converges linearly with
    ρ ≈ eps·cond), would be: ρ·|d_k| ≤ target (then no residual is evaluated for a step
    that could not change x by more than the target). Also stops when a correction no longer shrinks by
    half (stagnation: eps·cond(A) too large; ``converged`` is then True only if the correction is
    already below max(2^-60 · max|x|, floor), i.e. x is still far more accurate than a float64 solve).

    ``x0``, if given, must be ``lu.solve(b_hi + b_lo)`` (the float solve already done by the
    caller with the same factors, offset None): it is taken as the first step instead of solving again.
    """
    rh, rl = b
    if offset is not None:
        rh, rl = A.residual(rh, rl, *offset)
    r0 = (rh, rl)
    xh, xl = np.zeros(A.size), np.zeros(A.size)
    result = Refinement(xh, xl)
    previous = np.inf
    for step in range(max_iter):
        d = lu.solve(rh + rl) if step or x0 is None else np.array(x0, dtype=float)
        del rh, rl
        if not np.all(np.isfinite(d)):
            raise np.linalg.LinAlgError("refinement produced a non-finite correction")
        size, scale = accumulate(xh, xl, d)
        del d
        result.corrections.append(size)
        target = max(tol * scale, floor, result.noise)
        if size <= target or scale == 0.0:
            result.converged = True
            break
        if size > 0.5 * previous:
            result.converged = size <= max(2.0 ** -60 * scale, floor)
            break
        if previous < np.inf and size * (size / previous) <= target:
            result.converged = True
            break
        previous = size
        rh, rl = A.residual(r0[0], r0[1], xh, xl)
        if estimate_noise and step == 0:
            result.noise = noise_floor(lu, rl)
    result.hi, result.lo = xh, xl
    return result


def factors_and_matrix(kernel, sizes: tuple[int, ...], h, E, kappa_factor, ab_float: np.ndarray,
                       lu=None, overwrite_ab: bool = False) -> tuple[object, DDBanded]:
    """(float factors, double-double matrix) of a kernel's system, in that order.

    ``E`` is the constant modulus (exact) or the nodal moduli as double-doubles (hi, lo); ``h`` and
    ``kappa_factor`` are exact (``numeric.residual.dd_matrix``).

    The factors are ``lu`` if given, else ``numeric.segmented.SegmentedLU`` of ``ab_float``
    (tridiagonal runs + banded core). ``overwrite_ab=True`` lets the double-double matrix take over
    ``ab_float`` (filled by the same kernel for the same sizes) for its high parts
    (``numeric.residual.dd_matrix`` ``out``): no second band is allocated; ``ab_float`` then holds
    the double-double high parts, not the float matrix, which is why the factors come first.
    """
    if lu is None:
        lu = SegmentedLU(np.asarray(ab_float, dtype=float), *kernel.bands(*sizes))
    out = ab_float if overwrite_ab and isinstance(ab_float, np.ndarray) and ab_float.dtype == np.float64 else None
    return lu, dd_matrix(kernel, sizes, h, E, kappa_factor, out=out)


def refined_solve(kernel, sizes: tuple[int, ...], h, E, kappa_factor, ab_float: np.ndarray,
                  b: tuple, offset: tuple | None = None, tol: float = REFERENCE_TOL, lu=None,
                  x0: np.ndarray | None = None, overwrite_ab: bool = False,
                  estimate_noise: bool = False) -> Refinement:
    """Factor the float matrix (unless ``lu`` is given), assemble the double-double one, refine
    (see :func:`refine`; factors and ``overwrite_ab`` as in :func:`factors_and_matrix`)."""
    if lu is None:
        x0 = None                        # x0 is only valid with the caller's factors
    lu, A = factors_and_matrix(kernel, sizes, h, E, kappa_factor, ab_float, lu, overwrite_ab)
    return refine(lu, A, b, offset, tol=tol, x0=x0, estimate_noise=estimate_noise)
