"""Banded systems from generated kernels, in float64, exact rationals or mpmath.

:func:`assemble` calls a generated kernel's ``values``, ``banded`` and ``rhs`` functions; the
matrix is held in the ``scipy.linalg.solve_banded`` layout ``ab[u + i - j, j] = A[i, j]`` with the
rows exactly as the paper writes them (sections 5.2–5.4). The modulus is a constant (folded into
the kernel's values) or the vector of nodal values E_k (docs/discretization.md), which the kernel's
``banded`` applies. No coefficient is typed here.

While ``banded`` fills the band, the column stretches it writes on each diagonal are recorded
(:attr:`System.extents`): a coupled system's wide diagonals are nonzero only near its patches, so
the split into finite-difference runs (``numeric.segmented``) reads those stretches and never the
zeros of the rest.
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
    extents: tuple | None = None     # per diagonal of ab, the (j0, j1) column stretches written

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


def _same_view(a: np.ndarray, b: np.ndarray) -> bool:
    """Whether two arrays are the same view of one buffer."""
    return (a.__array_interface__["data"][0] == b.__array_interface__["data"][0] and a.shape == b.shape
            and a.strides == b.strides)


class _Recording:
    """The band as a kernel's ``banded`` sees it: writes pass through to ``ab`` and their column
    stretches are recorded per diagonal (:func:`assemble`)."""

    def __init__(self, ab: np.ndarray):
        self.ab = ab
        self.writes: list[tuple[int, int, int]] = []

    def __getitem__(self, key):
        return self.ab[key]

    def __setitem__(self, key, value) -> None:
        d, cols = key
        if not (isinstance(cols, slice) and isinstance(value, np.ndarray) and value.base is self.ab
                and _same_view(value, self.ab[key])):
            self.ab[key] = value                # ``ab[d, cols] += v`` hands back the view it updated in place
        if isinstance(cols, slice):
            j0, j1, _ = cols.indices(self.ab.shape[1])
            if j1 > j0:
                self.writes.append((int(d), j0, j1))
            return
        ds, js = np.broadcast_arrays(np.asarray(d, dtype=np.int64), np.asarray(cols, dtype=np.int64) % self.ab.shape[1])
        for diagonal in np.unique(ds).tolist():         # scattered entries: their runs of columns
            j = np.unique(js[ds == diagonal])
            breaks = np.flatnonzero(np.diff(j) > 1) + 1
            for run in np.split(j, breaks):
                self.writes.append((diagonal, int(run[0]), int(run[-1]) + 1))

    def extents(self) -> tuple:
        """Per diagonal, the merged (j0, j1) stretches written, in column order."""
        out = [[] for _ in range(self.ab.shape[0])]
        for d, j0, j1 in sorted(self.writes):
            spans = out[d]
            if spans and j0 <= spans[-1][1]:
                spans[-1] = (spans[-1][0], max(spans[-1][1], j1))
            else:
                spans.append((j0, j1))
        return tuple(tuple(spans) for spans in out)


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
    recording = _Recording(ab)
    kernel.banded(*sizes, V, moduli, recording)
    rhs = np.zeros(size, dtype=dtype)
    if dtype is object:
        rhs[:] = conv(0)
        fb = np.asarray([conv(v) for v in fb], dtype=object)
    else:
        fb = np.asarray(fb, dtype=float)
    kernel.rhs(*sizes, fb, conv(g), conv(u0), conv(ul), rhs)
    return System(kernel, sizes, h, ab, lower, upper, rhs, arithmetic, recording.extents())
