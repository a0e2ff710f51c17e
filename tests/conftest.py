"""Shared fixtures for the test suite."""
import pytest


@pytest.fixture(autouse=True)
def _isolated_cache(tmp_path, monkeypatch):
    """Kernels generated on demand go to a per-test cache, never to the working tree."""
    monkeypatch.setenv("PDCOUPLE_CACHE", str(tmp_path / "cache"))
