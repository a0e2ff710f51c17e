"""pdcouple: the reference toolkit for verifying local–nonlocal coupling on a 1D bar.

The public API (:mod:`pdcouple.api`) mirrors the command line: :func:`case`, :func:`solve`,
:func:`vmax`, :func:`run_scene`, :func:`kernel_source`, :func:`place_patches`. Importing the package is light; each
function loads numpy, scipy or sympy when it runs.
"""
from .symbolic.errors import InputError

__all__ = ["InputError", "case", "solve", "vmax", "run_scene", "kernel_source", "place_patches"]


def __getattr__(name):
    if name in __all__:
        from . import api
        return getattr(api, name)
    raise AttributeError(f"module 'pdcouple' has no attribute {name!r}")
