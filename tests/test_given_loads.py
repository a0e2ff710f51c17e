"""Given loads (docs/discretization.md): ``--load f_b`` with ``--traction g`` (mixed) instead of ``--solution``.

u(0) = 0 and, for the Dirichlet problem, u(ℓ) = 0; no exact solution exists, so every output that
needs one is null, and Δ is a difference of discrete solutions. With the data of a manufactured
solution the systems are the same as with that solution, so Δ is too.
"""
from __future__ import annotations

import json

import pytest

from pdcouple.cli import main

BASE = ["solve", "--length=3", "--a=1", "--b=2", "--delta=1/8", "--m=2", "--json"]
NEEDS_SOLUTION = ("max_error_vs_solution", "max_error", "v_max", "relative_error", "max_error_vs_solution_exact",
                  "max_error_exact", "v_max_exact", "relative_error_exact", "solution")


def _records(argv, capsys):
    code = main(argv)
    out = capsys.readouterr()
    assert code == 0, out.err
    return [json.loads(line) for line in out.out.splitlines()]


def test_load_gives_the_records_of_its_solution_without_the_errors(capsys):
    given = _records(BASE + ["--method=MDCM,MSCM,VHCM,PD", "--load=-12*x**2", "--traction=108"], capsys)
    solution = _records(BASE + ["--method=MDCM,MSCM,VHCM,PD", "--solution=x**4"], capsys)
    assert set(given[0]) == set(solution[0])
    for g, s in zip(given, solution):
        assert g["delta_max"] == pytest.approx(s["delta_max"], rel=1e-12)
        assert g["x_at_delta_max_exact"] == s["x_at_delta_max_exact"]
        assert all(g[k] is None for k in NEEDS_SOLUTION) and s["max_error"] is not None
        assert g["body_force"] == "-12*x**2" and g["traction"] == "108"


@pytest.mark.parametrize("bc", ["mixed", "dirichlet"])
def test_linear_load_has_no_modeling_error_exactly(bc, capsys):
    """f_b of degree ≤ 1 and constant E: the solution is a cubic, which every method reproduces."""
    extra = ["--traction=-1/2"] if bc == "mixed" else []
    records = _records(BASE + ["--method=MDCM,MSCM,VHCM,PD", f"--bc={bc}", "--load=1 - x/3", "--arithmetic=exact"]
                       + extra, capsys)
    assert [r["delta_max_exact"] for r in records] == ["0"] * 4
    assert all(r["max_error_exact"] is None for r in records)


@pytest.mark.parametrize("argv,flag", [
    (["--load=1", "--solution=x**4"], "--load"),
    (["--load=1", "--bc=dirichlet", "--traction=1"], "--traction"),
    (["--solution=x**4", "--traction=1"], "--traction"),
    (["--load=sin(y)"], "--load"),
    (["--load=1", "--traction=x"], "--traction"),
])
def test_refusals_name_the_argument(argv, flag, capsys):
    assert main(BASE + ["--method=MDCM"] + argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"pdcouple: error: {flag}: ")


@pytest.mark.parametrize("arithmetic", ["float64", "mpmath:40"])
@pytest.mark.parametrize("reference", ["FDM", "PD"])
def test_contract_command_with_variable_modulus_and_load(arithmetic, reference, capsys):
    """The documented call, ``--key=value`` form: every method, E(x), a constant load (a constant
    expression evaluates to a plain number in mpmath), both references."""
    records = _records(["solve", "--method=MDCM,MSCM,VHCM,PD,FDM", "--bc=mixed", "--length=3",
                        "--E=1 - (1/2)*exp(-200*(x - 3/2)**2)", "--load=1", "--traction=1", "--a=1", "--b=2",
                        "--delta=1/16", "--m=4", "--variant=paper", f"--reference={reference}",
                        f"--arithmetic={arithmetic}", "--json"], capsys)
    assert [r["method"] for r in records] == ["MDCM", "MSCM", "VHCM", "PD", "FDM"]
    assert all(r["reference"] == reference and r["max_error"] is None for r in records)
    assert [r["patches"] for r in records] == [[["1", "2"]]] * 3 + [[], []]
    position = {"PD": 3, "FDM": 4}
    own = records[position[reference]]
    assert own["max_abs_delta"] < 1e-20
    # away from the dip of E the load is constant: local and nonlocal rows agree there (docs/discretization.md),
    # so the couplings (PD on the dip) follow PD, and FDM differs from PD by the dip's modeling error
    other = records[position["FDM" if reference == "PD" else "PD"]]
    assert other["max_abs_delta"] > 1e-3
    couplings = records[:3]
    assert all(r["max_abs_delta"] < 1e-12 for r in couplings) == (reference == "PD")
