"""The smallest horizon of the stability study, δ = 1/2048 at m = 8, in the default suite.

One case per method, variant and boundary condition: Δ_max of the default (cancellation-safe)
float path within 1e-8 relative of the exact-residual reference, pointwise Δ too. The full sweep
(δ = 1/512 .. 1/2048, m = 2, 4, 8) is in tests/test_stability.py under the ``slow`` mark.
"""
from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

from paper_cases import paper_case, solve
from test_stability import BCS, VARIANTS, exact_refined


@pytest.mark.parametrize("method,variant", VARIANTS)
@pytest.mark.parametrize("bc", BCS)
def test_stable_delta_max_at_delta_1_over_2048(method, variant, bc):
    case = paper_case(method, bc, Fraction(1, 2048), 8, variant)
    values, dmax = exact_refined(case)
    result = solve(case)
    assert result.refinement["converged"]
    assert abs(float(result.delta_max) - float(dmax)) <= 1e-8 * abs(float(dmax))
    assert np.max(np.abs(result.delta - values)) <= 1e-8 * abs(dmax)
