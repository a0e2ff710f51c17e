"""The float64 solve in flux form (numeric.solve.solve_flux_float): finite-difference runs held by their
fluxes, refinement with the residual in difference form. It must give the coupled solution to the
accuracy of the cancellation-safe path, reproduce cubics to rounding, and agree with the plain
banded solve where both are accurate; the assembly's extents must cover every nonzero of the band."""
from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
import scipy.linalg

from pdcouple import model
from pdcouple.loads import nodal_data
from pdcouple.numeric.segmented import SegmentedLU, _FluxChain
from pdcouple.numeric.solve import solve_flux_float
from pdcouple.pipeline import _assemble, run, solve_on_grid, solve_reference

DIP = "1 - (1/2)*exp(-400*(x - 17/10)**2)"


def _system(method, bc, m, p, E="1", patches=((Fraction(3, 2), Fraction(2)),), solution=None, body_force="0",
            traction=1):
    kwargs = {"solution": solution} if solution else {"body_force": body_force,
                                                      "traction": traction if bc == "mixed" else None}
    problem = model.make_problem(length=3, bc=bc, E=E, patches=patches if method not in ("FDM", "PD") else None,
                                 **kwargs)
    disc = model.make_discretization(method=method, delta=Fraction(m, p), m=m)
    options = model.SolverOptions(delta_method="naive")
    data = nodal_data(problem, disc.h, 3 * p, options)
    return problem, disc, _assemble(problem, disc, model.geometry(problem, disc, options), data, options)


@pytest.mark.parametrize("method", ["MSCM", "MDCM", "VHCM", "FDM", "PD"])
@pytest.mark.parametrize("bc", ["mixed", "dirichlet"])
@pytest.mark.parametrize("m", [1, 2, 4, 8])
def test_extents_hold_every_nonzero_of_the_band(method, bc, m):
    if method == "FDM" and m > 1:
        pytest.skip("FDM has m = 1")
    _, _, system = _system(method, bc, m, 16 * m, E=DIP)
    covered = np.zeros(system.ab.shape, dtype=bool)
    for d, spans in enumerate(system.extents):
        for j0, j1 in spans:
            covered[d, j0:j1] = True
    assert not np.any((system.ab != 0) & ~covered)


@pytest.mark.parametrize("method", ["MSCM", "MDCM", "VHCM"])
@pytest.mark.parametrize("bc", ["mixed", "dirichlet"])
def test_the_coupled_solve_has_the_accuracy_of_the_cancellation_safe_path(method, bc):
    """50 000 unknowns, E(x) with a dip at the patch: u from solve_flux_float against u_CM of the
    cancellation-safe path (double-double residuals with the exact coefficients); the plain float
    solve of the same system is worse by orders of magnitude."""
    problem, disc, system = _system(method, bc, 8, 16000, E=DIP, patches=((Fraction(13, 8), Fraction(15, 8)),),
                                    body_force="0" if bc == "mixed" else "1")
    x, previous = solve_flux_float(system)
    u = system.to_grid(x)
    options = model.SolverOptions(reference="PD")
    solved = run(problem, disc, options, reference=solve_reference(problem, disc.h, options, m=disc.m))
    error = np.max(np.abs(u - solved.u_cm))
    plain = np.max(np.abs(system.to_grid(scipy.linalg.solve_banded((system.lower, system.upper), system.ab,
                                                                   system.rhs)) - solved.u_cm))
    assert error <= 64 * np.finfo(float).eps * np.max(np.abs(u))
    assert plain > 100 * error
    assert np.max(np.abs(system.to_grid(previous) - u)) <= 64 * np.finfo(float).eps * np.max(np.abs(u))


@pytest.mark.parametrize("method,bc", [("MSCM", "mixed"), ("MDCM", "dirichlet"), ("VHCM", "mixed"), ("FDM", "dirichlet")])
def test_cubics_are_reproduced_to_rounding_at_two_hundred_thousand_unknowns(method, bc):
    """Degree of precision three: u = cubic is the discrete solution on the grid, so what is left is the
    solver's rounding; with a body force the runs carry particular solutions."""
    solution = "x**3/5 - x**2/3 + x/2 + 1/7"
    _, _, system = _system(method, bc, 4, 66668, solution=solution)
    x, _ = solve_flux_float(system)
    u = system.to_grid(x)
    xs = np.arange(u.size) * (3 / (u.size - 1))
    exact = xs ** 3 / 5 - xs ** 2 / 3 + xs / 2 + 1 / 7
    assert np.max(np.abs(u - exact)) <= 1e-13


def test_runs_that_are_not_flux_differences_keep_their_lu_factors():
    """A symmetric tridiagonal run whose row sums are not zero (a spring to the ground) is not a chain of
    flux differences: it is factored as before, and the solve agrees with LAPACK's banded solve."""
    rng = np.random.default_rng(3)
    n, lower, upper = 3000, 3, 3
    ab = np.zeros((lower + upper + 1, n))
    ab[upper] = 4.0
    ab[upper - 1, 1:] = ab[upper + 1, :-1] = -1.0
    for d in range(lower + upper + 1):                          # a wide core in the middle
        ab[d, 1400:1600] += 0.1 * rng.standard_normal(200) if d != upper else 0.0
    lu = SegmentedLU(ab, lower, upper, flux=True)
    assert lu.runs and not any(isinstance(run[2], _FluxChain) for run in lu.runs)
    b = rng.standard_normal(n)
    assert np.allclose(lu.solve(b), scipy.linalg.solve_banded((lower, upper), ab, b), rtol=1e-12, atol=1e-12)


def test_flux_runs_are_used_and_agree_with_lapack_on_a_small_coupled_system():
    problem, disc, system = _system("MSCM", "mixed", 4, 400, E=DIP)
    lu = SegmentedLU(system.ab, system.lower, system.upper, system.extents, flux=True)
    assert sum(isinstance(run[2], _FluxChain) for run in lu.runs) == 2
    b = np.random.default_rng(5).standard_normal(system.size)
    reference = scipy.linalg.solve_banded((system.lower, system.upper), system.ab, b)
    assert np.allclose(lu.solve(b), reference, rtol=1e-9, atol=1e-9 * np.max(np.abs(reference)))
    refined = lu.refine(system.ab, b, lu.solve(b))
    assert np.max(np.abs(refined - reference)) <= 1e-10 * np.max(np.abs(reference))


def test_solve_on_grid_in_flux_form_matches_the_plain_solve_where_both_are_accurate():
    problem, disc, system = _system("VHCM", "dirichlet", 2, 64, E="1 + x/3")
    options = model.SolverOptions(delta_method="naive")
    data = nodal_data(problem, disc.h, 3 * 64, options)
    u, previous = solve_on_grid(problem, disc, options, data, flux=True)
    plain = solve_on_grid(problem, disc, options, data)
    assert np.allclose(u, plain, rtol=1e-12, atol=1e-13) and np.allclose(previous, u, rtol=1e-12, atol=1e-13)
