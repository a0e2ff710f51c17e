"""One (problem, discretization, options) solved end to end: Δ(x) (eq. 65), Δ_max (eq. 66), the error.

:func:`solve_reference` solves the reference of a problem on one grid: the FDM solution (shared by
every method on that grid, whatever δ and m) or, with ``options.reference = "PD"``, the whole-bar
peridynamic one of horizon δ = m h (docs/discretization.md; shared by the methods with the same h and m);
:func:`run` solves the method's system and computes Δ = u_method − u_reference on the grid nodes,
its signed maximum and max |u_method − u|, timing each stage. The cancellation-safe Δ below works
against either reference: P copies the reference's grid values onto the method's copies.

In float64 Δ is computed by default by the cancellation-safe path (``delta_method = "stable"``,
:mod:`pdcouple.numeric.delta`): the FDM reference is refined to double-double accuracy and the
coupled solution is solved for its correction D = U − P u_FDM, so Δ keeps its relative accuracy
even when it is 1e-7 of u (docs/stability.md). ``delta_method = "naive"`` keeps the plain float
solve and subtraction. Exact and mpmath arithmetic subtract directly.

Memory: the stable path refines the reference first, so the FDM band and factors are freed
before the coupled ones are allocated, and the coupled system is only factored (u_CM is
recovered as u_FDM + Δ).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np

from pdcouple.numeric.assemble import assemble
from pdcouple.numeric.dd import two_sum
from pdcouple.numeric.delta import delta as difference, max_abs, signed_max, stable_delta
from pdcouple.numeric.refine import REFERENCE_TOL, refined_solve
from pdcouple.numeric.residual import dd_rhs
from pdcouple.numeric.segmented import SegmentedLU, uses_segmented
from pdcouple.numeric.solve import solve

from .kernels import kernel
from .loads import NodalData, nodal_data, precision
from .model import Discretization, Geometry, Problem, SolverOptions, geometry


def _assemble(problem: Problem, disc: Discretization, geo: Geometry, data: NodalData, options: SolverOptions):
    mod = kernel(disc.method, problem.bc, disc.m, disc.kernel_variant, problem.patch_count(disc.method))
    return assemble(mod, geo.sizes, disc.h, data.E, data.fb, data.g, data.u0, data.ul, options.arithmetic,
                    disc.kappa_factor if disc.method != "FDM" else 1)


def _dd_modulus(data: NodalData):
    """The modulus the double-double residuals use: the exact constant, or the nodal E_k as (hi, lo)."""
    return data.E_dd if data.E_dd is not None else data.E


def _factor_and_solve(system, options: SolverOptions, keep_factors: bool, need_solution: bool, progress=None):
    """(lu, x): float LU factors (SegmentedLU, or None for small or tridiagonal systems) when kept,
    and the solution in the unknowns' order (None when only the factors were wanted).
    ``progress(done, total)`` is called during exact and mpmath eliminations."""
    if keep_factors and options.arithmetic == "float64" and uses_segmented(system.ab, system.lower, system.upper):
        lu = SegmentedLU(system.ab, system.lower, system.upper)
        return lu, (lu.solve(system.rhs) if need_solution else None)
    return None, solve(system, progress=progress)


def solve_on_grid(problem: Problem, disc: Discretization, options: SolverOptions, data: NodalData,
                  flux: bool = False):
    """The method's float solution on the grid nodes (no Δ), from nodal data already built; with
    ``flux`` the pair (u, u₁) of numeric.solve.solve_flux_float (finite-difference runs in flux
    form, refinement in difference form; u₁ the iterate before its last step)."""
    from pdcouple.numeric.solve import solve_flux_float
    geo = geometry(problem, disc, options)
    system = _assemble(problem, disc, geo, data, options)
    if flux:
        x, x0 = solve_flux_float(system)
        return system.to_grid(x), system.to_grid(x0)
    _, x = _factor_and_solve(system, options, keep_factors=False, need_solution=True)
    return system.to_grid(x)


class Reference:
    """The FDM solution on one grid (shared by all methods with the same grid, BC and data).

    In float64 ``u`` is the refined solution (double-double ``u + u_lo`` solves the FDM system
    with its exact coefficients to its noise floor); ``u_naive`` is the plain float64 solve, kept
    for the naive Δ. The refinement is lazy: the first access to ``u``, ``u_lo``, ``u_dd`` or
    ``refinement`` runs it (``timings["refine"]``), so the naive Δ never pays for it.
    In exact and mpmath arithmetic ``u_lo`` and ``u_naive`` are None.
    """

    def __init__(self, geo: Geometry, data: NodalData, u, timings: dict, refine=None):
        self.geometry, self.data, self.timings = geo, data, timings
        self._u, self._u_lo, self._refinement, self._refine = u, None, None, refine
        self.u_naive = u if refine is not None else None

    @property
    def refined(self) -> bool:
        return self._refine is None

    def ensure_refined(self) -> float:
        """Run the pending refinement; return the seconds it took (0 when already done)."""
        if self._refine is None:
            return 0.0
        t0 = time.perf_counter()
        self._u, self._u_lo, self._refinement = self._refine()
        self._refine = None
        self.timings["refine"] = elapsed = time.perf_counter() - t0
        return elapsed

    @property
    def u(self) -> np.ndarray:
        self.ensure_refined()
        return self._u

    @property
    def u_lo(self) -> np.ndarray | None:
        self.ensure_refined()
        return self._u_lo

    @property
    def refinement(self) -> dict | None:
        self.ensure_refined()
        return self._refinement

    @property
    def u_dd(self) -> tuple[np.ndarray, np.ndarray]:
        return self.u, self.u_lo if self.u_lo is not None else np.zeros(len(self.u))

    def __repr__(self) -> str:
        return f"Reference(sizes={self.geometry.sizes}, refined={self.refined})"


def reference_discretization(h: Fraction, options: SolverOptions, m: int = 1) -> Discretization:
    """The reference's discretization on the grid of spacing ``h``: FDM, or PD with m = δ/h (its horizon
    is the method's δ = m h, docs/discretization.md)."""
    if options.reference == "PD":
        return Discretization(method="PD", delta=h * m, m=m)
    return Discretization(method="FDM", delta=h, m=1)


def solve_reference(problem: Problem, h: Fraction, options: SolverOptions, progress=None, m: int = 1) -> Reference:
    """The reference solution of ``problem`` on the grid of spacing ``h`` (``options.reference``:
    FDM, or PD with horizon m h)."""
    disc = reference_discretization(h, options, m)
    geo = geometry(problem, disc, options)
    timings: dict = {}
    with precision(options):
        t0 = time.perf_counter()
        data = nodal_data(problem, h, geo.n, options)
        t1 = time.perf_counter()
        system = _assemble(problem, disc, geo, data, options)
        t2 = time.perf_counter()
        lu, x0 = _factor_and_solve(system, options, keep_factors=options.arithmetic == "float64", need_solution=True,
                                   progress=progress)
        u = system.to_grid(x0)
        timings.update(loads=t1 - t0, assemble=t2 - t1, solve=time.perf_counter() - t2)
    if options.arithmetic != "float64":
        return Reference(geo, data, u, timings)

    def refine():
        ref = refined_solve(system.kernel, geo.sizes, h, _dd_modulus(data), 1, system.ab,
                            dd_rhs(system.kernel, geo.sizes, data.fb, data.g, data.u0, data.ul), lu=lu, x0=x0,
                            tol=REFERENCE_TOL, overwrite_ab=True, estimate_noise=True)
        hi, lo = two_sum(system.to_grid(ref.hi), system.to_grid(ref.lo))
        return hi, lo, ref.info()

    return Reference(geo, data, u, timings, refine)


@dataclass
class Solved:
    """A solved (problem, discretization, options): Δ on the grid, Δ_max, the error against u."""

    problem: Problem
    disc: Discretization
    options: SolverOptions
    geometry: Geometry
    dofs: int
    x: np.ndarray
    u_cm: np.ndarray
    u_fdm: np.ndarray
    delta: np.ndarray
    delta_max: object
    index_at_max: int
    max_error: object
    max_abs_delta: object = 0
    timings: dict = field(default_factory=dict)
    refinement: dict | None = None

    @property
    def h(self) -> Fraction:
        return self.disc.h

    def record(self) -> dict:
        """The JSON record of ``pdcouple solve`` for this case (:func:`pdcouple.records.case_record`)."""
        from .records import case_record
        return case_record(self)

    @property
    def x_at_delta_max(self) -> Fraction:
        return self.index_at_max * self.disc.h

    @property
    def converged(self) -> bool | None:
        """Whether every refinement Δ depends on converged (None when Δ was not refined)."""
        if self.refinement is None:
            return None
        reference = self.refinement.get("reference") or {}
        return bool(self.refinement.get("converged", False)) and bool(reference.get("converged", True))


def _stable(problem, disc, geo, system, reference: Reference, timings: dict, lu):
    """Δ by the correction D = U − P u_FDM (numeric.delta.stable_delta), and u_CM = u_FDM + Δ."""
    t0 = time.perf_counter()
    d, ref = stable_delta(system.kernel, geo.sizes, disc.h, _dd_modulus(reference.data), disc.kappa_factor, system.ab,
                          dd_rhs(system.kernel, geo.sizes, reference.data.fb, reference.data.g,
                                 reference.data.u0, reference.data.ul),
                          reference.u_dd, lu=lu, overwrite_ab=True, reference_error=reference.refinement["error"])
    timings["refine"] = time.perf_counter() - t0
    info = ref.info()
    info["reference"] = reference.refinement
    return d, reference.u + (reference.u_lo + d), info


def run(problem: Problem, disc: Discretization, options: SolverOptions, reference: Reference | None = None,
        progress=None) -> Solved:
    """Solve one combination; ``reference`` (from :func:`solve_reference`, same h) is reused when given.
    ``progress(done, total)`` reports the rows eliminated by an exact or mpmath solve."""
    start = time.perf_counter()
    geo = geometry(problem, disc, options)
    timings: dict = {}
    if reference is None:
        reference = solve_reference(problem, disc.h, options, progress, disc.m)
        timings.update({f"reference_{k}": v for k, v in reference.timings.items()})
    info = None
    stable_path = options.arithmetic == "float64" and options.delta_method == "stable"
    with precision(options):
        if stable_path:
            pending = reference.ensure_refined()
            if pending:
                timings["reference_refine"] = timings.get("reference_refine", 0.0) + pending
        t0 = time.perf_counter()
        system = _assemble(problem, disc, geo, reference.data, options)
        t1 = time.perf_counter()
        lu, x = _factor_and_solve(system, options, keep_factors=stable_path, need_solution=not stable_path,
                                  progress=progress)
        timings.update(assemble=t1 - t0, solve=time.perf_counter() - t1)
        u_fdm = reference.u_naive if options.delta_method == "naive" and reference.u_naive is not None else None
        t0 = time.perf_counter()
        if stable_path:
            d, u_cm, info = _stable(problem, disc, geo, system, reference, timings, lu)
        else:
            u_cm = system.to_grid(x)
            u_fdm = reference.u if u_fdm is None else u_fdm
            d = difference(u_cm, u_fdm)
        dmax, imax = signed_max(d)
        err = max_abs(u_cm - reference.data.u) if reference.data.u is not None else None
        largest = max_abs(d)
        timings["delta"] = time.perf_counter() - t0
    timings["total"] = time.perf_counter() - start
    return Solved(problem, disc, options, geo, system.size, reference.data.x, u_cm,
                  reference.u if u_fdm is None else u_fdm, d, dmax, imax, err, largest, timings, info)
