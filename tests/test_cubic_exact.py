"""Degree of precision three, proven in exact rational arithmetic.

For every method and every MSCM variant of ``pdcouple.symbolic.vocabulary.VARIANTS`` (``text``,
``published`` and ``table3``), m from 1 to 8, both boundary conditions, the exact solve reproduces a
cubic manufactured solution at every node exactly: u_CM − u == 0 as rationals, no tolerance. The
paper's cubic cases (eq. 63 and, with its irrational factor 2/(3√3) removed so that the data are
rational, eq. 64) and hypothesis-drawn random rational configurations.
"""
from __future__ import annotations

from fractions import Fraction

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from paper_cases import paper_case, solve
from pdcouple.model import Case
from pdcouple.symbolic.errors import InputError
from pdcouple.symbolic.manufactured import manufactured
from pdcouple.symbolic.vocabulary import VARIANTS

LAYOUTS = [("MDCM", "text")] + [("MSCM", variant) for variant in VARIANTS] + [("VHCM", "text")]
CUBICS = {"mixed": "x**3", "dirichlet": "x*(3-2*x)*(3-x)"}


def test_every_variant_is_covered():
    assert {v for method, v in LAYOUTS if method == "MSCM"} == set(VARIANTS) and "table3" in VARIANTS


def _assert_reproduced(case: Case):
    result = solve(case)
    assert result.disc.variant == case.disc.variant
    man = manufactured(case.problem.solution, case.problem.E)
    u = man.exact(man.u)
    assert all(v == u(k * case.disc.h) for k, v in enumerate(result.u_cm))
    assert all(d == 0 for d in result.delta)
    assert result.delta_max == 0 and result.max_error == 0


@pytest.mark.parametrize("method,variant", LAYOUTS)
@pytest.mark.parametrize("bc", ["mixed", "dirichlet"])
@pytest.mark.parametrize("m", range(1, 9))
def test_paper_cubics_exact(method, variant, bc, m):
    _assert_reproduced(paper_case(method, bc, Fraction(1, 4), m, variant, solution=CUBICS[bc], arithmetic="exact"))


@pytest.mark.parametrize("method,variant", LAYOUTS)
@pytest.mark.parametrize("bc", ["mixed", "dirichlet"])
@pytest.mark.parametrize("m", [3, 4, 8])
def test_overlaps_touching_the_ends_exact(method, variant, bc, m):
    """a = δ and b = ℓ − δ: the one-sided FD stress windows shift into the bar, still exact."""
    delta = Fraction(1, 4)
    _assert_reproduced(paper_case(method, bc, delta, m, variant, a=delta, b=3 - delta, solution=CUBICS[bc],
                                  arithmetic="exact"))


@pytest.mark.parametrize("bc", ["mixed", "dirichlet"])
@pytest.mark.parametrize("m", range(1, 9))
def test_pd_whole_bar_cubics_exact(bc, m):
    """PD on the whole bar (docs/discretization.md): every node stencil has degree of precision three and the
    boundary rows are the FDM's, so a cubic is reproduced at every node."""
    _assert_reproduced(paper_case("PD", bc, Fraction(1, 4), m, solution=CUBICS[bc], arithmetic="exact"))


def test_fdm_reference_is_exact_for_cubics():
    case = paper_case("FDM", "mixed", Fraction(1, 4), 3, solution="x**3 - x/7 + 2", arithmetic="exact")
    result = solve(case)
    assert result.max_error == 0


@pytest.mark.parametrize("method,variant", LAYOUTS)
def test_quartic_is_not_reproduced(method, variant):
    """The check can fail: a quartic gives a nonzero exact Δ."""
    case = paper_case(method, "mixed", Fraction(1, 4), 4, variant, solution="x**4", arithmetic="exact")
    result = solve(case)
    assert result.delta_max > 0 and result.max_error > 0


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
    return paper_case(method, bc, m * h, m, variant, length=(n1 + nd + n2) * h, a=n1 * h, b=(n1 + nd) * h,
                      solution=solution, E=E, arithmetic="exact")


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(configurations())
def test_random_rational_cubics_exact(case):
    try:
        _assert_reproduced(case)
    except InputError as exc:
        pytest.fail(f"valid configuration rejected: {exc}")
