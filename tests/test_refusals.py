"""Every refusal is one line on stderr and exit 2, every printed number finite, every Δ with its validity.

Regression tests, one per class of failure of the CLI and scenes; each
input here broke a promise before (a traceback, a non-finite number, a silent result).
"""
from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from pdcouple.cli import main

BAR = ["--length", "3", "--a", "1", "--b", "2"]


def _cli(args, env=None, timeout=120):
    return subprocess.run([sys.executable, "-m", "pdcouple", *args], capture_output=True, text=True,
                          env=dict(os.environ, **(env or {})), timeout=timeout)


def _one_line_refusal(proc, argument: str | None = None):
    assert proc.returncode == 2, proc.stdout + proc.stderr
    lines = proc.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("pdcouple: error: "), proc.stderr
    if argument:
        assert lines[0].startswith(f"pdcouple: error: {argument}: "), lines[0]
    return lines[0]


@pytest.mark.parametrize("solution, arithmetic", [("exp(1000*x)", "mpmath:30"), ("exp(exp(exp(x)))", "mpmath:30"),
                                                  ("exp(230*x)", "float64"), ("exp(500*x)", "float64")])
def test_non_finite_results_are_refused_not_printed(solution, arithmetic):
    proc = _cli(["solve", "--method", "MSCM", "--solution", solution, "--arithmetic", arithmetic, *BAR, "--json"])
    _one_line_refusal(proc)
    assert proc.stdout == ""


def test_memory_guard_refuses_before_printing_anything():
    proc = _cli(["solve", "--method", "MSCM", "--delta", "1/8", "--m", "2,4096", *BAR, "--json"])
    assert "--m" in _one_line_refusal(proc) and proc.stdout == ""


def test_exact_cost_guard_refuses_with_the_estimate():
    proc = _cli(["solve", "--method", "MSCM", "--arithmetic", "exact", "--delta", "1/256", "--m", "8", *BAR, "--json"],
                env={"PDCOUPLE_MAX_SECONDS": "20"})
    line = _one_line_refusal(proc, "--delta")
    assert "estimated" in line and "would pass" in line


def test_generation_guard_answers_quickly():
    proc = _cli(["codegen", "show", "--method", "VHCM", "--m", "4096"])
    assert "--m" in _one_line_refusal(proc)
    proc = _cli(["solve", "--method", "VHCM", "--delta", "4096/4096", "--m", "4096", "--length", "8", "--a", "2",
                 "--b", "6", "--json"])
    _one_line_refusal(proc, "--m")


def test_limit_variable_with_thousands_of_digits():
    proc = _cli(["solve", "--method", "MDCM", "--json"], env={"PDCOUPLE_MAX_UNKNOWNS": "9" * 5000})
    line = _one_line_refusal(proc, "PDCOUPLE_MAX_UNKNOWNS")
    assert len(line) < 400


def test_deeply_nested_scene(tmp_path):
    path = tmp_path / "deep.toml"
    path.write_text("x = " + "[" * 5000 + "]" * 5000 + "\n")
    _one_line_refusal(_cli(["run", str(path)]), "deep.toml")


@pytest.mark.parametrize("edit, key", [
    ('variant = { "02" = "published" }', "[methods] variant.02"),
    ('variant = "paper"\n[output]\nwant = "delta_max"', "[output] want"),
])
def test_scene_values_that_used_to_be_ignored(tmp_path, capsys, edit, key):
    text = ('[bar]\nlength = "3"\n[load]\nsolution = "x**4"\n[boundary]\nright = "neumann"\n'
            '[nonlocal]\na = "1"\nb = "2"\ndelta = "1/8"\nm = 2\n[methods]\n' + edit + "\n")
    if "[output]" not in edit:
        text += '[output]\nwant = ["delta_max"]\n'
    path = tmp_path / "s.toml"
    path.write_text(text)
    assert main(["run", str(path)]) == 2
    assert f"s.toml: {key}" in capsys.readouterr().err


def test_scene_errors_about_the_solution_name_the_file_and_key(tmp_path, capsys):
    path = tmp_path / "u.toml"
    path.write_text('[bar]\nlength = "3"\n[load]\nsolution = "x**"\n[boundary]\nright = "neumann"\n'
                    '[nonlocal]\na = "1"\nb = "2"\ndelta = "1/8"\nm = 2\n[output]\nwant = ["delta_max"]\n')
    assert main(["run", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("pdcouple: error: u.toml: [load] solution") and "--solution" not in err


def test_interrupt_during_start_up_is_one_line(monkeypatch, capsys):
    """SIGINT while the command's modules are still being imported: one line, exit 130."""
    from pdcouple.__main__ import entry

    class Interrupting:
        def find_spec(self, name, path=None, target=None):
            if name == "pdcouple.cli":
                raise KeyboardInterrupt
            return None

    monkeypatch.delitem(sys.modules, "pdcouple.cli", raising=False)
    monkeypatch.setattr(sys, "meta_path", [Interrupting(), *sys.meta_path])
    with pytest.raises(SystemExit) as stop:
        entry()
    assert stop.value.code == 130
    assert capsys.readouterr().err == "pdcouple: interrupted\n"


def test_validity_is_carried_to_every_output(monkeypatch, capsys, tmp_path):
    """A refinement that did not converge marks the record (JSON), the table and the CSV."""
    from pdcouple import pipeline

    original = pipeline.Solved.converged
    monkeypatch.setattr(pipeline.Solved, "converged", property(lambda self: False))
    assert main(["solve", "--method", "MSCM", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["converged"] is False
    assert main(["solve", "--method", "MSCM"]) == 0
    assert "NOT CONVERGED" in capsys.readouterr().out
    scene = tmp_path / "v.toml"
    scene.write_text('[bar]\nlength = "3"\n[load]\nsolution = "x**4"\n[boundary]\nright = "neumann"\n'
                     '[nonlocal]\na = "1"\nb = "2"\ndelta = "1/8"\nm = 2\n[output]\nwant = ["delta_max"]\n')
    assert main(["run", str(scene), "--out", str(tmp_path / "out"), "--quiet"]) == 0
    csv_text = (tmp_path / "out" / "v_delta_max.csv").read_text()
    assert "converged" in csv_text.splitlines()[0] and "False" in csv_text
    assert "NOT CONVERGED" in (tmp_path / "out" / "v_table.md").read_text()
    monkeypatch.setattr(pipeline.Solved, "converged", original)


def test_converged_covers_the_reference_refinement():
    from pdcouple import pipeline
    solved = pipeline.Solved.__new__(pipeline.Solved)
    solved.refinement = {"converged": True, "reference": {"converged": False}}
    assert solved.converged is False
    solved.refinement = {"converged": True, "reference": {"converged": True}}
    assert solved.converged is True
    solved.refinement = None
    assert solved.converged is None


def test_long_exact_runs_show_progress_inside_the_solve(capsys):
    """An accepted exact run reports the rows eliminated, not only the products finished."""
    from pdcouple.scene_cli import run_loaded
    from pdcouple.solve_cli import scene_from_options
    scene = scene_from_options({"method": "MSCM", "delta": "1/32", "m": "4", "arithmetic": "exact"})
    run_loaded(scene, progress=True)
    err = capsys.readouterr().err
    shares = [float(part.split("%")[0].split("]")[-1]) for part in err.split("\r") if "%" in part]
    assert len(shares) > 10 and shares == sorted(shares) and shares[-1] == 100.0
