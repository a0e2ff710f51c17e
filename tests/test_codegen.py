"""The generator: committed modules fresh, byte-reproducible, floats equal to the exact fractions."""
from __future__ import annotations

import importlib
import subprocess
import sys
from fractions import Fraction

import numpy as np
import pytest

from pdcouple.symbolic import codegen
from pdcouple.symbolic.layouts import build_layout, dof_count, row_count


def test_committed_modules_are_fresh():
    """`pdcouple codegen --check` exits 0 on the committed tree (and 1 when one is stale)."""
    out = subprocess.run([sys.executable, "-m", "pdcouple.cli", "codegen", "--check"], capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr


def test_check_detects_a_stale_module(tmp_path):
    codegen.write_shipped(tmp_path)
    assert codegen.check_shipped(tmp_path) == []
    path = tmp_path / "mscm_text_mixed_m4.py"
    path.write_text(path.read_text().replace("V[1]", "V[2]", 1))
    assert codegen.check_shipped(tmp_path) == ["stale mscm_text_mixed_m4.py"]
    (tmp_path / "fdm_mixed.py").unlink()
    assert "missing fdm_mixed.py" in codegen.check_shipped(tmp_path)


def test_generation_is_byte_reproducible():
    a = codegen.generate("VHCM", "dirichlet", 5)
    b = codegen.generate("VHCM", "dirichlet", 5)
    assert a == b
    assert "DO NOT EDIT" in a and "Signature: sha256:" in a and "import numpy as np" in a


@pytest.mark.parametrize("name", ["mscm_published_mixed_m8", "vhcm_dirichlet_m3", "fdm_mixed", "mdcm_mixed_m1"])
def test_floats_equal_exact_fractions_bit_for_bit(name):
    mod = importlib.import_module(f"pdcouple.numeric._generated.{name}")
    assert len(mod.EXACT) == len(mod.COEFF)
    for (p, q), value in zip(mod.EXACT, mod.COEFF):
        assert float(Fraction(p, q)) == value
        assert Fraction(value) == Fraction(p, q) or q not in (1, 2, 4, 8)


def test_cache_generation_for_other_m(tmp_path, monkeypatch):
    monkeypatch.setenv("PDCOUPLE_CACHE", str(tmp_path))
    path = codegen.ensure_cached("MSCM", "mixed", 13, "text")
    assert path.parent == tmp_path / "generated" and path.exists()
    assert not list(path.parent.glob("*.tmp"))
    assert codegen.ensure_cached("MSCM", "mixed", 13, "text") == path


def test_codegen_show_prints_the_source():
    out = subprocess.run([sys.executable, "-m", "pdcouple.cli", "codegen", "show", "--method", "MSCM", "--m", "4",
                          "--bc", "mixed"], capture_output=True, text=True)
    assert out.returncode == 0
    shipped = (codegen.SHIPPED_DIR / "mscm_text_mixed_m4.py").read_text()
    assert codegen._without_version(out.stdout) == codegen._without_version(shipped)


@pytest.mark.parametrize("method", ["FDM", "MDCM", "MSCM", "VHCM"])
def test_rows_equal_unknowns_and_band_matches(method):
    for m in (1, 2, 5, 8):
        layout = build_layout(method, "mixed", m, "published")
        spec = codegen.describe(layout)
        for sizes in ((m + 3, 3, m + 3), (m + 7, 2 * m + 5, m + 4)):
            assert row_count(layout, *sizes) == dof_count(layout, *sizes)
        assert spec.lower <= m + 4 and spec.upper <= m + 4


def test_every_entry_is_written_once():
    """The diagonal slices of one module never overwrite each other."""
    mod = importlib.import_module("pdcouple.numeric._generated.vhcm_mixed_m4")
    n1, nd, n2 = 9, 11, 8
    size = mod.size(n1, nd, n2)
    ab = np.zeros((mod.LOWER + mod.UPPER + 1, size))
    V = np.arange(1, len(mod.COEFF) + 1, dtype=float)
    mod.banded(n1, nd, n2, np.ones_like(V), ab)
    count = np.count_nonzero(ab)
    ab2 = np.zeros_like(ab)
    hits = np.zeros_like(ab)
    for i in range(len(V)):
        ab2[:] = 0
        W = np.zeros_like(V)
        W[i] = 1
        mod.banded(n1, nd, n2, W, ab2)
        hits += ab2
    assert np.count_nonzero(hits) == count and hits.max() == 1
