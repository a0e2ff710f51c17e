"""Scene files: the documented keys as written, bundled scenes, and bad scenes (one line, exit 2)."""
from __future__ import annotations

import json
from fractions import Fraction
from pathlib import Path

import pytest

from pdcouple import scene_cli
from pdcouple.scenes import load_scene
from pdcouple.symbolic.errors import InputError

from scene_helpers import REFERENCE_SCENE, run_cli, run_json, scene_text, write_scene

SCENES = Path(__file__).resolve().parent.parent / "scenes"


def test_reference_scene_as_written(tmp_path):
    scene = load_scene(write_scene(tmp_path, REFERENCE_SCENE))
    assert scene.deltas == (Fraction(1, 8), Fraction(1, 16)) and scene.ms == (2, 4, 8)
    assert scene.problems[0].bc == "mixed" and scene.a == 1 and scene.b == 2
    doc = run_json(tmp_path / "scene.toml")
    rows = doc["results"]["relative_error"]
    assert len(rows) == 18 and len(doc["results"]["delta_max"]) == 18
    mdcm = next(r for r in rows if (r["method"], r["delta"], r["m"]) == ("MDCM", "1/8", 2))
    assert mdcm["v_max_exact"] == "3/128"  # eq. (20): 3/2 δ²
    vhcm = next(r for r in rows if (r["method"], r["delta"], r["m"]) == ("VHCM", "1/8", 2))
    assert vhcm["v_max_exact"] == "5/256"  # eq. (70): 3/2 δ² − 2 δ³


@pytest.mark.parametrize("path", sorted(SCENES.glob("*.toml")), ids=lambda p: p.name)
def test_bundled_scenes_validate(path):
    scene = load_scene(path)
    assert scene.outputs


def test_table1_prints_the_paper_layout():
    status, out, err = run_cli([str(SCENES / "table1.toml"), "--quiet"])
    assert status == 0, err
    assert "| 1/8 | 2 | 0.0189985 | 0.0266890 | 0.0225350 |" in out
    assert "| 1/8 | v_max | 0.0234375 | 0.0234375 | 0.0195312 |" in out


def test_single_values_and_per_m_variant(tmp_path):
    text = scene_text(nonlocal__delta='"1/8"', nonlocal__m="4", methods__use='["MSCM"]',
                      methods__mscm_variant='{ "2" = "text", default = "published" }')
    scene = load_scene(write_scene(tmp_path, text))
    assert scene.variant("MSCM", 4) == "published" and scene.variant("MSCM", 2) == "text"
    assert scene.variant("MDCM", 4) is None
    assert scene.discretization("MSCM", Fraction(1, 8), 4).variant == "published"


@pytest.mark.parametrize("rule, expected", [('"paper"', {2: "text", 4: "published", 8: "published"}),
                                            ('"paper-table3"', {2: "text", 4: "table3", 8: "table3"}),
                                            ('"table3"', {2: "table3", 4: "table3", 8: "table3"})])
def test_variant_rules_and_table3(tmp_path, rule, expected):
    text = scene_text(methods__mscm_variant=rule).replace("mscm_variant", "variant")
    scene = load_scene(write_scene(tmp_path, text))
    assert {m: scene.variant("MSCM", m) for m in scene.ms} == expected
    assert {scene.variant(method, 4) for method in ("MDCM", "VHCM")} == {None}


def test_scene_use_must_be_a_list(tmp_path):
    with pytest.raises(InputError) as info:
        load_scene(write_scene(tmp_path, scene_text(methods__use='"MSCM"')))
    assert "[methods] use = MSCM must be a list" in str(info.value)


@pytest.mark.parametrize("right,solution,force,traction", [
    ("neumann", "x**4", "-12*x**2", "108"),
    ("dirichlet", "16/81*x**2*(3-x)**2", "-16/81*(12*x**2 - 36*x + 18)", None)])
def test_body_force_is_a_given_load(tmp_path, right, solution, force, traction):
    """A body force is a given load (docs/discretization.md), not integrated into a solution: with the data of a
    manufactured solution (u(0) = 0, and g = u′(ℓ) or u(ℓ) = 0) the discrete systems are the same, so
    Δ is the same, and the errors against a solution are null."""
    base = scene_text(nonlocal__m="2", methods__use='["MDCM", "VHCM"]', output__want='["delta_max"]',
                      boundary__right=f'"{right}"').replace('solution = "x**4"', f'solution = "{solution}"')
    load = f'body_force = "{force}"' + (f'\ntraction = "{traction}"' if traction else "")
    given = base.replace(f'solution = "{solution}"', load)
    scene = load_scene(write_scene(tmp_path, given, "force.toml"))
    assert scene.problems[0].solution is None and scene.problems[0].body_force == force
    with_load = run_json(tmp_path / "force.toml")["results"]["delta_max"]
    with_solution = run_json(write_scene(tmp_path, base, "u.toml"))["results"]["delta_max"]
    assert [r["delta_max"] for r in with_load] == pytest.approx([r["delta_max"] for r in with_solution], rel=1e-12)
    assert all(r["max_error_vs_solution"] is None and r["solution"] is None and r["v_max"] is None
               for r in with_load)
    assert all(r["max_error_vs_solution"] is not None for r in with_solution)


def test_exact_arithmetic_reproduces_cubic(tmp_path):
    text = scene_text(load__solution='"x**3"', nonlocal__delta='"1/8"', nonlocal__m="2",
                      methods__arithmetic='"exact"', output__want='["delta_max"]')
    doc = run_json(write_scene(tmp_path, text))
    assert {r["delta_max_exact"] for r in doc["results"]["delta_max"]} == {"0"}


BAD = [
    ({"nonlocal__a": '"1/16"', "nonlocal__delta": '["1/8"]'},
     ("[nonlocal] a = 1/16 (with δ = 1/8, m = 2, MDCM, neumann)", "a = 1/16 must be ≥ δ = 1/8")),
    ({"nonlocal__a": "0.25"}, "[nonlocal] a = 0.25 must be an exact rational"),
    ({"nonlocal__m": '["2"]'}, "[nonlocal] m = 2 must be a TOML integer"),
    ({"output__want": '["delta_max", "sparkle"]'}, "[output] want = sparkle must be one of"),
    ({"methods__use": '["XYZ"]'}, "[methods] use = XYZ must be one of FDM, MDCM, MSCM, VHCM"),
    ({"boundary__right": '"robin"'}, "[boundary] right = robin must be one of mixed, neumann, dirichlet"),
    ({"nonlocal__b": '"47/16"'}, ("[nonlocal] b = 47/16 (with δ = 1/8, m = 2, MDCM, neumann)",
                                  "b = 47/16 must be ≤ ℓ − δ = 23/8")),
    ({"nonlocal__a": '"1/3"'}, "[nonlocal] a = 1/3 (with δ = 1/8, m = 2"),
    ({"methods__arithmetic": '"quad"'}, "[methods] arithmetic = quad"),
    ({"methods__mscm_variant": '"fancy"'},
     "[methods] mscm_variant = fancy must be one of text, published, table3, paper, paper-table3"),
    ({"load__solution": '"x**"'}, "[load] solution = x**"),
]


@pytest.mark.parametrize("changes, messages", [(c, m if isinstance(m, tuple) else (m,)) for c, m in BAD],
                         ids=[(b[1] if isinstance(b[1], str) else b[1][0])[:30] for b in BAD])
def test_bad_scene_one_line_exit_2_no_files(tmp_path, changes, messages):
    path = write_scene(tmp_path, scene_text(**changes))
    out = tmp_path / "out"
    status, stdout, stderr = run_cli([str(path), "--out", str(out)])
    assert status == 2
    assert stdout == ""
    lines = stderr.strip().splitlines()
    assert len(lines) == 1, stderr
    assert lines[0].startswith("pdcouple: error: scene.toml: ")
    assert all(message in lines[0] for message in messages), lines[0]
    assert not out.exists() or not any(out.iterdir())


@pytest.mark.parametrize("text, message", [
    (REFERENCE_SCENE + "colour = \"red\"\n", "[output] colour is not a known key of [output]"),
    (REFERENCE_SCENE + "[extras]\nx = 1\n", "[extras] is not a known section"),
    (REFERENCE_SCENE.replace('length = "3"\n', ""), "[bar] length is required"),
    (REFERENCE_SCENE.replace('[bar]', '[bar]\nlength = "4"'), "is not valid TOML"),
    (REFERENCE_SCENE + "[study]\nfixed_m = 3\n", "[study] fixed_m = 3 must be one of [nonlocal] m"),
    (REFERENCE_SCENE.replace('"x**4"', '"sqrt(2)*x**3"').replace('"float64"', '"exact"'),
     "[methods] arithmetic = exact cannot be used"),
])
def test_bad_scene_messages(tmp_path, text, message):
    with pytest.raises(InputError) as info:
        load_scene(write_scene(tmp_path, text))
    assert str(info.value).startswith("scene.toml: ")
    assert message in str(info.value)


def test_missing_file_is_an_input_error(tmp_path):
    status, _, stderr = run_cli([str(tmp_path / "nope.toml")])
    assert status == 2 and "nope.toml: cannot read" in stderr


def test_out_writes_atomically(tmp_path, monkeypatch):
    text = scene_text(nonlocal__delta='"1/8"', nonlocal__m="2", output__want='["delta_max", "v_max", "fig10"]')
    path = write_scene(tmp_path, text)
    out = tmp_path / "out"
    status, stdout, stderr = run_cli([str(path), "--out", str(out), "--quiet"])
    assert status == 0, stderr
    names = {p.name for p in out.iterdir()}
    assert {"fig10.png", "fig10.pdf", "scene_table.md", "scene_delta_max.csv", "scene_v_max.csv",
            "scene.json"} <= names
    assert not [n for n in names if n.endswith(".tmp")]
    assert (out / "fig10.png").read_bytes()[:4] == b"\x89PNG"

    def broken(*args, **kwargs):
        raise InputError("fig10", "drawing failed")
    monkeypatch.setattr("pdcouple.figures.render", broken)
    fresh = tmp_path / "fresh"
    status, _, stderr = run_cli([str(path), "--out", str(fresh)])
    assert status == 2 and not fresh.exists()


def test_progress_bar_only_on_a_terminal(tmp_path, capsys):
    path = write_scene(tmp_path, scene_text(output__want='["delta_max"]'))
    status, _, stderr = run_cli([str(path), "--json"])  # stderr is not a TTY here
    assert status == 0 and stderr == ""
    from pdcouple.graph import Progress
    bar = Progress(3, enabled=True)
    for i in range(3):
        bar.step(1, "solve", last=i == 2)
    drawn = capsys.readouterr().err
    assert " 33.3% solve" in drawn and "100.0% solve" in drawn and drawn.endswith("\n")
    silent = Progress(3, enabled=False)
    silent.step(1, "solve", last=True)
    assert capsys.readouterr().err == ""


def test_markdown_without_json(tmp_path):
    path = write_scene(tmp_path, scene_text(nonlocal__m="2", output__want='["delta_max", "relative_error"]'))
    status, out, _ = run_cli([str(path)])
    assert status == 0
    assert out.startswith("### ") and "| δ | m | Δ_max MDCM |" in out and "E_r VHCM" in out
    assert scene_cli.paper_table  # the Table 1–3 layout is public


def test_body_force_rules(tmp_path):
    base = scene_text(output__want='["delta_max"]').replace('solution = "x**4"', 'body_force = "-12*x**2"')
    assert load_scene(write_scene(tmp_path, base)).problems[0].traction == 0   # the traction defaults to 0
    with pytest.raises(InputError, match=r"\[load\] right_value = 1 must be 0"):
        load_scene(write_scene(tmp_path, base.replace('body_force', 'right_value = "1"\nbody_force')))
    with pytest.raises(InputError, match=r"\[load\] right_value = 0 applies to a Dirichlet right end only"):
        load_scene(write_scene(tmp_path, base.replace('body_force', 'right_value = "0"\nbody_force')))
    both = base.replace('body_force', 'traction = "108"\nbody_force').replace(
        'right = "neumann"', 'right = ["neumann", "dirichlet"]')
    scene = load_scene(write_scene(tmp_path, both))
    assert [(p.bc, p.traction, p.solution) for p in scene.problems] == [("mixed", 108, None), ("dirichlet", 0, None)]


@pytest.mark.slow
@pytest.mark.parametrize("path", sorted(SCENES.glob("*.toml")), ids=lambda p: p.name)
def test_bundled_scene_runs_and_writes(path, tmp_path):
    status, _, stderr = run_cli([str(path), "--out", str(tmp_path), "--quiet"])
    assert status == 0, stderr
    scene = load_scene(path)
    for name in scene.outputs:
        if name.startswith("fig"):
            assert (tmp_path / f"{name}.png").stat().st_size > 0 and (tmp_path / f"{name}.pdf").stat().st_size > 0
    assert (tmp_path / f"{path.stem}.json").exists()


def test_case_outputs_share_the_solve_schema(tmp_path, capsys):
    """delta, solution, delta_max and relative_error are case records with the keys of
    `pdcouple solve --json`; delta is the horizon, the Δ(x) array is `profile` beside `x`."""
    from pdcouple.cli import main
    text = scene_text(nonlocal__delta='"1/8"', nonlocal__m="2",
                      output__want='["delta", "solution", "delta_max", "relative_error"]')
    results = run_json(write_scene(tmp_path, text))["results"]
    assert main(["solve", "--method", "MDCM,MSCM,VHCM", "--delta", "1/8", "--m", "2", "--json"]) == 0
    solve_records = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    schema = set(solve_records[0])
    assert {"variant", "delta", "converged", "relative_error", "v_max"} <= schema
    for name in ("delta_max", "relative_error"):
        assert [set(r) for r in results[name]] == [schema] * 3
    assert [set(r) - schema for r in results["delta"]] == [{"x", "profile"}] * 3
    assert [set(r) - schema for r in results["solution"]] == [{"x", "u"}] * 3
    for rec, solved in zip(results["relative_error"], solve_records):
        assert rec["method"] == solved["method"] and rec["delta_max"] == pytest.approx(solved["delta_max"], rel=1e-12)
        assert rec["relative_error"] == pytest.approx(solved["relative_error"], rel=1e-9)
        assert rec["variant"] == ("text" if rec["method"] == "MSCM" else None)
    for rec in results["delta"]:
        assert rec["delta"] == "1/8" and len(rec["profile"]) == len(rec["x"]) == 49
        assert max(rec["profile"], key=abs) == pytest.approx(rec["delta_max"], rel=1e-12)
    for rec in results["solution"]:
        error = max(abs(u - x ** 4) for x, u in zip(rec["x"], rec["u"]))
        assert error == pytest.approx(rec["max_error_vs_solution"], rel=1e-9)
