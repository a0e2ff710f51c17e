"""Shared fixtures and settings for the test suite: tests write only under tmp_path."""
import pytest
from hypothesis import settings

settings.register_profile("pdcouple", database=None)
settings.load_profile("pdcouple")


@pytest.fixture(autouse=True)
def _isolated_cache(tmp_path, monkeypatch):
    """Kernels generated on demand go to a per-test cache, never to the working tree."""
    monkeypatch.setenv("PDCOUPLE_CACHE", str(tmp_path / "cache"))
