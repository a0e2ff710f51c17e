"""Banded systems from generated kernels, in float64, exact rationals or mpmath.

:func:`assemble` calls a generated kernel's ``values``, ``banded`` and ``rhs`` functions; the
matrix is held in the ``scipy.linalg.solve_banded`` layout ``ab[u + i - j, j] = A[i, j]`` with the
rows exactly as the paper writes them (sections 5.2–5.4). The modulus is a constant (folded into
the kernel's values) or the vector of nodal values E_k (docs/discretization.md), which the kernel's
``banded`` applies. No coefficient is typed here.
"""
from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from types import ModuleType

import numpy as np

ARITHMETICS = ("float64", "exact", "mpmath")


@dataclass
class System:
    """A banded linear system A U = r of one method on one grid."""

    kernel: ModuleType
    sizes: tuple[int, ...]
    h: object
    ab: np.ndarray
    lower: int
    upper: int
    rhs: np.ndarray
    arithmetic: str

    @property
    def size(self) -> int:
        return self.ab.shape[1]

    @property
    def n(self) -> int:
        return sum(self.sizes)

    def to_grid(self, U) -> np.ndarray:
        return self.kernel.to_grid(*self.sizes, np.asarray(U) if not isinstance(U, np.ndarray) else U)

    def sparse(self):
        """The matrix as scipy.sparse CSR (float64 systems)."""
        import scipy.sparse as sps
        offsets = np.arange(self.upper, -self.lower - 1, -1)
        return sps.dia_matrix((np.asarray(self.ab, dtype=float), offsets), shape=(self.size, self.size)).tocsr()

    def dense(self) -> np.ndarray:
        """Dense copy, for small diagnostics only."""
        return self.sparse().toarray()


def number_type(arithmetic: str, dps: int | None = None):
    """(convert, exact-pair converter) for an arithmetic."""
    if arithmetic == "float64":
        return float, None
    if arithmetic == "exact":
        return Fraction, Fraction
    if arithmetic == "mpmath":
        import mpmath

        def to_mpf(value):
            if isinstance(value, Fraction):
                return mpmath.mpf(value.numerator) / value.denominator
            return mpmath.mpf(value)
        return to_mpf, lambda p, q: mpmath.mpf(p) / q
    raise ValueError(f"unknown arithmetic {arithmetic!r}")


def nodal_moduli(E, n: int, conv, dtype) -> tuple[object, np.ndarray]:
    """(constant folded into the values or None, the E_k given to ``banded``) for a modulus E that is
    a number or the array of E_k at the nodes 0..n."""
    if np.ndim(E) == 0:
        ones = np.ones(n + 1) if dtype is float else np.array([conv(1)] * (n + 1), dtype=object)
        return conv(E), ones
    if len(E) != n + 1:
        raise ValueError(f"E holds {len(E)} nodal values, the grid has {n + 1} nodes")
    if dtype is float:
        return None, np.asarray(E, dtype=float)
    return None, np.array([conv(v) for v in E], dtype=object)


def assemble(kernel: ModuleType, sizes: tuple[int, ...], h, E, fb, g=0, u0=0, ul=0,
             arithmetic: str = "float64", kappa_factor=1) -> System:
    """Assemble the kernel's system on sizes (n1, nd, n2) (the 2P + 1 sizes of a kernel of P patches,
    docs/discretization.md) with spacing h and modulus E.

    ``E`` is a number (a constant modulus) or the array of E_k = E(x_k) at the grid nodes 0..n;
    ``fb`` holds f_b at the grid nodes 0..n (an array of floats, Fractions or mpf); ``g`` is the
    traction at ℓ, ``u0``/``ul`` the Dirichlet data. ``kappa_factor`` scales κ (κδ²/2 = E ×
    kappa_factor), for the κ study of section 6.3. Values are converted to the arithmetic's number
    type; for ``mpmath`` the caller sets the working precision.
    """
    conv, exact = number_type(arithmetic)
    dtype = float if arithmetic == "float64" else object
    sizes = tuple(sizes)
    constant, moduli = nodal_moduli(E, sum(sizes), conv, dtype)
    V = kernel.values(conv(1), conv(h), conv(kappa_factor), exact, E=constant)
    h = conv(h)
    size = kernel.size(*sizes)
    lower, upper = kernel.bands(*sizes)
    ab = np.zeros((lower + upper + 1, size), dtype=dtype)
    if dtype is object:
        ab[:] = conv(0)
        V = np.asarray(V, dtype=object)
    kernel.banded(*sizes, V, moduli, ab)
    rhs = np.zeros(size, dtype=dtype)
    if dtype is object:
        rhs[:] = conv(0)
        fb = np.asarray([conv(v) for v in fb], dtype=object)
    else:
        fb = np.asarray(fb, dtype=float)
    kernel.rhs(*sizes, fb, conv(g), conv(u0), conv(ul), rhs)
    return System(kernel, sizes, h, ab, lower, upper, rhs, arithmetic)
