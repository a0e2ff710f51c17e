"""Exact Taylor expansions (symbolic/taylor.py): eqs. (5)-(11) and the stencils' modified equations."""
import sympy as sp
import pytest

from pdcouple.symbolic.expressions import delta, x
from pdcouple.symbolic.stencils import central_second, h, one_sided_first, pd_trapezoid, u
from pdcouple.symbolic.taylor import (E, OPERATORS, coefficients, derivative, discrete_source_coefficient, expansion_of,
                             pd_coefficient, pd_continuous, pd_stencil_coefficient, render, stencil_expansion,
                             stress)

q = sp.Symbol("q", real=True)


def test_general_coefficient_values():
    assert [pd_coefficient(k) for k in range(1, 5)] == [1, sp.Rational(1, 24), sp.Rational(1, 1080),
                                                        sp.Rational(1, 80640)]


def test_pd_continuous_every_term_matches_general_coefficient():
    exp = pd_continuous(12)
    for k in range(1, 8):
        assert sp.expand(exp.coefficient(2 * k) - E * pd_coefficient(k) * delta ** (2 * k - 2)) == 0
        assert exp.coefficient(2 * k - 1) == 0
    assert exp.remainder == 14


def test_pd_continuous_on_a_polynomial_is_exact():
    """The truncated series is the exact integral of eq. (5) for a degree-8 polynomial."""
    y = sp.Symbol("y", real=True)
    poly = 3 * x ** 8 - x ** 5 + 2 * x ** 4 - 7 * x + 1
    kappa = 2 * E / delta ** 2
    diff = sp.cancel((poly.subs(x, y) - poly) / (y - x))
    exact = sp.integrate(kappa * diff, (y, x, x + delta)) - sp.integrate(kappa * diff, (y, x - delta, x))
    series = sum(c * sp.diff(poly, x, k) for k, c in pd_continuous(8).terms)
    assert sp.expand(exact - series) == 0


def test_eq7_misprint_u_triple_prime_should_be_fourth_derivative():
    """Eq. (7) prints (δ²/24) u''' ; the derivation gives (δ²/24) u'''' and no odd derivatives."""
    exp = pd_continuous(4)
    assert exp.coefficient(3) == 0
    assert sp.expand(exp.coefficient(4) / E) == delta ** 2 / 24
    assert sp.expand(exp.coefficient(2) - 2 * E / delta ** 2 * delta ** 2 / 2) == 0  # κδ²/2 = E, eq. (9)


def test_sigma_plus_series():
    """σ+ = E Σ c_k δ^(2k-2) u^(2k-1): eq. (10)'s claim Eu' + Eδ²/24 u''' + O(δ³) holds; the δ³ term is 0."""
    exp = stress("plus", 8)
    for k in range(1, 5):
        assert sp.expand(exp.coefficient(2 * k - 1) - E * pd_coefficient(k) * delta ** (2 * k - 2)) == 0
        assert exp.coefficient(2 * k) == 0


def test_sigma_minus_as_meant_equals_sigma_plus():
    assert stress("minus", 8).terms == stress("plus", 8).terms


def test_sigma_minus_printed_limits_lose_precision():
    """Eq. (10) with upper limit z - δ read literally has an -Eδ u'' term: degree of precision one."""
    exp = stress("minus-printed", 4)
    assert sp.expand(exp.coefficient(2)) == -E * delta
    assert sp.expand(exp.coefficient(3)) == 13 * E * delta ** 2 / 24


def _stress_of(poly, reading="plus"):
    return sp.expand(sum(c * sp.diff(poly, x, k) for k, c in stress(reading, 10).terms))


def test_eq11_corrected_reading_has_degree_of_precision_four():
    """σ - κδ⁴/48 u''' (eq. 11 without the factor δ/2) returns E u' exactly for quartics."""
    exp = stress("plus", 10, corrected=True)
    assert exp.coefficient(3) == 0
    for poly in (x, x ** 2, x ** 3, 5 * x ** 4 - x):
        assert sp.expand(sum(c * sp.diff(poly, x, k) for k, c in exp.terms) - E * sp.diff(poly, x)) == 0
    assert sp.expand(sum(c * sp.diff(x ** 5, x, k) for k, c in exp.terms) - E * sp.diff(x ** 5, x)) != 0


def test_eq11_printed_reading_is_inconsistent():
    """With the printed prefactor δ/2 even u = x gives (δ/2) E, not E: that reading cannot be meant."""
    printed = delta / 2 * _stress_of(x)  # the correction term -κδ⁴/48 u''' vanishes for u = x
    assert sp.expand(printed - E) != 0
    assert sp.expand(printed) == E * delta / 2


def test_stress_exact_double_integral_for_a_quartic():
    """Cross-check σ+ against direct integration of eq. (10) for u = x⁴ at x = 0."""
    y, z = sp.symbols("y z", real=True)
    kappa = 2 * E / delta ** 2
    integrand = kappa * sp.cancel((y ** 4 - z ** 4) / (y - z))
    direct = sp.integrate(sp.integrate(integrand, (y, 0, z + delta)), (z, -delta, 0))
    assert sp.expand(direct - _stress_of(x ** 4).subs(x, 0)) == 0


def test_pd_stencil_coefficient_matches_stencil_moments():
    for qq in range(1, 7):
        exp = stencil_expansion(pd_trapezoid(qq), 10)
        for k in range(1, 6):
            assert exp.coefficient(2 * k) == pd_stencil_coefficient(k).subs(q, qq) * h ** (2 * k - 2)


def test_pd_stencil_known_forms():
    assert pd_stencil_coefficient(2) == (q ** 2 + 1) / 24
    assert pd_stencil_coefficient(1) == 1
    assert stencil_expansion(pd_trapezoid(2), 2, m=2).coefficient(4) == 5 * delta ** 2 / 96


def test_discrete_source_is_pd_minus_fd():
    """h²(A_2(m) - A_2(1)) = (m² - 1) h²/24 = (1 - 1/m²) δ²/24 for δ = m h."""
    m = sp.Symbol("m", positive=True)
    assert sp.expand(discrete_source_coefficient(2, m * h, h) - (m ** 2 - 1) * h ** 2 / 24) == 0
    for k in range(2, 5):
        assert discrete_source_coefficient(k, h, h) == 0  # q = 1 is the FD Laplacian (eq. 54)
    fd = stencil_expansion(central_second(), 8)
    pd = stencil_expansion(pd_trapezoid(3), 8)
    for k in range(2, 5):
        assert sp.expand(pd.coefficient(2 * k) - fd.coefficient(2 * k) - discrete_source_coefficient(k, 3 * h, h)) == 0


def test_fd_stencils_modified_equations():
    assert stencil_expansion(central_second(), 4).terms == ((2, 1), (4, h ** 2 / 12), (6, h ** 4 / 360))
    fwd, bwd = stencil_expansion(one_sided_first("forward"), 3), stencil_expansion(one_sided_first("backward"), 3)
    assert fwd.coefficient(4) == h ** 3 / 4 and bwd.coefficient(4) == -h ** 3 / 4


def test_coefficients_roundtrip():
    expr = 3 * derivative(4) * h ** 2 + derivative(2) - u(x)
    assert coefficients(expr) == {0: -1, 2: 1, 4: 3 * h ** 2}


@pytest.mark.parametrize("name", sorted(OPERATORS))
def test_every_operator_renders(name):
    text = render(name, 4, m=4, horizon_nodes=3)
    assert "= " in text and "O(" in text


def test_render_pd_stencil_m4():
    text = str(expansion_of("pd", 6, m=4))
    assert text.startswith("pd_trapezoid(q=4)[u] = u'' + 17*delta**2/384*u''''")
    assert "O(delta**8)" in text
