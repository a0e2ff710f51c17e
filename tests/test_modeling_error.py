"""The modeling error v(x) (symbolic/modeling_error.py): eqs. (16)-(21), (70), (73)-(75), Tables 1-2,
an independent mpmath route on random configurations, and the `pdcouple vmax` contract."""
from fractions import Fraction

import mpmath as mp
import numpy as np
import pytest
import sympy as sp
from hypothesis import HealthCheck, given, settings, strategies as st

from pdcouple.symbolic_cli import run_taylor, run_vmax
from pdcouple.symbolic.errors import InputError
from pdcouple.symbolic.expressions import delta, x
from pdcouple.symbolic.modeling_error import (discrete_prediction, modeling_error, pd_source, relative_error_limit,
                                     solve_two_point, variable_profile, vmax_report)

R = sp.Rational
U_N, U_D = "x**4", "16/81*x**2*(3-x)**2"          # eqs. (68), (71)
a_, b_, l_, lam = sp.symbols("a b ell lambda", positive=True)
DELTAS = [R(1, 8), R(1, 16), R(1, 32), R(1, 64)]


def _constant_source(value):
    return ((a_, b_, value),)


# --- eqs. (16)-(21): constant horizon, quartic (u'''' = λ) ------------------------------------------

def test_eq18_vN():
    pieces = solve_two_point(_constant_source(lam * delta ** 2 / 24), l_, "mixed")
    printed = [lam * delta ** 2 / 24 * (b_ - a_) * x, lam * delta ** 2 / 48 * (b_ ** 2 - a_ ** 2 - (b_ - x) ** 2),
               lam * delta ** 2 / 48 * (b_ ** 2 - a_ ** 2)]
    assert all(sp.expand(v - p) == 0 for (_, _, v), p in zip(pieces, printed))


def test_eq19_vD():
    pieces = solve_two_point(_constant_source(lam * delta ** 2 / 24), l_, "dirichlet")
    c = lam * delta ** 2 / 48
    printed = [c * (b_ - a_) / l_ * (2 * l_ - (a_ + b_)) * x, c * ((b_ ** 2 - a_ ** 2) * (l_ - x) / l_ - (b_ - x) ** 2),
               c * (b_ ** 2 - a_ ** 2) * (l_ - x) / l_]
    assert all(sp.expand(v - p) == 0 for (_, _, v), p in zip(pieces, printed))


def test_eq17_quadratic_part():
    (_, _, v), = [p for p in solve_two_point(_constant_source(lam * delta ** 2 / 24), l_, "mixed") if p[0] == a_]
    assert sp.Poly(v, x).coeff_monomial(x ** 2) == -lam * delta ** 2 / 48


def test_eq20_eq21():
    me = modeling_error(3, 1, 2, delta, U_N, "mixed")
    assert me.v_max == R(3, 2) * delta ** 2 and me.x_max == 2 and me.x_max_set == sp.Interval(2, 3)
    me = modeling_error(3, 1, 2, delta, U_D, "dirichlet")
    assert me.v_max == R(10, 81) * delta ** 2 and me.x_max == R(3, 2)


def test_eq21_general_form_and_location():
    """x_max = b - (b² - a²)/(2ℓ) and the printed v_D,max, for symbolic a, b, ℓ."""
    (_, _, v), = [p for p in solve_two_point(_constant_source(lam * delta ** 2 / 24), l_, "dirichlet") if p[0] == a_]
    xs = b_ - (b_ ** 2 - a_ ** 2) / (2 * l_)
    assert sp.expand(sp.diff(v, x).subs(x, xs)) == 0
    printed = (lam * delta ** 2 / 48 * (b_ ** 2 - a_ ** 2) * (4 * l_ ** 2 - 4 * b_ * l_ + b_ ** 2 - a_ ** 2)
               / (4 * l_ ** 2))
    assert sp.expand(v.subs(x, xs) - printed) == 0


# --- eqs. (70), (73)-(75): variable horizon (26) ----------------------------------------------------

def _variable_pieces(bc):
    source = pd_source(lam * x ** 4 / 24, variable_profile(a_, b_, delta))
    return solve_two_point(source, l_, bc)


def test_eq70_is_right_in_general():
    plateau = _variable_pieces("mixed")[-1][2]
    printed = lam * delta ** 2 / 48 * (b_ ** 2 - a_ ** 2) - lam / 36 * (a_ + b_) * delta ** 3
    assert sp.expand(plateau - printed) == 0
    assert modeling_error(3, 1, 2, delta, U_N, "mixed", "variable").v_max == R(3, 2) * delta ** 2 - 2 * delta ** 3


def test_eq75_is_right_and_eq73_only_when_symmetric():
    (_, _, v), = [p for p in _variable_pieces("dirichlet") if p[0] == a_ + delta]
    xs = (2 * b_ * l_ + a_ ** 2 - b_ ** 2) / (2 * l_) + 2 * delta * (a_ + b_ - l_) / (3 * l_)       # eq. (75)
    assert sp.expand(sp.diff(v, x).subs(x, xs)) == 0
    printed73 = (lam * delta ** 2 / 48 * (b_ ** 2 - a_ ** 2) * (4 * l_ ** 2 - 4 * b_ * l_ + b_ ** 2 - a_ ** 2)
                 / (4 * l_ ** 2) - lam * delta ** 3 / 48 * (8 * a_ + 3 * delta) / 6)
    gap = sp.factor(sp.expand(v.subs(x, xs) - printed73))
    expected = lam * delta ** 3 * (a_ + b_ - l_) * (3 * a_ ** 2 + 2 * a_ * delta - 3 * b_ ** 2 + 2 * b_ * delta
                                                  + 6 * b_ * l_ - 2 * delta * l_) / (216 * l_ ** 2)
    assert sp.expand(gap - expected) == 0 and gap != 0
    assert sp.expand(gap.subs(b_, l_ - a_)) == 0


def test_eq73_numbers():
    me = modeling_error(3, 1, 2, delta, U_D, "dirichlet", "variable")
    assert sp.expand(me.v_max - (R(10, 81) * delta ** 2 - R(4, 243) * delta ** 3 * (8 + 3 * delta))) == 0
    assert me.x_max == R(3, 2)


def test_eq74_eq75_numbers():
    assert modeling_error(3, R(3, 4), 2, delta, U_D, "dirichlet").x_max == R(137, 96)
    assert modeling_error(3, R(3, 4), 2, delta, U_D, "dirichlet", "variable").x_max == R(137, 96) - delta / 18


# --- Tables 1 and 2 ----------------------------------------------------------------------------------

TABLE1_V = {"constant": [0.0234375, 0.0058594, 0.0014648, 0.0003662],
            "variable": [0.0195312, 0.0053711, 0.0014038, 0.0003586]}
TABLE2_V = {"constant": [0.0019290, 0.0004823, 0.0001206, 0.0000301],
            "variable": [0.0016598, 0.0004493, 0.0001165, 0.0000296]}


@pytest.mark.parametrize("bc,table", [("mixed", TABLE1_V), ("dirichlet", TABLE2_V)])
@pytest.mark.parametrize("horizon", ["constant", "variable"])
def test_table_vmax_rows(bc, table, horizon):
    for d, printed in zip(DELTAS, table[horizon]):
        value = modeling_error(3, 1, 2, d, U_N if bc == "mixed" else U_D, bc, horizon).v_max
        assert value.is_Rational and abs(float(value) - printed) <= 5e-8 + 1e-15


# Table 2, (δ, m) → printed Δ_max and E_r for (MDCM, MSCM, VHCM).
TABLE2 = {(8, 2): ([0.0015401, 0.0020472, 0.0017665], [0.20162, 0.06127, 0.06434]),
          (8, 4): ([0.0019049, 0.0020226, 0.0016350], [0.01249, 0.04850, 0.01493]),
          (8, 8): ([0.0019929, 0.0020258, 0.0016605], [0.03313, 0.05017, 0.00047]),
          (16, 2): ([0.0003734, 0.0004367, 0.0004021], [0.22578, 0.09444, 0.10521]),
          (16, 4): ([0.0004642, 0.0004789, 0.0004310], [0.03746, 0.00697, 0.04090]),
          (16, 8): ([0.0004865, 0.0004906, 0.0004455], [0.00880, 0.01731, 0.00856])}


def test_table2_er_consistent_with_printed_delta():
    """Every printed E_r lies in the interval its 7-digit Δ_max allows (the misprint hides in it)."""
    for (n, m), (deltas, ers) in TABLE2.items():
        for value, er, horizon in zip(deltas, ers, ["constant", "constant", "variable"]):
            v = float(modeling_error(3, 1, 2, R(1, n), U_D, "dirichlet", horizon).v_max)
            lo, hi = sorted(abs(value + s * 5e-8 - v) / v for s in (-1, 1))
            assert lo - 5e-6 <= er <= hi + 5e-6


def test_table2_er_misprint_delta_1_8_m4_mdcm():
    """With the exact discrete Δ_max the entry (δ = 1/8, m = 4, MDCM) is 0.01252, printed 0.01249."""
    import pdcouple
    solved = pdcouple.solve(method="MDCM", bc="dirichlet", length=3, a=1, b=2, delta=Fraction(1, 8), m=4,
                            solution=U_D, arithmetic="exact")
    assert isinstance(solved.delta_max, Fraction)
    dmax = sp.Rational(solved.delta_max)
    v = modeling_error(3, 1, 2, R(1, 8), U_D, "dirichlet").v_max
    er = abs(dmax - v) / v
    assert round(float(dmax), 7) == 0.0019049 and round(float(er), 5) == 0.01252 != 0.01249


def test_table1_delta_misprint_vhcm_1_64_m8():
    """Table 1 prints Δ_max = 0.0002925 with E_r = 0.01363; v_max(1 ± E_r) gives 0.0003537 or 0.0003635."""
    v = float(modeling_error(3, 1, 2, R(1, 64), U_N, "mixed", "variable").v_max)
    assert abs(abs(0.0002925 - v) / v - 0.01363) > 0.1
    assert round(v * (1 - 0.01363), 7) == 0.0003537


# --- discrete prediction (item 3) --------------------------------------------------------------------

@pytest.mark.parametrize("m", [2, 4, 8])
def test_discrete_prediction_constant_is_scaled_v(m):
    for bc, sol in (("mixed", U_N), ("dirichlet", U_D)):
        pred = discrete_prediction(3, 1, 2, delta, m, sol, bc, "MDCM").v_max
        assert sp.expand(pred - (1 - R(1, m * m)) * modeling_error(3, 1, 2, delta, sol, bc).v_max) == 0


def test_discrete_prediction_vhcm_leading_term():
    pred = discrete_prediction(3, 1, 2, delta, 2, U_N, "mixed", "VHCM").v_max
    assert sp.Poly(pred, delta).coeff_monomial(delta ** 2) == R(3, 4) * R(3, 2)
    assert relative_error_limit(2) == R(1, 4)


def test_discrete_delta_max_approaches_prediction():
    """E_r against the prediction is O(δ); against v_max it tends to 1/m² (Tables 1-2, δ → 0)."""
    import pdcouple
    for method in ("MDCM", "VHCM"):
        errs = []
        for n in (32, 64):
            dmax = float(pdcouple.solve(method=method, bc="mixed", length=3, a=1, b=2, delta=Fraction(1, n), m=2,
                                        solution=U_N).delta_max)
            pred = float(discrete_prediction(3, 1, 2, R(1, n), 2, U_N, "mixed", method).v_max)
            errs.append(abs(dmax - pred) / pred)
        assert errs[1] < 0.07 and 0.4 < errs[1] / errs[0] < 0.6


# --- general configurations, signs, plateaus ---------------------------------------------------------

def test_sign_changing_and_negative():
    me = modeling_error(3, 1, 2, R(1, 10), "(x - 3/2)**5", "dirichlet", "variable")
    assert me.v_max > 0 > me.v_min and sp.expand(me.v_max + me.v_min) == 0
    me = modeling_error(3, 1, 2, R(1, 10), "-x**4", "mixed")
    assert me.v_max == 0 and me.x_max == 0 and me.extreme.value == me.v_min == -R(3, 200)


def test_cubic_has_no_modeling_error():
    me = modeling_error(3, 1, 2, R(1, 8), "x**3 - 2*x", "mixed", "variable")
    assert me.v_max == me.v_min == 0 and me.x_max_set == sp.Interval(0, 3)


def test_higher_degree_irrational_extremum_is_exact():
    me = modeling_error(R(7, 2), R(3, 5), R(23, 10), R(1, 10), "x**7 - 3*x**6", "dirichlet", "variable")
    poly = sp.Poly([p for p in me.pieces if p[0] <= me.x_max <= p[1]][0][2], x)
    assert sp.minimal_polynomial(poly.diff(x).as_expr().subs(x, me.x_max), x) == x


def test_user_profile_equals_variable():
    nodes = [(1, 0), ("9/8", "1/8"), ("15/8", "1/8"), (2, 0)]
    assert modeling_error(3, 1, 2, R(1, 8), U_N, "mixed", nodes).v_max == R(5, 256)


# --- independent numerical route: mpmath quadrature of eq. (27) + shooting ---------------------------

_GL = {}


def _gauss(f, lo, hi):
    """Gauss-Legendre, 12 nodes (exact to degree 23, more than any integrand here), at mp precision."""
    if mp.mp.prec not in _GL:
        _GL[mp.mp.prec] = mp.calculus.quadrature.GaussLegendre(mp.mp).calc_nodes(3, mp.mp.prec)
    half, mid = (hi - lo) / 2, (hi + lo) / 2
    return half * mp.fsum(w * f(mid + half * t) for t, w in _GL[mp.mp.prec])


def _numeric_route(length, a, b, nodes, coeffs, bc):
    """v by quadrature only: s(x) = ∫κ̄(u(y)-u(x))/|y-x|dy/E - u''(x) (eq. 27 with κ̄ = 2E/δ_v², eq. 28),
    then shooting: v = Cx - ∫_0^x (x-t)s(t)dt solves -v'' = s, v(0) = 0, and the BC at ℓ fixes C."""
    mp.mp.dps = 30
    xs = [mp.mpf(p.numerator) / p.denominator for p, _ in nodes]
    ds = [mp.mpf(q.numerator) / q.denominator for _, q in nodes]
    c = [mp.mpf(k) for k in coeffs]
    c2 = [k * (len(c) - 1 - i) * (len(c) - 2 - i) for i, k in enumerate(c[:-2])]

    def horizon(t):
        for x0, x1, d0, d1 in zip(xs, xs[1:], ds, ds[1:]):
            if x0 <= t <= x1:
                return d0 + (d1 - d0) * (t - x0) / (x1 - x0)

    def source(t):
        d = horizon(t)
        if d <= mp.mpf(10) ** (5 - mp.mp.dps) * (1 + abs(t)):   # horizon → 0 at a, b: the source is O(d²)
            return mp.mpf(0)
        ut = mp.polyval(c, t)
        bond = lambda y: 2 / d ** 2 * (mp.polyval(c, y) - ut) / abs(y - t)  # noqa: E731
        return _gauss(bond, t - d, t) + _gauss(bond, t, t + d) - mp.polyval(c2, t)

    def integral(f, upper):
        pts = [p for p in xs if p < upper] + [min(upper, xs[-1])]
        return mp.fsum(_gauss(f, p, q) for p, q in zip(pts, pts[1:]))
    m0, m1 = integral(source, xs[-1]), integral(lambda t: t * source(t), xs[-1])
    slope = m0 if bc == "mixed" else m0 - m1 * length.denominator / mp.mpf(length.numerator)
    return lambda p: slope * p - integral(lambda t: (p - t) * source(t), p)


@st.composite
def configurations(draw):
    den = draw(st.integers(1, 8))
    length = Fraction(draw(st.integers(2 * den, 6 * den)), den)
    ia = draw(st.integers(2, 14))
    ib = draw(st.integers(ia + 3, 22))
    a, b = length * ia / 24, length * ib / 24
    horizon = draw(st.sampled_from(["constant", "variable", "profile"]))
    cap = min(a, length - b) if horizon == "constant" else (b - a) / 2
    d = cap * Fraction(draw(st.integers(1, 20)), 20)
    if horizon == "profile":
        k = draw(st.integers(1, 4))
        xs = [a + (b - a) * j / k for j in range(k + 1)]
        horizon = [(p, min(p, length - p) * Fraction(draw(st.integers(0, 20)), 20)) for p in xs]
    degree = draw(st.integers(4, 6))
    coeffs = [draw(st.integers(-5, 5).filter(bool))] + [draw(st.integers(-5, 5)) for _ in range(degree)]
    return length, a, b, d, horizon, coeffs, draw(st.sampled_from(["mixed", "dirichlet"]))


@settings(max_examples=25, deadline=None, database=None, suppress_health_check=[HealthCheck.too_slow])
@given(configurations())
def test_closed_form_matches_numerical_route(config):
    length, a, b, d, horizon, coeffs, bc = config
    solution = " + ".join(f"({k})*x**{len(coeffs) - 1 - i}" for i, k in enumerate(coeffs))
    me = modeling_error(length, a, b, d, solution, bc, horizon)
    if horizon == "constant":
        nodes = [(a, d), (b, d)]
    elif not isinstance(horizon, str):
        nodes = horizon
    else:
        nodes = [(Fraction(str(p)), Fraction(str(q))) for p, q in variable_profile(R(a), R(b), R(d)).nodes]
    numeric = _numeric_route(length, a, b, nodes, coeffs, bc)
    scale = max(abs(float(me.v_max)), abs(float(me.v_min)))
    points = [me.x_max, me.x_min, R(a + b) / 2, R(length) * R(5, 6)]
    for p in points:
        exact = me.at(p)
        assert abs(float(numeric(mp.mpf(float(p)))) - float(exact.subs(x, p))) <= 1e-12 * scale
    grid = np.linspace(0, float(length), 2001)
    values = sp.lambdify(x, me.v, "numpy")(grid)  # float64 on expanded pieces: rounding ~1e-12 relative
    assert values.max() <= float(me.v_max) + 1e-9 * scale and values.min() >= float(me.v_min) - 1e-9 * scale


# --- CLI contract ------------------------------------------------------------------------------------

def _args(**kw):
    base = dict(bc="dirichlet", horizon="variable", length="7/2", a="3/5", b="23/10", delta="1/10",
                solution="x**4", E="1")
    base.update(kw)
    return base


def test_run_vmax_contract():
    out = run_vmax(_args())
    for key in ("v_max", "v_max_float", "x_max", "x_max_float", "x_max_set", "v_min", "v_min_float", "v"):
        assert key in out
    assert out["v_max"] == "1011831/98000000" and out["x_max"] == "1109/700"
    assert isinstance(out["v_max_float"], float) and out["v_min"] == "0"
    assert sp.Rational(out["v_max"]) == modeling_error(R(7, 2), R(3, 5), R(23, 10), R(1, 10), "x**4",
                                                       "dirichlet", "variable").v_max


def test_run_vmax_plateau_and_symbol():
    out = run_vmax(_args(bc="mixed", horizon="constant", length="3", a="1", b="2", delta="delta"))
    assert out["v_max"] == "3*delta**2/2" and out["x_max"] == "2" and out["x_max_set"] == "Interval(2, 3)"
    assert out["v_max_float"] is None


@pytest.mark.parametrize("bad,argument", [(dict(a="0"), "--a"), (dict(b="7/2"), "--b"), (dict(a="3"), "--a"),
                                          (dict(solution="sin(x)"), "--solution"), (dict(bc="free"), "--bc"),
                                          (dict(horizon="tent"), "--horizon"), (dict(delta="-1"), "--delta"),
                                          (dict(horizon="constant", delta="1"), "--delta"),
                                          (dict(solution="x**4 + y"), "--solution"), (dict(E="0"), "--E")])
def test_run_vmax_rejects(bad, argument):
    with pytest.raises(InputError) as err:
        run_vmax(_args(**bad))
    assert err.value.argument.lstrip("-") == argument.lstrip("-")


def test_vmax_report_symbolic_variable():
    out = vmax_report(3, R(3, 4), 2, "delta", U_D, "dirichlet", "variable")
    assert out["x_max"] == "137/96 - delta/18" and "delta <= 5/8" in out["valid_for"]


def test_run_taylor():
    assert "17*delta**2/384*u''''" in run_taylor({"operator": "pd", "m": "4", "order": "6"})
    assert "5*h**2/12*u''''" in run_taylor({"operator": "vhcm-node", "horizon_nodes": "3", "order": "4"})
    with pytest.raises(InputError):
        run_taylor({"operator": "pd-stencil", "order": "4"})
    with pytest.raises(InputError):
        run_taylor({"operator": "nope"})


# --- u = 0, degree bombs, the polynomial-arithmetic source -------------------------------------------

@pytest.mark.parametrize("bc,horizon", [("mixed", "constant"), ("dirichlet", "variable")])
def test_zero_solution_has_zero_modeling_error(bc, horizon):
    me = modeling_error(3, 1, 2, R(1, 8), "0", bc, horizon)
    assert me.v_max == 0 and me.v_min == 0 and all(p == 0 for _, _, p in me.pieces)
    assert discrete_prediction(3, 1, 2, R(1, 8), 2, "0", bc, "VHCM").v_max == 0
    out = vmax_report(3, 1, 2, R(1, 8), "0", bc, horizon)
    assert out["v_max"] == "0" and out["v_max_float"] == 0.0


@pytest.mark.parametrize("text,degree", [("(x**64)**64", 4096), ("(((x+1)**64)**64)**64", 262144),
                                         ("x**40*(x-1)**25", 65)])
def test_degree_bomb_is_refused_with_the_limit(text, degree):
    with pytest.raises(InputError) as err:
        modeling_error(3, 1, 2, R(1, 8), text)
    assert err.value.argument == "--solution"
    assert f"degree up to {degree}" in err.value.rule and "exceeds 64" in err.value.rule


def test_degree_limit_is_inclusive():
    me = modeling_error(3, 1, 2, R(1, 8), "x**64/10**40")
    assert me.v_max > 0


@given(st.lists(st.fractions(min_value=-3, max_value=3, max_denominator=9), min_size=1, max_size=9))
@settings(max_examples=25, deadline=None, database=None)
def test_pd_source_equals_the_series_term_by_term(coeffs):
    """pd_source (Poly arithmetic) = Σ_k c_k δ_v^(2k-2) u^(2k) formed as expressions."""
    from pdcouple.symbolic.taylor import pd_coefficient
    u = sum(R(c.numerator, c.denominator) * x ** k for k, c in enumerate(coeffs))
    profile = variable_profile(R(1), R(2), delta)
    for (lo, hi, s), (_, _, dv) in zip(pd_source(u, profile), profile.pieces()):
        direct = sum((pd_coefficient(k) * dv ** (2 * k - 2) * sp.diff(u, x, 2 * k) for k in range(2, 6)), sp.Integer(0))
        assert sp.expand(s - direct) == 0
