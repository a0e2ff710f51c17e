"""Estimates of ‖u_CM − u_PD‖∞ without the fine solve (extensions §6).

The error e = u_CM − u_PD solves A_PD e = r, r = A_PD u_CM − f_b the residual of the nonlocal
equations at the coupled solution. Where the coupled model uses finite-difference rows, those hold,
so r = (A_PD − A_FD) u_CM = −δ_h F / h: the difference of the *flux defect* F across the sections
k ± ½ — the nonlocal bond force across a section minus the local stress there
(``symbolic.indicator``); inside a patch the PD rows hold and F = 0. Weighted by the local model's
Green's function (the dual solve of −(E w′)′ = r with the bar's boundary conditions, in closed form
in 1D) the error is

    e(x) = ∫_0^x (F(t) + C) / E(t) dt,   C = 0 (mixed: no flux at ℓ), C = −∫F/E / ∫1/E (Dirichlet).

:class:`Profile` is this integral, held on the window where F is not constant (left of it F is
the total of the sources, right of it zero: e is then a multiple of the compliance ∫1/E, or
constant), so that its cost is that of the window and not of the bar; :func:`predicted` feeds it
the indicator Ψ on the local solution (a priori, for the placement, trapezoid on the samples);
:func:`posterior` the discrete flux defect of the coupled solution itself (a posteriori),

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


@dataclass(frozen=True)
class Profile:
    """e at the points 0..N of a grid (the nodes, or the indicator's samples) for a flux F that is a
    constant F_total left of a window of points p0..p1 and zero right of it: e = F_total c left of
    the window and e(p1) right of it, minus α c for Dirichlet (α = e_N / c_N makes e_N = 0), c the
    compliance ∫1/E at the points (module docstring). Only the window is stored
    (:func:`windowed`); outside it e is linear in c, which grows monotonically from 0, so the
    largest |e| on the grid is on the window."""

    c: np.ndarray
    p0: int
    F_total: float
    window: np.ndarray            # e at the points p0..p1
    alpha: float

    @property
    def max(self) -> float:
        return float(np.max(np.abs(self.window)))

    def full(self) -> np.ndarray:
        """e at every point."""
        p0, p1 = self.p0, self.p0 + self.window.size - 1
        e = np.empty(self.c.size)
        np.multiply(self.c[:p0], self.F_total - self.alpha, out=e[:p0])
        e[p0:p1 + 1] = self.window
        e[p1 + 1:] = self.window[-1] - self.alpha * (self.c[p1 + 1:] - self.c[p1])
        return e

    def max_difference(self, other: "Profile") -> float:
        """max |e − e_other| over the grid (both linear in F, so on the window too), for two profiles
        of one window (one placement)."""
        if (self.p0, self.window.size) != (other.p0, other.window.size):
            return float(np.max(np.abs(self.full() - other.full())))
        return float(np.max(np.abs(self.window - other.window)))


def windowed(steps: np.ndarray, p0: int, F_total: float, c: np.ndarray, bc: str) -> Profile:
    """The profile with e(p0) = F_total c(p0) and the increments e(p + 1) − e(p) = ``steps`` on the
    window from p0, where the flux is not constant (module docstring)."""
    window = np.empty(steps.size + 1)
    window[0] = F_total * c[p0]
    np.cumsum(steps, out=window[1:])
    window[1:] += window[0]
    alpha = 0.0
    if bc == "dirichlet":
        alpha = window[-1] / c[-1]
        window -= alpha * c[p0:p0 + window.size]
    return Profile(c, p0, F_total, window, alpha)


def predicted(indicator, patches) -> float:
    """max |e| from the indicator's sources outside the patches: F(x_j) = Σ_{i ≥ j} source_i, on the
    window of the sample intervals that have a source (trapezoid; module docstring)."""
    nonzero = indicator.nonzero
    keep = nonzero[indicator.outside(patches, nonzero)]
    if not keep.size:
        return 0.0
    i0, i1 = int(keep[0]), int(keep[-1])
    src = np.zeros(i1 - i0 + 1)
    src[keep - i0] = indicator.source[keep]
    F = from_right(src)                         # at the samples i0..i1 + 1
    g = F / indicator.E[i0:i1 + 2]
    steps = np.diff(indicator.x[i0:i1 + 2]) * (g[1:] + g[:-1]) / 2
    return windowed(steps, i0, float(F[0]), indicator.compliance, indicator.bc).max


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
    placement): the nodal E_k and f_b, the compliance c_k = Σ_{j<k} h/E_{j+½} (the local
    Green's function, module docstring) and the rows where D_q u can be nonzero (:func:`active_rows`)."""

    E: np.ndarray
    fb: np.ndarray
    compliance: np.ndarray
    active: np.ndarray
    h: Fraction
    m: int
    bc: str

    @classmethod
    def of(cls, E_nodes, fb, h: Fraction, n: int, m: int, bc: str, cubic_exact: bool) -> "Bar":
        E = np.broadcast_to(np.asarray(E_nodes, dtype=float), (n + 1,))
        compliance = np.empty(n + 1)
        compliance[0] = 0.0
        np.add(E[1:], E[:-1], out=compliance[1:])               # 2 E_{k+½}
        np.divide(2.0 * float(h), compliance[1:], out=compliance[1:])
        np.cumsum(compliance[1:], out=compliance[1:])
        return cls(E, np.broadcast_to(np.asarray(fb, dtype=float), (n + 1,)), compliance,
                   active_rows(E_nodes, n, m, cubic_exact), h, m, bc)

    def Ehalf(self, k0: int, k1: int) -> np.ndarray:
        """E_{k+½} = (E_k + E_{k+1}) / 2 for k = k0..k1−1."""
        return 0.5 * (self.E[k0:k1] + self.E[k0 + 1:k1 + 1])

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
    """(max |e|, the :class:`Profile` of e at the nodes) from the coupled solution u on the grid nodes.

    h r_k = h ((A_PD u)_k − f_b(x_k)), the residual of the PD row k at u, is taken in flux form where
    the horizon is m: Ψ_{k−½} − Ψ_{k+½} with the flux defect Ψ on the finite-difference rows away
    from the patches (there the FD rows hold), Φ_{k−½} − Φ_{k+½} − h f_b(x_k) with the PD flux Φ on
    the rows within 2m + 2 nodes of an interface (there the coupling rows hold instead); directly
    on the rows within m of an end (the horizon shrinks); zero inside a patch, where the PD rows
    hold, and on the rows where D_q u vanishes identically (``bar.active``). Sums of flux
    differences telescope, so the rounding of u does not pile up over many rows. Then
    F_{k+½} = Σ_{j > k} h r_j and e by the local Green's function (module docstring), on the window
    of rows where r ≠ 0 (:class:`Profile`), so the cost is that of the window."""
    n, m, hf, E, fbs = bar.n, bar.m, float(bar.h), bar.E, bar.fb
    inside, near = _rows_near(n, m, patches)
    active = bar.active
    ends = np.concatenate((np.arange(1, min(m, n - 1) + 1), np.arange(max(m + 1, n - m), n)))
    plain = active[~_member(active, inside) & ~_member(active, near) & (active > m) & (active < n - m)]
    edge = ends[_member(ends, active) | _member(ends, inside)]
    rows = np.unique(np.concatenate((plain, near, edge)))
    if not rows.size:
        return 0.0, windowed(np.zeros(0), 0, 0.0, bar.compliance, bar.bc)
    k0, k1 = int(rows[0]), int(rows[-1])                # the window of rows k0..k1
    hr = np.zeros(k1 - k0 + 1)
    _flux_rows(hr, plain, k0, u, E, bar.h, m, local=True)
    _flux_rows(hr, near, k0, u, E, bar.h, m, local=False)
    hr[near - k0] -= hf * fbs[near]
    if edge.size:
        hr[edge - k0] = hf * (pd_rows(u, E, bar.h, m, edge) - fbs[edge])
    F = from_right(hr)                          # F_{k+½} for the sections k = k0 − 1 .. k1 (F = 0 at k1)
    profile = windowed(hf * F[:-1] / bar.Ehalf(k0 - 1, k1), k0 - 1, float(F[0]), bar.compliance, bar.bc)
    return profile.max, profile


def _flux_rows(hr: np.ndarray, rows: np.ndarray, k0: int, u, E, h, m: int, local: bool) -> None:
    """hr[k − k0] = G_{k−½} − G_{k+½} on the rows, G the bond flux (its defect when ``local``) at their
    sections (:func:`bond_flux`)."""
    if not rows.size:
        return
    cuts = np.unique(np.concatenate((rows - 1, rows)))
    values = bond_flux(u, E, h, m, cuts, local=local)
    hr[rows - k0] = values[np.searchsorted(cuts, rows - 1)] - values[np.searchsorted(cuts, rows)]
