"""Laziness of the product graph: `computed` lists exactly the products the outputs need."""
from __future__ import annotations

from collections import Counter
from fractions import Fraction
from itertools import product

import pytest

from pdcouple.graph import Runner
from pdcouple.scenes import load_scene

from scene_helpers import run_json, scene_text, write_scene


def _kinds(document) -> Counter:
    return Counter(entry["product"] for entry in document["computed"])


def _run(tmp_path, **changes) -> dict:
    return run_json(write_scene(tmp_path, scene_text(**changes)))


def _scene(tmp_path, **changes):
    return load_scene(write_scene(tmp_path, scene_text(**changes), "planned.toml"))


def test_only_v_max_is_symbolic(tmp_path):
    doc = _run(tmp_path, output__want='["v_max"]')
    # one constant-horizon v(x) (shared by MDCM and MSCM) and one variable-horizon one per δ
    assert _kinds(doc) == Counter({"v_max": 4})
    assert not {"solve", "reference", "system"} & set(_kinds(doc))
    assert {(e["delta"], e["horizon"]) for e in doc["computed"]} == {
        (d, h) for d in ("1/8", "1/16") for h in ("constant", "variable")}


def test_mscm_delta_max_touches_nothing_else(tmp_path):
    doc = _run(tmp_path, methods__use='["MSCM"]', output__want='["delta_max"]')
    kinds = _kinds(doc)
    assert set(kinds) == {"reference", "solve"}
    assert kinds["solve"] == 6
    assert {e["method"] for e in doc["computed"] if e["product"] == "solve"} == {"MSCM"}
    # h = δ/m ∈ {1/16, 1/32, 1/64, 1/128}: 1/32 and 1/64 each serve two (δ, m) pairs
    assert kinds["reference"] == 4


@pytest.mark.parametrize("right", ['"neumann"', '["neumann", "dirichlet"]'])
def test_reference_shared_across_methods_and_grids(tmp_path, right):
    """One FDM reference per (h, bc, solution), whatever δ, m and method; one solve per combination.
    The expected sets come from the scene's own lists, not from the plan."""
    changes = dict(output__want='["delta_max"]', boundary__right=right)
    scene = _scene(tmp_path, **changes)
    doc = _run(tmp_path, **changes)
    grids = {(p.bc, p.solution, d / m) for p in scene.problems for d in scene.deltas for m in scene.ms}
    refs = [(e["bc"], e["solution"], Fraction(e["h"])) for e in doc["computed"] if e["product"] == "reference"]
    assert sorted(refs) == sorted(grids)
    assert len(grids) == 4 * len(scene.problems)    # h = δ/m: 1/32 and 1/64 each serve two (δ, m) pairs
    combos = set(product((p.bc for p in scene.problems), scene.methods, scene.deltas, scene.ms))
    solves = [(e["bc"], e["method"], Fraction(e["delta"]), e["m"]) for e in doc["computed"] if e["product"] == "solve"]
    assert sorted(solves) == sorted(combos)
    records = doc["results"]["delta_max"]
    assert sorted((r["bc"], r["method"], Fraction(r["delta"]), r["m"]) for r in records) == sorted(combos)
    assert {r["variant"] for r in records if r["method"] != "MSCM"} == {None}
    assert {r["variant"] for r in records if r["method"] == "MSCM"} == {"text"}


def test_plan_computes_each_product_once(tmp_path):
    """Outputs sharing products (Δ_max, E_r and a figure on the same solves) plan each product once,
    and the run computes exactly the plan."""
    scene = _scene(tmp_path, output__want='["delta_max", "relative_error", "fig11", "m_convergence"]')
    runner = Runner(scene)
    plan = runner.plan()
    assert len(plan) == len(set(plan))
    requested = {k for keys in runner.requested.values() for k in keys}
    assert requested <= set(plan)
    runner.run()
    assert set(runner.values) == set(plan) and len(runner.computed) == len(plan)
    assert [entry["product"] for entry in runner.computed] == [k.kind for k in plan]
    labels = [tuple(sorted((k, str(v)) for k, v in entry.items() if k != "seconds")) for entry in runner.computed]
    assert len(labels) == len(set(labels)), "two products with the same label: the same work done twice"


def test_relative_error_needs_solve_and_v_max(tmp_path):
    doc = _run(tmp_path, methods__use='["VHCM"]', nonlocal__delta='"1/8"', nonlocal__m="2",
               output__want='["relative_error"]')
    assert _kinds(doc) == Counter({"reference": 1, "solve": 1, "v_max": 1, "relative_error": 1})
    assert doc["computed"][-1]["product"] == "relative_error"
    record = doc["results"]["relative_error"][0]
    assert record["relative_error"] == pytest.approx(abs(record["delta_max"] - record["v_max"]) / record["v_max"])


def test_condition_number_needs_no_solve(tmp_path):
    doc = _run(tmp_path, methods__use='["MDCM"]', nonlocal__m="2", output__want='["condition_number"]')
    kinds = _kinds(doc)
    assert set(kinds) == {"system", "condition_number", "condition_study"}
    assert kinds["system"] == kinds["condition_number"] == 4  # (FDM, MDCM) × two δ
    assert {e["method"] for e in doc["computed"] if e["product"] == "system"} == {"FDM", "MDCM"}


def test_generated_code_only_generates(tmp_path):
    doc = _run(tmp_path, methods__use='["VHCM"]', nonlocal__m="[2, 4]", output__want='["generated_code"]')
    assert _kinds(doc) == Counter({"generated_code": 2})
    assert "DO NOT EDIT" in doc["results"]["generated_code"][0]["source"]


def test_delta_convergence_solves_each_delta_once(tmp_path):
    doc = _run(tmp_path, methods__use='["MDCM"]', nonlocal__delta='["1/8", "1/16", "1/32"]', nonlocal__m="2",
               output__want='["delta_convergence", "delta_max"]')
    assert _kinds(doc) == Counter({"reference": 3, "solve": 3, "delta_convergence": 1})
    study = doc["results"]["delta_convergence"][0]
    assert study["order_delta_max"] == pytest.approx(2, abs=0.1)


def test_plan_is_topological_and_duplicate_free(tmp_path):
    scene = load_scene(write_scene(tmp_path, scene_text(output__want='["m_convergence", "fig11", "relative_error"]')))
    runner = Runner(scene)
    plan = runner.plan()
    assert len(plan) == len(set(plan))
    position = {k: i for i, k in enumerate(plan)}
    for k in plan:
        assert all(position[n] < position[k] for n in runner.needs(k))


def test_figure_pulls_only_its_columns(tmp_path):
    doc = _run(tmp_path, methods__use='["MSCM"]', nonlocal__delta='["1/8", "1/16"]', nonlocal__m="[2, 4, 8]",
               output__want='["fig11"]')
    solves = {(e["delta"], e["m"]) for e in doc["computed"] if e["product"] == "solve"}
    # left column: m = 2 for every δ; right column: δ = 1/8 for every m; not (1/16, 4) nor (1/16, 8)
    assert solves == {("1/8", 2), ("1/16", 2), ("1/8", 4), ("1/8", 8)}
    assert _kinds(doc)["figure"] == 1
