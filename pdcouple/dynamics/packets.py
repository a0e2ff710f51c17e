"""Wave packets through a patch: the simulated energy budget against the frequency-domain R and T.

A Gaussian packet of central wavenumber θ₀ and spectral width σ (in θ) travels right on the FD
lattice: u_k^n = Re Σ_θ â(θ) e^{i(θ(k − k_c) − ω̃(θ) n Δt)}, â = exp(−(θ − θ₀)²/(2σ²)), with the
frequency of central differences, (2/Δt) sin(ω̃Δt/2) = ω(θ) (the FD dispersion relation). Both
time levels come from this formula (FFT), so the packet is exactly right-going for the scheme.

Since the constraint rows carry no time derivative, a time-harmonic solution of the scheme at
frequency ω̃ solves the frequency-domain problem of :mod:`pdcouple.dynamics.reflection` with ω²
replaced by (2/Δt)² sin²(ω̃Δt/2) = ω(θ)²: the same r(θ), t(θ). The FD energy of central differences
is diagonal in θ for a one-directional packet, with weight e(θ) = ω²(1 + cos ω̃Δt) |â(θ)|², so the
reflected and transmitted fractions of the energy are

    E_R / E_I = ∫ R(θ) e(θ) dθ / ∫ e(θ) dθ,     E_T / E_I = ∫ T(θ) e(θ) dθ / ∫ e(θ) dθ,

evaluated by :func:`predicted` on a fine θ grid with R, T from :func:`reflection.sweep`.
:func:`experiment` builds a bar long enough for the packet, runs it until the patch region is
quiet, and returns both sides of the comparison. Units: h = 1, E = ρ = 1 (r, t depend on m,
W/h and θ only).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pdcouple.symbolic.errors import InputError

from .reflection import sweep
from .simulate import SAFETY, Model, local_energy, prepare, run, stable_step

TAILS = 8.5          # the band θ₀ ± TAILS σ: â = e^{−36} at its edges (energy e^{−72})


def band(theta0: float, sigma: float) -> tuple[float, float]:
    lo, hi = theta0 - TAILS * sigma, theta0 + TAILS * sigma
    if not (0 < lo and hi < math.pi):
        raise InputError("sigma", f"the packet's band θ₀ ± {TAILS}σ = [{lo:.4g}, {hi:.4g}] must lie in (0, π): "
                                  f"use a smaller σ or move θ₀")
    return lo, hi


def lattice_frequency(theta, dt: float) -> np.ndarray:
    """ω̃ of central differences on the FD lattice (h = E = ρ = 1)."""
    omega = 2 * np.sin(np.asarray(theta) / 2)
    return 2 / dt * np.arcsin(np.clip(omega * dt / 2, 0, 1))


def packet(n: int, center: float, theta0: float, sigma: float, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """The packet's grid fields at steps 0 and 1 on nodes 0..n (module docstring), peak 1."""
    lo, hi = band(theta0, sigma)
    size = 1 << int(math.ceil(math.log2(4 * (n + 1) + 64)))
    theta = 2 * np.pi * np.arange(size) / size
    amp = np.where((theta >= lo) & (theta <= hi), np.exp(-(theta - theta0) ** 2 / (2 * sigma ** 2)), 0.0)
    phase = np.exp(-1j * theta * center)
    fields = []
    for step in (0, 1):
        spec = amp * phase * np.exp(-1j * lattice_frequency(theta, dt) * step * dt)
        fields.append(np.real(np.fft.ifft(spec) * size)[:n + 1])
    peak = np.abs(fields[0]).max()
    return fields[0] / peak, fields[1] / peak


def predicted(method: str, m: int, n_width: int, theta0: float, sigma: float, dt: float,
              variant: str | None = None, points: int = 1201) -> dict:
    """The spectrally weighted R and T of the module docstring, and R, T at θ₀."""
    lo, hi = band(theta0, sigma)
    theta = np.linspace(lo, hi, points)
    r, t = sweep(method, m, n_width, theta, variant)
    w = np.exp(-(theta - theta0) ** 2 / sigma ** 2) * (2 * np.sin(theta / 2)) ** 2 * (1 + np.cos(lattice_frequency(theta, dt) * dt))
    r0, t0 = sweep(method, m, n_width, [theta0], variant)
    R, T = np.abs(r) ** 2, np.abs(t) ** 2
    return {"R_mean": float(np.trapezoid(R * w, theta) / np.trapezoid(w, theta)),
            "T_mean": float(np.trapezoid(T * w, theta) / np.trapezoid(w, theta)),
            "R_theta0": float(abs(r0[0]) ** 2), "T_theta0": float(abs(t0[0]) ** 2),
            "R_spread": float(R.max() - R.min())}


@dataclass
class Experiment:
    method: str
    variant: str | None
    m: int
    n_width: int
    theta0: float
    sigma: float
    dt: float
    steps: int
    incident: float
    reflected: float
    transmitted: float
    residual_amplitude: float
    prediction: dict
    model: Model

    def record(self) -> dict:
        return {"method": self.method, "variant": self.variant, "m": self.m, "width_over_h": self.n_width,
                "theta0": self.theta0, "sigma": self.sigma, "dt": self.dt, "steps": self.steps,
                "E_reflected": self.reflected / self.incident, "E_transmitted": self.transmitted / self.incident,
                "residual_amplitude": self.residual_amplitude, **self.prediction,
                "spectrum": self.model.spectrum.record()}


def experiment(method: str, m: int, n_width: int, theta0: float, sigma: float, *, variant: str | None = None,
               safety: float = SAFETY, quiet: float = 1e-9, slack: float = 3.0) -> Experiment:
    """Send the packet at a patch of n_width spacings, measure E_R, E_T (module docstring)."""
    lo, hi = band(theta0, sigma)
    half = TAILS / sigma                             # half-width of the packet in nodes
    v_min, v_max = math.cos(hi / 2), 1.0            # central differences with Δt ≤ h are no faster than 1
    gap = int(half + 2 * m + 12)                     # packet centre to the patch
    travel = (2 * gap + n_width) / v_min * slack     # longest run
    side = int(v_max * travel - gap + half + 2 * m + 30)
    n1 = max(side, gap + int(half) + 8)
    sizes = (n1, n_width, side) if method not in ("FDM", "PD") else (n1 + n_width + side, 0, 0)
    model = prepare(method, m, sizes, variant=variant)
    dt = stable_step(model, safety=safety)
    a, b = n1, n1 + n_width
    u0, u1 = packet(sum(sizes), a - gap, theta0, sigma, dt)
    left_end, right_start = a - m - 3, b + m + 3
    E_in = local_energy(u1, u0, 0, left_end, dt, 1.0, 1.0, 1.0)
    earliest = int((gap + half) / v_min / dt)
    lo_quiet, hi_quiet = max(0, left_end - 20), min(sum(sizes), right_start + 20)

    def stop(model, x_new, x, n):
        if n < earliest:
            return False
        return np.abs(model.grid(x_new)[lo_quiet:hi_quiet + 1]).max() < quiet

    hist = run(model, model.from_grid(u0), model.from_grid(u1), dt, int(travel / dt), stop=stop)
    if hist.stopped == "growth":
        raise InputError("method", f"{method} with m = {m}: the packet grew without bound")
    x, x_new = hist.last
    g0, g1 = model.grid(x), model.grid(x_new)
    if max(abs(g1[:20]).max(), abs(g1[-20:]).max()) > quiet:
        raise AssertionError("the packet reached an end of the bar: the bar is too short")
    refl = local_energy(g1, g0, 0, left_end, dt, 1.0, 1.0, 1.0)
    trans = local_energy(g1, g0, right_start, sum(sizes), dt, 1.0, 1.0, 1.0)
    residual = float(np.abs(g1[lo_quiet:hi_quiet + 1]).max())
    pred = predicted(method, m, n_width, theta0, sigma, dt, variant) if method not in ("FDM", "PD") else {}
    return Experiment(method, variant, m, n_width, theta0, sigma, dt, hist.steps, E_in, refl, trans, residual,
                      pred, model)
