"""Provisioning kernels (pdcouple.kernels): shipped or cached modules run only once verified, stale or
corrupted cache entries are regenerated, an edit of the generator invalidates the cache, and every
cache fault ends in a working kernel (or one InputError), never a traceback."""
from __future__ import annotations

import os
import random
import shutil
import tempfile
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from pdcouple import kernels as provision
from pdcouple.numeric import kernels
from pdcouple.symbolic import codegen, provenance
from pdcouple.symbolic.errors import InputError

INPUTS = ("MSCM", "mixed", 9, "published")
SIZES = (12, 7, 11)


@pytest.fixture(autouse=True)
def fresh(tmp_path, monkeypatch):
    """A cache and a private temporary directory under tmp_path; no kernel remembered from before."""
    provision.kernel.cache_clear()
    monkeypatch.setenv("PDCOUPLE_CACHE", str(tmp_path / "cache"))
    monkeypatch.setattr(provision, "_PRIVATE", [])
    (tmp_path / "tmp").mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "tmp"))
    yield
    provision.kernel.cache_clear()


def _matrix(mod):
    ab = np.zeros((mod.LOWER + mod.UPPER + 1, mod.size(*SIZES)))
    E = 1 + np.arange(sum(SIZES) + 1) / 7.0
    return mod.banded(*SIZES, mod.values(1.0, 0.125, 1.5), E, ab)


@pytest.fixture(scope="module")
def reference():
    """The banded matrix of INPUTS from a module generated in memory and checked by load_verified."""
    with tempfile.TemporaryDirectory() as root:
        path = Path(root) / "reference.py"
        path.write_text(codegen.generate(*INPUTS))
        return _matrix(kernels.load_verified(path, *INPUTS))


def _entry() -> Path:
    return codegen.cache_path(*INPUTS)


def _kernel(expect_warning: bool = False):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        mod = provision.kernel(*INPUTS)
    assert any(issubclass(w.category, provision.CacheWarning) for w in caught) is expect_warning
    return mod


def test_shipped_kernel_is_verified_and_needs_no_cache(tmp_path):
    mod = provision.kernel("VHCM", "mixed", 3)
    assert Path(mod.__file__).parent == kernels.SHIPPED_DIR and mod.M == 3
    assert not (tmp_path / "cache").exists()
    assert provision.kernel("FDM", "dirichlet", 5) is provision.kernel("FDM", "dirichlet", 1)


def test_other_m_is_generated_once_into_the_cache(tmp_path, monkeypatch, reference):
    mod = _kernel()
    assert Path(mod.__file__) == _entry() and _entry().parent == tmp_path / "cache" / "generated"
    assert np.array_equal(_matrix(mod), reference)
    assert "regenerated automatically" in _entry().read_text() and "pdcouple codegen`" not in _entry().read_text()
    assert not list(_entry().parent.glob("*.tmp"))
    provision.kernel.cache_clear()
    monkeypatch.setattr(codegen, "generate", lambda *a, **k: pytest.fail("a verified entry was regenerated"))
    assert Path(_kernel().__file__) == _entry()


def test_entry_is_written_with_the_umask(tmp_path):
    old = os.umask(0o022)
    try:
        _kernel()
    finally:
        os.umask(old)
    assert _entry().stat().st_mode & 0o777 == 0o644


def test_editing_the_generator_invalidates_cached_kernels(tmp_path, monkeypatch, reference):
    first = Path(_kernel().__file__)
    copy = tmp_path / "symbolic"
    shutil.copytree(provenance.GENERATOR_DIR, copy, ignore=shutil.ignore_patterns("__pycache__"))
    (copy / "render.py").write_text((copy / "render.py").read_text() + "\n# an edit of the renderer\n")
    monkeypatch.setattr(provenance, "GENERATOR_DIR", copy)
    provision.kernel.cache_clear()
    second = Path(_kernel().__file__)
    assert second != first and second.exists() and first.exists()
    with pytest.raises(kernels.KernelMismatch, match="signature"):
        kernels.load_verified(first, *INPUTS)
    shipped = provision.kernel("MSCM", "mixed", 2)      # the committed modules are stale as well
    assert Path(shipped.__file__).parent == tmp_path / "cache" / "generated"


def _marker_code(marker: Path) -> str:
    return f"\nimport pathlib; pathlib.Path({str(marker)!r}).touch()\n"


@pytest.mark.parametrize("damage", ["edit", "append", "empty", "truncate", "restamped_raise"])
def test_a_damaged_cache_entry_is_regenerated_never_executed(tmp_path, damage, reference):
    _kernel()
    provision.kernel.cache_clear()
    entry, marker = _entry(), tmp_path / "PWNED"
    text = entry.read_text()
    damaged = {
        "edit": text.replace("(-11, 6)", "(-11, 5)", 1),
        "append": text + _marker_code(marker),
        "empty": "",
        "truncate": text[: len(text) // 2],
        # consistent content hash and signature, but it fails when executed
        "restamped_raise": provenance.stamp(text.replace("import numpy as np\n",
                                                         "import numpy as np\nraise RuntimeError('boom')\n", 1)),
    }[damage]
    entry.write_text(damaged)
    mod = _kernel()
    assert Path(mod.__file__) == entry and entry.read_text() == text
    assert np.array_equal(_matrix(mod), reference) and not marker.exists()


def test_cache_pointing_at_a_file_falls_back(tmp_path, monkeypatch, reference):
    (tmp_path / "file").write_text("not a directory")
    monkeypatch.setenv("PDCOUPLE_CACHE", str(tmp_path / "file"))
    mod = _kernel(expect_warning=True)
    assert Path(mod.__file__).is_relative_to(tmp_path / "tmp") and np.array_equal(_matrix(mod), reference)
    assert (tmp_path / "file").read_text() == "not a directory"


def test_unwritable_parent_falls_back(tmp_path, monkeypatch, reference):
    parent = tmp_path / "readonly"
    parent.mkdir()
    parent.chmod(0o500)
    target = parent / "cache"
    if os.access(parent, os.W_OK):              # root ignores the mode: use a folder nobody can create in
        target = Path("/proc/self/pdcouple-cache")
        if not Path("/proc/self").is_dir():
            pytest.skip("no unwritable folder available")
    monkeypatch.setenv("PDCOUPLE_CACHE", str(target))
    try:
        mod = _kernel(expect_warning=True)
    finally:
        parent.chmod(0o700)
    assert Path(mod.__file__).is_relative_to(tmp_path / "tmp") and np.array_equal(_matrix(mod), reference)


def test_nonexistent_parent_is_created(tmp_path, monkeypatch, reference):
    monkeypatch.setenv("PDCOUPLE_CACHE", str(tmp_path / "a" / "b" / "c"))
    mod = _kernel()
    assert Path(mod.__file__).parent == tmp_path / "a" / "b" / "c" / "generated"
    assert np.array_equal(_matrix(mod), reference)


def test_generated_being_a_file_falls_back(tmp_path, reference):
    (tmp_path / "cache").mkdir()
    (tmp_path / "cache" / "generated").write_text("")
    mod = _kernel(expect_warning=True)
    assert Path(mod.__file__).is_relative_to(tmp_path / "tmp") and np.array_equal(_matrix(mod), reference)


def test_entry_being_a_directory_falls_back(tmp_path, reference):
    (_entry() / "inside").mkdir(parents=True)
    mod = _kernel(expect_warning=True)
    assert Path(mod.__file__).is_relative_to(tmp_path / "tmp") and np.array_equal(_matrix(mod), reference)
    assert (_entry() / "inside").is_dir()


def test_private_directory_is_made_once_per_process(tmp_path, monkeypatch):
    (tmp_path / "file").write_text("")
    monkeypatch.setenv("PDCOUPLE_CACHE", str(tmp_path / "file"))
    a = Path(_kernel(expect_warning=True).__file__).parent
    with pytest.warns(provision.CacheWarning):
        b = Path(provision.kernel("VHCM", "dirichlet", 10).__file__).parent
    assert a == b == provision.private_cache_dir() and a.parent.stat().st_mode & 0o777 == 0o700


def test_no_usable_cache_at_all_is_one_input_error(tmp_path, monkeypatch):
    (tmp_path / "file").write_text("")
    monkeypatch.setenv("PDCOUPLE_CACHE", str(tmp_path / "file"))
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "file"))
    with pytest.raises(InputError) as exc, warnings.catch_warnings():
        warnings.simplefilter("ignore")
        provision.kernel(*INPUTS)
    assert exc.value.argument == "PDCOUPLE_CACHE" and "writable" in exc.value.rule


def test_generation_cost_is_checked_before_generating(monkeypatch):
    monkeypatch.setattr(codegen, "generate", lambda *a, **k: pytest.fail("generation was attempted"))
    with pytest.raises(InputError) as exc:
        provision.kernel("VHCM", "mixed", 4096)
    assert exc.value.argument == "m" and "largest m accepted for VHCM" in exc.value.rule
    with pytest.raises(InputError):
        provision.kernel("MSCM", "mixed", 0)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(kind=st.sampled_from(["truncate", "flip", "append"]), seed=st.integers(0, 2**32 - 1))
def test_random_corruptions_never_run(tmp_path, reference, kind, seed):
    provision.kernel.cache_clear()
    entry = _entry()
    if not entry.exists():
        _kernel()
        provision.kernel.cache_clear()
    good = entry.read_bytes()
    rng, marker = random.Random(seed), tmp_path / f"PWNED-{seed}"
    if kind == "truncate":
        bad = good[: rng.randrange(len(good))]
    elif kind == "flip":
        at = rng.randrange(len(good))
        bad = good[:at] + bytes([good[at] ^ (1 << rng.randrange(8))]) + good[at + 1:]
    else:
        bad = good + _marker_code(marker).encode()
    entry.write_bytes(bad)
    with pytest.raises(kernels.KernelMismatch):
        kernels.load_verified(entry, *INPUTS)
    mod = provision.kernel(*INPUTS)
    assert np.array_equal(_matrix(mod), reference) and not marker.exists() and entry.read_bytes() == good
