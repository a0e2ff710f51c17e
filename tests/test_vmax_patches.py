"""The modeling error v(x) for several patches (extensions §3) and for the whole-bar PD model (§4):
the two-point problem of eq. (16) checked against an independently built source, superposition of
one-patch solutions, closed forms in δ, the ``pdcouple vmax`` flags, and Δ_max of discrete solves."""
import json

import pytest
import sympy as sp

from pdcouple.cli import main
from pdcouple.symbolic.errors import InputError
from pdcouple.symbolic.expressions import delta, x
from pdcouple.symbolic.modeling_error import modeling_error, modeling_error_patches
from pdcouple.symbolic_cli import run_vmax

R = sp.Rational


def _source(u, spans, d, horizon, length):
    """s/E = Σ_{k≥2} 2/(k (2k)!) δ_v^(2k-2) u^(2k) from the definitions, δ_v as a Min expression."""
    u = sp.sympify(u, locals={"x": x})
    if horizon == "pd":
        spans = [(0, length)]
    terms = []
    for a, b in spans:
        dv = {"constant": d, "variable": sp.Min(x - a, d, b - x), "pd": sp.Min(x, d, length - x)}[horizon]
        s = sum(R(2, k * sp.factorial(2 * k)) * dv ** (2 * k - 2) * sp.diff(u, x, 2 * k)
                for k in range(2, sp.degree(u, x) // 2 + 1)) + sp.Integer(0)
        terms.append((a, b, s))
    return lambda t: sum((s.subs(x, t) for a, b, s in terms if a < t < b), sp.Integer(0))


def _check_two_point(me, u, spans, d, horizon):
    """-v'' = s inside every piece, v and v' continuous, v(0) = 0 and the condition at ℓ, exactly."""
    s = _source(u, spans, d, horizon, me.length)
    pieces = me.pieces
    for lo, hi, v in pieces:
        degree = sp.degree(v, x) if v.has(x) else 0
        for j in range(1, degree + 3):
            t = lo + (hi - lo) * R(j, degree + 3)
            assert sp.expand(-sp.diff(v, x, 2).subs(x, t) - s(t)) == 0, (lo, hi, t)
    for (_, hi, v), (_, _, w) in zip(pieces, pieces[1:]):
        assert sp.expand((v - w).subs(x, hi)) == 0
        assert sp.expand(sp.diff(v - w, x).subs(x, hi)) == 0
    assert pieces[0][2].subs(x, 0) == 0
    end = pieces[-1][2]
    assert (sp.diff(end, x) if me.bc == "mixed" else end).subs(x, me.length) == 0


CASES = [("x**4", [(1, R(3, 2)), (2, 3)], R(1, 8), "constant", "mixed", 4),
         ("x**6 - 2*x**5 + x", [(R(1, 2), 1), (R(5, 4), 2), (R(5, 2), R(11, 4))], R(1, 8), "constant", "dirichlet", 3),
         ("x**5 + x**4", [(R(1, 2), R(3, 2)), (2, R(5, 2))], R(1, 5), "variable", "mixed", 3),
         ("(x - 1)**6", [(R(1, 2), R(3, 4)), (R(3, 2), R(5, 2))], R(1, 4), "variable", "dirichlet", 3)]


@pytest.mark.parametrize("u, spans, d, horizon, bc, length", CASES)
def test_several_patches_solve_the_two_point_problem(u, spans, d, horizon, bc, length):
    me = modeling_error_patches(length, spans, d, u, bc, horizon)
    _check_two_point(me, u, spans, d, horizon)
    assert me.patches == tuple((R(a), R(b)) for a, b in spans)
    assert sp.sign(me.v_max - me.v_min) >= 0


@pytest.mark.parametrize("u, spans, d, horizon, bc, length", CASES)
def test_several_patches_are_the_superposition_of_one_patch_errors(u, spans, d, horizon, bc, length):
    me = modeling_error_patches(length, spans, d, u, bc, horizon)
    ones = [modeling_error(length, a, b, d, u, bc, horizon) for a, b in spans]
    points = [R(j, 17) * length for j in range(18)] + [p for span in spans for p in span]
    for t in points:
        assert sp.expand(me.at(t) - sum(one.at(t) for one in ones)) == 0, t
    assert me.v_max >= max(me.at(t) for t in points)


def test_one_patch_through_the_patch_api_is_todays_result():
    for horizon in ("constant", "variable"):
        for bc in ("mixed", "dirichlet"):
            old = modeling_error(3, 1, 2, R(1, 8), "x**4 - x**5/5", bc, horizon)
            new = modeling_error(3, None, None, R(1, 8), "x**4 - x**5/5", bc, horizon, patches=[(1, 2)])
            assert new.pieces == old.pieces
            assert (new.v_max, new.x_max, new.v_min, new.x_min) == (old.v_max, old.x_max, old.v_min, old.x_min)


def test_a_far_apart_patch_adds_its_own_term_to_todays_result():
    """Mixed problem, u = x⁴, constant δ: s = δ² on the patches, so a second patch (8, 9) adds δ² to
    the slope of v left of the first patch and δ² (9² − 8²)/2 to v_max = v(ℓ) = ∫ t s(t) dt."""
    d = R(1, 8)
    one = modeling_error(10, 1, 2, d, "x**4")
    two = modeling_error_patches(10, [(1, 2), (8, 9)], d, "x**4")
    slope = lambda me: sp.diff(me.pieces[0][2], x)
    assert slope(two) - slope(one) == d ** 2
    assert two.v_max == one.v_max + d ** 2 * (9 ** 2 - 8 ** 2) / 2
    assert two.x_max == 9 and one.x_max == 2


def test_closed_form_in_delta_for_several_patches_and_pd():
    spans = [(1, R(3, 2)), (2, 3)]
    me = modeling_error_patches(4, spans, "delta", "x**4")
    assert sp.expand(me.v_max - delta ** 2 / 2 * sum(b ** 2 - a ** 2 for a, b in spans)) == 0   # eq. (20), summed
    pd = modeling_error_patches(1, (), "delta", "x**4", horizon="pd")
    # source δ_v² on [0, 1]: x², δ², (1 - x)²; mixed v_max = v(1) = ∫_0^1 t s(t) dt
    exact = (sp.integrate(x * x ** 2, (x, 0, delta)) + sp.integrate(x * delta ** 2, (x, delta, 1 - delta))
             + sp.integrate(x * (1 - x) ** 2, (x, 1 - delta, 1)))
    assert sp.expand(pd.v_max - exact) == 0
    assert pd.maximum.x == 1


@pytest.mark.parametrize("bc, u", [("mixed", "x**4"), ("dirichlet", "x**6/10 - x**4")])
def test_pd_model_solves_the_two_point_problem_on_the_whole_bar(bc, u):
    me = modeling_error(3, None, None, R(1, 4), u, bc, horizon="pd")
    assert (me.a, me.b, me.horizon) == (0, 3, "pd")
    _check_two_point(me, u, [], R(1, 4), "pd")


def test_bad_patches_are_input_errors():
    with pytest.raises(InputError) as e:
        modeling_error_patches(4, [(1, 2), (2, 3)], R(1, 8), "x**4")
    assert e.value.argument == "--patch"
    with pytest.raises(InputError):
        modeling_error_patches(4, [(2, 3), (R(1, 2), 1)], R(1, 8), "x**4")
    with pytest.raises(InputError) as e:
        modeling_error_patches(4, [(R(1, 16), 1), (2, 3)], R(1, 8), "x**4")
    assert e.value.argument == "--delta"
    with pytest.raises(InputError) as e:
        modeling_error_patches(4, [(1, 2)], R(1, 8), "x**4", horizon="pd")
    assert e.value.argument == "--patch"
    with pytest.raises(InputError):
        modeling_error_patches(1, (), R(3, 4), "x**4", horizon="pd")
    with pytest.raises(InputError):
        modeling_error_patches(4, [], R(1, 8), "x**4")


def test_vmax_cli_patches_and_pd(capsys):
    assert main(["vmax", "--length", "4", "--patch", "1:3/2", "--patch", "2:3", "--delta", "1/8",
                 "--solution", "x**4", "--json"]) == 0
    several = json.loads(capsys.readouterr().out)
    single = run_vmax({"length": "4", "a": "1", "b": "3/2", "delta": "1/8", "solution": "x**4"})
    assert set(several) == set(single) | {"patches"}
    assert several["patches"] == [["1", "3/2"], ["2", "3"]]
    assert R(several["v_max"]) == R(1, 128) * (R(9, 4) - 1 + 9 - 4)
    pd = run_vmax({"length": "1", "delta": "1/8", "solution": "x**4", "horizon": "pd"})
    assert set(pd) == set(single) and (pd["a"], pd["b"], pd["horizon"]) == ("0", "1", "pd")
    for argv in (["--a", "1", "--b", "2", "--patch", "1:2"], ["--horizon", "pd", "--patch", "1:2"],
                 ["--patch", "1-2"], ["--a", "1"]):
        assert main(["vmax", "--length", "4", "--delta", "1/8", "--solution", "x**4", *argv]) == 2
        err = capsys.readouterr().err.strip()
        assert err.startswith("pdcouple: error: --") and "\n" not in err


def _solve(capsys, *argv):
    assert main(["solve", "--json", "--solution", "x**4", "--length", "3", *argv]) == 0
    return [json.loads(line) for line in capsys.readouterr().out.splitlines()]


def test_mdcm_two_patches_delta_max_approaches_vmax(capsys):
    (rec,) = _solve(capsys, "--method", "MDCM", "--patch", "1/2:1", "--patch", "2:5/2", "--delta", "1/64", "--m", "8")
    me = modeling_error_patches(3, [(R(1, 2), 1), (2, R(5, 2))], R(1, 64), "x**4")
    assert rec["v_max_exact"] == str(me.v_max)
    assert rec["relative_error"] is not None and rec["relative_error"] < 0.05


def test_pd_delta_max_approaches_pd_vmax(capsys):
    errors = []
    for d in ("1/16", "1/64"):
        (rec,) = _solve(capsys, "--method", "PD", "--delta", d, "--m", "8")
        me = modeling_error_patches(3, (), R(d), "x**4", horizon="pd")
        assert rec["v_max_exact"] == str(me.v_max)
        errors.append(rec["relative_error"])
    assert errors[-1] < 0.05
    assert abs(errors[-1] - R(1, 64)) < abs(errors[0] - R(1, 64)) or errors[-1] < 0.02


def test_pd_against_a_pd_reference_has_no_vmax(capsys):
    (rec,) = _solve(capsys, "--method", "PD", "--delta", "1/8", "--m", "2", "--reference", "PD")
    assert rec["v_max"] is None and rec["relative_error"] is None
