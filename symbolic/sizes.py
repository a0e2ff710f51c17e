"""Sizes of a layout: the anchors of its nodes and the rules the sizes must satisfy.

A node of a :class:`~symbolic.layouts.Layout` is an anchor plus an offset; the anchors 0, a, b, ℓ
(grid indices 0, n1, n1 + nd, n) of one patch, or 0, a1, b1, …, aP, bP, ℓ of P patches with the
2P + 1 sizes (n1, nd1, ng1, …, ndP, n2) (docs/discretization.md), make every node index a linear form in the
sizes (:func:`anchor_vector`). :func:`size_rules` derives from a layout the inequalities c · sizes ≥
bound under which every row's stencil stays inside its copy (and, between two patches, the gap rule
a_{i+1} − b_i ≥ 2δ + h); :func:`check_sizes` raises the first one broken; :func:`dof_count` and
:func:`row_count` count unknowns and rows.
"""
from __future__ import annotations

from dataclasses import dataclass

from .errors import InputError
from .printing import linear_code
from .vocabulary import WHOLE_BAR


ANCHORS = {"0": (0, 0, 0), "a": (1, 0, 0), "b": (1, 1, 0), "l": (1, 1, 1)}
ANCHOR_CODE = {"0": "0", "a": "n1", "b": "n1 + nd", "l": "n"}
SIZE_NAMES = ("a", "b − a", "ℓ − b")


def anchor_vector(anchor: str, patches: int = 1) -> tuple[int, ...]:
    """Coefficients of the sizes in the grid index of ``anchor``: one patch "0", "a", "b", "l"
    (:data:`ANCHORS`); P patches "0", "a1", "b1", …, "aP", "bP", "l" (the first j of 2P + 1 sizes)."""
    if patches == 1:
        return ANCHORS[anchor]
    j = {"0": 0, "l": 2 * patches + 1}.get(anchor)
    if j is None:
        j = 2 * int(anchor[1:]) - (1 if anchor[0] == "a" else 0)
    return tuple(1 if i < j else 0 for i in range(2 * patches + 1))


def anchor_code(anchor: str, patches: int = 1) -> str:
    """The grid index of ``anchor`` as code in the size names (``n1 + nd``, ``n1 + nd1 + ng1``)."""
    if patches == 1:
        return ANCHOR_CODE[anchor]
    return linear_code((*anchor_vector(anchor, patches), 0))


def size_names(patches: int = 1) -> tuple[str, ...]:
    """The sizes as lengths: a, b − a, ℓ − b; for P patches a1, b1 − a1, a2 − b1, …, ℓ − bP."""
    if patches == 1:
        return SIZE_NAMES
    ends = ["0"] + [f"{e}{i}" for i in range(1, patches + 1) for e in "ab"] + ["ℓ"]
    return tuple(hi if lo == "0" else f"{hi} − {lo}" for lo, hi in zip(ends, ends[1:]))


@dataclass(frozen=True)
class SizeRule:
    """c · (n1, nd, n2) ≥ bound, with the human reason."""

    coeffs: tuple[int, ...]
    bound: int
    reason: str

    def holds(self, sizes: tuple[int, ...]) -> bool:
        return sum(c * s for c, s in zip(self.coeffs, sizes)) >= self.bound

    @property
    def argument(self) -> str:
        """The problem field the rule concerns: the whole bar is a matter of the spacing h = δ/m; with
        several patches, the patches."""
        if all(c == 1 for c in self.coeffs):
            return "delta"
        if len(self.coeffs) != 3:
            return "patches"
        return {0: "a", 1: "b", 2: "b"}[next(i for i, c in enumerate(self.coeffs) if c)]

    def describe(self, m: int) -> str:
        names = size_names((len(self.coeffs) - 1) // 2)
        if all(c == 1 for c in self.coeffs):
            return f"ℓ ≥ {_in_delta(self.bound, m)}"
        if sum(1 for c in self.coeffs if c) == 1:
            i = next(i for i, c in enumerate(self.coeffs) if c)
            lhs = names[i]
            rhs = _in_delta(self.bound // self.coeffs[i] if self.bound % self.coeffs[i] == 0 else self.bound, m)
            return f"{lhs} ≥ {rhs}"
        return " + ".join(f"{c}·{n}" for c, n in zip(self.coeffs, names) if c) + f" ≥ {self.bound}h"


def _in_delta(k: int, m: int) -> str:
    """k grid spacings, with the δ form beside it when k ≥ m: '3h', 'δ', '2δ', '5h = δ + h'."""
    q, r = divmod(k, m)
    if q == 0:
        return f"{k}h"
    lead = "δ" if q == 1 else f"{q}δ"
    return lead if r == 0 else f"{k}h = {lead} + {r if r > 1 else ''}h"


def size_rules(layout) -> tuple[SizeRule, ...]:
    """Every term of every non-empty row block must stay inside its copy, and b − a ≥ h; with P ≥ 2
    patches (docs/discretization.md), also a_{i+1} − b_i ≥ 2δ + h: the finite-difference copy between two
    patches holds both closed overlaps [b_i, b_i + δ] and [a_{i+1} − δ, a_{i+1}], disjoint, and
    finite-difference rows between them."""
    copies = {c.name: c for c in layout.copies}
    rules = {}
    count, P = layout.size_count, layout.patches
    unit = [tuple(1 if j == i else 0 for j in range(count)) for i in range(count)]
    if layout.method not in WHOLE_BAR and P == 1:
        rules[((0, 1, 0), 1)] = "the interfaces must satisfy a < b"
        rules[((1, 0, 0), 1)] = "the interface a must lie inside the bar"
        rules[((0, 0, 1), 1)] = "the interface b must lie inside the bar"
    elif layout.method not in WHOLE_BAR:
        rules[(unit[0], 1)] = "the interface a1 must lie inside the bar"
        for i in range(1, P + 1):
            rules[(unit[2 * i - 1], 1)] = f"the interfaces must satisfy a{i} < b{i}"
            if i < P:
                rules[(unit[2 * i], 2 * layout.m + 1)] = (
                    f"the finite-difference region between patches {i} and {i + 1} must hold both overlaps "
                    "and at least one finite-difference row")
        rules[(unit[-1], 1)] = f"the interface b{P} must lie inside the bar"
    for block in layout.rows:
        for term in block.terms:
            lo, hi = term.offset_range
            copy = copies[term.copy]
            if term.clip:
                span = hi - lo
                cv = tuple(copy.last.vector()[i] - copy.first.vector()[i] for i in range(count + 1))
                rules.setdefault((cv[:-1], span - cv[-1]), f"{block.title} (eq. {block.equation}) needs {span + 1} "
                                                          f"nodes in the copy {copy.name}: {copy.description}")
                lo = hi = 0
            for node, off, edge, sign in ((block.first, lo, copy.first, 1), (block.last, hi, copy.last, -1)):
                nv, ev = node.vector(), edge.vector()
                coeffs = tuple(sign * (nv[i] - ev[i]) for i in range(count))
                bound = -sign * (nv[-1] + off - ev[-1])
                if all(c >= 0 for c in coeffs) and bound <= 0:
                    continue
                if any(coeffs):
                    rules.setdefault((coeffs, bound), f"{block.title} (eq. {block.equation}) reaches outside "
                                                      f"the copy {copy.name}: {copy.description}")
                elif bound > 0:
                    raise AssertionError(f"{layout.key}: a term leaves its copy for every size")
    return tuple(SizeRule(c, b, why) for (c, b), why in rules.items())


def check_sizes(layout, *sizes: int) -> None:
    """Raise InputError naming the first size rule that the sizes (n1, nd, n2) (2P + 1 of them for
    P patches) break."""
    for rule in size_rules(layout):
        if not rule.holds(sizes):
            raise InputError(rule.argument, f"{layout.method} with m = {layout.m} needs {rule.describe(layout.m)} "
                                       f"({rule.reason})")


def row_count(layout, *sizes: int) -> int:
    sizes = (*sizes, 1)
    def idx(node):
        return sum(c * s for c, s in zip(node.vector(), sizes))
    return sum(max(0, idx(r.last) - idx(r.first) + 1) for r in layout.rows)


def dof_count(layout, *sizes: int) -> int:
    sizes = (*sizes, 1)
    def idx(node):
        return sum(c * s for c, s in zip(node.vector(), sizes))
    return sum(idx(c.last) - idx(c.first) + 1 for c in layout.copies)
