"""Layouts: the shortest configurations each method accepts give nonsingular systems (exactly)."""
from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

from numeric import assemble
from numeric.solve import solve_exact
from pdcouple.cases import kernel
from symbolic.errors import InputError
from symbolic.layouts import build_layout, check_sizes, size_rules


def _minimal(layout):
    """Smallest (n1, nd, n2) satisfying every size rule."""
    for total in range(3, 80):
        for n1 in range(1, total):
            for nd in range(1, total - n1):
                sizes = (n1, nd, total - n1 - nd)
                if all(r.holds(sizes) for r in size_rules(layout)):
                    yield sizes


@pytest.mark.parametrize("method,variant", [("MDCM", "text"), ("MSCM", "text"), ("MSCM", "published"),
                                            ("VHCM", "text"), ("FDM", "text")])
@pytest.mark.parametrize("bc", ["mixed", "dirichlet"])
@pytest.mark.parametrize("m", [1, 2, 3, 8])
def test_smallest_accepted_systems_are_nonsingular(method, variant, bc, m):
    layout = build_layout(method, bc, m, variant)
    gen = _minimal(layout)
    for _ in range(3):
        sizes = next(gen)
        h = Fraction(1, 4)
        system = assemble(kernel(method, bc, m, variant), *sizes, h, 1, [Fraction(1)] * (sum(sizes) + 1),
                          1, 0, 0, "exact")
        solve_exact(system)


def test_size_rule_messages_name_the_rule():
    with pytest.raises(InputError) as exc:
        check_sizes(build_layout("MSCM", "mixed", 4, "text"), 3, 10, 10)
    assert exc.value.argument == "--a" and "a ≥ δ" in exc.value.rule
    with pytest.raises(InputError) as exc:
        check_sizes(build_layout("MSCM", "mixed", 2, "published"), 2, 10, 10)
    assert exc.value.argument == "--a" and "a ≥ 3h = δ + h" in exc.value.rule
    with pytest.raises(InputError) as exc:
        check_sizes(build_layout("MDCM", "mixed", 2), 8, 10, 2)
    assert exc.value.argument == "--b" and "ℓ − b ≥" in exc.value.rule
    with pytest.raises(InputError) as exc:
        check_sizes(build_layout("VHCM", "mixed", 4), 8, 2, 8)
    assert "b − a ≥ 3h" in exc.value.rule


def test_vhcm_node_horizons():
    """Node a + k h has horizon min(k, m) h, symmetric near b (eq. 26 sampled at the nodes)."""
    mod = kernel("VHCM", "mixed", 3)
    n1, nd, n2 = 5, 9, 5
    k = np.arange(n1 + 1, n1 + nd)
    q = np.minimum(np.minimum(k - n1, mod.M), n1 + nd - k)
    assert list(q) == [1, 2, 3, 3, 3, 3, 2, 1]
