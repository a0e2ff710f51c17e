"""Stage 2 of the generator: a layout described as exact diagonal slices (:class:`KernelSpec`).

Input: a :class:`~symbolic.layouts.Layout`. Output: the exact coefficient table, the band widths,
and one diagonal slice per (row block, term, stencil offset), with every row and column position
a linear form in the sizes (n1, nd, n2) (2P + 1 sizes for P patches); a block whose diagonal offset is not constant is a bug
of the layout and raises.

The modulus E(x) enters through the nodal values E_k (docs/discretization.md), never as a typed
coefficient: a first-derivative term (stress, Neumann row) is E_k · D u at its row's node k
(``modulus = "k"``); a second-derivative term (finite-difference and peridynamic rows) is a sum of
bonds, the weight w_o of the bond k → k + o multiplied by the bond average (E_k + E_{k+o})/2, i.e.
E_{k±½} for the three-point row and κ_{k,l} = (E_k + E_l)/δ_k² for the peridynamic ones. Its
off-diagonal entries are (w_o/2)(E_k + E_{k+o}) (``"bond"``) and its diagonal entry
w_0 E_k + Σ_o (w_o/2)(E_k − E_{k+o}) (``"k"`` then ``"diff"``): for constant E the differences
vanish exactly, so the entries are bit for bit those of w · E. Each slice keeps the term it comes from (``note``), so the rendered line
states its exact value and origin. The spec also carries the layout's size rules
(:func:`symbolic.layouts.size_rules`) and the signature (:func:`symbolic.provenance.expected_signature`:
the generator's sources, its version and the canonical inputs).
"""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from .layouts import Layout, Term
from .sizes import anchor_code, size_rules
from .provenance import GENERATOR, VERSION, expected_signature, generator_digest

__all__ = ["GENERATOR", "VERSION", "SCALE_NAMES", "Slice", "ClipOp", "FamilyOp", "RhsOp", "BlockSpec", "KernelSpec",
           "describe", "signature"]

SCALE_NAMES = ("1", "E/h", "E/h**2", "K/h", "K/h**2")
HALF = sp.Rational(1, 2)


def _scale_id(coefficient: str, derivative: int) -> int:
    return {("1", 0): 0, ("E", 1): 1, ("E", 2): 2, ("K", 1): 3, ("K", 2): 4}[(coefficient, derivative)]


def _add(*forms):
    return tuple(sum(parts) for parts in zip(*forms))


def _neg(form):
    return tuple(-c for c in form)


def _const(value: int, like) -> tuple[int, ...]:
    """The constant ``value`` as a linear form of the length of ``like``."""
    return (0,) * (len(like) - 1) + (value,)


def term_label(term: Term) -> str:
    """A term as the row formula writes it, e.g. ``-E·d1_backward[u_L]``, ``K·pd_trapezoid(q=2)[u_P]``."""
    sign = "-" if term.factor < 0 else ""
    coef = {"1": "", "E": "E·", "K": "K·"}[term.coefficient]
    if term.family:
        return f"{sign}{coef}pd_trapezoid(q)[u_{term.copy}]"
    if term.stencil.derivative == 0:
        return f"{sign}{coef}u_{term.copy}"
    return f"{sign}{coef}{term.stencil.name}[u_{term.copy}]"


def _note(term: Term, offset: int, weight) -> str:
    at = f"k{offset:+d}" if offset else "k"
    if term.stencil is not None and term.stencil.derivative == 0:
        return f"{term_label(term)} at {at}"
    return f"{term_label(term)}: weight {weight} at {at}"


@dataclass(frozen=True)
class Slice:
    """ab[diag, col : col + count] = V[coef] × (modulus at the rows' nodes): one stencil weight along
    one row block.

    ``modulus``: "" (no E), "k" (E_k), "bond" (E_k + E_{k+reach}) or "diff" (added: E_k − E_{k+reach});
    ``node`` is the grid node of the block's first row. With ``clip`` (the index of a
    :class:`ClipOp`), the rows that op handles are left out. ``note`` names the term, its stencil
    weight and the node (relative to the row's node k).
    """

    diag: int
    col: tuple[int, int, int, int]
    count: tuple[int, int, int, int]
    coef: int
    clip: int | None = None
    note: str = ""
    modulus: str = ""
    node: tuple[int, int, int, int] = (0, 0, 0, 0)
    reach: int = 0


@dataclass(frozen=True)
class ClipOp:
    """Rows of a block whose one-sided window would leave its copy use shifted windows.

    ``side`` "first": the first c = min(max(0, reach), count) rows, row t shifted by reach − t nodes
    into the copy; "last": the last c rows, row t shifted by −(reach − (count − 1 − t)). ``shifts``
    maps a signed shift to the (offset, coefficient index) pairs of that stencil; each entry is
    multiplied by E_k at the row's node k = node + t.
    """

    index: int
    side: str
    diag: int
    col: tuple[int, int, int, int]
    count: tuple[int, int, int, int]
    reach: tuple[int, int, int, int]
    shifts: tuple[tuple[int, tuple[tuple[int, int], ...]], ...]
    label: str = ""
    node: tuple[int, int, int, int] = (0, 0, 0, 0)


@dataclass(frozen=True)
class FamilyOp:
    """Variable-horizon rows (VHCM, PD): V[table[q(k), o + m]] on diagonal diag(o), q(k) = min(k - lo, m, hi - k)
    with ``ends`` = (lo, hi) as index code: (n1, n1 + nd) for VHCM, (0, n) for PD. The table holds, for
    o ≠ 0, half the bond weight (the entry is V · (E_k + E_{k+o})) and, for o = 0, the centre weight
    (the entry is V · E_k plus the bonds' V · (E_k − E_{k+o}))."""

    row: tuple[int, int, int, int]
    first: tuple[int, int, int, int]
    count: tuple[int, int, int, int]
    col: tuple[int, int, int, int]
    table: tuple[tuple[int, ...], ...]
    label: str = ""
    ends: tuple[str, str] = ("n1", "n1 + nd")


@dataclass(frozen=True)
class RhsOp:
    kind: str
    row: tuple[int, int, int, int]
    first: tuple[int, int, int, int]
    count: tuple[int, int, int, int]


@dataclass(frozen=True)
class BlockSpec:
    title: str
    equation: str
    formula: str
    nodes: str
    slices: tuple[Slice, ...]
    family: FamilyOp | None
    clips: tuple[ClipOp, ...] = ()


@dataclass(frozen=True)
class KernelSpec:
    layout: Layout
    coefficients: tuple[tuple[sp.Rational, int], ...]
    lower: int
    upper: int
    copy_starts: tuple[tuple[str, tuple, tuple, tuple], ...]
    blocks: tuple[BlockSpec, ...]
    rhs: tuple[RhsOp, ...]
    total: tuple[int, int, int, int]
    signature: str
    size_rules: tuple[tuple[tuple[int, int, int], int, str], ...] = ()
    digest: str = ""


def signature(layout: Layout, digest: str | None = None) -> str:
    """The module's signature: generator sources, version and the canonical inputs of ``layout``."""
    return expected_signature(layout.method, layout.bc, layout.m, layout.variant, digest, layout.patches)


def _size_rules(layout: Layout) -> tuple[tuple[tuple[int, int, int], int, str], ...]:
    """(coeffs, bound, reason): c · (n1, nd, n2) ≥ bound, worded as ``check_sizes`` words it."""
    return tuple((r.coeffs, r.bound, f"{layout.method} with m = {layout.m} needs {r.describe(layout.m)} ({r.reason})")
                 for r in size_rules(layout))


def describe(layout: Layout) -> KernelSpec:
    """Stage 2: positions as linear forms; every diagonal offset must be a constant."""
    digest = generator_digest()
    zero = (0,) * (layout.size_count + 1)
    one = _const(1, zero)
    starts, dof = {}, zero
    copy_rows = []
    for c in layout.copies:
        first, last = c.first.vector(), c.last.vector()
        size = _add(last, _neg(first), one)
        starts[c.name] = (dof, first)
        copy_rows.append((c.name, dof, first, size))
        dof = _add(dof, size)
    table: dict[tuple[sp.Rational, int], int] = {}

    def coef_id(value, scale):
        return table.setdefault((sp.Rational(value), scale), len(table))

    diags, blocks, rhs, row, nclip = [], [], [], zero, 0
    copies = {c.name: c for c in layout.copies}
    for block in layout.rows:
        first, last = block.first.vector(), block.last.vector()
        count = _add(last, _neg(first), one)
        slices, family, clips = [], None, []
        for term in block.terms:
            cstart, cfirst = starts[term.copy]
            col0 = _add(cstart, first, _neg(cfirst))
            scale = _scale_id(term.coefficient, term.derivative)
            diag_base = _add(row, _neg(col0))
            if any(diag_base[:-1]):
                raise AssertionError(f"{layout.key}: block {block.title} is not on fixed diagonals")
            if term.family:
                m = len(term.family)
                weights = [dict(zip(s.offsets, s.weights)) for s in term.family]
                ids = tuple(tuple(coef_id(term.factor * w[o] * (1 if o == 0 else HALF), scale) if o in w else -1
                                  for o in range(-m, m + 1)) for w in weights)
                family = FamilyOp(row, first, count, col0, ((-1,) * (2 * m + 1),) + ids, term_label(term),
                                  tuple(anchor_code(e, layout.patches) for e in term.ends))
                diags.extend(diag_base[-1] - o for o in range(-m, m + 1))
                continue
            clip = None
            if term.clip:
                lo, hi = term.offset_range
                if lo < 0 < hi:
                    raise AssertionError("only one-sided stencils are clipped")
                width, side = hi - lo, "first" if lo < 0 else "last"
                shifts = []
                for shift in range(1, width + 1) if side == "first" else range(-width, 0):
                    st = term.shifted(shift)
                    shifts.append((shift, tuple((o, coef_id(term.factor * w, scale))
                                                for o, w in zip(st.offsets, st.weights))))
                    diags.extend(diag_base[-1] - o for o in st.offsets)
                clip = nclip
                reach = (_add(copies[term.copy].first.vector(), _const(-lo, first), _neg(first)) if side == "first"
                         else _add(last, _const(hi, last), _neg(copies[term.copy].last.vector())))
                clips.append(ClipOp(nclip, side, diag_base[-1], col0, count, reach, tuple(shifts), term_label(term),
                                    first))
                nclip += 1
            if term.coefficient == "1":
                modulus = ""
            elif term.derivative == 1:
                modulus = "k"
            elif term.derivative == 2:
                modulus = "bond"
            else:
                raise AssertionError(f"{layout.key}: no modulus rule for derivative {term.derivative}")
            pairs = list(zip(term.stencil.offsets, term.stencil.weights))
            if modulus == "bond":
                pairs.sort(key=lambda p: p[0] != 0)   # the centre first: the bonds' differences add to it
            for o, w in pairs:
                d = diag_base[-1] - o
                kind = "k" if modulus == "bond" and o == 0 else modulus
                value = term.factor * w * (HALF if kind == "bond" else 1)
                slices.append(Slice(d, _add(col0, _const(o, col0)), count, coef_id(value, scale), clip,
                                    _note(term, o, w), kind, first, o))
                diags.append(d)
            if modulus == "bond":
                d0 = diag_base[-1]
                for o, w in pairs:
                    if o:
                        slices.append(Slice(d0, col0, count, coef_id(term.factor * w * HALF, scale), clip,
                                            _note(term, o, w) + " (bond to the centre)", "diff", first, o))
        blocks.append(BlockSpec(block.title, block.equation, block.formula,
                                f"{block.first} .. {block.last}", tuple(slices), family, tuple(clips)))
        if block.rhs != "0":
            rhs.append(RhsOp(block.rhs, row, first, count))
        row = _add(row, count)
    if row != dof:
        raise AssertionError(f"{layout.key}: {row} rows for {dof} unknowns")
    lower, upper = max(max(diags), 0), max(-min(diags), 0)
    coefficients = tuple(sorted(table, key=table.get))
    return KernelSpec(layout, coefficients, lower, upper, tuple(copy_rows), tuple(blocks), tuple(rhs), dof,
                      signature(layout, digest), _size_rules(layout), digest)
