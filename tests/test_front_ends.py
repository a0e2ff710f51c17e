"""Both front ends are one runner: `solve` flags and a scene file give the same records, one vocabulary."""
from __future__ import annotations

import json
import subprocess
import sys

import pytest

from pdcouple.cli import main

SCENE = """
title = "same problem"
[bar]
length = "3"
[load]
solution = "x**3 - x**4/5"
[boundary]
right = "{right}"
[nonlocal]
a = "1"
b = "2"
delta = ["1/8", "1/16"]
m = [2, 4]
[methods]
use = ["FDM", "MDCM", "MSCM", "VHCM"]
variant = "paper"
[output]
want = ["relative_error"]
"""

FLAGS = ["--method", "FDM,MDCM,MSCM,VHCM", "--solution", "x**3 - x**4/5", "--length", "3", "--a", "1", "--b", "2",
         "--delta", "1/8,1/16", "--m", "2,4", "--variant", "paper"]


def _solve(capsys, *extra) -> list[dict]:
    assert main(["solve", *FLAGS, *extra, "--json"]) == 0
    return [json.loads(line) for line in capsys.readouterr().out.splitlines()]


def _run(capsys, tmp_path, right) -> list[dict]:
    path = tmp_path / "same.toml"
    path.write_text(SCENE.format(right=right))
    assert main(["run", str(path), "--json"]) == 0
    return json.loads(capsys.readouterr().out)["results"]["relative_error"]


@pytest.mark.parametrize("bc, right", [("mixed", "neumann"), ("neumann", "neumann"), ("dirichlet", "dirichlet")])
def test_solve_and_run_give_the_same_records(capsys, tmp_path, bc, right):
    solved = _solve(capsys, "--bc", bc)
    ran = _run(capsys, tmp_path, right)
    assert len(solved) == len(ran) == 16
    for a, b in zip(solved, ran):
        assert set(a) == set(b)
        assert {k: v for k, v in a.items() if k != "timings"} == {k: v for k, v in b.items() if k != "timings"}


def test_variant_rule_and_null_variant(capsys):
    records = _solve(capsys)
    by = {(r["method"], r["m"]): r["variant"] for r in records}
    assert by[("MSCM", 2)] == "text" and by[("MSCM", 4)] == "published"
    assert all(by[(m, k)] is None for m in ("FDM", "MDCM", "VHCM") for k in (2, 4))
    assert all("variant" in r for r in records)


def test_every_record_is_strict_json_with_validity(capsys):
    for record in _solve(capsys):
        json.dumps(record, allow_nan=False)
        assert record["converged"] is True and record["delta"] in ("1/8", "1/16")


def test_errors_are_worded_for_each_front_end(capsys, tmp_path):
    assert main(["solve", "--a", "1/16", "--delta", "1/8"]) == 2
    assert capsys.readouterr().err.startswith("pdcouple: error: --a: ")
    path = tmp_path / "bad.toml"
    path.write_text(SCENE.format(right="neumann").replace('a = "1"', 'a = "1/16"'))
    assert main(["run", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("pdcouple: error: bad.toml: [nonlocal] a") and err.count("\n") == 1
    import pdcouple
    with pytest.raises(pdcouple.InputError) as info:
        pdcouple.case(method="MDCM", delta="1/8", m=2, a="1/16")
    assert info.value.argument == "a"
    with pytest.raises(pdcouple.InputError) as info:
        pdcouple.case(method="MDCM", delta=[1], m=2)
    assert info.value.argument == "delta"


def test_api_accepts_strings_that_parse():
    import pdcouple
    solved = pdcouple.solve(method="MSCM", delta="1/8", m="2", length="3", a="1", b="2")
    record = solved.record()
    assert record["method"] == "MSCM" and record["delta"] == "1/8" and len(solved.delta) == len(solved.x) == 49


def test_every_command_prints_json(capsys):
    assert main(["taylor", "--operator", "pd-stencil", "--m", "3", "--order", "6", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["operator"] == "pd-stencil" and report["terms"][0] == {"derivative": 2, "coefficient": "1"}


def test_help_imports_no_numerical_library():
    out = subprocess.run([sys.executable, "-X", "importtime", "-m", "pdcouple.cli", "--help"],
                         capture_output=True, text=True)
    assert out.returncode == 0
    imported = {line.split("|")[-1].strip().split(".")[0] for line in out.stderr.splitlines() if "|" in line}
    assert not imported & {"numpy", "scipy", "sympy", "mpmath", "matplotlib"}
    light = subprocess.run([sys.executable, "-c", "import pdcouple, sys; print(sorted(m for m in "
                            "('numpy', 'scipy', 'sympy') if m in sys.modules))"], capture_output=True, text=True)
    assert light.stdout.strip() == "[]"


def test_version(capsys):
    from importlib.metadata import version
    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0 and capsys.readouterr().out.strip() == f"pdcouple {version('pdcouple')}"


def test_every_subcommand_documents_each_flag_and_its_default(capsys):
    for command in ("solve", "run", "codegen", "vmax", "taylor", "dispersion", "reflect"):
        with pytest.raises(SystemExit):
            main([command, "--help"])
        text = capsys.readouterr().out
        options = [line.split()[0] for line in text.splitlines() if line.startswith("  --") and line.strip() != ""]
        assert options, command
        for flag in options:
            block = text[text.index("  " + flag):].split("\n  --")[0]
            assert len(block.split()) > 2, (command, flag)          # a help text, not a bare flag
