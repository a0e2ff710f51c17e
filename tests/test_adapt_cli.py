"""``pdcouple adapt``: the JSON contract, exit 3 when τ cannot be met, bad input in one line."""
from __future__ import annotations

import json
from fractions import Fraction

import pytest

from pdcouple.cli import main

DEFECT = "1 - (3/5)*exp(-400*(x - 17/10)**2)"
BASE = ["adapt", "--bc=mixed", "--length=3", f"--E={DEFECT}", "--load=0", "--traction=1", "--delta=1/16", "--m=4"]


def _run(capsys, *args):
    code = main(list(args))
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.mark.parametrize("method", ["MSCM", "MDCM", "VHCM"])
def test_contract_keys_and_the_verified_tolerance(capsys, method):
    code, out, err = _run(capsys, *BASE, f"--method={method}", "--tol=1e-5", "--verify", "--json")
    assert code == 0, err
    rec = json.loads(out)
    for key in ("patches", "nonlocal_fraction", "estimated_error", "iterations", "timings", "true_error",
                "effectivity"):
        assert key in rec
    assert rec["true_error"] <= 1e-5
    h = Fraction(1, 64)
    total = Fraction(0)
    for a, b in rec["patches"]:
        a, b = Fraction(a), Fraction(b)
        assert (a / h).denominator == 1 and (b / h).denominator == 1 and 0 < a < b < 3
        total += b - a
    assert rec["nonlocal_fraction"] == pytest.approx(float(total / 3))
    assert rec["patches"], "the defect needs a patch at this tolerance"
    assert any(Fraction(a) < Fraction(17, 10) < Fraction(b) for a, b in rec["patches"])
    assert 0.5 < rec["effectivity"] < 2


def test_without_verify_no_true_error(capsys):
    code, out, _ = _run(capsys, *BASE, "--method=MSCM", "--tol=1e-4", "--json")
    rec = json.loads(out)
    assert code == 0 and "true_error" not in rec and "effectivity" not in rec
    assert rec["estimated_error"] <= 1e-4


def test_a_loose_tolerance_needs_no_patch(capsys):
    code, out, _ = _run(capsys, *BASE, "--method=MSCM", "--tol=1", "--verify", "--json")
    rec = json.loads(out)
    assert code == 0 and rec["patches"] == [] and rec["nonlocal_fraction"] == 0 and rec["true_error"] <= 1


def test_unreachable_tolerance_exits_3_with_the_best_placement(capsys):
    code, out, err = _run(capsys, "adapt", "--method=MSCM", "--load=0", "--traction=1", "--E=1 + x/3",
                          "--delta=1/16", "--m=4", "--tol=1e-10", "--json")
    assert code == 3
    rec = json.loads(out)
    assert rec["met"] is False and rec["patches"] and rec["estimated_error"] > 1e-10
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "cannot be met" in lines[0] and "PD everywhere" in lines[0]


@pytest.mark.parametrize("args,flag", [
    (["--tol=abc"], "--tol"), (["--tol=-1"], "--tol"), (["--tol=0"], "--tol"), (["--tol=nan"], "--tol"), ([], "--tol"),
    (["--tol=1e-6", "--method=PD"], "--method"), (["--tol=1e-6", "--method=MSCM,VHCM"], "--method"),
    (["--tol=1e-6", "--method=XYZ"], "--method"), (["--tol=1e-6", "--a=1"], "--patch"),
    (["--tol=1e-6", "--patch=1:2"], "--patch"), (["--tol=1e-6", "--E=x - 1"], "--E"),
    (["--tol=1e-6", "--load=y"], "--load"), (["--tol=1e-6", "--solution=x", "--load=1"], "--load"),
    (["--tol=1e-6", "--delta=2/7", "--m=1"], "--delta"), (["--tol=1e-6", "--m=1.5"], "--m"),
])
def test_bad_input_is_one_line_exit_2(capsys, args, flag):
    base = ["adapt", "--length=3", "--delta=1/16", "--m=4", "--load=0", "--traction=1"]
    if not any(a.startswith("--method") for a in args):
        base.append("--method=MSCM")
    if not any(a.startswith("--E") for a in args):
        base.append(f"--E={DEFECT}")
    if any(a.startswith("--solution") for a in args):
        base.remove("--load=0")
    if any(a.startswith("--delta") for a in args):
        base.remove("--delta=1/16")
    if any(a.startswith("--m=") for a in args):
        base.remove("--m=4")
    code, out, err = _run(capsys, *base, *args)
    assert code == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"pdcouple: error: {flag}"), lines


def test_the_api_gives_the_command_s_record(capsys):
    import pdcouple
    code, out, _ = _run(capsys, *BASE, "--method=VHCM", "--tol=1e-5", "--json")
    rec = json.loads(out)
    result = pdcouple.place_patches(method="VHCM", E=DEFECT, body_force="0", traction=1, delta="1/16", m=4, tol=1e-5)
    api = result.record()
    assert api["patches"] == rec["patches"] and api["estimated_error"] == rec["estimated_error"]
    with pytest.raises(pdcouple.InputError, match="^tol"):
        pdcouple.place_patches(method="VHCM", delta="1/16", m=4, tol="-1")
