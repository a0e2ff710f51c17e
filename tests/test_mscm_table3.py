"""The ``table3`` MSCM variant (symbolic.layouts._table3_right, symbolic.vocabulary), by structure.

At the right interface b it matches the stress at b and at b + 2h … b + δ and the displacement at
b + h; there is no row u_R(b) = u_P(b). Everything up to and including the peridynamic block is
the ``published`` variant's. Checked on the layout data and on the exactly assembled matrices of
the generated kernels; its cubic reproduction is in tests/test_cubic_exact.py.
"""
from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

from pdcouple.kernels import kernel
from pdcouple.model import make_discretization
from pdcouple.numeric.assemble import assemble
from pdcouple.symbolic.layouts import build_layout, dof_count, row_count
from pdcouple.symbolic.vocabulary import VARIANTS, variant_for

BCS = ("mixed", "dirichlet")
MS = (1, 2, 4, 8)


def _kind(block) -> str | None:
    """'stress' (a one-sided derivative of the PD copy), 'displacement' (u_P − u_R), or None."""
    on_p = [t for t in block.terms if t.copy == "P"]
    if not on_p or not any(t.copy in ("L", "R") for t in block.terms):
        return None
    return "stress" if on_p[0].derivative == 1 else "displacement" if on_p[0].derivative == 0 else None


def _right_coupling(layout) -> dict[int, str]:
    """{offset from b: kind} of the coupling rows at the right interface, one entry per row."""
    out: dict[int, str] = {}
    for block in layout.rows:
        kind = _kind(block)
        if kind is None or "R" not in {t.copy for t in block.terms}:
            continue
        assert block.first.anchor == block.last.anchor == "b"
        for offset in range(block.first.offset, block.last.offset + 1):
            assert offset not in out, f"two coupling rows at b{offset:+d}h"
            out[offset] = kind
    return out


def _pd_index(layout) -> int:
    (index,) = [i for i, block in enumerate(layout.rows)
                if any(t.copy == "P" and t.derivative == 2 for t in block.terms)]
    return index


@pytest.mark.parametrize("bc", BCS)
@pytest.mark.parametrize("m", MS)
def test_table3_right_rows(bc, m):
    layout = build_layout("MSCM", bc, m, "table3")
    expected = {0: "stress", 1: "displacement"} | {k: "stress" for k in range(2, m + 1)}
    assert _right_coupling(layout) == expected      # in particular no row u_R(b) = u_P(b)


@pytest.mark.parametrize("bc", BCS)
@pytest.mark.parametrize("m", MS)
def test_published_right_rows_differ(bc, m):
    """The same check on ``published``: stress on b + h … b + δ, displacement at b."""
    expected = {0: "displacement"} | {k: "stress" for k in range(1, m + 1)}
    assert _right_coupling(build_layout("MSCM", bc, m, "published")) == expected


@pytest.mark.parametrize("bc", BCS)
@pytest.mark.parametrize("m", MS)
def test_table3_left_side_is_published(bc, m):
    table3, published = build_layout("MSCM", bc, m, "table3"), build_layout("MSCM", bc, m, "published")
    k = _pd_index(published)
    assert _pd_index(table3) == k
    assert table3.copies == published.copies
    assert table3.rows[:k + 1] == published.rows[:k + 1]
    assert table3.rows[k + 1:] != published.rows[k + 1:]
    assert table3.key != published.key


def _exact_matrix(variant, bc, m, sizes):
    mod = kernel("MSCM", bc, m, variant)
    n = sum(sizes)
    system = assemble(mod, sizes, Fraction(1, 4 * m), 1, [Fraction(0)] * (n + 1), 0, 0, 0, "exact")
    size = system.size
    dense = np.zeros((size, size), dtype=object)
    dense[:] = Fraction(0)
    for d in range(system.ab.shape[0]):
        for j in range(size):
            i = j + d - system.upper
            if 0 <= i < size:
                dense[i, j] = system.ab[d, j]
    return dense


def _left_rows(layout, sizes) -> int:
    """The number of matrix rows of the blocks up to and including the peridynamic block."""
    head = layout.rows[:_pd_index(layout) + 1]
    trimmed = type(layout)(layout.method, layout.bc, layout.variant, layout.m, layout.copies, head)
    return row_count(trimmed, *sizes)


@pytest.mark.parametrize("bc", BCS)
@pytest.mark.parametrize("m", (2, 4, 8))
def test_generated_kernels_share_the_left_rows(bc, m):
    """The generated modules: same unknowns, the left rows (through the PD block) equal entry by
    entry in exact arithmetic, and the systems differ (so the comparison can fail)."""
    sizes = (2 * m + 3, 2 * m + 5, 2 * m + 3)
    table3, published = build_layout("MSCM", bc, m, "table3"), build_layout("MSCM", bc, m, "published")
    assert dof_count(table3, *sizes) == dof_count(published, *sizes) == row_count(table3, *sizes)
    A, B = _exact_matrix("table3", bc, m, sizes), _exact_matrix("published", bc, m, sizes)
    k = _left_rows(published, sizes)
    assert k == _left_rows(table3, sizes)
    assert (A[:k] == B[:k]).all()
    assert not (A[k:] == B[k:]).all()


@pytest.mark.parametrize("bc", BCS)
@pytest.mark.parametrize("m", (2, 4))
def test_generated_displacement_row_at_b_plus_h(bc, m):
    """In the assembled table3 matrix the row of the displacement block reads u_P(b + h) − u_R(b + h)."""
    sizes = (2 * m + 3, 2 * m + 5, 2 * m + 3)
    layout = build_layout("MSCM", bc, m, "table3")
    index = next(i for i, block in enumerate(layout.rows) if _kind(block) == "displacement"
                 and block.first.anchor == "b")
    trimmed = type(layout)(layout.method, layout.bc, layout.variant, layout.m, layout.copies, layout.rows[:index])
    row = _exact_matrix("table3", bc, m, sizes)[row_count(trimmed, *sizes)]
    n1, nd, _ = sizes
    p_first, r_first = n1 + 1, (n1 + 1) + (nd + 2 * m + 1)   # copies L on [0, a], P on [a − δ, b + δ], R
    node = n1 + nd + 1                                       # b + h
    p_col, r_col = p_first + node - (n1 - m), r_first + node - (n1 + nd)
    nonzero = {j: v for j, v in enumerate(row) if v != 0}
    assert nonzero == {p_col: 1, r_col: -1}


def test_variant_rules():
    assert "table3" in VARIANTS
    assert [variant_for("MSCM", m, "paper-table3") for m in (1, 3, 4, 8)] == ["text", "text", "table3", "table3"]
    assert variant_for("MDCM", 4, "table3") is None
    assert make_discretization(method="MSCM", delta="1/8", m=4, variant="paper-table3").variant == "table3"
    assert make_discretization(method="VHCM", delta="1/8", m=4, variant="table3").variant is None
