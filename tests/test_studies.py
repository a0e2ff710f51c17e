"""Studies of section 6: observed orders on the maximum error, the κ study, conditioning study."""
from __future__ import annotations

from fractions import Fraction

import pytest

from pdcouple import studies
from pdcouple.cases import run_case

from paper_cases import paper_case
from scene_helpers import run_json, scene_text, write_scene


def test_delta_convergence_is_quadratic():
    results = [run_case(paper_case("MSCM", "mixed", Fraction(1, n), 2)) for n in (8, 16, 32, 64)]
    study = studies.delta_convergence(results)
    assert [row["delta"] for row in study["rows"]] == ["1/8", "1/16", "1/32", "1/64"]
    # Δ_max = v_max + O(δ³) (eq. 70 has a δ³ term): the fitted order sits slightly above 2
    assert study["order_delta_max"] == pytest.approx(2, abs=0.25)
    assert study["order_max_abs_delta"] == pytest.approx(2, abs=0.25)


def test_m_convergence_changes_shrink():
    results = [run_case(paper_case("VHCM", "dirichlet", Fraction(1, 8), m)) for m in (2, 4, 8)]
    study = studies.m_convergence(results, v_max=float(Fraction(10, 81) * Fraction(1, 64)))
    changes = [row["change_to_next"] for row in study["rows"]]
    assert changes[-1] is None and changes[1] < changes[0]
    assert study["order_change"] > 1


def test_kappa_study_picks_minimal_max_abs_delta():
    delta = Fraction(1, 8)
    cs = [Fraction(c, 10) for c in range(-5, 6)]
    pairs = [(c, run_case(paper_case("MDCM", "dirichlet", delta, 2,
                                     kappa_factor=studies.kappa_factor(c, delta)))) for c in cs]
    study = studies.kappa_study(pairs)
    best = min(study["rows"], key=lambda r: r["max_abs_delta"])
    assert study["best_c"] == best["c"] and study["reduction"] >= 1
    nominal = next(r for r in study["rows"] if r["c"] == "0")
    assert nominal["kappa_exact"] == "128"  # κ = 2E/δ² at δ = 1/8 (eq. 9)
    assert next(r for r in study["rows"] if r["c"] == "1/2")["kappa_exact"] == "129"


def test_kappa_study_scene_reports_best_c_per_method_and_bc(tmp_path):
    text = scene_text(nonlocal__delta='"1/8"', nonlocal__m="2", methods__use='["MDCM", "MSCM"]',
                      output__want='["kappa_study"]') + '[kappa]\nc = ["-1/2", "0", "1/2"]\n'
    doc = run_json(write_scene(tmp_path, text))
    records = doc["results"]["kappa_study"]
    assert {r["method"] for r in records} == {"MDCM", "MSCM"}
    assert all(r["best_c"] in ("-1/2", "0", "1/2") for r in records)
    assert sum(e["product"] == "solve" for e in doc["computed"]) == 6


def test_condition_study_exponents():
    entries = [("FDM", Fraction(1, n), Fraction(1, 2 * n), {"paper": n ** 2.0, "equilibrated": n ** 1.5})
               for n in (8, 16, 32)]
    study = studies.condition_study(entries)
    assert study["growth_exponent_in_h"]["FDM"]["paper"] == pytest.approx(-2)
    assert study["growth_exponent_in_h"]["FDM"]["equilibrated"] == pytest.approx(-1.5)
