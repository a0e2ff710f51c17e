"""Reflection and transmission of a lattice wave at a nonlocal patch, from the discrete equations.

The frequency-domain problem of docs/dynamics.md: an infinite bar x_k = k h, E and ρ constant, one
patch [0, W] (W = n_W h) coupled by the method's rows, finite differences elsewhere. A field
U_k e^{−iωt} satisfies the constraint rows, and (K U)_i − ρω² U_own(i) = 0 on the inertial rows
(:mod:`pdcouple.dynamics.structure`), with ρω²h² = 2E(1 − cos θ) (the FD lattice's dispersion).

Solved exactly on a finite window: the method's generated kernel on a bar with the patch at grid
nodes n1 .. n1 + n_W and n1 = n2 = m + 6 finite-difference spacings on either side (enough that
no stress stencil is moved into its copy). The two Dirichlet rows are dropped, and the two outer
nodes at each end carry the closed forms U_j = e^{iθj} + r e^{−iθj} (left) and U_j = t e^{iθj}
(right), j = k − n1 (phases referred to the patch's left end), with r and t two more unknowns.
The finite-difference rows between the outer nodes and the patch then make the whole left field
the incident plus one reflected wave, and the right field one transmitted wave: the window is the
infinite bar, not an approximation of it. R = |r|², T = |t|², and R + T − 1 measures the energy a
coupling creates (> 0) or absorbs (< 0). The system, rows equilibrated, is banded (bandwidth ≈ m + 4); it is solved in
float64 (LAPACK) or in mpmath at a chosen precision (:mod:`pdcouple.dynamics.banded`).

Main entry points: :func:`scattering` (one θ, any arithmetic), :func:`sweep` (many θ, float64),
:func:`window_sizes`.
"""
from __future__ import annotations

import cmath
import math
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from pdcouple.symbolic import vocabulary as words
from pdcouple.symbolic.errors import InputError
from pdcouple.symbolic.numbers import fraction_str

from .banded import solve_entries
from .structure import coupled_system

COUPLINGS = ("MDCM", "MSCM", "VHCM")


def margin(m: int) -> int:
    """Finite-difference spacings between the window's ends and the patch (module docstring)."""
    return m + 6


def window_sizes(method: str, m: int, variant: str | None, delta: Fraction, width: Fraction,
                 pad: int | None = None) -> tuple[int, int, int]:
    """(n1, n_W, n2) of the window (``pad`` FD spacings each side, default :func:`margin`); InputError('width')
    when W is off the grid or too short for the method."""
    from pdcouple.kernels import kernel
    h = Fraction(delta) / m
    ratio = Fraction(width) / h
    if width <= 0 or ratio.denominator != 1:
        raise InputError("width", f"the patch width W = {fraction_str(width)} must be a positive multiple of "
                                  f"h = δ/m = {fraction_str(h)} (W/h = {fraction_str(ratio)})")
    pad = margin(m) if pad is None else pad
    sizes = (pad, int(ratio), pad)
    reason = kernel(method, "dirichlet", m, words.structure(variant, m)).size_violation(*sizes)
    if reason is not None:
        raise InputError("width", f"W = {fraction_str(width)} = {int(ratio)}h is too short: {reason}")
    return sizes


@dataclass(frozen=True)
class Window:
    """The window's static rows as {(row, column): value} and the data the closures need."""

    entries: dict
    inertial: tuple[tuple[int, int], ...]
    size: int
    n1: int
    n: int
    zero: object


def build_window(method: str, m: int, variant: str | None, sizes, h: Fraction, E: Fraction,
                 arithmetic: str = "float64") -> Window:
    """Rows 1 .. N−2 of the kernel's system (the Dirichlet rows 0 and N−1 dropped), indices shifted by one."""
    system = coupled_system(method, m, variant, sizes, h, E, "dirichlet", arithmetic)
    s, K = system.structure, system.K
    size = s.size
    if not (s.node[0] == 0 and s.node[-1] == sum(sizes) and 0 in s.constraint and size - 1 in s.constraint):
        raise AssertionError(f"{method}: the window's first and last rows are not its Dirichlet rows")
    entries = {}
    if arithmetic == "float64":
        coo = K.tocoo()
        for i, j, v in zip(coo.row.tolist(), coo.col.tolist(), coo.data.tolist()):
            if 0 < i < size - 1 and v != 0:
                entries[(i + 1, j + 1)] = v
        zero = 0.0
    else:
        zero = K[0, 0] * 0
        for i in range(1, size - 1):
            for j in range(size):
                if K[i, j] != 0:
                    entries[(i + 1, j + 1)] = K[i, j]
    inertial = tuple((int(i) + 1, int(o) + 1) for i, o in zip(s.inertial, s.own))
    return Window(entries, inertial, size, sizes[0], sum(sizes), zero)


def solve_window(window: Window, theta, rho_omega2, float64: bool = True, expi=cmath.exp, incoming=(1, 0)):
    """Outgoing amplitudes (left-going on the left, right-going on the right) at θ and ρω² for the
    incoming ones (a_L e^{iθj} from the left, a_R e^{−iθj} from the right), phases referred to j = 0."""
    entries = dict(window.entries)
    for row, own in window.inertial:
        entries[(row, own)] = entries.get((row, own), window.zero) - rho_omega2
    N, n1, n = window.size, window.n1, window.n
    total = N + 2
    one = window.zero + 1
    rhs = [window.zero * 0j if float64 else window.zero] * total
    a_left, a_right = incoming
    # left closures at grid nodes 0 and 1 (unknowns 1, 2), right at n − 1 and n (unknowns N − 1, N)
    for row, (col, k) in enumerate(((1, 0), (2, 1))):
        j = k - n1
        entries[(row, col)] = one
        entries[(row, 0)] = -expi(-1j * theta * j)
        rhs[row] = a_left * expi(1j * theta * j)
    for row, (col, k) in zip((N, N + 1), ((N - 1, n - 1), (N, n))):
        j = k - n1
        entries[(row, col)] = one
        entries[(row, total - 1)] = -expi(1j * theta * j)
        rhs[row] = a_right * expi(-1j * theta * j)
    x = solve_entries(*_equilibrated(entries, rhs), total, window.zero, float64)
    return x[0], x[-1]


def _equilibrated(entries: dict, rhs: list) -> tuple[dict, list]:
    """Every row divided by its largest entry: matching rows (scale 1), stress rows (E/h) and the
    FD and PD rows (E/h²) meet in one system, and unscaled, round-off would grow like 1/h²."""
    scale = {}
    for (i, _), v in entries.items():
        scale[i] = max(scale.get(i, 0), abs(v))
    return ({(i, j): v / scale[i] for (i, j), v in entries.items()},
            [b / scale[i] if i in scale else b for i, b in enumerate(rhs)])


@dataclass(frozen=True)
class Scattering:
    method: str
    variant: str | None
    m: int
    delta: Fraction
    width: Fraction
    theta: float
    omega: float
    r: complex
    t: complex
    R: float
    T: float
    balance: float

    def record(self) -> dict:
        return {"method": self.method, "variant": self.variant, "m": self.m, "delta": fraction_str(self.delta),
                "width": fraction_str(self.width), "theta": self.theta, "omega": self.omega, "R": self.R,
                "T": self.T, "balance": self.balance, "r_re": self.r.real, "r_im": self.r.imag,
                "t_re": self.t.real, "t_im": self.t.imag}


def check_theta(theta: float) -> None:
    if not (isinstance(theta, float) and 0 < theta < math.pi):
        raise InputError("theta", f"the wavenumber θ = k h must lie in (0, π), got {theta!r}")


def scattering(method: str, m: int, delta, width, theta, *, variant: str | None = None, E=1, rho=1,
               arithmetic: str = "float64", dps: int = 50, pad: int | None = None) -> Scattering:
    """r, t, R, T and R + T − 1 of ``method`` at θ (a float, or a callable dps → mpf for mpmath)."""
    delta, width, E, rho = (Fraction(v) for v in (delta, width, E, rho))
    if rho <= 0:
        raise InputError("rho", f"the density ρ must be positive, got {fraction_str(rho)}")
    if E <= 0:
        raise InputError("E", f"must be positive, got {fraction_str(E)}")
    if method not in COUPLINGS:
        raise InputError("method", f"reflection needs a coupling, one of {', '.join(COUPLINGS)}; got {method!r}")
    variant = variant if method == "MSCM" else None
    sizes = window_sizes(method, m, variant, delta, width, pad)
    h = delta / m
    theta_float = float(theta(17)) if callable(theta) else float(theta)
    check_theta(theta_float)
    if arithmetic == "float64":
        window = build_window(method, m, variant, sizes, h, E)
        rw2 = 2 * float(E) * (1 - math.cos(theta_float)) / float(h) ** 2
        r, t = solve_window(window, theta_float, rw2)
        r, t = complex(r), complex(t)
    else:
        import mpmath
        with mpmath.workdps(dps):
            window = build_window(method, m, variant, sizes, h, E, arithmetic="mpmath")
            th = theta(dps) if callable(theta) else mpmath.mpf(theta)
            hh = mpmath.mpf(h.numerator) / h.denominator
            rw2 = 2 * (mpmath.mpf(E.numerator) / E.denominator) * (1 - mpmath.cos(th)) / hh ** 2
            r, t = solve_window(window, th, rw2, float64=False, expi=mpmath.exp)
            R, T = abs(r) ** 2, abs(t) ** 2
            balance = R + T - 1
            r, t = complex(r), complex(t)
            R, T, balance = float(R), float(T), float(balance)
    if arithmetic == "float64":
        R, T = abs(r) ** 2, abs(t) ** 2
        balance = R + T - 1
    omega = math.sqrt(2 * float(E) * (1 - math.cos(theta_float)) / float(rho)) / float(h)
    return Scattering(method, variant, m, delta, width, theta_float, omega, r, t, R, T, balance)


def sweep(method: str, m: int, n_width: int, thetas, variant: str | None = None) -> tuple[np.ndarray, np.ndarray]:
    """r(θ), t(θ) for an array of θ in float64 (h = E = ρ = 1: r and t depend on m, W/h and θ only)."""
    variant = variant if method == "MSCM" else None
    sizes = window_sizes(method, m, variant, Fraction(m), Fraction(n_width))
    window = build_window(method, m, variant, sizes, Fraction(1), Fraction(1))
    thetas = np.asarray(thetas, dtype=float)
    r, t = np.empty(len(thetas), dtype=complex), np.empty(len(thetas), dtype=complex)
    for i, th in enumerate(thetas):
        r[i], t[i] = solve_window(window, float(th), 2 * (1 - math.cos(th)))
    return r, t
