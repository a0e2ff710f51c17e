"""The indicator on the local solution: the flux defect Ψ (symbolic.indicator) on a sample grid.

The local model's stress σ = E u′ follows from the load alone where the bar is statically
determinate, and from one quadrature where it is not (extensions §2, §6):

* manufactured u: σ = E u′;
* given load, mixed: σ(x) = g + ∫_x^ℓ f_b;
* given load, Dirichlet: σ(x) = σ₀ − ∫_0^x f_b with σ₀ fixed by u(ℓ) = ∫_0^ℓ σ/E = 0.

Ψ_q(x) of ``symbolic.indicator.local_flux_defect`` (to h⁴, with the node horizon q = min(k, n − k,
m) of the PD model) is evaluated on a sample grid of grid nodes: every node for small bars, every
s-th one for large ones (Ψ varies on the scale of E, not of h), so that the placement search costs
the same at 10³ and at 10⁶ unknowns. Entry point: :class:`Indicator`.
"""
from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from functools import lru_cache

import numpy as np

SAMPLES = 16384          # sample intervals at most


@dataclass
class Indicator:
    """Ψ on the sample nodes ``k`` (grid indices), x = k h, with E and σ there."""

    k: np.ndarray
    x: np.ndarray
    E: np.ndarray
    sigma: np.ndarray
    psi: np.ndarray
    h: Fraction
    n: int
    m: int
    bc: str
    cubic_exact: bool      # the load makes the local solution locally cubic where E is constant

    @classmethod
    def build(cls, problem, h: Fraction, m: int) -> "Indicator":
        import sympy as sp
        from pdcouple.symbolic import indicator as ind
        from pdcouple.symbolic.expressions import x as X
        from pdcouple.loads import problem_data, _modulus_expr
        n = int(problem.length / h)
        stride = max(1, -(-n // SAMPLES))
        k = np.unique(np.concatenate((np.arange(0, n + 1, stride), [n])))
        xs = k * float(h)
        data = problem_data(problem, "float64")
        E_expr = sp.Rational(problem.constant_E.numerator, problem.constant_E.denominator) \
            if problem.constant_E is not None else _modulus_expr(problem.E)
        f_expr = data.fb
        E_fun = sp.lambdify(X, E_expr, "numpy")
        Es = np.broadcast_to(np.asarray(E_fun(xs), dtype=float), xs.shape).copy()
        sigma = _stress(problem, data, E_expr, f_expr, xs, Es)
        qs = np.minimum(np.minimum(k, n - k), m).astype(float)
        psi_fun = _flux_defect_function(E_expr, f_expr)
        psi = np.broadcast_to(np.asarray(psi_fun(xs, sigma, qs, float(h)), dtype=float), xs.shape).copy()
        psi[qs <= 1] = 0.0
        poly = sp.Poly(f_expr, X) if f_expr.is_polynomial(X) else None
        cubic = poly is not None and poly.degree() <= 1
        return cls(k, xs, Es, sigma, psi, h, n, m, problem.bc, cubic)

    def outside(self, patches) -> np.ndarray:
        """Mask of the samples where the coupled model uses FD rows (outside every open patch)."""
        out = np.ones(self.k.size, dtype=bool)
        for ka, kb in patches:
            out &= ~((self.k > ka) & (self.k < kb))
        return out


@lru_cache(maxsize=32)
def _flux_defect_function(E_expr, f_expr):
    """Ψ_q to h⁴ on the local solution as a numpy function of (x, σ, q, h), derived once per (E, f_b)."""
    import sympy as sp
    from pdcouple.symbolic import indicator as ind
    from pdcouple.symbolic.expressions import x as X
    return sp.lambdify((X, ind.sigma, ind.q, ind.h), ind.local_flux_defect(E_expr, f_expr, ind.q, order=4), "numpy")


def _stress(problem, data, E_expr, f_expr, xs, Es) -> np.ndarray:
    """σ at the sample points (module docstring)."""
    import sympy as sp
    from pdcouple.symbolic.expressions import x as X
    if not problem.given_load:
        flux = sp.lambdify(X, data.flux, "numpy")
        return np.broadcast_to(np.asarray(flux(xs), dtype=float), xs.shape).copy()
    t = sp.Symbol("t", real=True)
    F = sp.integrate(f_expr.subs(X, t), (t, 0, X))
    if F.has(sp.Integral):
        fs = np.broadcast_to(np.asarray(sp.lambdify(X, f_expr, "numpy")(xs), dtype=float), xs.shape)
        Fs = np.concatenate(([0.0], np.cumsum(np.diff(xs) * (fs[1:] + fs[:-1]) / 2)))
    else:
        Fs = np.broadcast_to(np.asarray(sp.lambdify(X, F, "numpy")(xs), dtype=float), xs.shape)
    if problem.bc == "mixed":
        return float(problem.traction) + (Fs[-1] - Fs)
    g = 1.0 / Es
    w = np.diff(xs)
    sigma0 = np.sum(w * (Fs * g)[1:] + w * (Fs * g)[:-1]) / np.sum(w * (g[1:] + g[:-1]))
    return sigma0 - Fs
