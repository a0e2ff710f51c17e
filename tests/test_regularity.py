"""Data that cannot be computed are refused (symbolic/regularity.py, cost.py, intervals.py).

The rule: u, u', u'' (E, E'; f_b) finite, real and continuous on the closed bar [0, ℓ], |·| ≤ 1e300
in float64, and a bounded cost before anything is expanded. Each refusal is an InputError naming
the argument and where the rule fails; what satisfies the rule is accepted.
"""
from fractions import Fraction

import mpmath
import pytest
import sympy as sp

from pdcouple.symbolic.cost import MAX_DEGREE, check_cost, measure, polynomial, rational_function
from pdcouple.symbolic.errors import InputError
from pdcouple.symbolic.expressions import parse_expression, x
from pdcouple.symbolic.intervals import enclosure, piece
from pdcouple.symbolic.manufactured import manufactured
from pdcouple.symbolic.numbers import parse_int, parse_rational
from pdcouple.symbolic.regularity import check_data, check_magnitude

R = sp.Rational


def refused(text, length=3, arithmetic=None) -> str:
    with pytest.raises(InputError) as err:
        manufactured(text, 1, length=length, arithmetic=arithmetic)
    assert err.value.argument == "--solution"
    return err.value.rule


# --- the failures, one by one --------------------------------------------------------------------------

@pytest.mark.parametrize("text,where", [("1/(x-1/3)", "x = 1/3"), ("1/(x-3/2+1/1000)", "x = 1499/1000"),
                                        ("tan(x)", "x = pi/2"), ("1/(x**2-2)", "x = sqrt(2)"),
                                        ("sin(x)/x", "x = 0"), ("1/(x**2-9)", "x = 3"),
                                        ("1/(x**2-2*x+1)", "x = 1")])
def test_pole_in_the_closed_bar_is_refused_and_located(text, where):
    rule = refused(text)
    assert "pole" in rule and where in rule and "[0, 3]" in rule


@pytest.mark.parametrize("text", ["tan(x/2)", "1/(x+1)", "1/(x-4)", "1/(1+cos(x))", "log(x+1)", "asin(x/4)",
                                  "x**(5/2)", "exp(-50*x)", "0", "x**4", "16/81*x**2*(3-x)**2", "sqrt(2)*x"])
def test_regular_data_are_accepted(text):
    man = manufactured(text, 1, length=3, arithmetic="float64")
    assert man.u == parse_expression(text)


def test_old_call_without_length_still_works():
    assert manufactured("1/(x-1/3)", 2).fb == -2 * sp.diff(parse_expression("1/(x-1/3)"), x, 2)


@pytest.mark.parametrize("text,what", [("sqrt(x)", "u'"), ("x**(3/2)", "u''"), ("asin(x/3)", "u'"),
                                       ("sqrt(3*x-x**2)", "u'")])
def test_derivatives_the_method_uses_must_be_regular(text, what):
    rule = refused(text)
    assert rule.startswith(f"{what} (of u = ") and "unbounded" in rule
    check_data(parse_expression(text), 3, argument="--solution", derivatives=what.count("'") - 1)


@pytest.mark.parametrize("text,arithmetic", [("sqrt(x-2)", "mpmath"), ("log(x)", "exact"), ("(x-1)**(1/3)", None)])
def test_not_real_is_refused_up_front_with_the_rule(text, arithmetic):
    rule = refused(text, arithmetic=arithmetic)
    assert "ZeroDivisionError" not in rule and "at x = 0" in rule and ("not real" in rule or "not finite" in rule)


def test_overflow_refused_in_float64_only():
    rule = refused("exp(500*x)", arithmetic="float64")
    assert "e+651" in rule and "x = 3" in rule and "1e+300" in rule
    manufactured("exp(500*x)", 1, length=3, arithmetic="mpmath")


def test_size_bombs_are_refused_with_the_limit():
    rule = refused("(((x+1)**64)**64)**64")
    assert "262144" in rule and f"exceeds {MAX_DEGREE}" in rule
    assert "digits" in refused("((x/10**64+1)**64)**4")
    assert "terms" in refused("*".join(f"sin(x+{k})" for k in range(30)))
    manufactured("((x+1)**64)**8", 1)


def test_ascii_digits_only():
    for bad in ("x**٤", "x٤", "١/x"):
        with pytest.raises(InputError):
            parse_expression(bad)
    for parse in (lambda t: parse_rational(t, "--a"), lambda t: parse_int(t, "--m")):
        with pytest.raises(InputError):
            parse("٣")
    assert parse_expression("x**4") == x ** 4 and parse_rational(" 3/4 ", "--a") == Fraction(3, 4)


def test_stiffness_must_be_positive():
    for bad, where in (("2 - x", "x = 2"), ("(x-1)**2", "x = 1"), ("x", "x = 0")):
        with pytest.raises(InputError) as err:
            check_data(parse_expression(bad), 3, argument="--E", derivatives=1, positive=True, name="E")
        assert "E = " in err.value.rule and "positive" in err.value.rule and where in err.value.rule
    for good in ("1 + x/10", "(x-1)**2 + 1/10**6", "exp(-x)"):
        check_data(parse_expression(good), 3, argument="--E", derivatives=1, positive=True, name="E")


def test_unsupported_and_complex_are_refused():
    with pytest.raises(InputError, match="cannot verify"):
        check_data(sp.Piecewise((x, x < 1), (1, True)), 3, argument="--solution", derivatives=2)
    with pytest.raises(InputError, match="not real"):
        check_data(parse_expression("sqrt(-1)*x"), 3, argument="--solution", derivatives=2)


def test_magnitude_bound_names_the_derivative():
    with pytest.raises(InputError) as err:
        check_magnitude({"f_b": -(10 ** 151 * x) ** 2}, 3, "--solution")
    assert err.value.rule.startswith("f_b = ")


# --- generators, one per class -------------------------------------------------------------------------

def _rng(seed):
    import random
    return random.Random(seed)


@pytest.mark.parametrize("seed", range(4))
def test_random_poles_refused_inside_accepted_outside(seed):
    rng = _rng(seed)
    length = Fraction(rng.randint(2, 10), rng.randint(1, 3))
    for _ in range(8):
        r = Fraction(rng.randint(-40, 80), rng.randint(1, 13)) * length / 4
        power = rng.choice([1, 2, 3])
        text = f"1/(x - ({r.numerator}/{r.denominator}))**{power}"
        if 0 <= r <= length:
            rule = refused(text, length=length)
            assert "pole" in rule and f"x = {sp.Rational(r.numerator, r.denominator)}" in rule
        else:
            manufactured(text, 1, length=length, arithmetic="float64")


@pytest.mark.parametrize("seed", range(2))
def test_random_transcendental_poles(seed):
    rng = _rng(100 + seed)
    for _ in range(6):
        r = Fraction(rng.randint(-20, 50), rng.randint(1, 9)) / 4
        text = f"1/(exp(x) - exp({r.numerator}/{r.denominator}))"
        if 0 <= r <= 3:
            assert "pole" in refused(text)
        else:
            manufactured(text, 1, length=3)


def _threshold(length: Fraction) -> float:
    """k with max(1, k, k²) e^(kℓ) = 1e300: u, E u' and f_b = -k² e^(kx) of u = exp(kx), E = 1."""
    return float(mpmath.findroot(lambda k: k * length + 2 * mpmath.log(k) - mpmath.log(10 ** 300), 100))


@pytest.mark.parametrize("seed", range(3))
def test_exponential_growth_around_the_float64_threshold(seed):
    rng = _rng(200 + seed)
    length = Fraction(rng.randint(1, 8), rng.randint(1, 2))
    k_star = _threshold(length)
    for factor in (0.97, 0.995, 1.005, 1.03):
        k = Fraction(k_star * factor).limit_denominator(1000)
        text = f"exp({k.numerator}/{k.denominator}*x)"
        if factor > 1:
            assert "1e+300" in refused(text, length=length, arithmetic="float64")
        else:
            manufactured(text, 1, length=length, arithmetic="float64")
        manufactured(text, 1, length=length, arithmetic="mpmath")


@pytest.mark.parametrize("seed", range(3))
def test_nested_power_degree_bounds(seed):
    rng = _rng(300 + seed)
    for _ in range(10):
        a, b, c = rng.randint(1, 64), rng.randint(1, 64), rng.randint(1, 8)
        text = f"((x + {rng.randint(-3, 3)})**{a})**{b}*(x - 1)**{c}"
        degree = a * b + c
        u = parse_expression(text)
        assert measure(u).degree == degree
        if degree > MAX_DEGREE:
            with pytest.raises(InputError, match=f"degree up to {degree}"):
                manufactured(text, 1)
        else:
            check_cost(u, "--solution")


# --- the tools the rule rests on -----------------------------------------------------------------------

@pytest.mark.parametrize("seed", range(3))
def test_interval_enclosures_contain_the_values(seed):
    rng = _rng(400 + seed)
    texts = ["sin(3*x)*exp(x) - x**3", "atan(x - 1) + cosh(x)/3", "sqrt(x + 1)*log(x + 2)", "tanh(2*x - 3)*sinh(x)",
             "asin(x/4) + acos(x/5)", "x**(7/3) - tan(x/3)", "(x - 1)**5/(x**2 + 1)"]
    for text in texts:
        u = parse_expression(text)
        f = enclosure(u, x)
        for _ in range(5):
            p = Fraction(rng.randint(0, 290), 100)
            q = p + Fraction(rng.randint(1, 10), 100)
            box = f(piece(p, q))
            for t in (p, q, (p + q) / 2):
                value = u.subs(x, sp.Rational(t.numerator, t.denominator)).evalf(30)
                assert box.a <= mpmath.mpf(str(value)) <= box.b


def test_polynomial_arithmetic_on_the_tree():
    u = parse_expression("((x - 1/2)**3 + 2)**5*(x/3 - 1)**4 - 7")
    assert (polynomial(u).as_expr() - sp.expand(u)).expand() == 0
    num, den = rational_function(parse_expression("1/(x - 1/3) + x/(x**2 + 1)**2"))
    assert sp.cancel(num.as_expr() / den.as_expr() - (1 / (x - R(1, 3)) + x / (x ** 2 + 1) ** 2)) == 0
    man = manufactured("((x+1)**8)**8/7**20", 3)
    assert sp.expand(man.fb + 3 * sp.diff(man.u, x, 2)) == 0 and man.degree() == 64 and man.has_modeling_error
    exact = manufactured("1/((x+2)**2*(x-5))", 1).exact(parse_expression("1/((x+2)**2*(x-5))"))
    assert exact(Fraction(1, 2)) == Fraction(1) / (Fraction(5, 2) ** 2 * Fraction(-9, 2))
