"""Provenance of a generated kernel: what produced it, and a check that a file is exactly that.

Plain Python (hashlib, ast), no sympy: ``numeric`` verifies a module with it before executing it.

* :func:`generator_digest` — sha256 over the bytes of every generator source file: ``codegen.py``
  and, transitively, each module of this package it imports (found by reading the import
  statements, so a new import is covered without a list to keep up to date). The files are read
  from disk next to this module; ``GENERATOR_DIR`` names that folder.
* :func:`expected_signature` — sha256 over that digest, the generator's :data:`VERSION` and the
  canonical inputs (method, bc, variant, m). Every module carries it (``Signature: sha256:...``).
* :func:`stamp` / :func:`verify_source` — the content-hash line (line 2 of every module), the
  sha256 of the module text with that line's hex blanked; :func:`verify_source` checks it and the
  signature on the bytes it is given and returns the text, or raises :class:`KernelMismatch`.
"""
from __future__ import annotations

import ast
import hashlib
from functools import lru_cache
from pathlib import Path

GENERATOR = "pdcouple.symbolic.codegen"
VERSION = "4"
GENERATOR_DIR = Path(__file__).resolve().parent
GENERATOR_ROOTS = ("codegen.py",)
CONTENT_PREFIX = b"# Content: sha256:"
SIGNATURE_PREFIX = b"Signature: sha256:"


class KernelMismatch(Exception):
    """A generated module that is not the one its inputs and the current generator produce."""


@lru_cache(maxsize=512)
def _imports(source: bytes) -> tuple[str, ...]:
    """Sibling modules a source file imports: ``from .x import``, ``from . import x``, ``pdcouple.symbolic.x``."""
    names = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.ImportFrom) and node.level == 1:
            names += [node.module.split(".")[0]] if node.module else [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            parts = node.module.split(".")
            if parts[:2] == ["pdcouple", "symbolic"]:
                names += [parts[2]] if len(parts) > 2 else [a.name for a in node.names]
        elif isinstance(node, ast.Import):
            names += [a.name.split(".")[2] for a in node.names if a.name.startswith("pdcouple.symbolic.")]
    return tuple(names)


def generator_files(root: Path | None = None) -> dict[str, bytes]:
    """Name → bytes of every generator source file (the import closure of ``codegen.py``)."""
    root = Path(root) if root is not None else GENERATOR_DIR
    found, todo = {}, list(GENERATOR_ROOTS)
    while todo:
        name = todo.pop()
        if name in found:
            continue
        path = root / name
        if not path.is_file():
            if name in GENERATOR_ROOTS:
                raise KernelMismatch(f"the generator source {path} is missing: kernels cannot be verified")
            continue
        found[name] = path.read_bytes()
        todo += [f"{mod}.py" for mod in _imports(found[name])]
    return dict(sorted(found.items()))


def generator_digest(root: Path | None = None) -> str:
    """sha256 of the generator sources: one line 'name sha256' per file, sorted by name."""
    lines = "".join(f"{name} {hashlib.sha256(data).hexdigest()}\n" for name, data in generator_files(root).items())
    return hashlib.sha256(lines.encode()).hexdigest()


def canonical_inputs(method: str, bc: str, m: int, variant: str = "text") -> tuple[str, str, str, int]:
    """(method, bc, variant, m) as the generator sees them: the variant only for MSCM, m = 1 for FDM."""
    return method, bc, (variant if method == "MSCM" else "text"), (int(m) if method != "FDM" else 1)


def inputs_line(method: str, bc: str, m: int, variant: str = "text", patches: int = 1) -> str:
    """The inputs as one line; ``patches=P`` only when there are several patches (docs/discretization.md)."""
    method, bc, variant, m = canonical_inputs(method, bc, m, variant)
    return f"method={method} bc={bc} variant={variant} m={m}" + (f" patches={patches}" if patches != 1 else "")


def expected_signature(method: str, bc: str, m: int, variant: str = "text", digest: str | None = None,
                       patches: int = 1) -> str:
    """The signature a module for these inputs must carry under the current generator."""
    digest = generator_digest() if digest is None else digest
    text = f"{GENERATOR} {VERSION}\ngenerator sha256:{digest}\n{inputs_line(method, bc, m, variant, patches)}\n"
    return hashlib.sha256(text.encode()).hexdigest()


def _split(data: bytes) -> tuple[bytes, bytes, bytes]:
    """(line 1 with its newline, the recorded content hash, the rest from the newline ending line 2)."""
    first, sep, rest = data.partition(b"\n")
    line, sep2, tail = rest.partition(b"\n")
    if not sep or not line.startswith(CONTENT_PREFIX):
        raise KernelMismatch("no content-hash line (line 2 must start with '# Content: sha256:')")
    return first + sep, line[len(CONTENT_PREFIX):], sep2 + tail


def content_hash(data: bytes) -> str:
    """sha256 of ``data`` with the hex of its content-hash line blanked."""
    head, _, tail = _split(data)
    return hashlib.sha256(head + CONTENT_PREFIX + tail).hexdigest()


def stamp(text: str) -> str:
    """The module text with its content-hash line (line 2) filled in."""
    data = text.encode()
    head, _, tail = _split(data)
    return (head + CONTENT_PREFIX + content_hash(data).encode() + tail).decode()


def recorded_signature(data: bytes) -> str | None:
    for line in data.split(b"\n", 60)[:60]:
        if line.startswith(SIGNATURE_PREFIX):
            return line[len(SIGNATURE_PREFIX):].decode("ascii", "replace")
    return None


def verify_source(data: bytes, method: str, bc: str, m: int, variant: str = "text",
                  digest: str | None = None, patches: int = 1) -> str:
    """The text of ``data`` if its content hash holds and it carries the expected signature."""
    recorded = _split(data)[1]
    if recorded.decode("ascii", "replace") != content_hash(data):
        raise KernelMismatch("the content hash does not match: the file was edited, truncated or corrupted")
    want = expected_signature(method, bc, m, variant, digest, patches)
    got = recorded_signature(data)
    if got != want:
        raise KernelMismatch(f"signature {got} is not the expected {want} for "
                             f"{inputs_line(method, bc, m, variant, patches)} "
                             "(stale: generated by another generator version or for other inputs)")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise KernelMismatch(f"not UTF-8 text: {exc}") from None
