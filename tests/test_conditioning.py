"""pdcouple.numeric.conditioning: the scalable 2-norm estimate
against the dense SVD on small N, with and without equilibration, and the fitted growth exponents.
"""
from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

from pdcouple.numeric.assemble import assemble
from pdcouple.numeric.conditioning import cond2, cond2_dense, cond2_estimate, condition_numbers, equilibrate, loglog_slope
from paper_cases import grid_sizes, paper_case
from pdcouple.kernels import kernel

VARIANTS = (("FDM", "text"), ("MDCM", "text"), ("MSCM", "text"), ("MSCM", "published"), ("MSCM", "table3"),
            ("VHCM", "text"))


def matrix(method, variant, bc, delta, m):
    case = paper_case(method, bc, delta, m, variant)
    sizes = grid_sizes(case)
    return assemble(kernel(method, bc, m, variant), sizes, case.disc.h, case.problem.E,
                    np.zeros(sum(sizes) + 1)).sparse()


@pytest.mark.parametrize("method,variant", VARIANTS)
@pytest.mark.parametrize("bc", ["mixed", "dirichlet"])
@pytest.mark.parametrize("delta,m", [(Fraction(1, 8), 2), (Fraction(1, 16), 4)])
def test_estimate_matches_dense(method, variant, bc, delta, m):
    A = matrix(method, variant, bc, delta, m)
    for M in (A, equilibrate(A)):
        dense = cond2_dense(M)
        assert cond2_estimate(M) == pytest.approx(dense, rel=1e-6)


def test_equilibration_scales_rows_and_columns_to_unit_max_norm():
    B = abs(equilibrate(matrix("MDCM", "text", "mixed", Fraction(1, 16), 4)))
    assert np.all(B.max(axis=1).toarray().ravel() <= 1.0 + 1e-15)
    assert np.allclose(B.max(axis=0).toarray().ravel(), 1.0, rtol=1e-15)


def test_condition_numbers_switches_to_the_estimate():
    A = matrix("MSCM", "text", "mixed", Fraction(1, 16), 2)
    small = condition_numbers(A, dense_max=10 ** 6)
    large = condition_numbers(A, dense_max=10)
    assert small["how"] == "dense" and large["how"] == "estimate"
    assert large["paper"] == pytest.approx(small["paper"], rel=1e-6)
    assert large["equilibrated"] == pytest.approx(small["equilibrated"], rel=1e-6)
    assert cond2(A, dense_max=10)[1] == "estimate"


@pytest.mark.parametrize("method,variant", VARIANTS)
def test_growth_exponents(method, variant):
    """Cond ≈ C h^p with p between -2 and -4 for every method, as Figure 15 shows (m = 2)."""
    deltas = [Fraction(1, 8), Fraction(1, 16), Fraction(1, 32), Fraction(1, 64)]
    hs = [float(d / 2) for d in deltas]
    conds = [cond2_estimate(matrix(method, variant, "mixed", d, 2)) for d in deltas]
    p = loglog_slope(hs, conds)
    assert -4.0 <= p <= -1.9
    assert conds == sorted(conds)


def test_loglog_slope_on_known_data():
    hs = [1 / 8, 1 / 16, 1 / 32]
    assert loglog_slope(hs, [h ** -2.5 * 7 for h in hs]) == pytest.approx(-2.5)
    assert loglog_slope([1.0], [2.0]) is None
