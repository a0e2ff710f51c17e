"""The ``pdcouple adapt`` command: patches placed to a tolerance on ‖u_CM − u_PD‖∞ (docs/adaptivity.md).

``adapt --method MSCM [--variant ...] --bc mixed --length 3 --E '…' (--load '0' --traction 1 |
--solution '…') --delta 1/16 --m 4 --tol 1e-6 [--verify] --json`` prints one JSON object
(:func:`record`). The problem flags are those of ``pdcouple solve`` (``pdcouple.options``), one
method, one δ and one m; patches given with ``--a``/``--b``/``--patch`` are refused (adapt places
them). Exit 0 when the tolerance is met, 3 with the best placement and a one-line reason on
stderr when it cannot be. Entry points: :func:`add_adapt_arguments`, :func:`run_adapt`.
"""
from __future__ import annotations

import argparse
import json
import sys

from pdcouple.symbolic.errors import InputError

from ..options import SOLVE_OPTIONS

EXCLUDED = ("a", "b", "patches", "reference", "arithmetic", "delta_method")


def add_adapt_arguments(parser) -> None:
    for opt in SOLVE_OPTIONS:
        if opt.field in EXCLUDED:
            continue
        default = "MSCM" if opt.field == "method" else opt.default
        parser.add_argument(opt.flag, dest=opt.field, default=None, help=f"{opt.help} (default {default})")
    for flag in ("--a", "--b", "--patch"):
        parser.add_argument(flag, dest=f"given_{flag[2:]}", default=None, action="append", help=argparse.SUPPRESS)
    parser.add_argument("--tol", default=None, help="tolerance τ on ‖u_CM − u_PD‖∞ (required), e.g. 1e-6")
    parser.add_argument("--verify", action="store_true", help="also solve the fine model (PD everywhere) and report "
                                                              "the true error and the effectivity")
    parser.add_argument("--json", action="store_true", help="print one JSON object (default: text)")


def parse_tol(text) -> float:
    """τ > 0, finite, from a decimal or an exact rational."""
    from fractions import Fraction
    if text is None:
        raise InputError("tol", "give the tolerance --tol, e.g. --tol 1e-6")
    try:
        value = float(Fraction(str(text).strip()))
    except (ValueError, ZeroDivisionError, OverflowError):
        raise InputError("tol", f"{text!r} is not a number; give a positive tolerance such as 1e-6") from None
    if not 0 < value < float("inf"):
        raise InputError("tol", f"the tolerance must be positive and finite, not {text}")
    return value


def problem_from_args(args):
    """(problem, method, variant, δ, m) from the flags, checked as ``pdcouple solve`` checks them."""
    from .. import model
    from ..loads import problem_data
    from ..options import parse_options
    for name in ("a", "b", "patch"):
        if getattr(args, f"given_{name}", None):
            raise InputError("patches", "adapt places the patches itself; leave out --a, --b and --patch")
    values = {opt.field: getattr(args, opt.field, None) for opt in SOLVE_OPTIONS if opt.field not in EXCLUDED}
    values["method"] = values.get("method") or "MSCM"
    raw = parse_options(values)
    for field in ("method", "delta", "m"):
        if len(raw[field]) != 1:
            raise InputError(field, f"adapt takes one {field}, not a list")
    problem = model.make_problem(length=raw["length"], bc=raw["bc"], E=raw["E"], solution=raw["solution"],
                                 a=None, b=None, patches=(), body_force=raw["body_force"], traction=raw["traction"])
    problem_data(problem, "float64")
    return problem, raw["method"][0], raw["variant"], raw["delta"][0], raw["m"][0]


def _variant(variants, method: str):
    if variants is None:
        return None
    if isinstance(variants, dict):
        return variants.get(method)
    return variants


def record(result) -> dict:
    """The JSON object of ``pdcouple adapt``: the placement and its errors (floats), exact patch ends."""
    from ..records import check_finite
    out = {"method": result.method, "variant": result.variant, "bc": result.problem.bc,
           "length": str(result.problem.length), "E": str(result.problem.E), "delta": str(result.delta),
           "m": result.m, "tol": result.tol, "met": result.met,
           "patches": [[str(a), str(b)] for a, b in result.patches],
           "nonlocal_fraction": result.nonlocal_fraction,
           "estimated_error": result.estimated_error, "predicted_error": result.predicted_error,
           "iterations": len(result.iterations), "history": result.iterations,
           "timings": {k: round(v, 6) for k, v in result.timings.items()}}
    if result.verified:
        out["true_error"] = result.true_error
        out["effectivity"] = result.effectivity
    if result.reason:
        out["reason"] = result.reason
    return check_finite(out)


def run_adapt(args) -> int:
    from .loop import adapt
    tol = parse_tol(args.tol)
    problem, method, variants, delta, m = problem_from_args(args)
    result = adapt(problem, method, delta, m, tol, variant=_variant(variants, method), verify=args.verify)
    rec = record(result)
    if args.json:
        print(json.dumps(rec, allow_nan=False))
    else:
        print("\n".join(f"{k}: {v}" for k, v in rec.items() if k != "history"))
    if not result.met:
        print(f"pdcouple: {result.reason}", file=sys.stderr)
        return 3
    return 0
