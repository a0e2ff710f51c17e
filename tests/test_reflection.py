"""Reflection and transmission at a patch (dynamics.reflection) and the `pdcouple reflect` command."""
import argparse
import json
import math

import numpy as np
import pytest

from pdcouple.dynamics.reflection import scattering, solve_window, build_window, sweep, window_sizes
from pdcouple.symbolic.errors import InputError
from fractions import Fraction

CONSERVING = [("MDCM", None), ("MSCM", "text"), ("MSCM", "published"), ("VHCM", None)]
THETAS = np.linspace(0.05, 3.0, 25)


@pytest.mark.parametrize("m", [2, 4, 8])
@pytest.mark.parametrize("method, variant", CONSERVING)
def test_symmetric_couplings_conserve_flux(method, variant, m):
    # R + T = 1 is exact for these couplings; float64 round-off of a window solve with a condition
    # number below ~1e3 leaves |R + T − 1| at a few ulp × 1e3
    r, t = sweep(method, m, 4 * m, THETAS, variant)
    assert np.abs(np.abs(r) ** 2 + np.abs(t) ** 2 - 1).max() < 1e-12


def test_table3_variant_creates_energy():
    r, t = sweep("MSCM", 4, 16, THETAS, "table3")
    balance = np.abs(r) ** 2 + np.abs(t) ** 2 - 1
    assert balance.max() > 1e-2


@pytest.mark.parametrize("method, variant", CONSERVING + [("MSCM", "table3")])
def test_reflection_vanishes_for_long_waves(method, variant):
    thetas = np.array([0.04, 0.02, 0.01, 0.005])
    R = np.abs(sweep(method, 4, 16, thetas, variant)[0]) ** 2
    assert np.all(np.diff(R) < 0) and R[-1] < 1e-12
    # R ∝ θ⁶ for long waves (|r| ∝ θ³): halving θ divides R by about 2⁶
    assert 5.9 < np.log2(R[-2] / R[-1]) < 6.1


@pytest.mark.parametrize("method, variant", CONSERVING)
def test_r_and_t_do_not_depend_on_h_or_E(method, variant):
    a = scattering(method, 4, "1/4", "1", 0.4, variant=variant)
    b = scattering(method, 4, "1/4000", "1/1000", 0.4, variant=variant, E="7/3", rho="5")
    assert abs(a.r - b.r) < 1e-12 and abs(a.t - b.t) < 1e-12
    assert b.omega == pytest.approx(a.omega * 1000 * math.sqrt(7 / 3 / 5), rel=1e-14)


def test_window_is_exact_not_an_approximation():
    small = scattering("VHCM", 4, "1/4", "1", 0.7, pad=10)
    large = scattering("VHCM", 4, "1/4", "1", 0.7, pad=60)
    assert abs(small.r - large.r) < 1e-13 and abs(small.t - large.t) < 1e-13


def test_mdcm_with_m_1_is_transparent():
    # m = 1: the PD stencil is the FD stencil and the overlap matching copies it: no reflection at all
    import mpmath
    s = scattering("MDCM", 1, "1/8", "1", lambda dps: mpmath.pi / 3, arithmetic="mpmath", dps=40)
    assert s.R < 1e-70 and abs(s.t - complex(1, 0)) < 1e-30


@pytest.mark.parametrize("method, variant", CONSERVING)
def test_float64_agrees_with_mpmath(method, variant):
    import mpmath
    f = scattering(method, 4, "1/4", "1", math.pi / 4, variant=variant)
    p = scattering(method, 4, "1/4", "1", lambda dps: mpmath.mpf(math.pi / 4), variant=variant,
                   arithmetic="mpmath", dps=40)
    assert abs(f.r - p.r) < 1e-12 and abs(f.t - p.t) < 1e-12
    assert abs(p.balance) < 1e-35


def test_two_sided_scattering_matrix_is_unitary_for_the_symmetric_couplings():
    sizes = window_sizes("MSCM", 4, "published", Fraction(4), Fraction(16))
    w = build_window("MSCM", 4, "published", sizes, Fraction(1), Fraction(1))
    for th in (0.3, 0.6, 0.8):
        rw2 = 2 * (1 - math.cos(th))
        rl, tl = solve_window(w, th, rw2, incoming=(1, 0))
        tr, rr = solve_window(w, th, rw2, incoming=(0, 1))
        S = np.array([[rl, tr], [tl, rr]])
        assert np.abs(S.conj().T @ S - np.eye(2)).max() < 1e-12


def _reflect(argv, capsys):
    from pdcouple.dynamics.cli import add_reflect_arguments, run_reflect
    parser = argparse.ArgumentParser()
    add_reflect_arguments(parser)
    assert run_reflect(parser.parse_args(argv)) == 0
    return [json.loads(line) for line in capsys.readouterr().out.strip().splitlines()]


KEYS = {"method", "variant", "m", "delta", "width", "theta", "omega", "R", "T", "balance", "r_re", "r_im",
        "t_re", "t_im"}


def test_cli_contract(capsys):
    records = _reflect(["--method", "MDCM,MSCM,VHCM", "--m", "4", "--delta", "1/4", "--width", "1",
                        "--theta", "pi/16,pi/4,pi/2", "--json"], capsys)
    assert len(records) == 9
    for rec in records:
        assert set(rec) == KEYS
        assert rec["delta"] == "1/4" and rec["width"] == "1" and rec["m"] == 4
        assert (rec["variant"] is None) == (rec["method"] != "MSCM")
        assert rec["R"] == pytest.approx(rec["r_re"] ** 2 + rec["r_im"] ** 2, rel=1e-12)
        assert rec["balance"] == pytest.approx(rec["R"] + rec["T"] - 1, abs=1e-15)
    assert [r["theta"] for r in records[:3]] == [math.pi / 16, math.pi / 4, math.pi / 2]
    assert records[0]["omega"] == pytest.approx(16 * 2 * math.sin(math.pi / 32), rel=1e-14)


def test_cli_mpmath(capsys):
    rec = _reflect(["--method", "MSCM", "--variant", "published", "--theta", "pi/4", "--arithmetic", "mpmath:40",
                    "--json"], capsys)[0]
    flt = _reflect(["--method", "MSCM", "--variant", "published", "--theta", "pi/4", "--json"], capsys)[0]
    assert rec["variant"] == "published"
    assert abs(rec["r_re"] - flt["r_re"]) < 1e-12 and abs(rec["balance"]) < 1e-30


@pytest.mark.parametrize("argv, flag", [
    (["--theta", "pi"], "--theta"), (["--theta", "0"], "--theta"), (["--theta=-pi/4"], "--theta"),
    (["--theta", "x"], "--theta"), (["--width", "1/32"], "--width"), (["--width", "1/16", "--method", "VHCM"], "--width"),
    (["--rho", "0"], "--rho"), (["--rho", "-2"], "--rho"), (["--method", "FDM"], "--method"),
    (["--arithmetic", "exact"], "--arithmetic"), (["--m", "0"], "--m"),
])
def test_cli_bad_input(argv, flag):
    from pdcouple.dynamics.cli import add_reflect_arguments, run_reflect
    parser = argparse.ArgumentParser()
    add_reflect_arguments(parser)
    with pytest.raises(InputError) as info:
        run_reflect(parser.parse_args(argv + ["--json"]))
    assert info.value.argument == flag
