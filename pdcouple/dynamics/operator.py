"""The coupled operator with the constraints eliminated, its spectrum and the explicit time step.

With the rows split as in :mod:`pdcouple.dynamics.structure` — equations of motion (rows I,
each moving its own unknown x) and constraints (rows C on the other unknowns y) — ρ ü = F − K u
reads

    ρ ẍ = −(K_II x + K_IJ y),     C_I x + C_J y = 0,

so y = −C_J⁻¹ C_I x and ρ ẍ = −A x with the reduced operator A = K_II − K_IJ C_J⁻¹ C_I. C_J is
small (the unknowns no equation of motion owns: the Dirichlet nodes, the overlaps' copies, the
interface duplicates) and factored once (``scipy.sparse.linalg.splu``); K_IJ and C_I touch only
the rows and columns next to the interfaces, kept as small dense blocks.

Central differences x^{n+1} = 2x^n − x^{n−1} − (Δt²/ρ) A x^n are stable when every eigenvalue λ of
A/ρ is real, non-negative and λ Δt² ≤ 4; the step is a safety factor times 2/√λ_max. A/ρ of a
coupling is not symmetric, so its eigenvalues may leave the real axis: :func:`spectrum` computes
them all (dense) for small operators; for large ones, the modes that can leave the bulk band are
localized at the interfaces (and, for the PD model, at the ends), so it computes them on a *probe*
bar with the same patch and short finite-difference regions; the rest of the spectrum is the bulk
lattices' band, whose top ω_max² is known in closed form (:mod:`pdcouple.symbolic.dispersion`),
and ARPACK checks λ_max on the whole operator. Main entry points:
:func:`reduce`, :class:`Reduced`, :func:`spectrum`.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sps
import scipy.sparse.linalg as spla

from .structure import StaticSystem

DENSE_MAX = 800
ARPACK_MAX = 200_000          # above it the clustered top of the band costs more than it tells


@dataclass
class Reduced:
    """A/ρ = (K_II − K_IJ C_J⁻¹ C_I)/ρ of one static system (module docstring)."""

    system: StaticSystem
    rho: float
    K_II: sps.csr_matrix
    coupled_rows: np.ndarray
    K_IJ: np.ndarray
    coupled_cols: np.ndarray
    C_I: np.ndarray
    lu: object

    @property
    def size(self) -> int:
        return self.K_II.shape[0]

    def constrained(self, x: np.ndarray) -> np.ndarray:
        """y = −C_J⁻¹ C_I x: the constraint unknowns that go with x."""
        if not len(self.coupled_cols):
            return np.zeros(self.lu.shape[0]) if self.lu is not None else np.zeros(0)
        return -self.lu.solve(self.C_I @ x[self.coupled_cols])

    def apply(self, x: np.ndarray) -> np.ndarray:
        """(A/ρ) x."""
        out = self.K_II @ x
        if len(self.coupled_rows):
            out[self.coupled_rows] += self.K_IJ @ self.constrained(x)
        return out / self.rho

    def matrix(self) -> sps.csr_matrix:
        """A/ρ as a sparse matrix (the correction is dense only on coupled rows × coupled columns)."""
        if not len(self.coupled_rows):
            return (self.K_II / self.rho).tocsr()
        S = -self.lu.solve(self.C_I)
        block = self.K_IJ @ S
        corr = sps.coo_matrix((block.ravel(), (np.repeat(self.coupled_rows, len(self.coupled_cols)),
                                               np.tile(self.coupled_cols, len(self.coupled_rows)))),
                              shape=self.K_II.shape)
        return ((self.K_II + corr) / self.rho).tocsr()

    def full(self, x: np.ndarray) -> np.ndarray:
        """All unknowns (the kernel's order) from the inertial ones."""
        s = self.system.structure
        U = np.zeros(s.size)
        U[s.own] = x
        U[s.free] = self.constrained(x)
        return U


def reduce(system: StaticSystem, rho: float = 1.0) -> Reduced:
    """Eliminate the constraint unknowns of ``system`` (module docstring)."""
    s, K = system.structure, system.K.tocsr()
    rows = K[s.inertial]
    K_II = rows[:, s.own].tocsr()
    K_IJ = rows[:, s.free].tocsr()
    C = K[s.constraint]
    C_I, C_J = C[:, s.own].tocsc(), C[:, s.free].tocsc()
    coupled_rows = np.unique(K_IJ.nonzero()[0])
    coupled_cols = np.unique(C_I.nonzero()[1])
    lu = spla.splu(C_J) if C_J.shape[0] else None
    return Reduced(system, float(rho), K_II, coupled_rows, K_IJ[coupled_rows].toarray(), coupled_cols,
                   C_I[:, coupled_cols].toarray(), lu)


@dataclass(frozen=True)
class Spectrum:
    """Extremes of the spectrum of A/ρ: λ_max (largest |λ|), the largest |Im λ| and the smallest Re λ."""

    lambda_max: float
    max_imag: float
    min_real: float
    how: str

    @property
    def real_nonnegative(self) -> bool:
        """Every eigenvalue on the non-negative real axis, to a tolerance of 1e-9 λ_max (round-off of
        a dense eigen-solve of a nonsymmetric matrix with entries of size λ_max)."""
        tol = 1e-9 * self.lambda_max
        return self.max_imag <= tol and self.min_real >= -tol

    def dt_max(self) -> float:
        return 2.0 / np.sqrt(self.lambda_max)

    def record(self) -> dict:
        return {"lambda_max": self.lambda_max, "max_imag": self.max_imag, "min_real": self.min_real,
                "how": self.how, "real_nonnegative": self.real_nonnegative, "dt_max": self.dt_max()}


def dense_spectrum(reduced: Reduced) -> np.ndarray:
    return np.linalg.eigvals(reduced.matrix().toarray())


def bulk_bound(method: str, m: int, E: float, rho: float, h: float) -> float:
    """ρω_max²/… of the lattices filling the bar away from interfaces and ends: 4E/(ρh²) of the FD
    lattice (present in every method but the PD model), ω_max² of the PD stencil (symbolic.dispersion)."""
    from pdcouple.symbolic.dispersion import fd, pd
    top = pd(m).omega_max2 if method == "PD" else fd().omega_max2
    return float(top) * E / (rho * h * h)


def spectrum(reduced: Reduced, probe: Reduced | None = None, bulk: float = 0.0,
             dense_max: int = DENSE_MAX) -> Spectrum:
    """All eigenvalues when the operator is small; else λ_max = max(the bulk lattices' ω_max², the
    probe's eigenvalues, ARPACK's estimate when it converges), the rest from the probe (module docstring)."""
    if reduced.size <= dense_max:
        lam = dense_spectrum(reduced)
        return Spectrum(float(np.abs(lam).max()), float(np.abs(lam.imag).max()), float(lam.real.min()),
                        f"dense, all {len(lam)} eigenvalues")
    local = dense_spectrum(probe) if probe is not None else np.zeros(1)
    top = np.zeros(1)
    try:
        if reduced.size <= ARPACK_MAX:
            top = spla.eigs(spla.LinearOperator(reduced.K_II.shape, matvec=reduced.apply, dtype=float), k=1,
                            which="LM", tol=1e-8, maxiter=300, return_eigenvectors=False)
    except spla.ArpackNoConvergence as exc:
        top = np.asarray(exc.eigenvalues)
    top = np.concatenate([np.asarray(top, dtype=complex).ravel(), [0]])
    lam_max = float(max(np.abs(top).max(), np.abs(local).max(), bulk))
    return Spectrum(lam_max, float(max(np.abs(local.imag).max(), np.abs(top.imag).max())), float(local.real.min()),
                    f"bulk lattice bound {bulk:.6g}, ARPACK on {reduced.size} unknowns"
                    f"{'' if reduced.size <= ARPACK_MAX else ' skipped'}, all eigenvalues of a "
                    f"probe bar of {probe.size if probe else 0} unknowns")
