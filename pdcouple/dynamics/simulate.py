"""Explicit central differences for ρ ü = F − K u of every method, the constraints held at each step.

The reduced operator of :mod:`pdcouple.dynamics.operator` moves the inertial unknowns x; at every
step the constraint unknowns follow from the factored constraint block (y = −C_J⁻¹ C_I x):

    x^{n+1} = 2x^n − x^{n−1} − (Δt²/ρ) (K_II x^n + K_IJ y^n).

:class:`Stepper` folds this into one CSR product with G = 2I − (Δt²/ρ) K_II, accumulated in place
into the buffer of x^{n−1}, and a small dense correction on the rows next to the interfaces: a
step costs one sparse matrix–vector product and one vector pass, O(N) (benchmarks/bench_dynamics.py).

The discrete energy that central differences conserve for a symmetric operator is

    E^{n+½} = ½ ρ h |(x^{n+1} − x^n)/Δt|² + ½ ρ h (x^{n+1})ᵀ (A/ρ) x^n

(h per inertial unknown: each is one node of the grid). It is exact to round-off for FDM and for
the PD model away from its ends, where the shrinking horizon q_k = min(k, n − k, m) makes the rows
unsymmetric; for a coupling it measures what the interface rows do to the energy.
:func:`local_energy` is the same quantity restricted to a finite-difference node range, the
energy of a packet that has left the patch. Main entry points: :func:`prepare`, :func:`run`.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np
import scipy.sparse as sps

from pdcouple.symbolic import vocabulary as words
from pdcouple.symbolic.errors import InputError

from .operator import DENSE_MAX, Reduced, Spectrum, bulk_bound, reduce, spectrum
from .structure import coupled_system

SAFETY = 0.9


class UnstableWarning(UserWarning):
    """The reduced operator has eigenvalues off the non-negative real axis: central differences grow."""


@dataclass
class Model:
    """One method on one bar, reduced, with its spectrum."""

    method: str
    m: int
    variant: str | None
    sizes: tuple[int, int, int]
    h: float
    E: float
    rho: float
    reduced: Reduced
    spectrum: Spectrum

    @property
    def n(self) -> int:
        return sum(self.sizes)

    @property
    def own_nodes(self) -> np.ndarray:
        s = self.reduced.system.structure
        return s.node[s.own]

    def grid(self, x: np.ndarray) -> np.ndarray:
        """The displacement on the grid nodes 0..n (FD copy outside the patch, PD copy on it)."""
        U = self.reduced.full(x)
        if self.method in ("FDM", "PD"):
            return U
        from pdcouple.kernels import kernel
        mod = kernel(self.method, "dirichlet", self.m, words.structure(self.variant, self.m))
        return mod.to_grid(*self.sizes, U)

    def from_grid(self, u: np.ndarray) -> np.ndarray:
        """Inertial unknowns from a grid field (each takes its own node's value)."""
        return np.asarray(u, dtype=float)[self.own_nodes]


def prepare(method: str, m: int, sizes: tuple[int, int, int], *, variant: str | None = None, h=Fraction(1),
            E=Fraction(1), rho=Fraction(1), probe: bool = True, unstable: str = "refuse") -> Model:
    """Build, reduce and check the spectrum of ``method`` on a Dirichlet bar of ``sizes`` (n for FDM/PD)."""
    from pdcouple.limits import check_unknowns
    h, E, rho = Fraction(h), Fraction(E), Fraction(rho)
    if rho <= 0:
        raise InputError("rho", f"the density ρ must be positive, got {rho}")
    check_unknowns(sum(sizes) + 4 * m + 8, "float64", argument="length", what=f"{method} dynamics:")
    system = _static(method, m, variant, sizes, h, E)
    reduced = reduce(system, float(rho))
    probe_reduced = None
    if probe and reduced.size > DENSE_MAX:
        pad = 3 * m + 24
        small = (2 * pad + 40, 0, 0) if method in ("FDM", "PD") else (pad, _probe_width(method, m, variant, sizes[1]), pad)
        probe_reduced = reduce(_static(method, m, variant, small, h, E), float(rho))
    spec = spectrum(reduced, probe_reduced, bulk_bound(method, m, float(E), float(rho), float(h)))
    if not spec.real_nonnegative:
        text = (f"{method}{' ' + variant if variant else ''} with m = {m}: the reduced operator has eigenvalues "
                f"off the non-negative real axis (max |Im λ| = {spec.max_imag:.3g}, min Re λ = "
                f"{spec.min_real:.3g}, λ_max = {spec.lambda_max:.6g}; {spec.how}); central differences "
                "grow without bound")
        if unstable == "refuse":
            raise InputError("method", text + " (refused; allow it explicitly to watch the growth)")
        warnings.warn(UnstableWarning(text), stacklevel=2)
    return Model(method, m, variant, tuple(sizes), float(h), float(E), float(rho), reduced, spec)


def _probe_width(method: str, m: int, variant, width: int) -> int:
    """The patch of the probe bar: the bar's own up to 4m + 16 spacings (an interface mode decays
    over a few horizons), longer only where the layout's size rules ask for it."""
    from pdcouple.kernels import kernel
    mod = kernel(method, "dirichlet", m, words.structure(variant, m))
    probe = min(width, 4 * m + 16)
    while probe < width and mod.size_violation(3 * m + 24, probe, 3 * m + 24) is not None:
        probe += 1
    return probe


def _static(method, m, variant, sizes, h, E):
    if method == "PD":
        sizes = (sum(sizes), 0, 0)
    return coupled_system(method, m, variant if method == "MSCM" else None, sizes, h, E)


def stable_step(model: Model, dt=None, safety: float = SAFETY) -> float:
    """Δt = safety · 2/√λ_max, or the given Δt after checking it against that limit."""
    limit = model.spectrum.dt_max()
    if dt is None:
        return safety * limit
    dt = float(dt)
    if not 0 < dt <= limit:
        raise InputError("dt", f"the time step Δt = {dt:g} must lie in (0, {limit:.6g}], the central-difference "
                               f"limit 2/√λ_max of {model.method} (λ_max = {model.spectrum.lambda_max:.6g})")
    return dt


class Stepper:
    """x^{n+1} from (x^n, x^{n−1}) in the buffer of x^{n−1} (module docstring)."""

    def __init__(self, reduced: Reduced, dt: float):
        scale = dt * dt / reduced.rho
        n = reduced.size
        G = (sps.identity(n, format="csr") * 2.0 - reduced.K_II * scale).tocsr()
        G.sort_indices()
        self.G, self.n = G, n
        self.rows, self.cols = reduced.coupled_rows, reduced.coupled_cols
        self.Kc = -scale * reduced.K_IJ
        self.Ci, self.lu = reduced.C_I, reduced.lu
        try:
            from scipy.sparse._sparsetools import csr_matvec
            self._matvec = csr_matvec
        except ImportError:
            self._matvec = None

    def step(self, x: np.ndarray, old: np.ndarray) -> np.ndarray:
        np.negative(old, out=old)
        if self._matvec is not None:
            self._matvec(self.n, self.n, self.G.indptr, self.G.indices, self.G.data, x, old)
        else:
            old += self.G @ x
        if len(self.rows):
            y = -self.lu.solve(self.Ci @ x[self.cols])
            old[self.rows] += self.Kc @ y
        return old


def energy(model: Model, x_new: np.ndarray, x: np.ndarray, dt: float) -> float:
    """E^{n+½} of the module docstring."""
    v = (x_new - x) / dt
    return 0.5 * model.rho * model.h * (v @ v + x_new @ model.reduced.apply(x))


def local_energy(u_new: np.ndarray, u: np.ndarray, first: int, last: int, dt: float, h: float, E: float,
                 rho: float) -> float:
    """The FD lattice's E^{n+½} on grid nodes first..last (edges between them), from two grid fields."""
    a, b = u[first:last + 1], u_new[first:last + 1]
    v = (b - a) / dt
    return 0.5 * h * (rho * (v @ v) + E * (np.diff(b) @ np.diff(a)) / h ** 2)


@dataclass
class History:
    """What :func:`run` records: times, energy E^{n+½}, grid snapshots, and the last two grid fields."""

    dt: float
    times: list = field(default_factory=list)
    energy: list = field(default_factory=list)
    snapshot_times: list = field(default_factory=list)
    snapshots: list = field(default_factory=list)
    last: tuple | None = None
    steps: int = 0
    stopped: str = ""


def run(model: Model, x0: np.ndarray, x1: np.ndarray, dt: float, steps: int, *, energy_every: int = 0,
        snapshot_every: int = 0, stop=None, check_every: int = 50, growth: float = 1e6,
        snapshot_nodes=slice(None)) -> History:
    """Integrate from x^0, x^1 for up to ``steps`` steps; ``stop(model, x_new, x, n)`` may end the run early.
    Snapshots keep the grid nodes ``snapshot_nodes`` (an index or slice; default all).

    A run whose amplitude exceeds ``growth`` × the initial one stops with ``stopped = "growth"``."""
    stepper = Stepper(model.reduced, dt)
    hist = History(dt)
    x, x_new = np.array(x0, dtype=float), np.array(x1, dtype=float)
    peak = max(np.abs(x).max(), np.abs(x_new).max(), 1e-300)
    for n in range(steps + 1):
        if energy_every and n % energy_every == 0:
            hist.times.append((n + 0.5) * dt)
            hist.energy.append(energy(model, x_new, x, dt))
        if snapshot_every and n % snapshot_every == 0:
            hist.snapshot_times.append(n * dt)
            hist.snapshots.append(model.grid(x)[snapshot_nodes])
        if n % check_every == 0:
            if not np.isfinite(x_new).all() or np.abs(x_new).max() > growth * peak:
                hist.stopped = "growth"
                break
            if stop is not None and stop(model, x_new, x, n):
                hist.stopped = "stop"
                break
        if n == steps:
            break
        x, x_new = x_new, stepper.step(x_new, x)
    hist.steps = n
    hist.last = (x, x_new)
    return hist


def initial_from_expressions(model: Model, displacement: str, velocity: str = "0", dt: float | None = None,
                             origin: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """x^0 and x^1 from u(x, 0) and u̇(x, 0) (safe expressions in x; x_k = origin + k h):
    x^1 = x^0 + Δt v^0 + ½ Δt² ẍ^0, the second-order start of central differences."""
    import sympy as sp
    from pdcouple.symbolic.expressions import parse_expression, x as x_symbol
    nodes = origin + model.own_nodes * model.h
    values = []
    for text, name in ((displacement, "u0"), (velocity, "v0")):
        expr = parse_expression(text, name, symbols=("x",))
        f = sp.lambdify(x_symbol, expr, "numpy")
        values.append(np.broadcast_to(np.asarray(f(nodes), dtype=float), nodes.shape).copy())
    x0, v0 = values
    dt = stable_step(model) if dt is None else dt
    return x0, x0 + dt * v0 - 0.5 * dt * dt * model.reduced.apply(x0)
