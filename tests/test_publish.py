"""pdcouple.publish: all output files or none, no temporary left, previous files kept on failure."""
from __future__ import annotations

import os
import stat

import pytest

from pdcouple.publish import STAGE_PREFIX, publish
from pdcouple.symbolic.errors import InputError

FILES = {f"example_{k}.md": f"table {k}\n".encode() for k in range(5)} | {"example.json": b'{"ok": true}\n'}


def snapshot(directory) -> dict:
    """{relative path: bytes or 'dir'} of everything under ``directory``."""
    out = {}
    for root, dirs, files in os.walk(directory):
        for name in dirs:
            out[os.path.relpath(os.path.join(root, name), directory)] = "dir"
        for name in files:
            path = os.path.join(root, name)
            with open(path, "rb") as fh:
                out[os.path.relpath(path, directory)] = fh.read()
    return out


def no_temporaries(directory) -> bool:
    return not any(STAGE_PREFIX in p or p.endswith(".tmp") for p in snapshot(directory))


def test_publish_writes_every_file(tmp_path):
    out = tmp_path / "new" / "out"
    paths = publish(out, FILES)
    assert paths == [str(out / name) for name in FILES]
    assert snapshot(out) == FILES
    assert no_temporaries(out)


def test_publish_replaces_previous_files(tmp_path):
    publish(tmp_path, {name: b"old" for name in FILES})
    publish(tmp_path, FILES)
    assert snapshot(tmp_path) == FILES


def test_directory_at_a_target_writes_nothing(tmp_path):
    (tmp_path / "example.json").mkdir()
    (tmp_path / "example_0.md").write_bytes(b"previous")
    before = snapshot(tmp_path)
    with pytest.raises(InputError) as info:
        publish(tmp_path, FILES)
    assert info.value.argument == "--out" and "example.json" in info.value.rule and "directory" in info.value.rule
    assert snapshot(tmp_path) == before


@pytest.mark.parametrize("where", ["directory", "file"])
def test_read_only_target_writes_nothing(tmp_path, where):
    (tmp_path / "example_1.md").write_bytes(b"previous")
    locked = tmp_path if where == "directory" else tmp_path / "example_1.md"
    mode = locked.stat().st_mode
    locked.chmod(mode & ~(stat.S_IWUSR | stat.S_IWGRP | stat.S_IWOTH))
    try:
        before = snapshot(tmp_path)
        with pytest.raises(InputError) as info:
            publish(tmp_path, FILES)
        assert info.value.argument == "--out" and "read-only" in info.value.rule
        assert snapshot(tmp_path) == before
    finally:
        locked.chmod(mode)


def test_out_that_is_a_file_is_refused(tmp_path):
    (tmp_path / "out").write_bytes(b"x")
    with pytest.raises(InputError, match="not a directory"):
        publish(tmp_path / "out", FILES)
    with pytest.raises(InputError, match="not a directory"):
        publish(tmp_path / "out" / "deeper", FILES)


@pytest.mark.parametrize("name", ["", ".", "..", "a/b", "x\0y", STAGE_PREFIX + "1"])
def test_names_must_be_plain(tmp_path, name):
    with pytest.raises(InputError, match="plain file name"):
        publish(tmp_path, {"fine.md": b"1", name: b"2"})
    assert snapshot(tmp_path) == {}


def failing_on(monkeypatch, function: str, call: int, exc=None):
    """Make ``os.<function>`` raise on its ``call``-th call (1-based); later calls work."""
    real = getattr(os, function)
    count = {"n": 0}

    def wrapper(*args, **kwargs):
        count["n"] += 1
        if count["n"] == call:
            raise exc or OSError(5, "Input/output error (injected)")
        return real(*args, **kwargs)
    monkeypatch.setattr(os, function, wrapper)
    return count


def test_failure_in_the_middle_of_the_renames_rolls_back(tmp_path, monkeypatch):
    previous = {"example_0.md": b"old 0", "example_3.md": b"old 3", "unrelated.txt": b"keep"}
    for name, data in previous.items():
        (tmp_path / name).write_bytes(data)
    failing_on(monkeypatch, "replace", 3)
    with pytest.raises(InputError) as info:
        publish(tmp_path, FILES)
    assert info.value.argument == "--out" and "nothing was changed" in info.value.rule
    assert snapshot(tmp_path) == previous
    assert no_temporaries(tmp_path)


def test_interrupt_rolls_back_and_propagates(tmp_path, monkeypatch):
    (tmp_path / "example_0.md").write_bytes(b"old")
    failing_on(monkeypatch, "replace", 4, KeyboardInterrupt())
    with pytest.raises(KeyboardInterrupt):
        publish(tmp_path, FILES)
    assert snapshot(tmp_path) == {"example_0.md": b"old"}


def test_failure_removes_the_directory_it_created(tmp_path, monkeypatch):
    failing_on(monkeypatch, "replace", 2)
    with pytest.raises(InputError):
        publish(tmp_path / "a" / "b", FILES)
    assert snapshot(tmp_path) == {}


def test_failure_while_staging_writes_nothing(tmp_path, monkeypatch):
    (tmp_path / "example.json").write_bytes(b"old")
    failing_on(monkeypatch, "fsync", 4)
    with pytest.raises(InputError):
        publish(tmp_path, FILES)
    assert snapshot(tmp_path) == {"example.json": b"old"}


@pytest.mark.parametrize("umask, expected", [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)])
def test_files_follow_the_umask(tmp_path, umask, expected):
    old = os.umask(umask)
    try:
        publish(tmp_path, {"a.md": b"1", "b.json": b"2"})
    finally:
        os.umask(old)
    assert {stat.S_IMODE((tmp_path / n).stat().st_mode) for n in ("a.md", "b.json")} == {expected}
