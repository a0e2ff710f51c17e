"""The Python API: the same operations as the command line, returning plain result objects.

``import pdcouple`` stays light: numpy, scipy and sympy load when a function needs them.

* :func:`case` — a checked (problem, discretization, options) from keyword arguments, named as
  the CLI's flags (``method``, ``bc``, ``length``, ``a``, ``b``, ``delta``, ``m``, ``solution``,
  ``E``, ``variant``, ``arithmetic``, ``delta_method``); strings that parse are accepted
  (``delta="1/8"``), anything else is refused with an :class:`InputError` naming the keyword.
* :func:`solve` — solve one case: a :class:`~pdcouple.pipeline.Solved` with Δ(x) (``delta``),
  the grid ``x``, Δ_max (eq. 66) and ``record()``, the JSON record of ``pdcouple solve``.
* :func:`vmax` — the closed-form modeling error v(x), v_max, x_max (section 3.2), as ``pdcouple vmax``.
* :func:`run_scene` — run a scene file; {output name: records}, as ``pdcouple run --json``.
* :func:`kernel_source` — the generated assembly module of a method, as ``pdcouple codegen show``.
* :func:`place_patches` — patches placed to a tolerance on ‖u_CM − u_PD‖∞, as ``pdcouple adapt``:
  an :class:`~pdcouple.adapt.loop.Adapted` (``patches``, ``estimated_error``, ``true_error`` with
  ``verify=True``, ``record()`` the JSON object of the command).
"""
from __future__ import annotations

from pdcouple.symbolic.errors import InputError

from .vocabulary import worded


def _api(function):
    def wrapped(*args, **kwargs):
        try:
            return function(*args, **kwargs)
        except InputError as exc:
            raise worded(exc, "api") from None
    wrapped.__name__, wrapped.__doc__ = function.__name__, function.__doc__
    return wrapped


@_api
def case(**kwargs):
    """A checked :class:`~pdcouple.model.Case`; see the module docstring for the keywords."""
    from .model import make_case
    return make_case(**kwargs)


@_api
def solve(case_or_none=None, /, **kwargs):
    """Solve a case (given, or built from ``kwargs`` as :func:`case`); returns a ``Solved``."""
    from .model import make_case
    from .pipeline import run
    c = case_or_none if case_or_none is not None else make_case(**kwargs)
    return run(c.problem, c.disc, c.options)


@_api
def vmax(*, length, a, b, delta, solution, bc="mixed", horizon="constant", E=1) -> dict:
    """The ``pdcouple vmax`` object: v_max, x_max, v_min and their exact forms."""
    from .symbolic_cli import run_vmax
    return run_vmax({"length": str(length), "a": str(a), "b": str(b), "delta": str(delta),
                     "solution": solution, "bc": bc, "horizon": horizon, "E": str(E)})


@_api
def run_scene(path) -> dict:
    """Run a scene file; {output name: list of records}."""
    from .scene_cli import run_scene as run
    return run(str(path))[2]


@_api
def kernel_source(*, method, bc="mixed", m=2, variant="text") -> str:
    """The source of the generated module assembling ``method``'s banded system."""
    from pdcouple.symbolic.codegen import check_generation, generate
    check_generation(method, int(m), "m")
    return generate(method, bc, int(m), variant)


@_api
def place_patches(*, method="MSCM", delta, m, tol, length=3, bc="mixed", E=1, solution=None, body_force=None,
                  traction=None, variant=None, verify=False):
    """Adapt the patches of ``method`` to ``tol`` (docs/adaptivity.md); keywords as :func:`case`."""
    from .adapt.cli import parse_tol
    from .adapt.loop import adapt
    from .loads import problem_data
    from .model import make_problem
    problem = make_problem(length=length, bc=bc, E=E, solution=solution, a=None, b=None, patches=(),
                           body_force=body_force, traction=traction)
    problem_data(problem, "float64")
    return adapt(problem, method, delta, m, parse_tol(tol), variant=variant, verify=verify)
