"""Time-domain simulation (dynamics.simulate, dynamics.packets) against the frequency-domain R and T."""
import math

import numpy as np
import pytest

from pdcouple.dynamics.packets import experiment, packet, predicted
from pdcouple.dynamics.simulate import initial_from_expressions, prepare, run, stable_step
from pdcouple.symbolic.errors import InputError


@pytest.mark.parametrize("method, variant, m, theta0, sigma", [
    ("MDCM", None, 2, math.pi / 8, 0.04),
    ("MSCM", "text", 4, 0.5, 0.03),
    ("VHCM", None, 4, math.pi / 8, 0.03),
])
def test_packet_energy_budget_equals_spectrally_weighted_R_and_T(method, variant, m, theta0, sigma):
    e = experiment(method, m, 4 * m, theta0, sigma, variant=variant).record()
    assert e["residual_amplitude"] < 1e-8          # the patch region is quiet: the budget is complete
    assert abs(e["E_reflected"] / e["R_mean"] - 1) < 1e-4
    assert abs(e["E_transmitted"] / e["T_mean"] - 1) < 1e-4


def test_narrowband_packet_sees_R_at_its_centre_where_R_is_smooth():
    # MDCM, m = 2, W = 8h around θ₀ = 0.3: R(θ) is smooth there (no zero of the Fabry–Perot pattern)
    e = experiment("MDCM", 2, 8, 0.3, 0.01).record()
    assert abs(e["E_reflected"] / e["R_mean"] - 1) < 1e-4
    assert abs(e["E_reflected"] / e["R_theta0"] - 1) < 0.02
    # the gap to R(θ₀) is the packet's width: it shrinks like σ²
    gaps = [abs(predicted("MDCM", 2, 8, 0.3, s, e["dt"])["R_mean"] / e["R_theta0"] - 1) for s in (0.02, 0.01, 0.005)]
    assert all(3 < a / b < 5 for a, b in zip(gaps, gaps[1:]))


def test_broadband_packet_differs_from_R_at_its_centre():
    # VHCM, m = 4, W = 16h: R(θ) has a zero near θ = 0.33, so R(θ₀ = 0.3) says little about the packet
    e = experiment("VHCM", 4, 16, 0.3, 0.02).record()
    assert e["E_reflected"] / e["R_theta0"] - 1 > 0.5
    assert abs(e["E_reflected"] / e["R_mean"] - 1) < 1e-4


@pytest.mark.parametrize("method", ["FDM", "PD"])
def test_fd_and_pd_models_conserve_the_discrete_energy(method):
    n = 1600
    model = prepare(method, 4, (n, 0, 0))
    dt = stable_step(model)
    u0, u1 = packet(n, n / 2, 0.6, 0.05, dt)
    hist = run(model, model.from_grid(u0), model.from_grid(u1), dt, 600, energy_every=10)
    E = np.array(hist.energy)
    # round-off: ~1e-16 per step, 600 steps, a sum of ~300 significant terms
    assert np.abs(E / E[0] - 1).max() < 1e-12


def test_energy_of_a_coupling_returns_after_the_packet_has_passed():
    model = prepare("VHCM", 4, (700, 16, 700))
    dt = stable_step(model)
    u0, u1 = packet(1416, 350, 0.5, 0.05, dt)
    hist = run(model, model.from_grid(u0), model.from_grid(u1), dt, 1000, energy_every=20)
    E = np.array(hist.energy)
    assert abs(E[-1] / E[0] - 1) < 1e-6


def test_step_limit_comes_from_the_spectrum():
    model = prepare("MDCM", 4, (60, 16, 60))
    assert model.spectrum.real_nonnegative and model.spectrum.how.startswith("dense")
    assert 3.9 < model.spectrum.lambda_max < 4.0        # the FD lattice's 4E/(ρh²), from below
    with pytest.raises(InputError) as info:
        stable_step(model, dt=1.01 * model.spectrum.dt_max())
    assert info.value.argument == "dt"
    # just above the limit, central differences do blow up
    x0, x1 = initial_from_expressions(model, "sin(x)", dt=1.2 * model.spectrum.dt_max())
    hist = run(model, x0, x1, 1.2 * model.spectrum.dt_max(), 4000)
    assert hist.stopped == "growth"


@pytest.mark.parametrize("variant", ["published", "table3"])
def test_couplings_with_complex_spectrum_are_refused(variant):
    with pytest.raises(InputError) as info:
        prepare("MSCM", 4, (60, 16, 60), variant=variant)
    assert info.value.argument == "method" and "off the non-negative real axis" in info.value.rule


def test_unknown_limit_and_density(monkeypatch):
    monkeypatch.setenv("PDCOUPLE_MAX_UNKNOWNS", "1000")
    with pytest.raises(InputError) as info:
        prepare("FDM", 4, (5000, 0, 0))
    assert info.value.argument == "length"
    monkeypatch.delenv("PDCOUPLE_MAX_UNKNOWNS")
    with pytest.raises(InputError) as info:
        prepare("FDM", 4, (50, 0, 0), rho=0)
    assert info.value.argument == "rho"


def test_expression_initial_data_starts_a_standing_wave():
    # u = sin(πx/ℓ) on a Dirichlet FDM bar: the discrete eigenvector, so E^{n+1/2} is constant
    model = prepare("FDM", 1, (100, 0, 0), h="1/100")
    dt = stable_step(model)
    x0, x1 = initial_from_expressions(model, "sin(pi*x)", "0", dt)
    hist = run(model, x0, x1, dt, 300, energy_every=30)
    assert np.abs(np.array(hist.energy) / hist.energy[0] - 1).max() < 1e-12
