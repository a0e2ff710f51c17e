"""The `pdcouple solve` contract: JSON Lines fields, exact strings, and one-line errors (exit 2)."""
from __future__ import annotations

import json
import subprocess
import sys

import pytest

from pdcouple.cli import main

BASE = ["solve", "--bc", "mixed", "--solution", "x**4", "--length", "3", "--a", "1", "--b", "2"]


def _run(argv, capsys):
    code = main(argv)
    out = capsys.readouterr()
    return code, out.out, out.err


def test_json_lines_one_per_combination(capsys):
    code, out, _ = _run(BASE + ["--method", "MDCM,MSCM,VHCM", "--delta", "1/8,1/16", "--m", "2,4", "--json"], capsys)
    assert code == 0
    records = [json.loads(line) for line in out.splitlines()]
    assert len(records) == 12
    for r in records:
        for key in ("method", "bc", "variant", "delta", "m", "h", "dofs", "delta_max", "x_at_delta_max",
                    "max_error_vs_solution", "timings"):
            assert key in r
        assert set(r["timings"]) >= {"assemble", "solve", "total"}
        assert r["timings"]["total"] >= r["timings"]["assemble"] + r["timings"]["solve"]
        assert r["delta"] in ("1/8", "1/16")
    first = records[0]
    assert first["method"] == "MDCM" and first["m"] == 2 and round(first["delta_max"], 7) == 0.0189985


def test_exact_arithmetic_strings(capsys):
    code, out, _ = _run(BASE + ["--method", "MSCM,FDM", "--delta", "1/8", "--m", "2", "--arithmetic", "exact",
                                "--json"], capsys)
    assert code == 0
    mscm, fdm = (json.loads(line) for line in out.splitlines())
    assert fdm["delta_max_exact"] == "0" and fdm["delta_max"] == 0.0
    num, den = map(int, mscm["delta_max_exact"].split("/"))
    assert abs(num / den - mscm["delta_max"]) < 1e-15
    assert mscm["max_error_vs_solution_exact"].count("/") == 1


def test_cubic_exact_error_is_zero(capsys):
    code, out, _ = _run(["solve", "--method", "MDCM,MSCM,VHCM", "--solution", "x**3-x", "--delta", "1/8", "--m",
                         "1,3", "--arithmetic", "exact", "--json"], capsys)
    assert code == 0
    assert all(json.loads(l)["max_error_vs_solution_exact"] == "0" for l in out.splitlines())


def test_table_output(capsys):
    code, out, _ = _run(BASE + ["--method", "MSCM,MDCM", "--delta", "1/8", "--m", "4", "--variant", "published"],
                        capsys)
    assert code == 0 and out.startswith("| method | bc | variant | delta | m |")
    rows = [line.split("|")[1:-1] for line in out.splitlines()[2:]]
    header = [c.strip() for c in out.splitlines()[0].split("|")[1:-1]]
    mscm, mdcm = ({k: c.strip() for k, c in zip(header, row)} for row in rows)
    assert mscm["delta_max"] == "0.0252280" and mscm["variant"] == "published"   # Table 1, δ = 1/8, m = 4
    assert mdcm["delta_max"] == "0.0234427" and mdcm["variant"] == ""             # no variant outside MSCM


@pytest.mark.parametrize("variant, expected", [("paper", {2: "text", 4: "published"}),
                                               ("paper-table3", {2: "text", 4: "table3"}),
                                               ("table3", {2: "table3", 4: "table3"})])
def test_variant_rules_in_records(variant, expected, capsys):
    code, out, _ = _run(BASE + ["--method", "MSCM,VHCM", "--delta", "1/8", "--m", "2,4", "--variant", variant,
                                "--json"], capsys)
    assert code == 0
    records = [json.loads(line) for line in out.splitlines()]
    assert {r["m"]: r["variant"] for r in records if r["method"] == "MSCM"} == expected
    assert {r["variant"] for r in records if r["method"] == "VHCM"} == {None}


def test_neumann_alias(capsys):
    code, out, _ = _run(["solve", "--bc", "neumann", "--method", "MDCM", "--delta", "1/8", "--m", "2", "--json"],
                        capsys)
    assert code == 0
    record = json.loads(out)
    assert record["bc"] == "mixed" and record["right"] == "neumann" and round(record["delta_max"], 7) == 0.0189985


@pytest.mark.parametrize("args,argument", [
    (["--a", "1/3", "--m", "8"], "--a"),
    (["--a", "1/16"], "--a"),
    (["--b", "47/16", "--m", "1", "--method", "MDCM"], "--b"),
    (["--m", "0"], "--m"),
    (["--m", "2.5"], "--m"),
    (["--method", "XYZ"], "--method"),
    (["--bc", "robin"], "--bc"),
    (["--variant", "new"], "--variant"),
    (["--solution", "x**4 + y"], "--solution"),
    (["--solution", "x**4 +"], "--solution"),
    (["--solution", "__import__('os')"], "--solution"),
    (["--delta", "2/7", "--m", "1"], "--delta"),
    (["--delta=-1/8"], "--delta"),
    (["--a", "2", "--b", "1"], "--b"),
    (["--arithmetic", "quad"], "--arithmetic"),
    (["--method", "VHCM", "--a", "1", "--b", "9/8", "--delta", "1/8", "--m", "1"], "--b"),
    (["--solution", "sin(x)", "--arithmetic", "exact"], "--arithmetic"),
])
def test_bad_input_one_line_exit_2(args, argument, capsys):
    code, out, err = _run(["solve", "--delta", "1/8", "--m", "2"] + args, capsys)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"pdcouple: error: {argument}"), err
    assert "Traceback" not in err and out == ""


def test_console_script_exit_status():
    out = subprocess.run([sys.executable, "-m", "pdcouple.cli", "solve", "--m", "0"], capture_output=True, text=True)
    assert out.returncode == 2 and out.stderr.count("\n") == 1
