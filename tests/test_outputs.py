"""What scenes write: the horizon stays `delta`, profiles have their own key, figures are drawn only
when written, orders need three points, decimals are exact, files respect the umask."""
from __future__ import annotations

import csv
import io
import json
import os
import stat

from pdcouple.cli import main
from scene_helpers import scene_text, write_scene

def _scene(tmp_path, want, m="2"):
    return write_scene(tmp_path, scene_text(nonlocal__m=m, output__want=json.dumps(want)), "s.toml")


def test_delta_output_keeps_the_horizon_and_puts_the_profile_beside_the_grid(tmp_path, capsys):
    path = _scene(tmp_path, ["delta"])
    assert main(["run", str(path), "--json"]) == 0
    records = json.loads(capsys.readouterr().out)["results"]["delta"]
    assert sorted({r["delta"] for r in records}) == ["1/16", "1/8"]
    for r in records:
        assert len(r["x"]) == len(r["profile"]) == round(3 / r["h"]) + 1
        assert max(r["profile"]) == r["delta_max"]
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 0
    rows = list(csv.DictReader(io.StringIO((tmp_path / "out" / "s_delta.csv").read_text())))
    assert {row["delta"] for row in rows} == {"1/8", "1/16"} and "profile" in rows[0] and "x" in rows[0]
    table = (tmp_path / "out" / "s_delta.md").read_text()
    assert "[" not in table.splitlines()[2]          # no array printed in the δ column


def test_figures_are_drawn_only_when_written(tmp_path, capsys, monkeypatch):
    from pdcouple import figures
    drawn = []
    original = figures.render
    monkeypatch.setattr(figures, "render", lambda *a, **k: drawn.append(a[0]) or original(*a, **k))
    path = _scene(tmp_path, ["fig11"], m="[2, 4]")
    assert main(["run", str(path), "--quiet"]) == 0
    assert drawn == []
    assert main(["run", str(path), "--quiet", "--out", str(tmp_path / "out")]) == 0
    assert drawn == ["fig11"] and (tmp_path / "out" / "fig11.png").read_bytes()[:4] == b"\x89PNG"


def test_an_order_is_not_fitted_through_two_points(tmp_path, capsys):
    path = _scene(tmp_path, ["m_convergence", "delta_convergence"], m="[2, 4]")
    assert main(["run", str(path), "--json"]) == 0
    results = json.loads(capsys.readouterr().out)["results"]
    assert all(r["order_change"] is None for r in results["m_convergence"])
    assert all(r["order_delta_max"] is None for r in results["delta_convergence"])
    assert main(["run", str(path)]) == 0
    text = capsys.readouterr().out
    assert "order_change = n/a" in text and "= ," not in text


def test_decimals_are_read_exactly(capsys):
    assert main(["solve", "--method", "MDCM", "--delta", "0.125", "--json"]) == 0
    decimal = json.loads(capsys.readouterr().out)
    assert main(["solve", "--method", "MDCM", "--delta", "1/8", "--json"]) == 0
    exact = json.loads(capsys.readouterr().out)
    assert decimal["delta"] == "1/8" and decimal["delta_max"] == exact["delta_max"]


def test_written_files_respect_the_umask(tmp_path, capsys):
    path = _scene(tmp_path, ["delta_max"])
    old = os.umask(0o022)
    try:
        assert main(["run", str(path), "--quiet", "--out", str(tmp_path / "out")]) == 0
    finally:
        os.umask(old)
    for file in (tmp_path / "out").iterdir():
        assert stat.S_IMODE(file.stat().st_mode) == 0o644, file.name
