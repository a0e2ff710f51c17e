"""Scenes with an [adapt] section: the outputs adapt and adapt_figure (docs/adaptivity.md)."""
from __future__ import annotations

import contextlib
import csv
import io
import json
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from pdcouple import cli
from pdcouple.graph import Runner
from pdcouple.scene_cli import run_loaded
from pdcouple.scenes import load_scene
from pdcouple.symbolic.errors import InputError
from scene_helpers import REFERENCE_SCENE, run_cli, write_scene

ROOT = Path(__file__).resolve().parent.parent
BUNDLED = ROOT / "scenes" / "adapt_two_defects.toml"
E_TWO = "1 - (1/2)*exp(-400*(x - 3/4)**2) - (2/5)*exp(-400*(x - 11/5)**2)"
DEFECTS = (Fraction(3, 4), Fraction(11, 5))

SCENE = '''
[bar]
length = "3"
E = "{E}"
[load]
body_force = "0"
traction = "1"
[boundary]
right = "neumann"
[nonlocal]
delta = "1/16"
m = 4
{given}
[methods]
use = {use}
{methods}
[adapt]
{adapt}
[output]
want = {want}
'''


def adapt_scene(tmp_path, want='["adapt"]', use='["MSCM"]', adapt='tol = "1e-6"', nonlocal_="", methods="",
                E=E_TWO, name="scene.toml"):
    return write_scene(tmp_path, SCENE.format(E=E, want=want, use=use, adapt=adapt, given=nonlocal_,
                                              methods=methods), name)


def refused(path) -> str:
    with pytest.raises(InputError) as info:
        load_scene(path)
    assert info.value.argument == Path(path).name
    assert "\n" not in info.value.rule
    return info.value.rule


@pytest.mark.parametrize("changes, start", [
    ({"adapt": ""}, "[adapt] tol is required in [adapt] for the output adapt"),
    ({"adapt": 'tol = "0"'}, "[adapt] tol = 0 the tolerance must be positive"),
    ({"adapt": 'tol = "-1e-6"'}, "[adapt] tol = -1e-6 the tolerance must be positive"),
    ({"adapt": 'tol = "small"'}, "[adapt] tol = small 'small' is not a number"),
    ({"adapt": "tol = true"}, "[adapt] tol = true must be a positive number"),
    ({"adapt": 'tol = ["1e-6"]'}, "[adapt] tol = [1e-6] must be a positive number"),
    ({"adapt": 'tol = "1e-6"\nverify = "yes"'}, "[adapt] verify = yes must be true or false"),
    ({"adapt": 'tol = "1e-6"\nsafety = 2'}, "[adapt] safety is not a known key of [adapt]; known keys: tol, verify"),
    ({"nonlocal_": 'a = "1"\nb = "2"'}, "[nonlocal] a = 1 cannot be given with the outputs adapt and adapt_figure"),
    ({"nonlocal_": 'patches = [["1/2", "1"]]'}, "[nonlocal] patches = [[1/2, 1]] cannot be given with the outputs"),
    ({"use": '["MSCM", "VHCM"]'}, "[methods] use = [MSCM, VHCM] must name exactly one coupling"),
    ({"use": '["FDM"]'}, "[methods] use = [FDM] must name exactly one coupling"),
    ({"use": '["PD"]'}, "[methods] use = [PD] must name exactly one coupling"),
    ({"methods": 'arithmetic = "mpmath:30"'}, "[methods] arithmetic = mpmath:30 cannot be used with adapt"),
    ({"methods": 'reference = "PD"'}, "[methods] reference = PD does not apply to adapt"),
    ({"methods": 'delta_method = "naive"'}, "[methods] delta_method = naive does not apply to adapt"),
    ({"want": '["adapt", "delta_max"]'}, "[output] want = [adapt, delta_max] cannot combine adapt with delta_max"),
    ({"want": '"adapt"'}, "[output] want = adapt must be a list"),
])
def test_bad_values_are_refused_on_one_line(tmp_path, changes, start):
    kwargs = {"nonlocal_": changes.pop("nonlocal_", "")} | changes
    rule = refused(adapt_scene(tmp_path, **kwargs))
    assert rule.startswith(start), rule


def test_the_methods_default_and_lists_of_delta_or_m_are_refused(tmp_path):
    text = SCENE.format(E=E_TWO, want='["adapt"]', use='["MSCM"]', adapt='tol = "1e-6"', given="", methods="")
    assert refused(write_scene(tmp_path, text.replace('use = ["MSCM"]\n', ""))).startswith(
        "[methods] use = [MDCM, MSCM, VHCM] must name exactly one coupling")
    assert refused(write_scene(tmp_path, text.replace('delta = "1/16"', 'delta = ["1/16", "1/32"]'))).startswith(
        "[nonlocal] delta = [1/16, 1/32] must be a single value for adapt")
    assert refused(write_scene(tmp_path, text.replace("m = 4", "m = [2, 4]"))).startswith(
        "[nonlocal] m = [2, 4] must be a single value for adapt")
    rule = refused(write_scene(tmp_path, text.replace('length = "3"', 'length = "3.001"')))
    assert rule.startswith("[nonlocal] delta = 1/16 (with δ = 1/16, m = 4, neumann): ") and "grid" in rule


@pytest.mark.parametrize("tol", ['"1e-6"', '"1/1000000"', '"0.000001"', "1e-6"])
def test_tol_is_read_as_pdcouple_adapt_reads_it(tmp_path, tol):
    scene = load_scene(adapt_scene(tmp_path, adapt=f"tol = {tol}"))
    assert scene.adapt.tol == 1e-6 and scene.adapt.verify is True
    assert load_scene(adapt_scene(tmp_path, adapt=f"tol = {tol}\nverify = false")).adapt.verify is False


def test_the_plan_holds_one_run_and_nothing_else(tmp_path):
    scene = load_scene(adapt_scene(tmp_path, want='["adapt", "adapt_figure"]'))
    plan = Runner(scene).plan()
    assert [k.kind for k in plan].count("adapt_run") == 1
    assert {k.kind for k in plan} == {"adapt_run", "adapt", "adapt_figure"}
    assert {k.kind for k in Runner(load_scene(adapt_scene(tmp_path))).plan()} == {"adapt_run", "adapt"}
    # one run per boundary condition
    text = SCENE.format(E=E_TWO, want='["adapt"]', use='["VHCM"]', adapt='tol = "1e-6"', given="", methods="")
    both = text.replace('right = "neumann"', 'right = ["neumann", "dirichlet"]').replace('body_force = "0"',
                                                                                       'body_force = "1"')
    plan = Runner(load_scene(write_scene(tmp_path, both))).plan()
    assert sorted(k["bc"] for k in plan if k.kind == "adapt_run") == ["dirichlet", "mixed"]


def test_other_scenes_never_adapt(tmp_path):
    text = REFERENCE_SCENE + '[adapt]\ntol = "1e-6"\n'       # the section alone asks for nothing
    scene = load_scene(write_scene(tmp_path, text))
    assert scene.adapt.tol == 1e-6
    kinds = {k.kind for k in Runner(scene).plan()}
    assert kinds and not kinds & {"adapt_run", "adapt", "adapt_figure"}
    for bundled in sorted((ROOT / "scenes").glob("*.toml")):
        if bundled != BUNDLED:
            assert not {k.kind for k in Runner(load_scene(bundled)).plan()} & {"adapt_run", "adapt", "adapt_figure"}


@pytest.fixture(scope="module")
def bundled():
    scene = load_scene(BUNDLED)
    _, runner, results = run_loaded(scene)
    (result,) = [v for k, v in runner.values.items() if k.kind == "adapt_run"]
    return scene, runner, results, result


def test_the_bundled_scene_meets_the_tolerance_with_one_patch_per_defect(bundled):
    scene, runner, results, _ = bundled
    assert scene.outputs == ("adapt", "adapt_figure")
    assert {k.kind for k in runner.plan()} == {"adapt_run", "adapt", "adapt_figure"}
    (rec,) = results["adapt"]
    assert rec["met"] is True and rec["tol"] == 1e-6
    assert rec["true_error"] <= rec["tol"]
    assert 0.8 <= rec["effectivity"] <= 1.25
    assert rec["effectivity"] == pytest.approx(rec["estimated_error"] / rec["true_error"])
    patches = [(Fraction(a), Fraction(b)) for a, b in rec["patches"]]
    assert len(patches) == 2 and patches[0][1] < patches[1][0]
    for (a, b), centre in zip(patches, DEFECTS):
        assert a < centre < b                                    # each defect inside its own patch
        assert (a * 64).denominator == 1 and (b * 64).denominator == 1   # on the grid h = 1/64
    assert rec["nonlocal_fraction"] == pytest.approx(float(sum(b - a for a, b in patches) / 3))
    assert rec["nonlocal_fraction"] < 1 / 2                      # far from peridynamics everywhere
    assert rec["iterations"] == len(rec["history"]) >= 1


def test_the_record_is_what_pdcouple_adapt_prints(bundled):
    _, _, results, _ = bundled
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        status = cli.main(["adapt", "--method", "MSCM", "--variant", "text", "--bc", "mixed", "--length", "3",
                           "--E", E_TWO, "--load", "0", "--traction", "1", "--delta", "1/16", "--m", "4",
                           "--tol", "1e-6", "--verify", "--json"])
    assert status == 0
    expected = json.loads(out.getvalue())
    (rec,) = json.loads(json.dumps(results["adapt"]))
    assert set(rec) == set(expected)
    assert {k: v for k, v in rec.items() if k != "timings"} == {k: v for k, v in expected.items() if k != "timings"}


def test_the_figure_shows_the_modulus_indicator_patches_and_errors_against_tau(bundled):
    from matplotlib.colors import to_rgba
    from pdcouple.adapt.figure import SHADE
    _, runner, _, result = bundled
    (figure,) = [v for k, v in runner.values.items() if k.kind == "adapt_figure"]
    assert figure.stem == "adapt_MSCM_text_mixed"
    fig = figure.draw()
    assert fig.get_size_inches()[0] == pytest.approx(3.4)
    top, middle, bottom = fig.axes[:3]
    assert top.get_yscale() == "linear" and middle.get_yscale() == "log" and bottom.get_yscale() == "log"
    for ax in (top, middle, bottom):        # the patches shaded in every panel, where they are
        spans = [p for p in ax.patches if p.get_facecolor() == to_rgba(SHADE["color"])]
        assert len(spans) == len(result.patches)
        assert sorted(round(s.get_x(), 12) for s in spans) == [round(float(a), 12) for a, _ in result.patches]
    tau = [line for line in bottom.get_lines() if list(line.get_ydata()) == [result.tol, result.tol]]
    assert len(tau) == 1 and tau[0].get_linestyle() == ":"
    curves = [line for line in bottom.get_lines() if line not in tau]
    assert len(curves) == 2                                      # the true error and the estimate
    assert len({(c.get_linestyle(), c.get_marker(), c.get_color()) for c in curves}) == 2
    assert max(np.nanmax(c.get_ydata()) for c in curves) <= result.tol
    texts = [t for t in fig.findobj(lambda o: hasattr(o, "get_fontsize") and hasattr(o, "get_text"))
             if t.get_text().strip()]
    assert texts and min(t.get_fontsize() for t in texts) >= 8


def test_run_with_out_writes_png_pdf_and_the_tables(tmp_path):
    out = tmp_path / "out"
    status, _, err = run_cli([str(BUNDLED), "--out", str(out), "--quiet"])
    assert status == 0, err
    stem = out / "adapt_MSCM_text_mixed"
    assert stem.with_suffix(".png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert stem.with_suffix(".pdf").read_bytes()[:5] == b"%PDF-"
    document = json.loads((out / "adapt_two_defects.json").read_text())
    (figure,) = document["results"]["adapt_figure"]
    assert figure["files"] == [str(stem.with_suffix(".png")), str(stem.with_suffix(".pdf"))]
    (rec,) = document["results"]["adapt"]
    rows = list(csv.DictReader(io.StringIO((out / "adapt_two_defects_adapt.csv").read_text())))
    assert [[r["a"], r["b"]] for r in rows] == rec["patches"]
    table = (out / "adapt_two_defects_adapt.md").read_text()
    assert "τ = 1e-06, met" in table and all(f"| {a} | {b} |" in table for a, b in rec["patches"])


def test_the_figure_is_not_drawn_without_out(tmp_path):
    path = adapt_scene(tmp_path, want='["adapt_figure"]', adapt='tol = "1e-6"\nverify = false')
    status, out, err = run_cli([str(path), "--quiet"])
    assert status == 0, err
    assert "adapt_figure: not drawn" in out


def test_without_verify_the_figure_shows_the_estimate_only(tmp_path):
    scene = load_scene(adapt_scene(tmp_path, want='["adapt", "adapt_figure"]', adapt='tol = "1e-6"\nverify = false'))
    _, runner, results = run_loaded(scene)
    (rec,) = results["adapt"]
    assert "true_error" not in rec and "effectivity" not in rec and rec["met"] is True
    (figure,) = [v for k, v in runner.values.items() if k.kind == "adapt_figure"]
    bottom = figure.draw().axes[2]
    assert len(bottom.get_lines()) == 2                          # the estimate and τ
    assert "not verified" in bottom.get_title()


def test_a_tolerance_that_cannot_be_met_exits_3_with_the_reason(tmp_path):
    path = adapt_scene(tmp_path, adapt='tol = "1e-18"\nverify = false')
    status, out, err = run_cli([str(path), "--json", "--quiet"])
    assert status == 3
    (rec,) = json.loads(out)["results"]["adapt"]
    assert rec["met"] is False and rec["patches"] and rec["estimated_error"] > 1e-18
    assert err.startswith("pdcouple: scene.toml: MSCM, neumann: ") and rec["reason"] in err
    assert err.count("\n") == 1
