"""Load generated assembly modules, verified before they run.

:func:`load_verified` reads a module file once as bytes, checks its content hash and its signature
against the one the current generator gives these inputs (``symbolic.provenance``, plain Python),
and only then compiles and executes those same bytes into a fresh module; anything else raises
:class:`KernelMismatch`. The committed modules go through the same check: :func:`shipped_kernel`,
and an import by package name (``import pdcouple.numeric._generated.fdm_mixed``), which the
package routes through :class:`VerifiedFinder`. Generation belongs to ``symbolic.codegen`` and
provisioning (shipped, cache, regeneration) to ``pdcouple.kernels``; this module only verifies
and executes. No sympy.
"""
from __future__ import annotations

import importlib.abc
import importlib.util
import sys
from pathlib import Path
from types import ModuleType

from pdcouple.symbolic.names import kernel_name, parse_kernel_name
from pdcouple.symbolic.provenance import KernelMismatch, canonical_inputs, verify_source

__all__ = ["KernelMismatch", "SHIPPED_DIR", "load_verified", "shipped_kernel", "load_kernel", "VerifiedFinder",
           "install_finder"]

PACKAGE = "pdcouple.numeric._generated"
SHIPPED_DIR = Path(__file__).resolve().parent / "_generated"


def _verified_code(path: Path, method: str, bc: str, m: int, variant: str, patches: int = 1):
    """The compiled code of the bytes of ``path``, read once, if they verify."""
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise KernelMismatch(f"{path}: cannot be read ({exc.strerror or exc})") from None
    try:
        text = verify_source(data, method, bc, m, variant, patches=patches)
    except KernelMismatch as exc:
        raise KernelMismatch(f"{path}: {exc}") from None
    try:
        return compile(text, str(path), "exec", dont_inherit=True)
    except (SyntaxError, ValueError) as exc:
        raise KernelMismatch(f"{path}: does not compile ({exc})") from None


def _execute(code, module: ModuleType, expected: tuple, patches: int = 1) -> ModuleType:
    try:
        exec(code, module.__dict__)
    except Exception as exc:
        raise KernelMismatch(f"{module.__file__}: raised {type(exc).__name__} while executing: {exc}") from None
    method, bc, variant, m = expected
    found = tuple(getattr(module, k, None) for k in ("METHOD", "BC", "VARIANT", "M"))
    if found != (method, bc, variant, m) or getattr(module, "PATCHES", 1) != patches:
        raise KernelMismatch(f"{module.__file__}: defines {found} with {getattr(module, 'PATCHES', 1)} patches, "
                             f"not the inputs {expected} with {patches}")
    return module


def load_verified(path: str | Path, method: str, bc: str, m: int, variant: str = "text",
                  patches: int = 1) -> ModuleType:
    """A fresh module executed from the verified bytes of ``path``; KernelMismatch otherwise."""
    path = Path(path)
    expected = canonical_inputs(method, bc, m, variant)
    code = _verified_code(path, method, bc, m, variant, patches)
    module = ModuleType(f"pdcouple_kernel_{kernel_name(method, bc, expected[3], expected[2], patches)}")
    module.__file__ = str(path)
    return _execute(code, module, expected, patches)


def shipped_kernel(method: str, bc: str, m: int, variant: str = "text") -> ModuleType | None:
    """The committed module for these inputs, verified; None when it is not shipped.

    KernelMismatch when it is shipped but does not verify (hand-edited, or stale after an edit of
    the generator: run ``pdcouple codegen``).
    """
    method, bc, variant, m = canonical_inputs(method, bc, m, variant)
    name = kernel_name(method, bc, m, variant)
    if not (SHIPPED_DIR / f"{name}.py").is_file():
        return None
    return importlib.import_module(f"{PACKAGE}.{name}")


def load_kernel(path: str | Path) -> ModuleType:
    """A module file named by :func:`~symbolic.names.kernel_name` (or a cache name), verified for the
    inputs its name states."""
    inputs = parse_kernel_name(Path(path).stem)
    if inputs is None:
        raise KernelMismatch(f"{path}: not the name of a generated kernel")
    return load_verified(path, *inputs)


class _VerifiedLoader(importlib.abc.Loader):
    def __init__(self, path: Path, inputs: tuple[str, str, int, str]):
        self.path, self.inputs = path, inputs

    def create_module(self, spec):
        return None

    def exec_module(self, module):
        method, bc, m, variant = self.inputs
        code = _verified_code(self.path, method, bc, m, variant)
        _execute(code, module, canonical_inputs(method, bc, m, variant))


class VerifiedFinder(importlib.abc.MetaPathFinder):
    """Finds ``pdcouple.numeric._generated.NAME`` and loads it through :func:`load_verified`'s check."""

    @classmethod
    def find_spec(cls, fullname, path=None, target=None):
        parent, _, leaf = fullname.rpartition(".")
        if parent != PACKAGE:
            return None
        inputs = parse_kernel_name(leaf)
        file = SHIPPED_DIR / f"{leaf}.py"
        if inputs is None or len(inputs) != 4 or kernel_name(*inputs[:3], inputs[3]) != leaf or not file.is_file():
            return None
        return importlib.util.spec_from_file_location(fullname, file, loader=_VerifiedLoader(file, inputs))


def install_finder() -> None:
    """Put :class:`VerifiedFinder` first on ``sys.meta_path`` (once)."""
    if VerifiedFinder not in sys.meta_path:
        sys.meta_path.insert(0, VerifiedFinder)
