"""``pdcouple solve``: a scene built from flags, run by the same graph as ``pdcouple run``.

The flags (:data:`pdcouple.options.SOLVE_OPTIONS`) give one problem, lists of methods, δ and m,
the variant rule and the arithmetic; :func:`scene_from_options` turns them into a
:class:`~pdcouple.scenes.Scene` asking for the output ``relative_error`` (each case's Δ_max with
its v_max and E_r, eq. 67, where a closed form exists), checks every combination up front (so
nothing is computed when one of them is refused), and :func:`run_solve` prints one record per
(δ, m, method) — JSON Lines with ``--json``, else a Markdown table.
"""
from __future__ import annotations

import json
import sys

from . import model
from .options import parse_options


def scene_from_options(values: dict):
    """The scene of a ``solve`` call; ``values`` maps model fields to raw strings (None: default)."""
    from .loads import check_exact, problem_data
    from .scenes import Scene
    raw = parse_options(values)
    problem = model.make_problem(length=raw["length"], bc=raw["bc"], E=raw["E"], solution=raw["solution"],
                                 a=raw["a"], b=raw["b"], patches=raw["patches"], body_force=raw["body_force"],
                                 traction=raw["traction"])
    options = model.make_options(arithmetic=raw["arithmetic"], delta_method=raw["delta_method"],
                                 reference=raw["reference"])
    problem_data(problem, options.arithmetic)
    if options.arithmetic == "exact":
        check_exact(problem)
    scene = Scene(path="<command line>", title="pdcouple solve", problems=(problem,), deltas=tuple(raw["delta"]),
                  ms=tuple(raw["m"]), methods=tuple(raw["method"]), variants=raw["variant"], options=options,
                  outputs=("relative_error",), fixed_m=raw["m"][0], fixed_delta=raw["delta"][0])
    for delta in scene.deltas:
        for m in scene.ms:
            for method in scene.methods:
                model.geometry(problem, scene.discretization(method, delta, m), options)
    return scene


def run_solve(args) -> int:
    from .records import case_table
    from .scene_cli import run_loaded
    from .options import SOLVE_OPTIONS
    scene = scene_from_options({opt.field: getattr(args, opt.field) for opt in SOLVE_OPTIONS})
    _, _, results = run_loaded(scene, progress=sys.stderr.isatty())
    records = results["relative_error"]
    if args.json:
        for record in records:
            print(json.dumps(record, allow_nan=False), flush=True)
    else:
        print(case_table(records))
    return 0

