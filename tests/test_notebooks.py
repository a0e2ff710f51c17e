"""The notebooks under notebooks/ execute top to bottom as a user of an installed pdcouple runs them.

Each notebook is copied into an empty temporary directory and run there (nbclient, kernel
python3, working directory = that directory), so it cannot reach files of the repository by a
relative path. A static check refuses what only works from a source checkout: paths computed
from a module's ``__file__``, changes to ``sys.path`` or the working directory, and imports of
private modules (a name starting with ``_``).
"""
from __future__ import annotations

import re
import shutil
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

NOTEBOOKS = sorted((Path(__file__).resolve().parent.parent / "notebooks").glob("*.ipynb"))
CHECKOUT_ONLY = {
    "a path computed from __file__": re.compile(r"(Path|os\.path\.\w+)\([^)\n]*__file__|__file__\s*\)?\s*\.\s*(parent|resolve)"),
    "a change to sys.path": re.compile(r"\bsys\.path\b"),
    "a change of the working directory": re.compile(r"\bos\.chdir\b|%cd\b"),
    "an import of a private module": re.compile(r"^\s*(from|import)\s+pdcouple(\.\w+)*\._\w+", re.MULTILINE),
}


def test_three_notebooks_exist():
    assert len(NOTEBOOKS) >= 3


def _code(nb) -> list[tuple[int, str]]:
    return [(i, cell.source) for i, cell in enumerate(nb.cells) if cell.cell_type == "code"]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_notebook_needs_no_source_checkout(path):
    nb = nbformat.read(path, as_version=4)
    found = [f"cell {i}: {what}" for i, source in _code(nb) for what, pattern in CHECKOUT_ONLY.items()
             if pattern.search(source)]
    assert not found, f"{path.name} only works from a source checkout: {'; '.join(found)}"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_notebook_runs(path, tmp_path):
    work = tmp_path / "work"
    work.mkdir()
    copy = work / path.name
    shutil.copyfile(path, copy)
    nb = nbformat.read(copy, as_version=4)
    NotebookClient(nb, timeout=None, kernel_name="python3", resources={"metadata": {"path": str(work)}}).execute()
    errors = [f"{out.get('ename')}: {out.get('evalue')}" for cell in nb.cells if cell.cell_type == "code"
              for out in cell.get("outputs", []) if out.get("output_type") == "error"]
    assert not errors, errors
