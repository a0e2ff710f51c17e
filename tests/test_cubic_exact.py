"""Degree of precision three, proven in exact rational arithmetic.

For every method and variant, m from 1 to 8, both boundary conditions, the exact solve reproduces a
cubic manufactured solution at every node exactly: u_CM − u == 0 as rationals, no tolerance. The
paper's cubic cases (eq. 63 and, with its irrational factor 2/(3√3) removed so that the data are
rational, eq. 64) and hypothesis-drawn random rational configurations.
"""
from __future__ import annotations

from fractions import Fraction

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pdcouple.cases import Case, run_case
from pdcouple.symbolic.errors import InputError
from pdcouple.symbolic.manufactured import manufactured

LAYOUTS = [("MDCM", "text"), ("MSCM", "text"), ("MSCM", "published"), ("VHCM", "text")]
CUBICS = {"mixed": "x**3", "dirichlet": "x*(3-2*x)*(3-x)"}


def _assert_reproduced(case: Case):
    result = run_case(case)
    u = manufactured(case.solution, case.E).exact(manufactured(case.solution, case.E).u)
    assert all(v == u(k * case.h) for k, v in enumerate(result.u_cm))
    assert all(d == 0 for d in result.delta)
    assert result.delta_max == 0 and result.max_error == 0


@pytest.mark.parametrize("method,variant", LAYOUTS)
@pytest.mark.parametrize("bc", ["mixed", "dirichlet"])
@pytest.mark.parametrize("m", range(1, 9))
def test_paper_cubics_exact(method, variant, bc, m):
    _assert_reproduced(Case(method, bc, Fraction(3), Fraction(1), Fraction(2), Fraction(1, 4), m, CUBICS[bc],
                            variant=variant, arithmetic="exact"))


@pytest.mark.parametrize("method,variant", LAYOUTS)
@pytest.mark.parametrize("bc", ["mixed", "dirichlet"])
@pytest.mark.parametrize("m", [3, 4, 8])
def test_overlaps_touching_the_ends_exact(method, variant, bc, m):
    """a = δ and b = ℓ − δ: the one-sided FD stress windows shift into the bar, still exact."""
    delta = Fraction(1, 4)
    _assert_reproduced(Case(method, bc, Fraction(3), delta, 3 - delta, delta, m, CUBICS[bc],
                            variant=variant, arithmetic="exact"))


def test_fdm_reference_is_exact_for_cubics():
    case = Case("FDM", "mixed", Fraction(3), Fraction(1), Fraction(2), Fraction(1, 4), 3, "x**3 - x/7 + 2",
                arithmetic="exact")
    result = run_case(case)
    assert result.max_error == 0


def test_quartic_is_not_reproduced():
    """The check can fail: a quartic gives a nonzero exact Δ."""
    case = Case("MSCM", "mixed", Fraction(3), Fraction(1), Fraction(2), Fraction(1, 4), 2, "x**4",
                arithmetic="exact")
    assert run_case(case).delta_max > 0


@st.composite
def configurations(draw):
    method, variant = draw(st.sampled_from(LAYOUTS))
    bc = draw(st.sampled_from(["mixed", "dirichlet"]))
    m = draw(st.integers(1, 8))
    h = Fraction(1, draw(st.integers(1, 7))) * Fraction(draw(st.integers(1, 3)), draw(st.integers(1, 3)))
    need = max(m, 3)
    n1 = draw(st.integers(need, need + 6))
    nd = draw(st.integers(3, 12))
    n2 = draw(st.integers(need, need + 6))
    coeffs = [Fraction(draw(st.integers(-9, 9)), draw(st.integers(1, 9))) for _ in range(4)]
    solution = " + ".join(f"({c.numerator}/{c.denominator})*x**{p}" for p, c in enumerate(coeffs))
    E = Fraction(draw(st.integers(1, 50)), draw(st.integers(1, 7)))
    return Case(method, bc, (n1 + nd + n2) * h, n1 * h, (n1 + nd) * h, m * h, m, solution, E,
                variant=variant, arithmetic="exact")


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(configurations())
def test_random_rational_cubics_exact(case):
    try:
        _assert_reproduced(case)
    except InputError as exc:
        pytest.fail(f"valid configuration rejected: {exc}")
