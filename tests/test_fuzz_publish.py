"""Fuzzed partial writes: pdcouple.publish under failures injected at random points.

A random set of output files is published into a directory that already holds random previous
files (some at the targets, some unrelated, sometimes a directory at a target). One call of
``os.replace``, ``os.open``, ``os.fsync`` or ``os.link`` — the system calls :func:`publish` makes —
chosen at random fails with an ``OSError`` or a ``KeyboardInterrupt``. Whatever happens, the
directory afterwards holds either exactly the previous files overlaid by every new file
(success) or exactly the previous files (failure), and no temporary.
"""
from __future__ import annotations

import os
import tempfile
from pathlib import Path

import pytest
from hypothesis import given, settings, strategies as st

from pdcouple.publish import publish
from pdcouple.symbolic.errors import InputError

from test_publish import no_temporaries, snapshot

NAMES = st.sampled_from(["t.md", "t.csv", "t.json", "fig.png", "fig.pdf", "k_m2.py", "z.md"])
CONTENT = st.binary(max_size=64)
FUNCTIONS = ("replace", "open", "fsync", "link")


@settings(max_examples=120, deadline=None, database=None)
@given(new=st.dictionaries(NAMES, CONTENT, min_size=1, max_size=7),
       old=st.dictionaries(st.one_of(NAMES, st.just("other.txt")), CONTENT, max_size=5),
       blocked=st.one_of(st.none(), NAMES),
       function=st.sampled_from(FUNCTIONS), call=st.integers(min_value=1, max_value=20),
       interrupt=st.booleans())
def test_publish_is_all_or_nothing(new, old, blocked, function, call, interrupt):
    with tempfile.TemporaryDirectory() as root:
        directory = Path(root)
        for name, data in old.items():
            (directory / name).write_bytes(data)
        if blocked is not None and blocked not in old:
            (directory / blocked).mkdir()
        before = snapshot(directory)
        real = getattr(os, function)
        count = [0]

        def failing(*args, **kwargs):
            count[0] += 1
            if count[0] == call:
                raise KeyboardInterrupt() if interrupt else OSError(28, "No space left on device (injected)")
            return real(*args, **kwargs)
        with pytest.MonkeyPatch.context() as patch:
            patch.setattr(os, function, failing)
            try:
                publish(directory, new)
                outcome = "ok"
            except (InputError, KeyboardInterrupt) as exc:
                outcome = exc
        after = snapshot(directory)
        assert no_temporaries(directory), after
        if outcome == "ok":
            assert after == before | new
        else:
            assert after == before
            if isinstance(outcome, InputError):
                assert outcome.argument == "--out" and "\n" not in outcome.rule
        if blocked is not None and blocked in new and blocked not in old:
            assert outcome != "ok"              # a directory at a target is always refused
