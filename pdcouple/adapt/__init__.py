"""Adaptivity: nonlocal patches placed automatically to a tolerance on ‖u_CM − u_PD‖∞ (extensions §6).

``indicator`` (the source D_q and flux defect Ψ on the local solution), ``estimate`` (a priori and
a posteriori error), ``placement`` (patches within the size rules), ``loop`` (:func:`adapt`),
``cli`` (``pdcouple adapt``), ``section`` and ``kinds`` (the scene's ``[adapt]``), ``figure``.
docs/adaptivity.md. Importing the package is light: :func:`adapt` loads numpy when it is used.
"""
__all__ = ["Adapted", "adapt"]


def __getattr__(name):
    if name in __all__:
        from . import loop
        return getattr(loop, name)
    raise AttributeError(f"module 'pdcouple.adapt' has no attribute {name!r}")
