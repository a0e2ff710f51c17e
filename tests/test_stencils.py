"""Stencils: weights derived by Taylor conditions, orders and error terms computed (level 1–2)."""
from __future__ import annotations

import sympy as sp

from pdcouple.symbolic.expressions import x
from pdcouple.symbolic.stencils import central_second, finite_difference, h, one_sided_first, pd_trapezoid, u


def test_central_second_difference():
    s = central_second()
    assert s.offsets == (-1, 0, 1) and s.weights == (1, -2, 1)
    assert s.order == 2
    assert sp.expand(s.error - h**2 / 12 * sp.Derivative(u(x), (x, 4))) == 0


def test_one_sided_stencils_match_eqs_39_61():
    back = one_sided_first("backward")
    fwd = one_sided_first("forward")
    assert tuple(6 * w for w in back.weights) == (-2, 9, -18, 11)   # eq. (39)
    assert tuple(6 * w for w in fwd.weights) == (-11, 18, -9, 2)    # eq. (61)
    assert back.order == fwd.order == 3 and back.degree_of_precision == 3
    assert sp.expand(fwd.error + back.error) == 0


def test_pd_trapezoid_m2_is_eq_36():
    s = pd_trapezoid(2)
    assert tuple(8 * w for w in s.weights) == (1, 4, -10, 4, 1)
    assert pd_trapezoid(1).weights == central_second().weights      # eq. (54): the three-point Laplacian


def test_pd_trapezoid_invariants_for_any_m():
    for q in range(1, 33):
        s = pd_trapezoid(q)
        assert sum(s.weights) == 0
        assert s.weights == tuple(reversed(s.weights))
        assert s.moment(2) == 1                                     # κ = 2E/δ² makes it consistent
        assert s.order == 2 and s.degree_of_precision == 3


def test_pd_error_term_in_delta():
    """Leading term: (δ²/24) u⁗ of eq. (8) plus the trapezoid rule's own error (h²/24) u⁗."""
    d = sp.Symbol("delta", positive=True)
    for q in (1, 2, 4, 8, 16):
        coef = pd_trapezoid(q).moment(4)
        assert sp.expand(coef * (d / q) ** 2 - (d**2 / 24 + (d / q) ** 2 / 24)) == 0


def test_apply_is_exact_on_cubics():
    cubic = 3 * x**3 - x**2 + 5
    for s in (central_second(), one_sided_first("forward"), one_sided_first("backward"), pd_trapezoid(5)):
        assert sp.expand(s.apply(cubic) - sp.diff(cubic, x, s.derivative)) == 0


def test_printing():
    text = str(central_second())
    assert "offsets=(-1, 0, 1)" in text and "weights=(1, -2, 1)" in text and "u^(4)" in text


def test_finite_difference_general():
    s = finite_difference(1, (-2, -1, 0, 1, 2))
    assert s.order == 4
