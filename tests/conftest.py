"""Shared fixtures for the test suite."""
import pytest


@pytest.fixture(autouse=True)
def _isolated_cache(tmp_path, monkeypatch):
    """Kernels generated on demand go to a per-test cache, never to the working tree."""
    monkeypatch.setenv("PDCOUPLE_CACHE", str(tmp_path / "cache"))


from hypothesis import settings  # noqa: E402

settings.register_profile("pdcouple", database=None)   # tests write only under tmp_path
settings.load_profile("pdcouple")
