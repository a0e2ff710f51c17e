"""Tables 1 and 2 of the paper: every Δ_max entry to the printed 7 decimals.

MSCM m = 4, 8 use the published variant (docs/discretization.md), m = 2 the text variant.
The one misprinted entry (Table 1, VHCM, δ = 1/64, m = 8: printed 0.0002925, which is the MSCM
m = 2 value of the same row block; the correct value is 0.0003537, consistent with the printed
E_r = 0.01363 against v_max = 0.0003586) is asserted to be the misprint.
"""
from __future__ import annotations

from fractions import Fraction

import pytest

from paper_cases import paper_case, reference, solve

# (δ, m): (MDCM, MSCM, VHCM) as printed in the paper.
TABLE1 = {
    (8, 2): (0.0189985, 0.0266890, 0.0225350), (8, 4): (0.0234427, 0.0252280, 0.0194695),
    (8, 8): (0.0245057, 0.0250035, 0.0195917), (16, 2): (0.0045721, 0.0055334, 0.0050141),
    (16, 4): (0.0056769, 0.0059001, 0.0051803), (16, 8): (0.0059471, 0.0060094, 0.0053329),
    (32, 2): (0.0011208, 0.0012410, 0.0011761), (32, 4): (0.0013963, 0.0014242, 0.0013342),
    (32, 8): (0.0014644, 0.0014721, 0.0013876), (64, 2): (0.0002774, 0.0002925, 0.0002843),
    (64, 4): (0.0003462, 0.0003497, 0.0003384), (64, 8): (0.0003633, 0.0003643, 0.0002925),
}
TABLE2 = {
    (8, 2): (0.0015401, 0.0020472, 0.0017665), (8, 4): (0.0019049, 0.0020226, 0.0016350),
    (8, 8): (0.0019929, 0.0020258, 0.0016605), (16, 2): (0.0003734, 0.0004367, 0.0004021),
    (16, 4): (0.0004642, 0.0004789, 0.0004310), (16, 8): (0.0004865, 0.0004906, 0.0004455),
    (32, 2): (0.0000919, 0.0000998, 0.0000955), (32, 4): (0.0001145, 0.0001164, 0.0001104),
    (32, 8): (0.0001202, 0.0001207, 0.0001151), (64, 2): (0.0000228, 0.0000238, 0.0000232),
    (64, 4): (0.0000284, 0.0000287, 0.0000279), (64, 8): (0.0000299, 0.0000299, 0.0000292),
}
MISPRINT = ("mixed", 64, 8, "VHCM")
MISPRINT_CORRECT = 0.0003537


def _computed(bc: str, inv_delta: int, m: int) -> dict[str, float]:
    delta = Fraction(1, inv_delta)
    ref = reference(paper_case("FDM", bc, delta, m))
    out = {}
    for method in ("MDCM", "MSCM", "VHCM"):
        variant = "published" if method == "MSCM" and m >= 4 else "text"
        out[method] = float(solve(paper_case(method, bc, delta, m, variant), ref).delta_max)
    return out


@pytest.mark.parametrize("bc,table", [("mixed", TABLE1), ("dirichlet", TABLE2)])
@pytest.mark.parametrize("key", sorted(TABLE1))
def test_delta_max_reproduces_printed_digits(bc, table, key):
    inv_delta, m = key
    computed = _computed(bc, inv_delta, m)
    for method, printed in zip(("MDCM", "MSCM", "VHCM"), table[key]):
        if (bc, inv_delta, m, method) == MISPRINT:
            assert round(computed[method], 7) != printed
            assert round(computed[method], 7) == MISPRINT_CORRECT
            continue
        assert round(computed[method], 7) == printed, (bc, key, method, computed[method])


def test_published_and_text_variants_differ_by_a_few_percent():
    """The notes: the MSCM variants differ by 2–5 % at δ = 1/8 and by under 1 % at δ = 1/64."""
    for inv_delta, lo, hi in ((8, 0.005, 0.06), (64, 0.0, 0.01)):
        delta = Fraction(1, inv_delta)
        ref = reference(paper_case("FDM", "mixed", delta, 4))
        text = float(solve(paper_case("MSCM", "mixed", delta, 4, "text"), ref).delta_max)
        pub = float(solve(paper_case("MSCM", "mixed", delta, 4, "published"), ref).delta_max)
        assert lo <= abs(pub - text) / pub <= hi
