"""The estimates of ‖u_CM − u_PD‖∞ against the true error, and the pieces they are made of."""
from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

from pdcouple import model
from pdcouple.adapt import loop
from pdcouple.adapt.estimate import Bar, bond_flux, pd_rows, posterior, predicted
from pdcouple.adapt.indicator import Indicator
from pdcouple.loads import nodal_data

DIP = "1 - (3/5)*exp(-400*(x - 17/10)**2)"


def _setup(E, load, bc, method, delta="1/16", m=4, traction=None):
    kw = {} if traction is None else {"traction": traction}
    problem = model.make_problem(length=3, bc=bc, E=E, body_force=load, **kw)
    disc = model.make_discretization(method=method, delta=delta, m=m)
    options = model.SolverOptions(delta_method="naive")
    n = int(3 / disc.h)
    return problem, disc, options, nodal_data(problem, disc.h, n, options)


def test_flux_form_gives_the_pd_rows():
    """Differences of the PD flux across k ± ½ are the PD rows where the horizon is m, and the
    scattered (gathered) path equals the sliced one."""
    rng = np.random.default_rng(2)
    n, m, h = 80, 4, Fraction(1, 20)
    u, E = rng.standard_normal(n + 1), 1 + rng.random(n + 1)
    rows = np.arange(m + 1, n - m)
    cuts = np.arange(m, n - m)
    phi = bond_flux(u, E, h, m, cuts, local=False)
    assert np.allclose((phi[:-1] - phi[1:]) / float(h), pd_rows(u, E, h, m, rows), rtol=1e-12, atol=1e-9)
    scattered = cuts[::3]
    assert np.allclose(bond_flux(u, E, h, m, scattered), bond_flux(u, E, h, m, cuts)[::3], rtol=1e-13, atol=1e-12)
    assert np.allclose(bond_flux(u, E, h, 1, cuts), 0.0, atol=1e-12), "q = 1 is the FD flux: no defect"


CASES = [
    (DIP, "0", "mixed", "MSCM", 1, ((Fraction(15, 16), Fraction(15, 8)),)),
    (DIP, "0", "mixed", "VHCM", 1, ((Fraction(1), Fraction(59, 32)),)),
    (DIP, "0", "mixed", "MDCM", 1, ((Fraction(3, 2), Fraction(2)),)),
    ("1 - (1/2)*exp(-400*(x - 3/4)**2)", "1 - x/3", "mixed", "MSCM", 1, ((Fraction(5, 8), Fraction(75, 32)),)),
    ("1 - (1/2)*exp(-400*(x - 3/2)**2)", "1", "dirichlet", "VHCM", None, ((Fraction(35, 32), Fraction(57, 32)),)),
    ("1 - (1/2)*exp(-400*(x - 3/2)**2)", "1", "dirichlet", "MDCM", None, ((Fraction(11, 8), Fraction(13, 8)),)),
    (DIP, "0", "mixed", "MSCM", 1, ()),
]


@pytest.mark.parametrize("E,load,bc,method,traction,patches", CASES)
def test_posterior_effectivity_near_one(E, load, bc, method, traction, patches):
    problem, disc, options, data = _setup(E, load, bc, method, traction=traction)
    trial = loop._problem_with(problem, patches)
    u = loop.coupled_solution(trial, disc, options, data)[0]
    placement = tuple((int(a / disc.h), int(b / disc.h)) for a, b in patches)
    cubic = Indicator.build(problem, disc.h, disc.m).cubic_exact
    est, profile = posterior(u, Bar.of(data.E, data.fb, disc.h, u.size - 1, disc.m, bc, cubic), placement)
    true, _ = loop.true_error(trial, disc)
    assert true > 1e-9, "a case with a modeling error to estimate"
    assert 0.8 <= est / true <= 1.25


def test_posterior_is_at_the_noise_floor_when_the_patch_holds_the_defect_s_reach():
    """A defect narrower than h: E differs from 1 at one node only, but the nonlocal response to it
    reaches several δ (PD is not local), so the patch must reach far beyond it; then the error is nil."""
    problem, disc, options, data = _setup("1 - (3/5)*exp(-40000*(x - 17/10)**2)", "0", "mixed", "MSCM", traction=1)
    patches = ((Fraction(1), Fraction(5, 2)),)
    trial = loop._problem_with(problem, patches)
    u = loop.coupled_solution(trial, disc, options, data)[0]
    placement = tuple((int(a / disc.h), int(b / disc.h)) for a, b in patches)
    est, _ = posterior(u, Bar.of(data.E, data.fb, disc.h, u.size - 1, disc.m, "mixed", True), placement)
    assert loop.true_error(trial, disc)[0] < 1e-15 and est < 1e-11


def test_prediction_is_close_where_delta_is_small_against_the_scale_of_E():
    """δ = 1/64 against a dip of width 0.1: the Taylor indicator predicts the no-patch error."""
    problem, disc, options, data = _setup("1 - (1/2)*exp(-100*(x - 3/2)**2)", "0", "mixed", "MSCM", delta="1/64",
                                          m=4, traction=1)
    ind = Indicator.build(problem, disc.h, disc.m)
    true, _ = loop.true_error(problem, disc)
    assert 0.9 <= predicted(ind, ()) / true <= 1.1


@pytest.mark.parametrize("bc", ["mixed", "dirichlet"])
def test_the_windowed_profile_is_the_whole_error_profile(bc):
    """The estimate is held on the window where the flux varies; the profile on the whole grid starts
    at 0, ends at 0 for Dirichlet, grows outside the window like F_total c (left) and −α c (right),
    and its largest |e| is the one the window gives."""
    problem, disc, options, data = _setup(DIP, "1" if bc == "dirichlet" else "0", bc, "MSCM",
                                          traction=1 if bc == "mixed" else None)
    patches = ((Fraction(13, 8), Fraction(15, 8)),)
    trial = loop._problem_with(problem, patches)
    u = loop.coupled_solution(trial, disc, options, data)[0]
    placement = tuple((int(a / disc.h), int(b / disc.h)) for a, b in patches)
    bar = Bar.of(data.E, data.fb, disc.h, u.size - 1, disc.m, bc, Indicator.build(problem, disc.h, disc.m).cubic_exact)
    est, profile = posterior(u, bar, placement)
    e, c = profile.full(), bar.compliance
    p0, p1 = profile.p0, profile.p0 + profile.window.size - 1
    assert e[0] == 0 and np.isclose(np.max(np.abs(e)), est, rtol=0, atol=0)
    if bc == "dirichlet":
        assert abs(e[-1]) <= 1e-12 * est
    assert np.allclose(np.diff(e[:p0 + 1]), (profile.F_total - profile.alpha) * np.diff(c[:p0 + 1]), rtol=1e-9, atol=1e-18)
    assert np.allclose(np.diff(e[p1:]), -profile.alpha * np.diff(c[p1:]), rtol=1e-9, atol=1e-18)
