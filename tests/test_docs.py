"""The documentation stands on its own: every path it names exists in the repository, nothing
points outside it, the paper is cited in full, and generated numbers are current."""
from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DOCS = sorted((ROOT / "docs").glob("*.md")) + [ROOT / "README.md", ROOT / "benchmarks" / "README.md"]
PATH = re.compile(r"`((?:docs|scenes|benchmarks|tests|notebooks|symbolic|numeric|pdcouple)/[\w./-]+\.(?:md|py|toml|ipynb|png|pdf|json|csv))`")


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: p.name)
def test_named_paths_exist_and_nothing_points_outside(doc):
    text = doc.read_text()
    assert "../shared" not in text and "coupling-paper.md" not in text and "discretization-notes.md" not in text
    missing = [p for p in PATH.findall(text) if not (ROOT / p).exists() and "*" not in p]
    assert not missing, missing


@pytest.mark.parametrize("name", ["modeling-error.md", "stability.md"])
def test_the_paper_is_cited_in_full(name):
    text = (ROOT / "docs" / name).read_text()
    assert "Diehl" in text and "Prudhomme" in text and "Coupling approaches" in text and "2022" in text


def test_stability_page_numbers_are_current_for_the_quick_table():
    proc = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "docs_numbers.py"), "--check", "--only", "cost"],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr
