"""The choice of reference: Δ = u_method − u_reference against the FDM or the whole-bar PD solution.

Against the PD reference of the same δ and m (docs/discretization.md), PD itself has Δ = 0; every Δ is
the difference of the two Δ against FDM (Δ_PD-ref = Δ_FDM-ref − (u_PD − u_FDM), node by node);
and the cancellation-safe float64 Δ (the copy map P projects the PD reference's grid values onto the
method's copies) agrees with an mpmath solve to far below a naive subtraction's error.
"""
from __future__ import annotations

import json
from fractions import Fraction

import numpy as np
import pytest

import pdcouple
from pdcouple.cli import main
from pdcouple.symbolic.errors import InputError

COMMON = dict(length=3, a=1, b=2, delta=Fraction(1, 16), m=4)


def _solve(method, reference, bc="mixed", solution="x**4", **kw):
    return pdcouple.solve(method=method, reference=reference, bc=bc, solution=solution, **(COMMON | kw))


@pytest.mark.parametrize("bc,solution", [("mixed", "x**4"), ("dirichlet", "16/81*x**2*(3-x)**2")])
def test_pd_against_itself_is_zero_exactly(bc, solution):
    solved = _solve("PD", "PD", bc, solution, arithmetic="exact")
    assert all(d == 0 for d in solved.delta)
    assert solved.record()["reference"] == "PD" and solved.record()["patches"] == []


@pytest.mark.parametrize("method", ["MDCM", "MSCM", "VHCM", "FDM"])
def test_delta_against_pd_is_the_difference_of_deltas_against_fdm(method):
    exact = dict(bc="dirichlet", solution="16/81*x**2*(3-x)**2", arithmetic="exact", delta=Fraction(1, 4), m=2)
    against_pd = _solve(method, "PD", **exact)
    against_fdm = _solve(method, "FDM", **exact)
    pd_vs_fdm = _solve("PD", "FDM", **exact)
    assert list(against_pd.delta) == list(against_fdm.delta - pd_vs_fdm.delta)
    assert any(d != 0 for d in against_pd.delta)


@pytest.mark.parametrize("method", ["MDCM", "MSCM", "VHCM"])
@pytest.mark.parametrize("bc", ["mixed", "dirichlet"])
def test_stable_delta_against_pd_matches_mpmath(method, bc):
    """Δ against PD is O(δ²) of u while both solutions are O(1): the stable path keeps ~14 digits of it."""
    solution = "x**4" if bc == "mixed" else "sin(x)*(3 - x)"
    stable = _solve(method, "PD", bc, solution, delta=Fraction(1, 64))
    precise = _solve(method, "PD", bc, solution, delta=Fraction(1, 64), arithmetic="mpmath:40")
    reference = np.array([float(v) for v in precise.delta])
    scale = np.max(np.abs(reference))
    assert scale > 1e-6
    # the data f_b(x_k) are rounded to float64 in the stable path only: eps·|f|·δ² of Δ, far below 1e-12
    assert np.max(np.abs(stable.delta - reference)) <= 1e-12 * scale
    assert stable.converged


def test_reference_flag_and_record(capsys):
    code = main(["solve", "--method=MSCM,PD", "--delta=1/8", "--m=2", "--reference=PD", "--json"])
    records = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert code == 0 and [r["reference"] for r in records] == ["PD", "PD"]
    assert records[1]["delta_max"] == 0 or abs(records[1]["max_abs_delta"]) < 1e-20
    assert main(["solve", "--reference=GD"]) == 2
    assert "--reference" in capsys.readouterr().err


def test_reference_is_checked_by_the_model():
    with pytest.raises(InputError) as info:
        pdcouple.case(method="MDCM", delta="1/8", m=2, reference="XFEM")
    assert info.value.argument == "reference"
