"""Load generated assembly modules: committed ones by name, cached ones by path.

Generation itself belongs to ``symbolic.codegen``; this module only imports what it wrote.
"""
from __future__ import annotations

import importlib
import importlib.util
import sys
from pathlib import Path
from types import ModuleType

from pdcouple.symbolic.names import kernel_name


def shipped_kernel(method: str, bc: str, m: int, variant: str = "text") -> ModuleType | None:
    """The committed module for these inputs, or None when it is not shipped."""
    name = f"pdcouple.numeric._generated.{kernel_name(method, bc, m, variant)}"
    try:
        return importlib.import_module(name)
    except ModuleNotFoundError as exc:
        if exc.name != name:
            raise
        return None


def load_kernel(path: str | Path) -> ModuleType:
    """Import a generated module from a file (the cache keyed by signature)."""
    path = Path(path)
    name = f"pdcouple_kernel_{path.stem}"
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    sys.modules[name] = module
    return module
