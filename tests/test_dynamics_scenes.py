"""Scenes with a [dynamics] section: the outputs energy, reflection and spacetime (docs/dynamics.md)."""
from __future__ import annotations

from fractions import Fraction

import contextlib
import io
import json
import warnings

import pytest

from pdcouple import cli
from pdcouple.dynamics.simulate import UnstableWarning
from pdcouple.graph import Runner
from pdcouple.scene_cli import run_loaded
from pdcouple.scenes import load_scene
from pdcouple.symbolic.errors import InputError
from scene_helpers import run_cli, write_scene

PACKET = '''
[bar]
length = "60"
[boundary]
right = "dirichlet"
[nonlocal]
a = "36"
b = "37"
delta = "1/4"
m = 4
[methods]
use = {use}
[dynamics]
packet = {{ theta0 = "pi/8", width = "2" }}
theta = ["pi/16", "pi/8", "pi/4"]
{extra}
[output]
want = {want}
'''

SMALL = '''
[bar]
length = "6"
[boundary]
right = "{right}"
[nonlocal]
a = "5/2"
b = "7/2"
delta = "1/4"
m = 2
[methods]
use = {use}
variant = "{variant}"
[dynamics]
displacement = "sin(pi*x/6)*exp(-(x-1)**2)"
{extra}
[output]
want = {want}
'''


def packet_scene(tmp_path, want='["energy"]', use='["MDCM", "VHCM"]', extra=""):
    return write_scene(tmp_path, PACKET.format(want=want, use=use, extra=extra))


def small_scene(tmp_path, want='["energy"]', use='["FDM"]', variant="text", right="dirichlet", extra=""):
    return write_scene(tmp_path, SMALL.format(want=want, use=use, variant=variant, right=right, extra=extra))


def refused(path) -> str:
    with pytest.raises(InputError) as info:
        load_scene(path)
    assert info.value.argument == "scene.toml"
    return info.value.rule


@pytest.mark.parametrize("extra, start", [
    ('rho = "0"', "[dynamics] rho = 0 must be positive"),
    ('rho = "-1/2"', "[dynamics] rho = -1/2 must be positive"),
    ('cfl = "0"', "[dynamics] cfl = 0 must lie in (0, 1]"),
    ('cfl = "11/10"', "[dynamics] cfl = 11/10 must lie in (0, 1]"),
    ('cfl = 0.5', "[dynamics] cfl = 0.5 must be an exact rational"),
    ('t_end = "-1"', "[dynamics] t_end = -1 must be positive"),
    ('unstable = "ignore"', "[dynamics] unstable = ignore must be one of refuse, warn"),
    ('steps = 3', "[dynamics] steps is not a known key of [dynamics]"),
])
def test_bad_values_are_refused_on_one_line(tmp_path, extra, start):
    rule = refused(packet_scene(tmp_path, extra=extra))
    assert rule.startswith(start), rule
    assert "\n" not in rule


@pytest.mark.parametrize("theta", ['"pi"', '"0"', '"-pi/4"', '"4"', '"x"'])
def test_theta_outside_the_open_interval_is_refused(tmp_path, theta):
    text = PACKET.format(want='["reflection"]', use='["MDCM"]', extra="").replace(
        'theta = ["pi/16", "pi/8", "pi/4"]', f"theta = [{theta}]")
    rule = refused(write_scene(tmp_path, text))
    assert rule.startswith(f"[dynamics] theta = {theta.strip(chr(34))} "), rule


def test_packet_rules(tmp_path):
    text = PACKET.format(want='["energy"]', use='["MDCM"]', extra="")
    assert refused(write_scene(tmp_path, text.replace('theta0 = "pi/8"', 'theta0 = "pi"'))).startswith(
        "[dynamics] packet.theta0 = pi ")
    assert "band" in refused(write_scene(tmp_path, text.replace('width = "2"', 'width = "1/8"')))
    rule = refused(write_scene(tmp_path, text.replace('width = "2" }', 'width = "2", center = "30" }')))
    assert rule.startswith("[dynamics] packet.center = 30 ") and "must lie in [0, 35.5625]" in rule
    assert refused(write_scene(tmp_path, text.replace('length = "60"', 'length = "50"'))).startswith("[bar] length = 50")
    both = text.replace("[output]", 'displacement = "x"\n[output]')
    assert refused(write_scene(tmp_path, both)).startswith("[dynamics] packet = ")
    assert refused(write_scene(tmp_path, text.replace('width = "2" }', 'width = "2", size = "1" }'))).startswith(
        "[dynamics] packet.size = 1 is not a packet key")


def test_expressions_are_parsed_safely(tmp_path):
    path = small_scene(tmp_path, extra='velocity = "__import__(1)"')
    assert refused(path).startswith("[dynamics] velocity = __import__(1) ")
    text = SMALL.format(want='["energy"]', use='["FDM"]', variant="text", right="dirichlet", extra="")
    assert refused(write_scene(tmp_path, text.replace("sin(pi*x/6)", "sin(pi*y/6)"))).startswith(
        "[dynamics] displacement = ")


def test_time_domain_needs_dirichlet_ends_and_initial_data(tmp_path):
    rule = refused(small_scene(tmp_path, right="neumann"))
    assert rule.startswith("[boundary] right = neumann must be dirichlet") and "Dirichlet ends only" in rule
    text = SMALL.format(want='["spacetime"]', use='["FDM"]', variant="text", right="dirichlet", extra="")
    rule = refused(write_scene(tmp_path, text.replace('displacement = "sin(pi*x/6)*exp(-(x-1)**2)"', "")))
    assert rule.startswith("[dynamics] packet or displacement is required")
    # the frequency domain has no ends: a Neumann scene may ask for reflection
    text = PACKET.format(want='["reflection"]', use='["MDCM"]', extra="").replace("dirichlet", "neumann")
    assert load_scene(write_scene(tmp_path, text)).outputs == ("reflection",)


def test_the_unknown_limit_refuses_the_simulation(tmp_path, monkeypatch):
    path = small_scene(tmp_path)
    monkeypatch.setenv("PDCOUPLE_MAX_UNKNOWNS", "60")      # the static FDM bar has 49 unknowns
    rule = refused(path)
    assert rule.startswith("[nonlocal] delta = 1/4 (m = 2): the simulation:") and "PDCOUPLE_MAX_UNKNOWNS" in rule


def test_reflection_plan_runs_no_simulation(tmp_path):
    scene = load_scene(packet_scene(tmp_path, want='["reflection"]', use='["FDM", "MDCM", "MSCM"]'))
    kinds = {k.kind for k in Runner(scene).plan()}
    assert kinds == {"reflection"}
    assert {k["method"] for k in Runner(scene).plan()} == {"MDCM", "MSCM"}     # FDM has no patch


def test_reflection_records_equal_pdcouple_reflect(tmp_path):
    scene = load_scene(packet_scene(tmp_path, want='["reflection"]', use='["MDCM", "MSCM", "VHCM"]'))
    _, _, results = run_loaded(scene)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert cli.main(["reflect", "--method", "MDCM,MSCM,VHCM", "--variant", "text", "--m", "4", "--delta", "1/4",
                         "--width", "1", "--theta", "pi/16,pi/8,pi/4", "--json"]) == 0
    expected = [json.loads(line) for line in out.getvalue().splitlines()]
    assert json.loads(json.dumps(results["reflection"])) == expected
    assert len(expected) == 9


def test_packet_energies_match_the_frequency_domain(tmp_path):
    scene = load_scene(packet_scene(tmp_path, use='["FDM", "MDCM", "VHCM"]'))
    _, runner, results = run_loaded(scene)
    assert {k.kind for k in runner.plan()} == {"dynamics_model", "simulation", "energy"}
    by_method = {r["method"]: r for r in results["energy"]}
    for method in ("MDCM", "VHCM"):
        r = by_method[method]
        assert r["reflected_ratio"] > 1e-5                      # something is reflected
        assert abs(r["reflected_ratio"] - r["R_mean"]) <= 1e-4 * r["R_mean"]
        assert abs(r["transmitted_ratio"] - r["T_mean"]) <= 1e-4 * r["T_mean"]
        assert r["residual_amplitude"] < 1e-9                   # the patch is quiet at t_end
        assert r["dt"] == pytest.approx(0.9 * r["dt_max"], rel=1e-12)
        assert len(r["times"]) == len(r["energy"]) > 100
    fdm = by_method["FDM"]
    assert fdm["reflected_ratio"] < 1e-12 and abs(fdm["transmitted_ratio"] - 1) < 1e-12
    assert fdm["energy_excursion"] < 1e-12                       # central differences conserve E^{n+½}


def test_cfl_and_rho_set_the_step(tmp_path):
    scene = load_scene(small_scene(tmp_path, extra='cfl = "1/2"\nrho = "4"'))
    (r,) = run_loaded(scene)[2]["energy"]
    h = 1 / 8
    assert r["dt"] == pytest.approx(0.5 * r["dt_max"], rel=1e-12)
    assert r["dt_max"] == pytest.approx(h * 2, rel=1e-2)           # 2/√λ_max, λ_max ≲ 4E/(ρh²)
    assert r["t_end"] >= 6 * 2 and r["energy_excursion"] < 1e-12   # default: one crossing, ℓ√(ρ/E)


def test_published_below_m4_is_the_text_structure(tmp_path):
    """Extensions §1: MSCM published is defined for m ≥ 4; for m < 4 it is the text structure."""
    from pdcouple import model
    text = model.Discretization(method="MSCM", delta=Fraction(1, 4), m=2, variant="text")
    published = model.Discretization(method="MSCM", delta=Fraction(1, 4), m=2, variant="published")
    assert published.kernel_variant == text.kernel_variant == "text"
    assert model.Discretization(method="MSCM", delta=Fraction(1, 4), m=4, variant="published").kernel_variant \
        == "published"
    stable = load_scene(small_scene(tmp_path, use='["MSCM"]', variant="published"))
    run_loaded(stable)                          # the text structure: a real spectrum, no refusal


def test_an_unstable_variant_is_refused_naming_the_variant(tmp_path):
    scene = load_scene(small_scene(tmp_path, use='["MSCM"]', variant="table3"))
    with pytest.raises(InputError) as info:
        run_loaded(scene)
    rule = info.value.rule
    assert info.value.argument == "scene.toml"
    assert rule.startswith("[methods] variant = table3 (MSCM table3, δ = 1/4, m = 2)") and "\n" not in rule
    assert "off the non-negative real axis" in rule
    scene = load_scene(small_scene(tmp_path, use='["MSCM"]', variant="table3", extra='unstable = "warn"'))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        run_loaded(scene)
    assert any(issubclass(w.category, UnstableWarning) for w in caught)


def test_run_with_out_writes_the_space_time_figures(tmp_path):
    status, _, err = run_cli(["scenes/dynamics_packet.toml", "--out", str(tmp_path / "out"), "--quiet"])
    assert status == 0, err
    for method in ("MDCM", "MSCM_text", "VHCM"):
        stem = tmp_path / "out" / f"spacetime_{method}_delta1_4_m4"
        assert stem.with_suffix(".png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert stem.with_suffix(".pdf").read_bytes()[:5] == b"%PDF-"
    document = json.loads((tmp_path / "out" / "dynamics_packet.json").read_text())
    assert all(len(r["files"]) == 2 for r in document["results"]["spacetime"])


def test_spacetime_is_not_drawn_without_out(tmp_path):
    status, out, _ = run_cli([str(small_scene(tmp_path, want='["spacetime"]')), "--quiet"])
    assert status == 0 and "not drawn" in out
