"""Provision the generated kernel of (method, bc, m, variant): always a verified module.

:func:`kernel` returns, in this order of preference,

1. the committed module under numeric/_generated, if it verifies (content hash and signature:
   ``numeric.kernels.load_verified``);
2. the cache entry ``$PDCOUPLE_CACHE/generated/<name>_<signature>.py`` (``symbolic.codegen.cache_dir``),
   if it verifies and executes;
3. a module (re)generated into that cache entry, atomically (``symbolic.codegen.ensure_cached``),
   then loaded verified. A hand-edited, truncated or stale entry is regenerated, never executed;
   an edit of the generator's sources changes every signature and so every entry name.

When the cache cannot be used (PDCOUPLE_CACHE is a file, its parent is unwritable, ``generated``
or the entry is not what it should be, ...) the kernel is generated into a private temporary
directory made once per process (:func:`private_cache_dir`, removed at exit), with a
:class:`CacheWarning`; when that fails too, ``InputError("PDCOUPLE_CACHE", ...)``. Generation is
refused beforehand when it would take too long (``symbolic.codegen.check_generation``).
"""
from __future__ import annotations

import atexit
import shutil
import tempfile
import warnings
from functools import lru_cache
from pathlib import Path
from types import ModuleType

from pdcouple.numeric.kernels import SHIPPED_DIR, KernelMismatch, load_verified
from pdcouple.symbolic.errors import InputError
from pdcouple.symbolic.names import kernel_name
from pdcouple.symbolic.provenance import canonical_inputs

__all__ = ["CacheWarning", "kernel", "private_cache_dir"]

_PRIVATE: list[Path] = []


class CacheWarning(UserWarning):
    """The kernel cache could not be used; a private temporary directory serves instead."""


def private_cache_dir() -> Path:
    """A fresh private temporary cache (``tempfile.mkdtemp``: mode 0o700), made once per process."""
    if not _PRIVATE:
        try:
            root = Path(tempfile.mkdtemp(prefix="pdcouple-kernels-"))
        except OSError as exc:
            raise InputError("PDCOUPLE_CACHE", f"the kernel cache is unusable and no private temporary directory "
                                               f"can be made ({exc}); set PDCOUPLE_CACHE to a writable directory")
        atexit.register(shutil.rmtree, root, True)
        _PRIVATE.append(root)
    return _PRIVATE[0] / "generated"


def _provision(directory: Path, inputs: tuple[str, str, int, str], patches: int = 1) -> ModuleType:
    """The verified module from ``directory``: the entry as found, else regenerated once."""
    from pdcouple.symbolic.codegen import ensure_cached
    path = ensure_cached(*inputs, directory=directory, patches=patches)
    try:
        return load_verified(path, *inputs, patches=patches)
    except KernelMismatch:
        return load_verified(ensure_cached(*inputs, directory=directory, force=True, patches=patches), *inputs,
                             patches=patches)


def kernel(method: str, bc: str, m: int, variant: str = "text", patches: int = 1) -> ModuleType:
    """The verified generated module for these inputs (module docstring); one per process and inputs.
    ``patches`` = P ≥ 2 (docs/discretization.md): the kernel of P patches, always from the cache."""
    if isinstance(m, bool) or not isinstance(m, int) or m < 1:
        raise InputError("m", f"m = δ/h must be an integer ≥ 1, got {m!r}")
    method, bc, variant, m = canonical_inputs(method, bc, m, variant)
    return _kernel(method, bc, m, variant, patches)


kernel.cache_clear = lambda: _kernel.cache_clear()


@lru_cache(maxsize=256)
def _kernel(method: str, bc: str, m: int, variant: str, patches: int = 1) -> ModuleType:
    inputs = (method, bc, m, variant)
    shipped = SHIPPED_DIR / f"{kernel_name(method, bc, m, variant, patches)}.py"
    if patches == 1 and shipped.is_file():
        try:
            return load_verified(shipped, *inputs)
        except KernelMismatch:
            pass
    from pdcouple.symbolic.codegen import cache_dir
    directory = cache_dir()
    try:
        return _provision(directory, inputs, patches)
    except (OSError, KernelMismatch) as exc:
        reason = f"{type(exc).__name__}: {exc}"
    fallback = private_cache_dir()
    warnings.warn(CacheWarning(f"kernel cache {directory} is unusable ({reason}); using {fallback} for this run"),
                  stacklevel=2)
    try:
        return _provision(fallback, inputs, patches)
    except OSError as exc:
        raise InputError("PDCOUPLE_CACHE", f"no usable kernel cache: {directory} ({reason}), nor the private "
                                           f"{fallback} ({exc}); set PDCOUPLE_CACHE to a writable directory") from None
