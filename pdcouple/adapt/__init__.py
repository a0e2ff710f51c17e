"""Adaptivity: nonlocal patches placed automatically to a tolerance on ‖u_CM − u_PD‖∞ (extensions §6).

``indicator`` (the flux defect Ψ on the local solution), ``estimate`` (a priori and a posteriori
error), ``placement`` (patches within the size rules), ``loop`` (:func:`adapt`), ``cli``
(``pdcouple adapt``), ``section`` (the scene's ``[adapt]``), ``figure``. docs/adaptivity.md.
"""
from .loop import Adapted, adapt

__all__ = ["Adapted", "adapt"]
