"""The ``[adapt]`` section of a scene: patches placed to a tolerance on ‖u_CM − u_PD‖∞ (docs/adaptivity.md).

Keys (:data:`KEYS`):

* ``tol`` — the tolerance τ > 0 on ‖u_CM − u_PD‖∞, required for the outputs ``adapt`` and
  ``adapt_figure``: a string (``"1e-6"``, ``"1/1000000"``, read as ``pdcouple adapt --tol`` reads
  it), a TOML float or an integer;
* ``verify`` — a TOML boolean, default ``true``: also solve the fine model (PD everywhere), so the
  record carries the true error and the effectivity and the placement is checked against the true
  error (``pdcouple adapt --verify``).

The rest comes from the scene as ``pdcouple adapt`` takes it from its flags: the bar, the load and
the boundary condition (one run per boundary condition of ``[boundary] right``), the method from
``[methods] use`` (exactly one of MDCM, MSCM, VHCM; ``variant`` as usual), one δ and one m from
``[nonlocal]``. Patches given in ``[nonlocal]`` (``a``, ``b``, ``patches``) are refused: adapt places
them. The computation is float64 with the true error against PD by the cancellation-safe
difference, so ``[methods] arithmetic`` other than float64, ``reference`` and ``delta_method`` are
refused too, and so is asking for other outputs in the same scene (the placement is not the
scene's). :func:`parse_section` checks the values at load time; :func:`refuse_patches` and
:func:`check_scene` the rules that involve the rest of the scene, every error one line
``FILE: [section] key = value RULE``. Main entry points: :class:`Adapt`, :func:`asked`.
"""
from __future__ import annotations

from dataclasses import dataclass

from pdcouple.symbolic.errors import InputError
from pdcouple.symbolic.numbers import fraction_str
from pdcouple.vocabulary import ADAPT_OUTPUTS as OUTPUTS

KEYS = ("tol", "verify")
METHODS = ("MDCM", "MSCM", "VHCM")


@dataclass(frozen=True)
class Adapt:
    tol: float | None = None
    verify: bool = True


def asked(outputs) -> bool:
    """Whether any of ``outputs`` is an adapt output."""
    return any(o in OUTPUTS for o in outputs)


def parse_section(check, raw: dict) -> Adapt:
    """The section's values, each checked on its own (module docstring)."""
    from .cli import parse_tol
    tol = None
    if "tol" in raw:
        value = raw["tol"]
        if isinstance(value, bool) or not isinstance(value, (str, int, float)):
            check.fail("adapt", "tol", value, "must be a positive number such as \"1e-6\" or \"1/1000000\"")
        try:
            tol = parse_tol(value)
        except InputError as exc:
            check.fail("adapt", "tol", value, exc.rule)
    verify = raw.get("verify", True)
    if not isinstance(verify, bool):
        check.fail("adapt", "verify", verify, "must be true or false (a TOML boolean)")
    return Adapt(tol=tol, verify=verify)


def refuse_patches(check, nonlocal_: dict) -> None:
    """Patches in ``[nonlocal]`` are refused when adapt outputs are asked: adapt places them."""
    for key in ("a", "b", "patches"):
        if key in nonlocal_:
            check.fail("nonlocal", key, nonlocal_[key], "cannot be given with the outputs adapt and adapt_figure: "
                                                        "adapt places the patches itself; remove it")


def check_scene(check, scene) -> None:
    """Rules that involve the outputs, the methods, δ, m and the bar (module docstring)."""
    wanted = [o for o in scene.outputs if o in OUTPUTS]
    if not wanted:
        return
    raw = scene.raw
    others = [o for o in scene.outputs if o not in OUTPUTS]
    if others:
        check.fail("output", "want", raw["output"]["want"], f"cannot combine {', '.join(wanted)} with "
                                                            f"{', '.join(others)}: adapt places its own patches, "
                                                            "so the other outputs have none; use two scenes")
    if scene.adapt.tol is None:
        check.fail("adapt", "tol", None, f"is required in [adapt] for the output {', '.join(wanted)} (the tolerance "
                                         "τ on ‖u_CM − u_PD‖∞, e.g. tol = \"1e-6\")")
    methods = raw.get("methods", {})
    if len(scene.methods) != 1 or scene.methods[0] not in METHODS:
        shown = methods.get("use", list(scene.methods))
        check.fail("methods", "use", shown, "must name exactly one coupling, MDCM, MSCM or VHCM, for adapt: "
                                            "it places that method's patches")
    for key in ("delta", "m"):
        values = scene.deltas if key == "delta" else scene.ms
        if len(values) != 1:
            check.fail("nonlocal", key, raw["nonlocal"][key], f"must be a single value for adapt (one {key})")
    if scene.options.arithmetic != "float64":
        check.fail("methods", "arithmetic", scene.options.name, "cannot be used with adapt: the placement is "
                                                                "computed in float64")
    for key in ("reference", "delta_method"):
        if key in methods:
            check.fail("methods", key, methods[key], "does not apply to adapt: the true error is always measured "
                                                     "against PD everywhere, by the cancellation-safe difference")
    _check_geometry(check, scene)


def _check_geometry(check, scene) -> None:
    """The bar on the grid h = δ/m and the fine model's size, as :func:`pdcouple.adapt.loop.adapt` checks them."""
    from pdcouple import model
    from pdcouple.vocabulary import FIELDS, field_of
    from pdcouple.scene_reading import show
    delta, m = scene.deltas[0], scene.ms[0]
    for problem in scene.problems:
        try:
            model.geometry(problem, model.Discretization(method="PD", delta=delta, m=m),
                           model.SolverOptions(delta_method="naive"))
        except InputError as exc:
            name = field_of(exc.argument)
            section, key = FIELDS[name][1:] if name else ("nonlocal", "delta")
            check.fail(section, key, show(scene.raw.get(section, {}).get(key)),
                       f"(with δ = {fraction_str(delta)}, m = {m}, {problem.right}): {exc.rule}")
