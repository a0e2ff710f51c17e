"""The stiffness-drop study (pdcouple/stiffness.py, scenes/stiffness_drop.toml) at a reduced size.

Properties: the bundled scene loads and runs; max |Δ| against FDM grows as the dip deepens
(smaller c); the condition numbers are finite, per c and method, FDM included; with c = 1 the
study is the constant-E problem (the same Δ as ``pdcouple.solve``, the same Cond₂ as the
``condition_number`` output); bad ``[stiffness]`` values are refused naming the key.
"""
from __future__ import annotations

import math
from dataclasses import replace
from fractions import Fraction
from pathlib import Path

import pytest

import pdcouple
from pdcouple.scene_cli import markdown_sections, run_loaded
from pdcouple.scenes import load_scene
from pdcouple.stiffness import DEFAULT_C, parse_section
from pdcouple.symbolic.errors import InputError

SCENE = Path(__file__).resolve().parent.parent / "scenes" / "stiffness_drop.toml"
METHODS = ("MDCM", "MSCM", "VHCM", "PD")


def reduced(raw_stiffness=None, methods=METHODS, outputs=("stiffness_drop",)):
    """The bundled scene at δ = 1/8, m = 2 (and the given [stiffness] keys)."""
    scene = load_scene(SCENE)
    raw = scene.raw | ({"stiffness": raw_stiffness} if raw_stiffness is not None else {})
    return replace(scene, deltas=(Fraction(1, 8),), ms=(2,), conditioning_ms=(2,), fixed_m=2,
                   fixed_delta=Fraction(1, 8), methods=methods, outputs=outputs, raw=raw)


@pytest.fixture(scope="module")
def record():
    _, _, results = run_loaded(reduced())
    (rec,) = results["stiffness_drop"]
    return rec


def test_bundled_scene_asks_for_the_study():
    scene = load_scene(SCENE)
    assert scene.outputs == ("stiffness_drop",)
    assert all(p.given_load and p.bc == "mixed" for p in scene.problems)


def test_rows_and_profiles_per_c_and_method(record):
    assert record["c"] == ["1/10", "1/2", "9/10"] == [str(c) for c in DEFAULT_C]
    pairs = [(r["c"], r["method"]) for r in record["rows"]]
    assert pairs == [(c, m) for c in record["c"] for m in ("FDM",) + METHODS]
    assert len(record["profiles"]) == len(record["c"]) * len(METHODS)
    for prof, row in zip(record["profiles"], (r for r in record["rows"] if r["method"] != "FDM")):
        assert (prof["c"], prof["method"]) == (row["c"], row["method"])
        assert len(prof["profile"]) == len(record["x"])
        assert max(abs(v) for v in prof["profile"]) == pytest.approx(row["max_abs_delta"], rel=1e-12)


def test_delta_grows_as_the_dip_deepens(record):
    for method in METHODS:
        by_c = {Fraction(r["c"]): r["max_abs_delta"] for r in record["rows"] if r["method"] == method}
        ordered = [by_c[c] for c in sorted(by_c)]
        assert ordered[0] > ordered[1] > ordered[2] > 0, (method, ordered)
        assert ordered[0] > 10 * ordered[2]
    assert record["grows_as_c_drops"] == {m: True for m in METHODS}


def test_condition_numbers_finite_per_c(record):
    for c in record["c"]:
        rows = [r for r in record["rows"] if r["c"] == c]
        assert {r["method"] for r in rows} == {"FDM", *METHODS}
        for r in rows:
            assert math.isfinite(r["cond_paper"]) and r["cond_paper"] >= 1
            assert math.isfinite(r["cond_equilibrated"]) and r["cond_equilibrated"] >= 1


def test_c_equal_one_is_the_constant_modulus_problem():
    scene = reduced({"c": ["1"]}, methods=("MDCM", "MSCM", "VHCM"), outputs=("stiffness_drop", "condition_number"))
    _, _, results = run_loaded(scene)
    rows = results["stiffness_drop"][0]["rows"]
    conds = {r["method"]: r for r in results["condition_number"][0]["rows"]}
    for row in rows:
        assert row["cond_paper"] == pytest.approx(conds[row["method"]]["paper"], rel=1e-9)
        if row["method"] != "FDM":
            solved = pdcouple.solve(method=row["method"], delta="1/8", m=2, E=1, body_force="1", traction="0")
            assert row["max_abs_delta"] == pytest.approx(float(solved.max_abs_delta), rel=1e-9)


def test_markdown_table_lists_every_row(record):
    text = markdown_sections(reduced(), {"stiffness_drop": [record]})["stiffness_drop"]
    assert text.count("| 1/10 |") == 1 + len(METHODS)
    assert "grows as c drops" in text


@pytest.mark.parametrize("raw, match", [
    ({"c": ["0"]}, r"\[stiffness\] c = 0 must lie in \(0, 1\]"),
    ({"c": ["3/2"]}, r"\[stiffness\] c = 3/2 must lie in \(0, 1\]"),
    ({"c": [0.5]}, r"\[stiffness\] c = 0.5 must be an exact rational"),
    ({"shape": "1 + x"}, r"\[stiffness\] shape = 1 \+ x must be an expression of x and of the placeholder c"),
    ({"shape": "c - 1/2", "c": ["1/10"]}, r"\[stiffness\] shape = c - 1/2 \(with c = 1/10\)"),
    ({"width": "1"}, r"\[stiffness\] width is not a known key"),
])
def test_bad_stiffness_values_are_refused(raw, match):
    with pytest.raises(InputError, match=match):
        parse_section(load_scene(SCENE), raw)


def test_a_given_shape_is_used():
    drop = parse_section(load_scene(SCENE), {"c": ["1/4"], "shape": "1 - (1 - c)*exp(-400*(x - 3/2)**2)"})
    assert drop.cs == (Fraction(1, 4),) and drop.modulus(Fraction(1, 4)) == "1 - (1 - (1/4))*exp(-400*(x - 3/2)**2)"
