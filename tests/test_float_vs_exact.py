"""The float64 path agrees with the exact path, within a bound tied to machine epsilon.

The bound: a backward-stable banded LU gives a forward error ‖ΔU‖ ≤ c · eps · κ(A) · ‖U‖ for a
modest constant c; Δ = u_CM − u_FDM then carries the errors of both solves, so
|Δ_max,float − Δ_max,exact| ≤ c · eps · (κ(A_CM) + κ(A_FDM)) · ‖u‖_∞ with c = 10, and κ the 2-norm
condition number computed densely (these are small systems).
"""
from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

from paper_cases import changed, grid_sizes, paper_case, solve
from pdcouple.kernels import kernel
from pdcouple.numeric.assemble import assemble

EPS = np.finfo(float).eps


def _cond(case, method):
    case = changed(case, method=method)
    shape = grid_sizes(case)
    p, d = case.problem, case.disc
    system = assemble(kernel(method, p.bc, d.m, d.kernel_variant), shape, d.h, p.E, np.zeros(sum(shape) + 1))
    return np.linalg.cond(system.dense())


@pytest.mark.parametrize("method,variant", [("MDCM", "text"), ("MSCM", "text"), ("MSCM", "published"),
                                            ("MSCM", "table3"), ("VHCM", "text")])
@pytest.mark.parametrize("bc", ["mixed", "dirichlet"])
@pytest.mark.parametrize("inv_delta,m", [(8, 2), (8, 8), (16, 4)])
def test_float_matches_exact(method, variant, bc, inv_delta, m):
    case = paper_case(method, bc, Fraction(1, inv_delta), m, variant)
    floating = solve(case)
    exact = solve(changed(case, arithmetic="exact"))
    bound = 10 * EPS * (_cond(case, method) + _cond(case, "FDM")) * np.max(np.abs(floating.u_fdm))
    assert abs(floating.delta_max - float(exact.delta_max)) <= bound
    assert np.max(np.abs(floating.delta - np.array(exact.delta, dtype=float))) <= bound
