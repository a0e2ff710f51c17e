"""Estimates of ‖u_CM − u_PD‖∞ without the fine solve (extensions §6).

The error e = u_CM − u_PD solves A_PD e = r, r = A_PD u_CM − f_b the residual of the nonlocal
equations at the coupled solution. Where the coupled model uses finite-difference rows, those hold,
so r = (A_PD − A_FD) u_CM = −δ_h F / h: the difference of the *flux defect* F across the sections
k ± ½ — the nonlocal bond force across a section minus the local stress there
(``symbolic.indicator``); inside a patch the PD rows hold and F = 0. Weighted by the local model's
Green's function (the dual solve of −(E w′)′ = r with the bar's boundary conditions, in closed form
in 1D) the error is

    e(x) = ∫_0^x (F(t) + C) / E(t) dt,   C = 0 (mixed: no flux at ℓ), C = −∫F/E / ∫1/E (Dirichlet).

:func:`profile` is this integral (trapezoid); :func:`predicted` feeds it the indicator Ψ on the
local solution (a priori, for the placement); :func:`posterior` the discrete flux defect of the
coupled solution itself (a posteriori),

    F_{k+½} = h Σ_{bonds i ≤ k < l, l − i ≤ q} ω_{l−i}/((l − i) h) · (E_i + E_l)/(q h)² · (u_l − u_i) − (same, q = 1),

the PD row's bond forces in flux form with the trapezoid weights of ``symbolic.stencils`` (q = 1 is
the FD flux E_{k+½}(u_{k+1} − u_k)/h). In flux form the rounding of u enters F as eps·E|u|/h, not
the eps·E|u|/h² of a row residual, so the estimate stays clean at 10⁶ unknowns. Left out: the
residuals of the coupling rows themselves (interfaces; they vanish where the solution is a cubic
and E constant there) and the difference between the local and nonlocal Green's functions.
"""
from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from functools import lru_cache

import numpy as np


def from_right(values: np.ndarray) -> np.ndarray:
    """F_j = Σ_{i ≥ j} values_i, with a zero after the last: the flux a source leaves to its left."""
    return np.concatenate((np.cumsum(values[::-1])[::-1], [0.0]))


def _green(steps: np.ndarray, bc: str, compliance) -> np.ndarray:
    """e from its increments; for Dirichlet minus the multiple of ∫1/E (``compliance()``, its
    increments) that makes e(ℓ) = 0 (module docstring)."""
    e = np.concatenate(([0.0], np.cumsum(steps)))
    if bc == "dirichlet":
        c = np.concatenate(([0.0], np.cumsum(compliance())))
        e = e - c * (e[-1] / c[-1])
    return e


def profile(x: np.ndarray, flux: np.ndarray, E: np.ndarray, bc: str) -> np.ndarray:
    """e at the points x from the flux defect and E there (trapezoid; module docstring)."""
    w = np.diff(x)
    g = flux / E
    return _green(w * (g[1:] + g[:-1]) / 2, bc, lambda: w * (1 / E[1:] + 1 / E[:-1]) / 2)


def predicted(indicator, patches) -> float:
    """max |e| from the indicator's sources outside the patches: F(x_j) = Σ_{i ≥ j} source_i."""
    flux = from_right(np.where(indicator.outside(patches), indicator.source, 0.0))
    return float(np.max(np.abs(profile(indicator.x, flux, indicator.E, indicator.bc))))


@lru_cache(maxsize=None)
def _bond_weights(q: int) -> tuple[float, ...]:
    """ω_L / (L q²) in units of 1/h for L = 1..q, from the trapezoid weights of symbolic.stencils."""
    from pdcouple.symbolic.stencils import trapezoid_weights
    return tuple(float(w / (L * q * q)) for L, w in enumerate(trapezoid_weights(q), start=1))


def active_rows(E_nodes, n: int, m: int, cubic_exact: bool) -> np.ndarray:
    """Rows k (1..n−1) where D_q u can be nonzero: all, unless the load keeps the solution a cubic
    where E is constant; then within m + 1 of a change of E_k."""
    if not cubic_exact:
        return np.arange(1, n)
    if np.ndim(E_nodes) == 0:
        return np.arange(0)
    change = np.flatnonzero(E_nodes[1:] != E_nodes[:-1])
    if change.size == 0:
        return np.arange(0)
    mark = np.zeros(n + 2, dtype=np.int64)
    np.add.at(mark, np.maximum(change - m, 1), 1)
    np.add.at(mark, np.minimum(change + m + 2, n), -1)
    active = np.flatnonzero(np.cumsum(mark)[:n] > 0)
    return active[(active >= 1) & (active <= n - 1)]


def bond_flux(u: np.ndarray, E: np.ndarray, h: Fraction, m: int, cuts: np.ndarray, local: bool = True) -> np.ndarray:
    """The PD flux Φ_{k+½} of horizon min(m, k + 1, n − k) at the given (sorted) cuts (module
    docstring), minus the FD flux E_{k+½}(u_{k+1} − u_k)/h when ``local`` (then the flux defect).
    Runs of consecutive cuts go by slices (for each bond length L the bond terms
    (E_i + E_{i+L})(u_{i+L} − u_i) once, then the L of them that cross each section); scattered cuts
    (a sample grid) by gathering."""
    n = u.size - 1
    out = np.zeros(cuts.size)
    if not cuts.size:
        return out
    qs = np.minimum(np.minimum(cuts + 1, n - cuts), m)
    breaks = np.flatnonzero((np.diff(cuts) != 1) | (np.diff(qs) != 0)) + 1
    if breaks.size > cuts.size // 64:
        for q in np.unique(qs).tolist():
            here = qs == q
            out[here] = _gathered(u, E, cuts[here], int(q), local) / float(h)
        return out
    for s0, s1 in zip(np.concatenate(([0], breaks)).tolist(), np.concatenate((breaks, [cuts.size])).tolist()):
        c0, c1, q = int(cuts[s0]), int(cuts[s1 - 1]) + 1, int(qs[s0])
        total = np.zeros(c1 - c0)
        for L, w in enumerate(_bond_weights(q), start=1):
            lo = c0 - L + 1                                  # bonds (i, i + L) with lo ≤ i < c1
            bonds = (E[lo:c1] + E[lo + L:c1 + L]) * (u[lo + L:c1 + L] - u[lo:c1])
            part = np.zeros(c1 - c0)
            for t in range(L):                               # i = k − t for the cut k + ½
                part += bonds[L - 1 - t:L - 1 - t + c1 - c0]
            total += w * part
        if local:
            total -= 0.5 * (E[c0:c1] + E[c0 + 1:c1 + 1]) * (u[c0 + 1:c1 + 1] - u[c0:c1])
        out[s0:s1] = total / float(h)
    return out


def _gathered(u, E, k: np.ndarray, q: int, local: bool) -> np.ndarray:
    """h Φ_{k+½} (or the defect) at scattered cuts k of one horizon q, by fancy indexing."""
    total = np.zeros(k.size)
    for L, w in enumerate(_bond_weights(q), start=1):
        part = np.zeros(k.size)
        for t in range(L):
            i = k - t
            part += (E[i] + E[i + L]) * (u[i + L] - u[i])
        total += w * part
    if local:
        total -= 0.5 * (E[k] + E[k + 1]) * (u[k + 1] - u[k])
    return total


def pd_rows(u: np.ndarray, E: np.ndarray, h: Fraction, m: int, rows: np.ndarray) -> np.ndarray:
    """(A_PD u)_k at interior rows k: Σ_j ω_j/(j h) · (E_k + E_{k±j})/(q_k h)² · (u_k − u_{k±j}),
    q_k = min(k, n − k, m) (extensions §4), with the trapezoid weights of symbolic.stencils."""
    n = u.size - 1
    out = np.zeros(rows.size)
    qk = np.minimum(np.minimum(rows, n - rows), m)
    for q in range(1, m + 1):
        here = qk == q
        if not here.any():
            continue
        k = rows[here]
        total = np.zeros(k.size)
        for j, w in enumerate(_bond_weights(q), start=1):
            for s in (j, -j):
                total += w * (E[k] + E[k + s]) * (u[k] - u[k + s])
        out[here] = total / float(h) ** 2
    return out


@dataclass(frozen=True)
class Bar:
    """What the a posteriori estimate reads of the bar, once per adaptation (it does not depend on the
    placement): the nodal E_k and f_b, E_{k+½}, the compliance c_k = Σ_{j<k} h/E_{j+½} (the local
    Green's function, module docstring) and the rows where D_q u can be nonzero (:func:`active_rows`)."""

    E: np.ndarray
    fb: np.ndarray
    Ehalf: np.ndarray
    compliance: np.ndarray
    active: np.ndarray
    h: Fraction
    m: int
    bc: str

    @classmethod
    def of(cls, E_nodes, fb, h: Fraction, n: int, m: int, bc: str, cubic_exact: bool) -> "Bar":
        E = np.broadcast_to(np.asarray(E_nodes, dtype=float), (n + 1,))
        Ehalf = 0.5 * (E[1:] + E[:-1])
        compliance = np.concatenate(([0.0], np.cumsum(float(h) / Ehalf)))
        return cls(E, np.broadcast_to(np.asarray(fb, dtype=float), (n + 1,)), Ehalf, compliance,
                   active_rows(E_nodes, n, m, cubic_exact), h, m, bc)

    @property
    def n(self) -> int:
        return self.E.size - 1


def _rows_near(n: int, m: int, patches) -> tuple:
    """(rows inside a patch, rows within 2m + 2 of an interface), both off the m rows at each end."""
    inside, near = [], []
    w = 2 * m + 2
    for ka, kb in patches:
        inside.append(np.arange(ka, kb + 1))
        for k in (ka, kb):
            near.append(np.arange(max(1, k - w), min(n, k + w + 1)))
    inside = np.unique(np.concatenate(inside)) if inside else np.zeros(0, dtype=np.int64)
    near = np.unique(np.concatenate(near)) if near else np.zeros(0, dtype=np.int64)
    return inside, near[(near > m) & (near < n - m)]


def _member(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Mask of the entries of ``a`` that are in the sorted array ``b``."""
    if not b.size:
        return np.zeros(a.size, dtype=bool)
    i = np.minimum(np.searchsorted(b, a), b.size - 1)
    return b[i] == a


def posterior(u: np.ndarray, bar: Bar, patches) -> tuple:
    """(max |e|, e at the nodes) from the coupled solution u on the grid nodes.

    h r_k = h ((A_PD u)_k − f_b(x_k)), the residual of the PD row k at u, is taken in flux form where
    the horizon is m: Ψ_{k−½} − Ψ_{k+½} with the flux defect Ψ on the finite-difference rows away
    from the patches (there the FD rows hold), Φ_{k−½} − Φ_{k+½} − h f_b(x_k) with the PD flux Φ on
    the rows within 2m + 2 nodes of an interface (there the coupling rows hold instead); directly
    on the rows within m of an end (the horizon shrinks); zero inside a patch, where the PD rows
    hold, and on the rows where D_q u vanishes identically (``bar.active``). Sums of flux
    differences telescope, so the rounding of u does not pile up over many rows. Then
    F_{k+½} = Σ_{j > k} h r_j and e by the local Green's function (module docstring), evaluated on
    the window of rows where r ≠ 0: to its left F is the constant total and e = F c (c the
    compliance), to its right F = 0 and e constant, so the cost is that of the window."""
    n, m, hf, E, fbs = bar.n, bar.m, float(bar.h), bar.E, bar.fb
    inside, near = _rows_near(n, m, patches)
    active = bar.active
    ends = np.concatenate((np.arange(1, min(m, n - 1) + 1), np.arange(max(m + 1, n - m), n)))
    plain = active[~_member(active, inside) & ~_member(active, near) & (active > m) & (active < n - m)]
    edge = ends[_member(ends, active) | _member(ends, inside)]
    rows = np.unique(np.concatenate((plain, near, edge)))
    if not rows.size:
        return 0.0, np.zeros(n + 1)
    k0, k1 = int(rows[0]), int(rows[-1])                # the window of rows k0..k1
    hr = np.zeros(k1 - k0 + 1)
    _flux_rows(hr, plain, k0, bond_flux, u, E, bar.h, m, local=True)
    _flux_rows(hr, near, k0, bond_flux, u, E, bar.h, m, local=False)
    hr[near - k0] -= hf * fbs[near]
    if edge.size:
        hr[edge - k0] = hf * (pd_rows(u, E, bar.h, m, edge) - fbs[edge])
    F = from_right(hr)                          # F_{k+½} for the sections k = k0 − 1 .. k1
    e = np.empty(n + 1)
    c = bar.compliance
    np.multiply(c[:k0], F[0], out=e[:k0])       # left of the window: e_k = F_total c_k
    e[k0:k1 + 2] = e[k0 - 1] + np.cumsum(hf * F / bar.Ehalf[k0 - 1:k1 + 1])
    e[k1 + 2:] = e[k1 + 1]
    if bar.bc == "dirichlet":
        e -= c * (e[-1] / c[-1])
    return float(np.max(np.abs(e))), e


def _flux_rows(hr: np.ndarray, rows: np.ndarray, k0: int, flux, u, E, h, m: int, local: bool) -> None:
    """hr[k − k0] = G_{k−½} − G_{k+½} on the rows, G the flux (defect when ``local``) at their sections."""
    if not rows.size:
        return
    cuts = np.unique(np.concatenate((rows - 1, rows)))
    values = flux(u, E, h, m, cuts, local=local)
    hr[rows - k0] = values[np.searchsorted(cuts, rows - 1)] - values[np.searchsorted(cuts, rows)]
