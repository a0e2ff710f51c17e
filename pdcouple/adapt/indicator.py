"""The indicator on the local solution: the flux defect Ψ (symbolic.indicator) on a sample grid.

The local model's stress σ = E u′ follows from the load alone where the bar is statically
determinate, and from one quadrature where it is not (extensions §2, §6):

* manufactured u: σ = E u′;
* given load, mixed: σ(x) = g + ∫_x^ℓ f_b;
* given load, Dirichlet: σ(x) = σ₀ − ∫_0^x f_b with σ₀ fixed by u(ℓ) = ∫_0^ℓ σ/E = 0.

The indicator η = D_q(x) of ``symbolic.indicator.local_source`` (to h⁴, with the node horizon
q = min(k, n − k, m) of the PD model) and the flux defect Ψ_m are evaluated on a sample grid of
grid nodes: every node for small bars, every s-th one for large ones (they vary on the scale of E,
not of h), so that the placement search costs the same at 10³ and at 10⁶ unknowns. Between two
samples the rows' sources add up to a difference of Ψ_m (D = −dΨ/dx), which no sampling spoils.
Entry point: :class:`Indicator`.
"""
from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from functools import cached_property, lru_cache

import numpy as np

SAMPLES = 16384          # sample intervals at most


@dataclass
class Indicator:
    """The indicator η = D_q and the flux defect Ψ_m on the sample nodes ``k`` (grid indices),
    x = k h, with E and σ there; ``source[j]`` = Σ h D_k over the rows k_j < k ≤ k_{j+1} of the
    sample interval j (a difference of Ψ_m where the PD horizon is m at both ends of the interval,
    the trapezoid of η near the ends of the bar, where it shrinks)."""

    k: np.ndarray
    x: np.ndarray
    E: np.ndarray
    sigma: np.ndarray
    eta: np.ndarray
    psi: np.ndarray
    source: np.ndarray
    h: Fraction
    n: int
    m: int
    bc: str
    cubic_exact: bool      # the load makes the local solution locally cubic where E is constant

    @classmethod
    def build(cls, problem, h: Fraction, m: int) -> "Indicator":
        import sympy as sp
        from pdcouple.symbolic.expressions import x as X
        from pdcouple.loads import problem_data, _modulus_expr
        n = int(problem.length / h)
        stride = max(1, -(-n // SAMPLES))
        k = np.arange(0, n + 1, stride)
        k = k if k[-1] == n else np.append(k, n)
        xs = k * float(h)
        data = problem_data(problem, "float64")
        E_expr = sp.Rational(problem.constant_E.numerator, problem.constant_E.denominator) \
            if problem.constant_E is not None else _modulus_expr(problem.E)
        f_expr = data.fb
        Es = _values(E_expr, xs)
        sigma = _stress(problem, data, E_expr, f_expr, xs, Es)
        qs = np.minimum(np.minimum(k, n - k), m).astype(float)
        eta_fun, psi_fun = _functions(E_expr, f_expr)
        eta = np.broadcast_to(np.asarray(eta_fun(xs, sigma, qs, float(h)), dtype=float), xs.shape).copy()
        psi = np.broadcast_to(np.asarray(psi_fun(xs, sigma, float(m), float(h)), dtype=float), xs.shape).copy()
        eta[qs <= 1] = 0.0
        interior = _interior(k, n, m)
        src = np.where(interior, psi[:-1] - psi[1:], np.diff(xs) * (eta[1:] + eta[:-1]) / 2)
        poly = sp.Poly(f_expr, X) if f_expr.is_polynomial(X) else None
        cubic = poly is not None and poly.degree() <= 1
        return cls(k, xs, Es, sigma, eta, psi, src, h, n, m, problem.bc, cubic)

    def sharpened(self, u: np.ndarray, bar) -> "Indicator":
        """The same samples with the sources of a solution u on the grid, discrete instead of Taylor:
        differences of the discrete flux defect (``pdcouple.adapt.estimate.bond_flux``) at the
        sections k_j + ½, and the PD rows themselves near the ends. No truncation, so they stay
        right where δ is not small against the scale on which E varies. Only the sample intervals
        that hold a row where D_q u can be nonzero (``bar.active``) get a source; η and Ψ stay the
        Taylor ones of the local solution."""
        from dataclasses import replace
        from .estimate import bond_flux, pd_rows
        E, k, n = bar.E, self.k, self.n
        first = np.searchsorted(bar.active, k, side="right")          # active rows ≤ k_j
        intervals = np.flatnonzero(first[1:] > first[:-1])            # an active row in (k_j, k_{j+1}]
        src = np.zeros(k.size - 1)
        interior = _interior(k, n, self.m)
        inner = intervals[interior[intervals]]
        if inner.size:
            cuts = np.unique(np.concatenate((k[inner], k[inner + 1])))
            psi = bond_flux(u, E, self.h, self.m, cuts)
            src[inner] = psi[np.searchsorted(cuts, k[inner])] - psi[np.searchsorted(cuts, k[inner + 1])]
            # what rounding u leaves in a difference of two fluxes (each ~ 2 eps E |u| / (m h)) is no source
            rows = np.arange(int(k[inner[0]]), int(k[inner[-1] + 1]) + 1)
            noise = 16 * np.finfo(float).eps * float(np.max(E[rows])) * float(np.max(np.abs(u[rows]))) \
                / (self.m * float(self.h))
            src[inner[np.abs(src[inner]) < noise]] = 0.0
        for j in intervals[~interior[intervals]]:
            rows = np.arange(k[j] + 1, min(k[j + 1] + 1, n))
            if rows.size:
                d = pd_rows(u, E, self.h, self.m, rows) - pd_rows(u, E, self.h, 1, rows)
                src[j] = float(self.h) * float(np.sum(d))
        return replace(self, source=src)

    def outside(self, patches, at: np.ndarray | None = None) -> np.ndarray:
        """Mask of the sample intervals (all, or those ``at``) where the coupled model uses FD rows
        (outside every patch)."""
        j = np.arange(self.k.size - 1) if at is None else at
        out = np.ones(j.size, dtype=bool)
        for ka, kb in patches:
            out &= (self.k[j + 1] <= ka) | (self.k[j] >= kb)
        return out

    @cached_property
    def nonzero(self) -> np.ndarray:
        """The sample intervals with a source."""
        return np.flatnonzero(self.source)

    @cached_property
    def compliance(self) -> np.ndarray:
        """∫1/E from 0 to each sample (trapezoid)."""
        return np.concatenate(([0.0], np.cumsum(np.diff(self.x) * (1 / self.E[1:] + 1 / self.E[:-1]) / 2)))


def _interior(k: np.ndarray, n: int, m: int) -> np.ndarray:
    """Sample intervals whose rows all have the full horizon m (no end of the bar within m)."""
    return (k[:-1] >= m) & (k[1:] <= n - m - 1)


@lru_cache(maxsize=32)
def _functions(E_expr, f_expr):
    """D_q and Ψ_q to h⁴ on the local solution as numpy functions of (x, σ, q, h), derived once per (E, f_b);
    with common subexpressions evaluated once (the expansions repeat the derivatives of E many times:
    ten times faster on the samples)."""
    import sympy as sp
    from pdcouple.symbolic import indicator as ind
    from pdcouple.symbolic.expressions import x as X
    args = (X, ind.sigma, ind.q, ind.h)
    return (sp.lambdify(args, ind.local_source(E_expr, f_expr, ind.q, order=4), "numpy", cse=True),
            sp.lambdify(args, ind.local_flux_defect(E_expr, f_expr, ind.q, order=4), "numpy", cse=True))


@lru_cache(maxsize=32)
def _antiderivative(f_expr):
    """F(x) = ∫_0^x f_b in closed form, or None when sympy leaves the integral (then a quadrature)."""
    import sympy as sp
    from pdcouple.symbolic.expressions import x as X
    t = sp.Symbol("t", real=True)
    F = sp.integrate(f_expr.subs(X, t), (t, 0, X))
    return None if F.has(sp.Integral) else F


def _values(expr, xs: np.ndarray) -> np.ndarray:
    from pdcouple.symbolic.manufactured import numpy_callable
    return numpy_callable(expr)(xs)


def _stress(problem, data, E_expr, f_expr, xs, Es) -> np.ndarray:
    """σ at the sample points (module docstring)."""
    if not problem.given_load:
        return _values(data.flux, xs)
    F = _antiderivative(f_expr)
    if F is None:
        fs = _values(f_expr, xs)
        Fs = np.concatenate(([0.0], np.cumsum(np.diff(xs) * (fs[1:] + fs[:-1]) / 2)))
    else:
        Fs = _values(F, xs)
    if problem.bc == "mixed":
        return float(problem.traction) + (Fs[-1] - Fs)
    g = 1.0 / Es
    w = np.diff(xs)
    sigma0 = np.sum(w * (Fs * g)[1:] + w * (Fs * g)[:-1]) / np.sum(w * (g[1:] + g[:-1]))
    return sigma0 - Fs
