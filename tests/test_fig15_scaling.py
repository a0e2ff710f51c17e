"""Figure 15's column "paper": the rows scaled as the paper's code scales them give its growth rates.

Per halving of δ at m = 2 (a = 3/4, b = 2): about 11.3 for MDCM (h^-3.5), 5.65 for MSCM, VHCM and FDM
with mixed BCs (h^-2.5), 4.0 for FDM with Dirichlet BCs (h^-2). The ratios approach these from below
as δ → 0; on the small grids here they are within 3 %.
"""
from __future__ import annotations

import json

import pytest

from pdcouple.cli import main

SCENE = """
[bar]
length = "3"
[load]
solution = {{ neumann = "x**4", dirichlet = "16/81*x**2*(3-x)**2" }}
[boundary]
right = ["neumann", "dirichlet"]
[nonlocal]
a = "3/4"
b = "2"
delta = ["1/16", "1/32", "1/64"]
m = 2
[methods]
use = ["MDCM", "MSCM", "VHCM"]
[conditioning]
dense_max = {dense}
[output]
want = ["condition_number"]
"""

GROWTH = {("mixed", "FDM"): 5.65, ("mixed", "MDCM"): 11.3, ("mixed", "MSCM"): 5.65, ("mixed", "VHCM"): 5.65,
          ("dirichlet", "FDM"): 4.0, ("dirichlet", "MDCM"): 11.3, ("dirichlet", "MSCM"): 5.65,
          ("dirichlet", "VHCM"): 5.65}


@pytest.fixture(scope="module")
def studies(tmp_path_factory):
    path = tmp_path_factory.mktemp("fig15") / "fig15.toml"
    path.write_text(SCENE.format(dense=1000))
    import contextlib
    import io
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main(["run", str(path), "--json", "--quiet"]) == 0
    return json.loads(out.getvalue())["results"]["condition_number"]


def test_growth_per_halving_matches_the_paper(studies):
    seen = set()
    for study in studies:
        for method in ("FDM", "MDCM", "MSCM", "VHCM"):
            conds = [row["paper"] for row in study["rows"] if row["method"] == method]
            ratios = [b / a for a, b in zip(conds, conds[1:])]
            target = GROWTH[(study["bc"], method)]
            assert all(abs(r / target - 1) < 0.03 for r in ratios), (study["bc"], method, ratios)
            assert ratios == sorted(ratios) or target == 4.0       # approached from below
            seen.add((study["bc"], method))
    assert seen == set(GROWTH)


def test_equilibration_does_not_depend_on_the_row_scaling(studies):
    """The equilibrated numbers are those of the matrix as assembled, whatever the paper's row factors."""
    from pdcouple.numeric.conditioning import cond2_dense, equilibrate
    from pdcouple.studies import paper_row_scale
    from paper_cases import paper_case, system
    import scipy.sparse as sps
    from fractions import Fraction
    case = paper_case("VHCM", "mixed", Fraction(1, 16), 2, a=Fraction(3, 4))
    matrix = system(case).sparse()
    scaled = sps.diags(paper_row_scale("VHCM", "mixed", matrix.shape[0], case.disc.h)) @ matrix
    assert cond2_dense(equilibrate(scaled)) == pytest.approx(cond2_dense(equilibrate(matrix)), rel=1e-9)
    assert cond2_dense(scaled) != pytest.approx(cond2_dense(matrix), rel=1e-3)
