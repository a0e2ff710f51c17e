"""Which rows of a static system are equations of motion, and which unknown each one moves.

Dynamics (docs/dynamics.md) reads the static system K U = F of a method as
ρ ü = F − K u on its *inertial* rows — every finite-difference interior row and every
peridynamic row, each for its own unknown (the node it is written at, in the copy it belongs to)
— while all other rows (boundary, displacement copy, stress matching) are constraints that hold
at every instant. The layouts of :mod:`pdcouple.symbolic.layouts` say this as data: a row block
with right-hand side ``fb`` is an equation of motion, its one term names the copy, and the
kernel's copy map gives each unknown's node. :func:`structure` turns that into index arrays;
:func:`coupled_system` assembles any method's static rows, the fully nonlocal model "PD"
(docs/discretization.md, node horizon q_k = min(k, n − k, m)) included, from its generated kernel.

Main entry points: :func:`coupled_system`, :class:`Structure`.
"""
from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from pdcouple.symbolic import vocabulary as words

INERTIAL_RHS = "fb"


@dataclass(frozen=True)
class Structure:
    """Rows and unknowns of one static system, split into equations of motion and constraints.

    ``inertial[i]`` is a row index whose own unknown is ``own[i]``; ``constraint`` are the other
    rows and ``free`` the unknowns no inertial row owns (as many as constraint rows). ``node`` is
    the grid node of every unknown; ``copy`` its copy name.
    """

    inertial: np.ndarray
    own: np.ndarray
    constraint: np.ndarray
    free: np.ndarray
    node: np.ndarray
    copy: np.ndarray

    @property
    def size(self) -> int:
        return len(self.node)


@dataclass(frozen=True)
class StaticSystem:
    """K (CSR, float64 or object entries in a dense array for mpmath) with its structure."""

    method: str
    m: int
    variant: str | None
    sizes: tuple[int, int, int]
    h: Fraction
    E: Fraction
    K: object
    structure: Structure


def _index(vector, sizes) -> int:
    return sum(c * s for c, s in zip(vector[:3], sizes)) + vector[3]


def layout_structure(layout, node: np.ndarray, sizes: tuple[int, int, int]) -> Structure:
    """Index arrays of :class:`Structure` from a layout's row blocks and copies (module docstring)."""
    offsets, start = {}, 0
    for c in layout.copies:
        first, last = _index(c.first.vector(), sizes), _index(c.last.vector(), sizes)
        offsets[c.name] = (start, first)
        start += last - first + 1
    if start != len(node):
        raise AssertionError(f"{layout.key}: the copies hold {start} unknowns, the kernel {len(node)}")
    copy = np.empty(len(node), dtype=object)
    for c in layout.copies:
        s, first = offsets[c.name]
        copy[s:s + _index(c.last.vector(), sizes) - first + 1] = c.name
    inertial, own, constraint, row = [], [], [], 0
    for block in layout.rows:
        first, last = _index(block.first.vector(), sizes), _index(block.last.vector(), sizes)
        count = max(0, last - first + 1)
        rows = np.arange(row, row + count)
        if block.rhs == INERTIAL_RHS:
            if len(block.terms) != 1:
                raise AssertionError(f"{layout.key}: the equation of motion {block.title!r} has several terms")
            s, copy_first = offsets[block.terms[0].copy]
            inertial.append(rows)
            own.append(s + np.arange(first, first + count) - copy_first)
        else:
            constraint.append(rows)
        row += count
    if row != len(node):
        raise AssertionError(f"{layout.key}: {row} rows for {len(node)} unknowns")
    inertial, own = np.concatenate(inertial), np.concatenate(own)
    if len(np.unique(own)) != len(own):
        raise AssertionError(f"{layout.key}: two equations of motion move the same unknown")
    free = np.setdiff1d(np.arange(len(node)), own)
    constraint = np.concatenate(constraint) if constraint else np.zeros(0, dtype=int)
    return Structure(inertial, own, constraint, free, np.asarray(node), copy)


def coupled_system(method: str, m: int, variant: str | None, sizes: tuple[int, int, int], h: Fraction,
                   E: Fraction = Fraction(1), bc: str = "dirichlet", arithmetic: str = "float64") -> StaticSystem:
    """The static rows of FDM, PD, MDCM, MSCM or VHCM from the generated kernel (no load)."""
    from pdcouple.kernels import kernel
    from pdcouple.numeric.assemble import assemble
    from pdcouple.symbolic.layouts import build_layout
    mod = kernel(method, bc, m, words.structure(variant, m))
    n = sum(sizes)
    system = assemble(mod, sizes, h, E, [0] * (n + 1) if arithmetic != "float64" else np.zeros(n + 1),
                      arithmetic=arithmetic)
    layout = build_layout(method, bc, m, words.structure(variant, m))
    structure = layout_structure(layout, mod.copy_nodes(*sizes), sizes)
    K = system.sparse() if arithmetic == "float64" else _dense_object(system)
    return StaticSystem(method, m, variant, sizes, Fraction(h), Fraction(E), K, structure)


def _dense_object(system) -> np.ndarray:
    """The banded object-dtype matrix of an mpmath system as a dense object array (small windows)."""
    size, up = system.size, system.upper
    zero = system.ab[0, 0] * 0
    A = np.empty((size, size), dtype=object)
    A[:] = zero
    for d in range(system.ab.shape[0]):
        off = up - d
        for j in range(max(0, off), min(size, size + off)):
            i = j - off
            if 0 <= i < size:
                A[i, j] = system.ab[d, j]
    return A

