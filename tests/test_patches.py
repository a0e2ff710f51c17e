"""Several nonlocal patches (docs/discretization.md): the kernels of P patches reproduce cubics exactly, the
stable Δ agrees with a 40-digit solve, the size rules between patches refuse with both patches
named, and every front end (API, CLI, scene) takes the patches."""
from __future__ import annotations

import json
import random
import subprocess
import sys
from fractions import Fraction

import numpy as np
import pytest

import pdcouple
from pdcouple.model import geometry, make_case, make_discretization, make_problem
from pdcouple.symbolic.errors import InputError
from pdcouple.symbolic.layouts import build_layout, size_rules
from pdcouple.symbolic.names import kernel_name, parse_kernel_name

COUPLED = [("MDCM", None), ("MSCM", "text"), ("MSCM", "published"), ("MSCM", "table3"), ("VHCM", None)]


def _configuration(rng: random.Random, patches: int, m: int):
    """Random sizes on the grid h = δ/m that every method accepts: the ends at least 3h and δ from the
    patches, each patch at least 3h long, the gaps 2δ + h or more; a random rational δ."""
    delta = Fraction(rng.randint(1, 3), rng.choice((4, 6, 8)))
    h = delta / m
    end = max(m, 3)
    sizes = [rng.randint(end, end + 3)]
    for i in range(patches):
        sizes.append(rng.randint(3, 6))
        sizes.append(rng.randint(2 * m + 1, 2 * m + 4) if i < patches - 1 else rng.randint(end, end + 3))
    nodes = np.cumsum([0] + sizes)
    pairs = [(nodes[2 * i + 1] * h, nodes[2 * i + 2] * h) for i in range(patches)]
    return delta, nodes[-1] * h, pairs, tuple(sizes)


@pytest.mark.parametrize("patches", [2, 3])
@pytest.mark.parametrize("bc", ["mixed", "dirichlet"])
def test_cubics_are_reproduced_exactly(patches, bc):
    rng = random.Random(1000 * patches + len(bc))
    for method, variant in COUPLED * 2:
        m = rng.randint(1, 3)
        delta, length, pairs, sizes = _configuration(rng, patches, m)
        E = Fraction(rng.randint(1, 9), rng.randint(1, 5))
        solved = pdcouple.solve(method=method, variant=variant, delta=delta, m=m, length=length, patches=pairs,
                                bc=bc, E=E, solution="x**3 - 2*x**2 + x/3 + 1", arithmetic="exact")
        assert solved.geometry.sizes == sizes
        assert solved.max_error == 0 and solved.max_abs_delta == 0, (method, variant, m, pairs)


def test_a_quartic_differs_from_fdm_in_every_patch():
    """The patches are all coupled: with u = x⁴ each one leaves its own modeling error in Δ."""
    pairs = [(Fraction(1, 2), Fraction(1)), (Fraction(2), Fraction(5, 2))]
    solved = pdcouple.solve(method="MDCM", delta="1/8", m=2, length=3, patches=pairs, bc="dirichlet",
                            arithmetic="exact")
    x = solved.x
    for a, b in pairs:
        inside = [i for i, xi in enumerate(x) if a <= xi <= b]
        assert any(solved.delta[i] != 0 for i in inside)


@pytest.mark.parametrize("reference", ["FDM", "PD"])
@pytest.mark.parametrize("E, bc", [("1", "dirichlet"), ("1 + x/4", "mixed")])
def test_stable_delta_matches_40_digits(reference, E, bc):
    for method, variant in COUPLED[:2] + COUPLED[-1:]:
        kw = dict(method=method, variant=variant, delta="1/16", m=4, length=3, patches=[("1/2", "1"), ("2", "5/2")],
                  bc=bc, E=E, reference=reference)
        fast = pdcouple.solve(**kw, arithmetic="float64", delta_method="stable")
        slow = pdcouple.solve(**kw, arithmetic="mpmath:40")
        want = np.array([float(v) for v in slow.delta])
        # the stable Δ carries eps·|Δ| plus the double-double noise floor, far below 1e-8 relative
        assert np.max(np.abs(fast.delta - want)) <= max(1e-8 * np.max(np.abs(want)), 1e-10), method
        assert abs(fast.delta_max - float(slow.delta_max)) <= max(1e-8 * abs(float(slow.delta_max)), 1e-10)


def _refusal(**kw) -> InputError:
    with pytest.raises(InputError) as info:
        make_case(**kw)
    return info.value


def test_patches_too_close_are_refused_naming_both():
    # δ = 1/8, h = 1/16: between two patches a2 − b1 ≥ 2δ + h = 5/16
    err = _refusal(method="MDCM", delta="1/8", m=2, patches=[("1/2", "1"), ("5/4", "5/2")])
    assert err.argument == "patches"
    assert err.rule.startswith("patches [1/2, 1] and [5/4, 5/2]: ") and "2δ + h = 5/16" in err.rule
    make_case(method="MDCM", delta="1/8", m=2, patches=[("1/2", "1"), ("21/16", "5/2")])   # exactly 2δ + h
    err = _refusal(method="VHCM", delta="1/8", m=2, patches=[("1/2", "1"), ("2", "9/4"), ("37/16", "5/2")])
    assert err.rule.startswith("patches [2, 9/4] and [37/16, 5/2]: ")
    err = _refusal(method="MSCM", delta="1/8", m=2, patches=[("1", "2"), ("3/2", "5/2")])
    assert err.rule.startswith("patches [1, 2] and [3/2, 5/2]: ") and "ordered" in err.rule


def test_the_gap_rule_is_a_size_rule_of_the_kernel():
    for method, variant in COUPLED:
        for m in (1, 3):
            rules = {(r.coeffs, r.bound) for r in size_rules(build_layout(method, "mixed", m, variant or "text", 3))}
            assert ((0, 0, 1, 0, 0, 0, 0), 2 * m + 1) in rules and ((0, 0, 0, 0, 1, 0, 0), 2 * m + 1) in rules


def test_other_refusals_of_several_patches():
    err = _refusal(method="MDCM", delta="1/4", m=2, patches=[("1/8", "1"), ("2", "5/2")])
    assert err.argument == "patches" and err.rule.startswith("patch [1/8, 1]: ")
    err = _refusal(method="MDCM", delta="1/8", m=2, patches=[("1/2", "1"), ("2", "2001/800")])
    assert err.argument == "patches" and "grid" in err.rule
    with pytest.raises(InputError) as info:
        make_problem(length=3, a=1, b=2, patches=[(1, 2)])
    assert info.value.argument == "patches"


def test_one_patch_is_the_kernel_of_the_paper():
    assert build_layout("MSCM", "mixed", 4, "published", 1) == build_layout("MSCM", "mixed", 4, "published")
    problem = make_problem(length=3, patches=[(1, 2)])
    disc = make_discretization(method="VHCM", delta="1/8", m=2)
    assert geometry(problem, disc).sizes == (16, 16, 16)
    several = make_problem(length=3, patches=[("1/2", "1"), ("2", "5/2")])
    assert geometry(several, disc).sizes == (8, 8, 16, 8, 8)
    assert geometry(several, make_discretization(method="FDM", delta="1/8", m=2)).sizes == (48, 0, 0)


def test_kernel_names_of_several_patches():
    assert kernel_name("MSCM", "mixed", 4, "table3", 2) == "mscm_table3_mixed_m4_p2"
    assert parse_kernel_name("mscm_table3_mixed_m4_p2") == ("MSCM", "mixed", 4, "table3", 2)
    assert parse_kernel_name("vhcm_dirichlet_m2_p3_0123456789abcdef") == ("VHCM", "dirichlet", 2, "text", 3)
    assert parse_kernel_name("mdcm_mixed_m2") == ("MDCM", "mixed", 2, "text")
    assert parse_kernel_name("fdm_mixed_p2") is None and parse_kernel_name("pd_mixed_m2_p2") is None
    with pytest.raises(InputError):
        build_layout("PD", "mixed", 2, "text", 2)


def test_records_and_cli(tmp_path):
    cmd = [sys.executable, "-m", "pdcouple", "solve", "--method=MDCM,VHCM", "--patch=1/2:1", "--patch", "2:5/2",
           "--delta=1/8", "--m=2", "--json"]
    out = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout.splitlines()
    records = [json.loads(line) for line in out]
    assert [r["method"] for r in records] == ["MDCM", "VHCM"]
    for r in records:
        assert r["patches"] == [["1/2", "1"], ["2", "5/2"]] and (r["a"], r["b"]) == ("1/2", "1")
        assert r["v_max"] is not None and r["relative_error"] is not None
    bad = subprocess.run(cmd[:6] + ["--patch=5/4:5/2", "--delta=1/8"], capture_output=True, text=True)
    assert bad.returncode == 2
    assert bad.stderr.strip() == ("pdcouple: error: --patch: patches [1/2, 1] and [5/4, 5/2]: the finite-difference "
                                  "region between them must hold both overlaps and at least one finite-difference "
                                  "row: a2 − b1 = 1/4 must be ≥ 2δ + h = 5/16 for MDCM")
    both = subprocess.run(cmd[:6] + ["--a=1"], capture_output=True, text=True)
    assert both.returncode == 2 and "--patch: " in both.stderr and "not both" in both.stderr
    form = subprocess.run(cmd[:5] + ["--patch=1/2-1"], capture_output=True, text=True)
    assert form.returncode == 2 and "A:B" in form.stderr


def test_scene_patches(tmp_path):
    scene = tmp_path / "two.toml"
    body = ('[bar]\nlength = "3"\n[load]\nsolution = "x**3"\n[boundary]\nright = ["neumann"]\n'
            '[nonlocal]\n{}\ndelta = ["1/8"]\nm = [2]\n[methods]\nuse = ["MSCM"]\narithmetic = "exact"\n'
            '[output]\nwant = ["delta_max"]\n')
    scene.write_text(body.format('patches = [["1/2", "1"], ["2", "5/2"]]'))
    records = pdcouple.run_scene(scene)["delta_max"]
    assert records[0]["patches"] == [["1/2", "1"], ["2", "5/2"]] and records[0]["delta_max_exact"] == "0"
    scene.write_text(body.format('patches = [["1/2", "1"], ["5/4", "5/2"]]'))
    with pytest.raises(InputError) as info:
        pdcouple.run_scene(scene)
    assert "[nonlocal] patches" in info.value.rule and "patches [1/2, 1] and [5/4, 5/2]" in info.value.rule
    scene.write_text(body.format('a = "1"\npatches = [["1/2", "1"]]'))
    with pytest.raises(InputError) as info:
        pdcouple.run_scene(scene)
    assert "exclude each other" in info.value.rule
