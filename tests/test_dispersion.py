"""Dispersion relations (symbolic.dispersion) and the `pdcouple dispersion` command."""
import argparse
import json

import pytest
import sympy as sp

from pdcouple.symbolic import dispersion as disp
from pdcouple.symbolic.errors import InputError
from pdcouple.symbolic.stencils import h, pd_trapezoid

th = disp.theta


def test_fd_relation_and_limit_are_exact():
    d = disp.dispersion("fd")
    assert sp.expand(d.omega2 - (2 - 2 * sp.cos(th))) == 0
    assert d.omega_max2 == 4 and d.theta_max == sp.pi and d.closed_form
    assert sp.simplify(d.dt_max - h * sp.sqrt(disp.rho / disp.E)) == 0
    # v_g = √(E/ρ) cos(θ/2): compare squares, both sides exact
    assert sp.simplify(sp.expand_trig(d.group_velocity ** 2 - disp.E / disp.rho * sp.cos(th / 2) ** 2)
                       .rewrite(sp.cos)) == 0


def test_pd_with_m_1_is_the_fd_stencil():
    assert sp.expand(disp.pd(1).omega2 - disp.fd().omega2) == 0


@pytest.mark.parametrize("m", [2, 3, 4, 5, 8])
def test_pd_is_consistent_and_its_maximum_bounds_the_symbol(m):
    d = disp.pd(m)
    # ρω²h²/E = θ² + O(θ⁴): the stencil approximates the second derivative
    assert sp.series(d.omega2, th, 0, 4).removeO() == th ** 2
    # the Chebyshev polynomial equals the symbol
    assert sp.expand(sp.expand_trig(d.omega2) - d.polynomial.subs(disp.c, sp.cos(th))) == 0
    top = d.omega_max2
    assert top == d.polynomial.subs(disp.c, sp.cos(d.theta_max))
    samples = [sp.Rational(k, 64) for k in range(-64, 65)]
    assert all(d.polynomial.subs(disp.c, s) <= top for s in samples)


def test_pd_maxima_are_the_sums_of_the_trapezoid_weights_at_pi():
    for m in (2, 4, 8):
        d = disp.pd(m)
        weights = pd_trapezoid(m).weights
        alternating = -sum(w * (-1) ** abs(o) for o, w in zip(pd_trapezoid(m).offsets, weights))
        assert d.theta_max == sp.pi and d.omega_max2 == alternating
    assert disp.pd(2).omega_max2 == 2 and disp.pd(4).omega_max2 == sp.Rational(2, 3)


def test_zero_group_velocity_inside_the_band_for_m_4():
    d = disp.pd(4)
    assert sp.pi / 2 in d.stationary
    assert sp.simplify(d.group_velocity.subs(th, sp.pi / 2)) == 0


def test_cutoff_is_where_the_fd_frequency_leaves_the_pd_band():
    assert disp.cutoff(1) == sp.pi and disp.cutoff(2) == sp.pi / 2
    assert disp.cutoff(4) == sp.acos(sp.Rational(2, 3))


def test_continuous_operator_is_consistent_and_unbounded():
    d = disp.pd_continuous(4)
    assert sp.series(d.omega2, th, 0, 4).removeO() == th ** 2
    assert d.omega_max is None and d.dt_max is None
    assert sp.limit(d.omega2, th, sp.oo) == sp.oo


def test_discrete_pd_approaches_the_continuous_operator_for_small_theta():
    # both agree with E k² at O(θ²); their θ⁴ terms differ (quadrature error of the trapezoid rule)
    a, b = disp.pd(4).omega2, disp.pd_continuous(4).omega2
    assert sp.series(a - b, th, 0, 4).removeO() == 0


def _run(argv):
    from pdcouple.dynamics.cli import add_dispersion_arguments, run_dispersion
    parser = argparse.ArgumentParser()
    add_dispersion_arguments(parser)
    return run_dispersion(parser.parse_args(argv))


def test_cli_prints_one_json_object(capsys):
    assert _run(["--operator=pd", "--m=4", "--json"]) == 0
    out = capsys.readouterr().out.strip().splitlines()
    assert len(out) == 1
    record = json.loads(out[0])
    assert record["operator"] == "pd" and record["m"] == 4
    assert record["omega_max"] == "sqrt(6)*sqrt(E)/(3*h*sqrt(rho))"
    assert record["dt_max_value"] == pytest.approx(2 / (2 / 3) ** 0.5, rel=1e-15)
    assert record["cutoff_theta_value"] == pytest.approx(float(sp.acos(sp.Rational(2, 3))), rel=1e-15)


def test_cli_continuous_and_fd(capsys):
    _run(["--operator", "pd-continuous", "--m", "4", "--json"])
    record = json.loads(capsys.readouterr().out)
    assert record["omega_max"] is None and record["bounded"] is False
    _run(["--operator", "fd", "--json", "--h", "1/10"])
    record = json.loads(capsys.readouterr().out)
    assert record["omega_max_value"] == pytest.approx(20.0, rel=1e-15)


@pytest.mark.parametrize("argv, flag", [(["--operator", "spectral"], "--operator"), (["--m", "0"], "--m"),
                                        (["--rho", "-1"], "--rho")])
def test_cli_bad_input(argv, flag):
    with pytest.raises(InputError) as info:
        _run(argv + ["--json"])
    assert info.value.argument == flag
