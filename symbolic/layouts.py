"""Degree-of-freedom layouts (eqs. 32 and 49) and the rows of each method, as data.

A :class:`Layout` lists the copies of the displacement (blocks of unknowns on node ranges) and the
row blocks of the linear system in the order the paper writes them (sections 5.2–5.4), so that the
matrix is banded with a bandwidth of O(m). Nodes are written relative to four anchors: the ends
0 and ℓ and the interfaces a and b (grid indices 0, n1, n1 + nd and n). Several patches
(docs/discretization.md) have the anchors 0, a1, b1, …, aP, bP, ℓ and 2P + 1 sizes (n1, nd1, ng1, …, ndP, n2):
each patch is coupled exactly as the single one, to the finite-difference copy on its left (L, or
the copy F_{i−1} between patches i − 1 and i) and on its right (F_i, or R). Everything else is derived
from this data: the generated assembly code (``codegen``), the size rules that reject a bar too
short for a method (:func:`symbolic.sizes.check_sizes`), and the load vector structure.

Methods: FDM (the reference, eqs. 1–3), MDCM (eqs. 33–39), MSCM (eqs. 40–48, in the ``text`` and
``published`` and ``table3`` variants of docs/discretization.md), VHCM (eqs. 50–62, node a + k h
with horizon min(k, m) h) and PD, peridynamics on the whole bar (docs/discretization.md: node k
with horizon min(k, n − k, m) h, the FDM's boundary rows at 0 and ℓ).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache


from .errors import InputError
from .names import kernel_name
from .sizes import anchor_code, anchor_vector
# The size rules of a layout live in ``symbolic.sizes``; they are named here too, where callers look for them.
from .sizes import SizeRule, check_sizes, dof_count, row_count, size_rules  # noqa: F401
from .vocabulary import BCS, METHODS, VARIANTS, WHOLE_BAR
from .stencils import Stencil, central_second, finite_difference, one_sided_first, pd_trapezoid


# Physical coefficient of a term: 1, E, or K = κδ²/2 (= E for the nominal κ = 2E/δ², eq. 9).
COEFFICIENTS = ("1", "E", "K")


@dataclass(frozen=True)
class Node:
    """Grid node ``anchor + offset`` (anchors of ``patches`` patches: ``symbolic.sizes.anchor_vector``)."""

    anchor: str
    offset: int = 0
    patches: int = 1

    def code(self) -> str:
        base = anchor_code(self.anchor, self.patches)
        if self.offset == 0:
            return base
        if base == "0":
            return str(self.offset)
        return f"{base} {'+' if self.offset > 0 else '-'} {abs(self.offset)}"

    def vector(self) -> tuple[int, int, int, int]:
        """(c_n1, c_nd, c_n2, constant) with node index = c · (n1, nd, n2) + constant (2P + 1
        coefficients for P patches)."""
        return (*anchor_vector(self.anchor, self.patches), self.offset)

    def __str__(self) -> str:
        name = {"0": "0", "l": "ℓ"}.get(self.anchor, self.anchor)
        return name if not self.offset else f"{name}{self.offset:+d}h"


@dataclass(frozen=True)
class Copy:
    """A block of unknowns: one copy of the displacement on the nodes first..last."""

    name: str
    first: Node
    last: Node
    description: str


@dataclass(frozen=True)
class Term:
    """factor × coefficient × stencil, applied to ``copy`` at the row's node.

    ``family`` (VHCM, PD) replaces ``stencil`` by one stencil per node horizon q = 1..m, chosen at
    node k by q(k) = min(k - lo, m, hi - k) with ``ends`` = (lo, hi) the anchors the horizon
    shrinks towards: (a, b) for VHCM, (0, ℓ) for PD. With ``clip``, a row whose stencil window would
    leave the copy (an overlap reaching an end of the bar, a = δ or b = ℓ − δ) uses the same
    number of nodes shifted into the copy: :meth:`shifted`, of the same order and degree of
    precision.
    """

    copy: str
    factor: int
    coefficient: str
    stencil: Stencil | None = None
    family: tuple[Stencil, ...] = ()
    clip: bool = False
    ends: tuple[str, str] = ("a", "b")

    def shifted(self, shift: int) -> Stencil:
        """The stencil on the offsets moved by ``shift`` nodes (derivative still at offset 0)."""
        offsets = tuple(o + shift for o in self.stencil.offsets)
        return finite_difference(self.stencil.derivative, offsets, f"{self.stencil.name}{shift:+d}")

    @property
    def stencils(self) -> tuple[Stencil, ...]:
        return self.family or (self.stencil,)

    @property
    def derivative(self) -> int:
        return self.stencils[0].derivative

    @property
    def offset_range(self) -> tuple[int, int]:
        """Offsets the term reaches; a family's horizon q(k) is clipped to stay inside its ends."""
        offsets = [o for s in self.stencils[:1] for o in s.offsets]
        return min(offsets), max(offsets)


@dataclass(frozen=True)
class RowBlock:
    """Equations on the nodes first..last (inclusive), one row per node, right-hand side ``rhs``.

    ``rhs``: ``fb`` (body force at the row's node), ``g`` (traction), ``u0``/``ul`` (Dirichlet
    data at 0/ℓ) or ``0``.
    """

    title: str
    equation: str
    first: Node
    last: Node
    terms: tuple[Term, ...]
    rhs: str

    @property
    def formula(self) -> str:
        parts = []
        for t in self.terms:
            sign = "-" if t.factor < 0 else "+"
            coef = {"1": "", "E": "E ", "K": "(κδ²/2) "}[t.coefficient]
            if t.family:
                op = f"PD_q[u_{t.copy}]"
            elif t.stencil.derivative == 0:
                op = f"u_{t.copy}"
            else:
                op = f"{t.stencil.name}[u_{t.copy}]"
            parts.append(f"{sign} {coef}{op}")
        text = " ".join(parts).lstrip("+ ")
        return f"{text} = {self.rhs}"


@dataclass(frozen=True)
class Layout:
    method: str
    bc: str
    variant: str
    m: int
    copies: tuple[Copy, ...]
    rows: tuple[RowBlock, ...]
    patches: int = 1

    @property
    def key(self) -> str:
        return kernel_name(self.method, self.bc, self.m, self.variant, self.patches)

    @property
    def size_count(self) -> int:
        """Number of sizes: 2P + 1 (3 for one patch and for the whole-bar methods)."""
        return 2 * self.patches + 1

    def canonical(self) -> str:
        """A canonical text of everything that determines the generated code."""
        lines = [f"method={self.method} bc={self.bc} variant={self.variant} m={self.m}"
                 + (f" patches={self.patches}" if self.patches != 1 else "")]
        for c in self.copies:
            lines.append(f"copy {c.name} {c.first.vector()} {c.last.vector()}")
        for r in self.rows:
            lines.append(f"rows {r.first.vector()} {r.last.vector()} rhs={r.rhs}")
            for t in r.terms:
                for s in t.stencils:
                    lines.append(f"  term {t.copy} {t.factor} {t.coefficient} {s.derivative} "
                                 f"{s.offsets} {tuple(str(w) for w in s.weights)} family={bool(t.family)} clip={t.clip}"
                                 + (f" ends={t.ends}" if t.family else ""))
        return "\n".join(lines)


VALUE = finite_difference(0, (0,), "value")


def _value(copy: str, factor: int = 1) -> Term:
    return Term(copy, factor, "1", VALUE)


def _laplacian(copy: str, first: Node, last: Node, equation: str, where: str) -> RowBlock:
    return RowBlock(f"finite differences in {where}", equation, first, last,
                    (Term(copy, -1, "E", central_second()),), "fb")


def _boundary_rows(bc: str, left_copy: str, copy: str, first_interior: Node,
                   patches: int = 1) -> tuple[tuple[RowBlock, ...], tuple[RowBlock, ...]]:
    """The Dirichlet row at 0, and the right part: finite differences up to ℓ − h and the BC row at ℓ."""
    zero, end = Node("0", 0, patches), Node("l", 0, patches)
    left = (RowBlock("Dirichlet condition at x = 0", "33", zero, zero, (_value(left_copy),), "u0"),)
    right = (_laplacian(copy, first_interior, Node("l", -1, patches), "34, 38", "Ω₂" if copy == "R" else "Ω"),)
    if bc == "mixed":
        right += (RowBlock("Neumann condition at x = ℓ", "39", end, end,
                           (Term(copy, 1, "E", one_sided_first("backward")),), "g"),)
    else:
        right += (RowBlock("Dirichlet condition at x = ℓ", "2", end, end, (_value(copy),), "ul"),)
    return left, right


@dataclass(frozen=True)
class _Patch:
    """Names of one patch in a layout: its anchors, its PD copy and the FD copies on either side."""

    a: str = "a"
    b: str = "b"
    left: str = "L"
    pd: str = "P"
    right: str = "R"
    patches: int = 1

    def node(self, anchor: str, offset: int = 0) -> Node:
        return Node({"a": self.a, "b": self.b}.get(anchor, anchor), offset, self.patches)

    def where(self, text: str) -> str:
        """Row titles name the patch's interfaces (a → a2) when there are several."""
        if self.patches == 1:
            return text
        return "".join({"a": self.a, "b": self.b}.get(c, c) if not (i and text[i - 1].isalpha()) and
                       not (i + 1 < len(text) and text[i + 1].isalpha()) else c for i, c in enumerate(text))


def _stress(p: _Patch, node_first: Node, node_last: Node, side: str, pd_coefficient: str, equation: str,
            where: str) -> RowBlock:
    """σ_h^± of the PD copy matched with E u' of the FD copy taken into Ω_e (eqs. 43, 45, 53, 57)."""
    pd_dir, fd_dir, fd_copy = ("forward", "backward", p.left) if side == "a" else ("backward", "forward", p.right)
    return RowBlock(f"stress matching {p.where(where)}", equation, node_first, node_last,
                    (Term(p.pd, 1, pd_coefficient, one_sided_first(pd_dir)),
                     Term(fd_copy, -1, "E", one_sided_first(fd_dir), clip=True)), "0")


def _table3_right(p: _Patch, m: int) -> tuple[RowBlock, ...]:
    """The right side of the ``table3`` MSCM variant: the stress is matched at b and at b + 2h … b + δ,
    the displacement at b + h (not at b: the field at b is the PD copy's)."""
    rows = (_stress(p, p.node("b"), p.node("b"), "b", "K", "45", "at x = b"),
            RowBlock(p.where("displacement matching at x = b + h"), "46", p.node("b", 1), p.node("b", 1),
                     (_value(p.pd), _value(p.right, -1)), "0"))
    if m >= 2:
        rows += (_stress(p, p.node("b", 2), p.node("b", m), "b", "K", "45", "on b + 2h .. b + δ"),)
    return rows


@lru_cache(maxsize=1024)
def build_layout(method: str, bc: str, m: int, variant: str = "text", patches: int = 1) -> Layout:
    """The layout and row blocks of ``method`` with m = δ/h, in the paper's row order; with
    ``patches`` = P ≥ 2 (docs/discretization.md), the rows of every patch in turn, each coupled as the single
    patch to the finite-difference copies on its two sides."""
    if method not in METHODS:
        raise InputError("method", f"unknown method {method!r}; choose from {', '.join(METHODS)}")
    if bc not in BCS:
        raise InputError("bc", f"unknown boundary condition {bc!r}; choose from {', '.join(BCS)}")
    variant = variant or "text"
    if variant not in VARIANTS:
        raise InputError("variant", f"unknown variant {variant!r}; choose from {', '.join(VARIANTS)}")
    if not isinstance(m, int) or isinstance(m, bool) or m < 1:
        raise InputError("m", f"m = δ/h must be an integer ≥ 1, got {m!r}")
    variant = variant if method == "MSCM" else "text"
    if not isinstance(patches, int) or isinstance(patches, bool) or patches < 1:
        raise InputError("patches", f"the number of patches must be an integer ≥ 1, got {patches!r}")
    if patches != 1 and method in WHOLE_BAR:
        raise InputError("patches", f"{method} covers the whole bar: it takes no patches")
    if method == "FDM":
        left, right = _boundary_rows(bc, "G", "G", Node("0", 1))
        copies = (Copy("G", Node("0"), Node("l"), "finite-difference displacement on [0, ℓ]"),)
        return Layout("FDM", bc, "text", m, copies, left + right)
    if method == "PD":
        return _pd_layout(bc, m)

    if patches != 1:
        return _several(method, bc, m, variant, patches)
    p = _Patch()
    overlap = 0 if method == "VHCM" else m
    copies = (Copy("L", Node("0"), Node("a"), "finite-difference displacement on [0, a]"),
              _pd_copy(p, overlap),
              Copy("R", Node("b"), Node("l"), "finite-difference displacement on [b, ℓ]"))
    left, right = _boundary_rows(bc, "L", "R", Node("b", 1))
    left += (_laplacian("L", Node("0", 1), Node("a", -1), "34", "Ω₁"),)
    return Layout(method, bc, variant, m, copies, left + _middle(p, method, variant, m) + right)


def _pd_copy(p: _Patch, overlap: int) -> Copy:
    text = "[a − δ, b + δ]" if overlap else "[a, b]"
    return Copy(p.pd, p.node("a", -overlap), p.node("b", overlap), f"peridynamic displacement on {p.where(text)}")


def _several(method: str, bc: str, m: int, variant: str, patches: int) -> Layout:
    """P ≥ 2 patches (docs/discretization.md): copies L, P1, F1, P2, …, PP, R in the order of the bar; rows:
    the Dirichlet row at 0, finite differences in L, then for every patch its coupling rows followed
    by the finite differences of the copy on its right, and the boundary row at ℓ."""
    overlap = 0 if method == "VHCM" else m
    fd = ["L"] + [f"F{i}" for i in range(1, patches)] + ["R"]
    names = [_Patch(f"a{i}", f"b{i}", fd[i - 1], f"P{i}", fd[i], patches) for i in range(1, patches + 1)]
    copies = [Copy("L", Node("0", 0, patches), names[0].node("a"), "finite-difference displacement on [0, a1]")]
    for i, p in enumerate(names, start=1):
        copies.append(_pd_copy(p, overlap))
        if i < patches:
            copies.append(Copy(p.right, p.node("b"), names[i].node("a"),
                               f"finite-difference displacement on [b{i}, a{i + 1}]"))
    copies.append(Copy("R", names[-1].node("b"), Node("l", 0, patches), f"finite-difference displacement on [b{patches}, ℓ]"))
    left, right = _boundary_rows(bc, "L", "R", names[-1].node("b", 1), patches)
    rows = left + (_laplacian("L", Node("0", 1, patches), names[0].node("a", -1), "34", "Ω₁"),)
    for i, p in enumerate(names, start=1):
        rows += _middle(p, method, variant, m)
        if i < patches:
            rows += (_laplacian(p.right, p.node("b", 1), names[i].node("a", -1), "34",
                                f"the gap (b{i}, a{i + 1})"),)
    return Layout(method, bc, variant, m, tuple(copies), rows + right, patches)


def _middle(p: _Patch, method: str, variant: str, m: int) -> tuple[RowBlock, ...]:
    """The coupling rows of one patch (sections 5.2–5.4), between the FD copies p.left and p.right."""
    node, L, P, R = p.node, p.left, p.pd, p.right
    pd = Term(P, -1, "K", pd_trapezoid(m))
    if method == "MDCM":
        return (
            RowBlock(p.where("displacement matching on the closed overlap Γ_a"), "35", node("a", -m), node("a"),
                     (_value(L), _value(P, -1)), "0"),
            RowBlock(p.where("peridynamics on the closed [a, b]"), "36", node("a"), node("b"), (pd,), "fb"),
            RowBlock(p.where("displacement matching on the closed overlap Γ_b"), "37", node("b"), node("b", m),
                     (_value(P), _value(R, -1)), "0"),
        )
    if method == "MSCM":
        text = variant == "text"
        return (
            RowBlock(p.where("displacement matching at x = a"), "42", node("a"), node("a"),
                     (_value(L), _value(P, -1)), "0"),
            _stress(p, node("a", -m), node("a", 0 if text else -1), "a", "K", "43",
                    "on Γ̄_a" if text else "on a − δ .. a − h"),
            RowBlock(p.where("peridynamics on " + ("the open (a, b)" if text else "the closed [a, b]")), "44",
                     node("a", 1 if text else 0), node("b", -1 if text else 0), (pd,), "fb"),
        ) + (_table3_right(p, m) if variant == "table3" else (
            _stress(p, node("b", 0 if text else 1), node("b", m), "b", "K", "45",
                    "on Γ̄_b" if text else "on b + h .. b + δ"),
            RowBlock(p.where("displacement matching at x = b"), "46", node("b"), node("b"),
                     (_value(P), _value(R, -1)), "0"),
        ))
    family = tuple(pd_trapezoid(q) for q in range(1, m + 1))
    return (
        RowBlock(p.where("displacement matching at x = a"), "52", node("a"), node("a"),
                 (_value(L), _value(P, -1)), "0"),
        _stress(p, node("a"), node("a"), "a", "E", "53, 61", "at x = a"),
        RowBlock(p.where("peridynamics with variable horizon min(k, m) h on the open (a, b)"), "54–56",
                 node("a", 1), node("b", -1), (Term(P, -1, "K", family=family, ends=(p.a, p.b)),), "fb"),
        _stress(p, node("b"), node("b"), "b", "E", "57, 62", "at x = b"),
        RowBlock(p.where("displacement matching at x = b"), "58", node("b"), node("b"),
                 (_value(P), _value(R, -1)), "0"),
    )


def _pd_layout(bc: str, m: int) -> Layout:
    """PD on the whole bar (docs/discretization.md): the FDM's boundary rows at 0 and ℓ, and at node k = 1..n−1
    the trapezoid stencil of horizon q_k h, q_k = min(k, n − k, m), as VHCM's node stencils."""
    family = tuple(pd_trapezoid(q) for q in range(1, m + 1))
    copies = (Copy("G", Node("0"), Node("l"), "peridynamic displacement on [0, ℓ]"),)
    left, right = _boundary_rows(bc, "G", "G", Node("0", 1))
    pd = RowBlock("peridynamics with horizon min(k, n − k, m) h on the open (0, ℓ)", "ext. §4",
                  Node("0", 1), Node("l", -1), (Term("G", -1, "K", family=family, ends=("0", "l")),), "fb")
    return Layout("PD", bc, "text", m, copies, left + (pd,) + right[1:])
