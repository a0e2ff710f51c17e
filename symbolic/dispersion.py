"""Dispersion relations of the finite-difference and peridynamic operators, exactly.

A lattice wave u_k = e^{i(θk − ωt)}, θ = k_wave h, in ρ ü = −E L u with L a symmetric stencil
(weights w_o × h⁻²) gives

    ρ ω² h² / E = −Σ_o w_o cos(o θ)

(the stencil's symbol; derived from the :class:`~pdcouple.symbolic.stencils.Stencil`, never
typed). For the central difference of eq. (34) this is 2(1 − cos θ); for the trapezoidal PD
stencil of eq. (36) with horizon m h it is Σ_j 2 w_j (1 − cos jθ). Writing cos(jθ) = T_j(c),
c = cos θ (Chebyshev), makes the right side a polynomial f(c) on [−1, 1]: its largest value, at
an end or at a real root of f′(c), is ρ ω_max² h²/E, so the explicit central-difference step must
satisfy ω_max Δt ≤ 2. Roots of f′ come as rationals or radicals where the factor has degree ≤ 2,
else as exact ``CRootOf``; ``closed_form`` says whether the maximizer is one of the former.

The continuous operator of eq. (5) with κ = 2E/δ² (eq. 9) gives, integrated here by sympy,
ρω² = (4E/δ²) ∫₀^δ (1 − cos kξ)/ξ dξ = (4E/δ²) (γ + ln kδ − Ci(kδ)), i.e. with δ = m h and
k δ = m θ, ρω²h²/E = (4/m²) Cin(mθ): unbounded in θ, so it has no ω_max.

Group velocity v_g = dω/dk = h dω/dθ; at a stationary point of f (f′(c) = 0 inside (−1, 1),
a double root for the trapezoid stencils with m = 3, 4, 5, …) v_g vanishes.

Main entry points: :func:`dispersion` (operator ``fd``, ``pd``, ``pd-continuous``),
:class:`Dispersion`, :func:`cutoff` (the θ above which a PD patch does not carry the FD lattice's
frequency).
"""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from .errors import InputError
from .stencils import Stencil, central_second, h, pd_trapezoid

theta = sp.Symbol("theta", positive=True)
E = sp.Symbol("E", positive=True)
rho = sp.Symbol("rho", positive=True)
c = sp.Symbol("c", real=True)
OPERATORS = ("fd", "pd", "pd-continuous")


@dataclass(frozen=True)
class Dispersion:
    """ω(θ) of one operator: ``omega2`` = ρω²h²/E (dimensionless, in θ), the rest in E, ρ, h, θ."""

    operator: str
    m: int | None
    omega2: sp.Expr
    polynomial: sp.Expr | None
    omega_max2: sp.Expr | None
    theta_max: sp.Expr | None
    closed_form: bool
    stationary: tuple[sp.Expr, ...]

    @property
    def omega(self) -> sp.Expr:
        return sp.sqrt(E / rho) * sp.sqrt(self.omega2) / h

    @property
    def group_velocity(self) -> sp.Expr:
        """dω/dk = h dω/dθ = √(E/ρ) (d(ρω²h²/E)/dθ) / (2 √(ρω²h²/E))."""
        return sp.sqrt(E / rho) * sp.diff(self.omega2, theta) / (2 * sp.sqrt(self.omega2))

    @property
    def phase_velocity(self) -> sp.Expr:
        return sp.sqrt(E / rho) * sp.sqrt(self.omega2) / theta

    @property
    def omega_max(self) -> sp.Expr | None:
        return None if self.omega_max2 is None else sp.sqrt(E / rho) * sp.sqrt(self.omega_max2) / h

    @property
    def dt_max(self) -> sp.Expr | None:
        """The explicit central-difference limit Δt ≤ 2/ω_max."""
        return None if self.omega_max2 is None else 2 * h * sp.sqrt(rho / E) / sp.sqrt(self.omega_max2)


def symbol(stencil: Stencil) -> sp.Expr:
    """ρω²h²/E = −Σ_o w_o cos(oθ) of a symmetric stencil (weights in units of h⁻²)."""
    pairs = dict(zip(stencil.offsets, stencil.weights))
    if any(pairs.get(-o) != w for o, w in pairs.items()):
        raise ValueError(f"{stencil.name} is not symmetric: no real dispersion relation")
    return -sp.Add(*[w * sp.cos(o * theta) for o, w in pairs.items()])


def chebyshev(stencil: Stencil) -> sp.Expr:
    """The symbol as a polynomial in c = cos θ (cos oθ = T_|o|(c))."""
    return sp.expand(-sp.Add(*[w * sp.chebyshevt(abs(o), c) for o, w in zip(stencil.offsets, stencil.weights)]))


def _critical(poly: sp.Expr) -> list[sp.Expr]:
    """Distinct real roots of f′(c) in (−1, 1): radicals for factors of degree ≤ 2, else CRootOf."""
    derivative = sp.diff(poly, c)
    if derivative == 0:
        return []
    roots = []
    for factor, _ in sp.factor_list(derivative, c)[1]:
        p = sp.Poly(factor, c)
        if p.degree() <= 2:
            found = [r for r in sp.roots(p, filter="R")]
        else:
            found = list(sp.real_roots(p))
        roots += [r for r in found if bool(sp.Gt(r, -1)) and bool(sp.Lt(r, 1))]
    return list(dict.fromkeys(roots))


def _discrete(operator: str, stencil: Stencil, m: int | None) -> Dispersion:
    poly = chebyshev(stencil)
    critical = _critical(poly)
    best_c, best = sp.Integer(1), poly.subs(c, 1)
    for point in [sp.Integer(-1)] + critical:
        value = sp.expand(poly.subs(c, point))
        if bool(sp.Gt(value, best)):
            best_c, best = point, value
    stationary = tuple(sp.acos(r) for r in critical)
    closed = not best_c.has(sp.CRootOf)
    return Dispersion(operator, m, sp.expand(symbol(stencil)), poly, best, sp.acos(best_c), closed, stationary)


def fd() -> Dispersion:
    """The central difference (eqs. 34, 38): ρω²h²/E = 2(1 − cos θ), ω_max at θ = π."""
    return _discrete("fd", central_second(), None)


def pd(m: int) -> Dispersion:
    """The trapezoidal PD stencil with horizon δ = m h (eqs. 28, 36)."""
    return _discrete("pd", pd_trapezoid(m), m)


def pd_continuous(m: int) -> Dispersion:
    """The continuous operator of eq. (5), κ = 2E/δ², δ = m h: ρω²h²/E = (4/m²)(γ + ln mθ − Ci(mθ))."""
    xi, k, delta = sp.symbols("xi k delta", positive=True)
    integral = sp.integrate((1 - sp.cos(k * xi)) / xi, (xi, 0, delta))
    omega2 = sp.expand(4 / delta ** 2 * integral).subs({k: theta / h, delta: m * h})
    omega2 = sp.expand(sp.expand_log(omega2 * h ** 2, force=True))
    return Dispersion("pd-continuous", m, omega2, None, None, None, True, ())


def dispersion(operator: str, m: int | None = None) -> Dispersion:
    """The dispersion relation of ``operator`` (``fd``, ``pd`` or ``pd-continuous``) with m = δ/h."""
    if operator not in OPERATORS:
        raise InputError("operator", f"unknown operator {operator!r}; choose from {', '.join(OPERATORS)}")
    if operator == "fd":
        return fd()
    if isinstance(m, bool) or not isinstance(m, int) or m < 1:
        raise InputError("m", f"m = δ/h must be an integer ≥ 1, got {m!r}")
    return pd(m) if operator == "pd" else pd_continuous(m)


def cutoff(m: int) -> sp.Expr:
    """θ_c with 2(1 − cos θ_c) = ρω_max²h²/E of the PD stencil: above it a PD patch carries no
    propagating wave at the FD lattice's frequency (π when the PD stencil reaches the FD maximum)."""
    top = pd(m).omega_max2
    if bool(sp.Ge(top, 4)):
        return sp.pi
    return sp.acos(1 - top / 2)
