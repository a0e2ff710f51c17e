"""Helpers for the scene tests: write a scene file, run `pdcouple run` through the CLI."""
from __future__ import annotations

import contextlib
import io
import json

from pdcouple import cli

REFERENCE_SCENE = '''
[bar]
length = "3"
E = "1"
[load]
solution = "x**4"
[boundary]
right = "neumann"
[nonlocal]
a = "1"
b = "2"
delta = ["1/8", "1/16"]
m = [2, 4, 8]
[methods]
use = ["MDCM", "MSCM", "VHCM"]
mscm_variant = "text"
arithmetic = "float64"
[output]
want = ["delta_max", "relative_error", "v_max"]
'''


def scene_text(**changes) -> str:
    """REFERENCE_SCENE with `key = value` lines replaced (key given as section__key)."""
    lines = REFERENCE_SCENE.strip().splitlines()
    section = ""
    out = []
    for line in lines:
        if line.startswith("["):
            section = line.strip("[]")
        name = line.split("=")[0].strip()
        replacement = changes.pop(f"{section}__{name}", None)
        out.append(f"{name} = {replacement}" if replacement is not None else line)
    assert not changes, changes
    return "\n".join(out) + "\n"


def write_scene(tmp_path, text: str, name: str = "scene.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def run_cli(argv: list[str]) -> tuple[int, str, str]:
    """(exit status, stdout, stderr) of `pdcouple run ARGV`."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = cli.main(["run", *argv])
    return status, out.getvalue(), err.getvalue()


def run_json(path) -> dict:
    status, out, err = run_cli([str(path), "--json", "--quiet"])
    assert status == 0, err
    return json.loads(out)
