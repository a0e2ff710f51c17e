"""Layouts: the shortest configurations each method accepts give nonsingular systems (exactly)."""
from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

from pdcouple.numeric.assemble import assemble
from pdcouple.numeric.solve import solve_exact
from pdcouple.kernels import kernel
from pdcouple.symbolic.errors import InputError
from pdcouple.symbolic.layouts import build_layout, check_sizes, size_rules


def _minimal(layout):
    """Smallest (n1, nd, n2) satisfying every size rule."""
    for total in range(3, 80):
        for n1 in range(1, total):
            for nd in range(1, total - n1):
                sizes = (n1, nd, total - n1 - nd)
                if all(r.holds(sizes) for r in size_rules(layout)):
                    yield sizes


@pytest.mark.parametrize("method,variant", [("MDCM", "text"), ("MSCM", "text"), ("MSCM", "published"),
                                            ("MSCM", "table3"), ("VHCM", "text"), ("FDM", "text")])
@pytest.mark.parametrize("bc", ["mixed", "dirichlet"])
@pytest.mark.parametrize("m", [1, 2, 3, 8])
def test_smallest_accepted_systems_are_nonsingular(method, variant, bc, m):
    layout = build_layout(method, bc, m, variant)
    gen = _minimal(layout)
    for _ in range(3):
        sizes = next(gen)
        h = Fraction(1, 4)
        system = assemble(kernel(method, bc, m, variant), sizes, h, 1, [Fraction(1)] * (sum(sizes) + 1),
                          1, 0, 0, "exact")
        solve_exact(system)


def test_size_rule_messages_name_the_rule():
    with pytest.raises(InputError) as exc:
        check_sizes(build_layout("MSCM", "mixed", 4, "text"), 3, 10, 10)
    assert exc.value.argument == "a" and "a ≥ δ" in exc.value.rule
    with pytest.raises(InputError) as exc:
        check_sizes(build_layout("MSCM", "mixed", 2, "published"), 2, 10, 10)
    assert exc.value.argument == "a" and "a ≥ 3h = δ + h" in exc.value.rule
    with pytest.raises(InputError) as exc:
        check_sizes(build_layout("MDCM", "mixed", 2), 8, 10, 2)
    assert exc.value.argument == "b" and "ℓ − b ≥" in exc.value.rule
    with pytest.raises(InputError) as exc:
        check_sizes(build_layout("VHCM", "mixed", 4), 8, 2, 8)
    assert "b − a ≥ 3h" in exc.value.rule


def test_vhcm_node_horizons():
    """The row of node a + k h applies the trapezoidal stencil of horizon min(k, m) h (eq. 26 at the
    nodes, κ̄ = 2E/δ_v², eq. 28), symmetrically near b; found through the load vector's row ↔ node map."""
    from pdcouple.symbolic.stencils import pd_trapezoid
    mod = kernel("VHCM", "mixed", 3)
    n1, nd, n2 = 5, 9, 5
    size = mod.size(n1, nd, n2)
    ab = np.zeros((mod.LOWER + mod.UPPER + 1, size))
    mod.banded(n1, nd, n2, mod.values(1.0, 1.0, 1.0), np.ones(n1 + nd + n2 + 1), ab)
    dense = np.zeros((size, size))
    for d in range(ab.shape[0]):
        for j in range(size):
            i = j + d - mod.UPPER
            if 0 <= i < size:
                dense[i, j] = ab[d, j]
    tag = 1000.0
    rhs = mod.rhs(n1, nd, n2, tag + np.arange(n1 + nd + n2 + 1), 0.0, 0.0, 0.0, np.zeros(size))
    horizons = []
    for k in range(n1 + 1, n1 + nd):
        (row,) = np.flatnonzero(rhs == tag + k)
        entries = dense[row][dense[row] != 0]
        q = (entries.size - 1) // 2
        assert list(-entries) == [float(w) for w in pd_trapezoid(q).weights]
        horizons.append(q)
    assert horizons == [1, 2, 3, 3, 3, 3, 2, 1]
