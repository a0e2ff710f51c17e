"""Shared fixtures and settings for the test suite: tests write only under temporary directories."""
import shutil
import tempfile

import pytest
from hypothesis import settings
from hypothesis.configuration import set_hypothesis_home_dir

settings.register_profile("pdcouple", database=None)
settings.load_profile("pdcouple")
_HYPOTHESIS_HOME = tempfile.mkdtemp(prefix="pdcouple-hypothesis-")
set_hypothesis_home_dir(_HYPOTHESIS_HOME)       # its caches, never in the working tree


def pytest_unconfigure(config):
    shutil.rmtree(_HYPOTHESIS_HOME, ignore_errors=True)


@pytest.fixture(autouse=True)
def _isolated_cache(tmp_path, monkeypatch):
    """Kernels generated on demand go to a per-test cache, never to the working tree."""
    monkeypatch.setenv("PDCOUPLE_CACHE", str(tmp_path / "cache"))
