"""How each front end names the fields of the problem model, and the outputs a scene can ask for.

The core raises :class:`~pdcouple.symbolic.errors.InputError` naming a *field* of the model
(``a``, ``delta``, ``method``, …, see :mod:`pdcouple.model`). Each front end words it its own way
with :func:`worded`: the CLI as a flag (``--a``), scenes as ``[section] key``, the Python API as
the keyword argument. Arguments that are not fields (a file name, an environment variable) are
left as they are. The words for methods, boundary conditions and variants themselves are in
:mod:`pdcouple.symbolic.vocabulary`. Plain Python: the CLI imports it at start-up.
"""
from __future__ import annotations

from pdcouple.symbolic.errors import InputError

FIGURES = ("fig3", "fig10", "fig11", "fig12", "fig13", "fig14", "fig15")
TABLE_OUTPUTS = ("solution", "delta", "delta_max", "v_max", "relative_error", "condition_number",
                 "delta_convergence", "m_convergence", "kappa_study", "generated_code", "stiffness_drop")
DYNAMICS_OUTPUTS = ("energy", "reflection", "spacetime")      # waves (pdcouple.dynamics.section)
ADAPT_OUTPUTS = ("adapt", "adapt_figure")                     # adaptivity (pdcouple.adapt.section)
OUTPUTS = TABLE_OUTPUTS + FIGURES + DYNAMICS_OUTPUTS + ADAPT_OUTPUTS

# field → (CLI flag, scene section, scene key)
FIELDS = {
    "length": ("--length", "bar", "length"),
    "E": ("--E", "bar", "E"),
    "bc": ("--bc", "boundary", "right"),
    "solution": ("--solution", "load", "solution"),
    "body_force": ("--load", "load", "body_force"),
    "traction": ("--traction", "load", "traction"),
    "a": ("--a", "nonlocal", "a"),
    "b": ("--b", "nonlocal", "b"),
    "patches": ("--patch", "nonlocal", "patches"),
    "delta": ("--delta", "nonlocal", "delta"),
    "m": ("--m", "nonlocal", "m"),
    "method": ("--method", "methods", "use"),
    "variant": ("--variant", "methods", "variant"),
    "arithmetic": ("--arithmetic", "methods", "arithmetic"),
    "delta_method": ("--delta-method", "methods", "delta_method"),
    "reference": ("--reference", "methods", "reference"),
    "kappa_factor": ("--kappa-factor", "kappa", "c"),
    "tol": ("--tol", "adapt", "tol"),
}


def field_of(argument: str) -> str | None:
    """The model field an error argument names ('--delta-method' and 'delta_method' alike)."""
    name = argument.lstrip("-").replace("-", "_")
    return name if name in FIELDS else None


def worded(exc: InputError, front_end: str, where: str = "") -> InputError:
    """``exc`` with its argument worded for ``front_end``: 'cli', 'scene' (``where`` = the file) or 'api'."""
    name = field_of(exc.argument)
    if name is None:
        return exc
    flag, section, scene_key = FIELDS[name]
    if front_end == "cli":
        return InputError(flag, exc.rule)
    if front_end == "scene":
        return InputError(where or "scene", f"[{section}] {scene_key}: {exc.rule}")
    return InputError(name, exc.rule)
