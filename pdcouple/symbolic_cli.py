"""Adapters for ``pdcouple vmax`` and ``pdcouple taylor``: argparse helpers and pure functions.

``run_vmax(args)`` turns the command-line strings into exact values and returns the JSON object of
the CLI contract from :func:`symbolic.modeling_error.vmax_report`;
``run_taylor(args)`` returns the text of an operator's or stencil's expansion
(:func:`symbolic.taylor.render`). Bad input raises :class:`symbolic.errors.InputError` naming the
argument; argparse itself only collects strings, so every rule lives here and in ``symbolic``.
"""
from __future__ import annotations

import argparse

from pdcouple.symbolic.errors import InputError
from pdcouple.symbolic.numbers import parse_int, split_list

TAYLOR_OPERATORS = ("pd", "pd-continuous", "sigma-plus", "sigma-minus", "sigma-minus-printed", "sigma-corrected",
                    "central-second", "forward", "backward", "pd-stencil", "vhcm-node")


def add_vmax_arguments(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    parser.add_argument("--bc", default="mixed", help="mixed (u(0) given, traction at ℓ; alias neumann) or dirichlet (default mixed)")
    parser.add_argument("--horizon", default="constant",
                        help="constant (MDCM, MSCM), variable (eq. 26, VHCM) or pd (the whole-bar PD model, "
                             "delta_v = min(x, delta, length - x); no patch) (default constant)")
    parser.add_argument("--profile", default=None,
                        help="user piecewise-linear horizon 'x0:d0,x1:d1,...' from a to b (overrides --horizon; default none)")
    parser.add_argument("--length", required=True, help="bar length ℓ, exact (e.g. 7/2); required")
    parser.add_argument("--a", default=None, help="left interface a, 0 < a < b; one patch (or --patch) (default none)")
    parser.add_argument("--b", default=None, help="right interface b, a < b < ℓ; one patch (or --patch) (default none)")
    parser.add_argument("--patch", action="append", default=None,
                        help="a patch 'a:b', repeatable for several (docs/discretization.md); excludes --a/--b (default none)")
    parser.add_argument("--delta", required=True, help="horizon, exact (1/10), or the symbol 'delta' for a closed form; required")
    parser.add_argument("--solution", required=True, help="polynomial manufactured solution u(x), e.g. 'x**4'; required")
    parser.add_argument("--E", default="1", help="modulus of elasticity (cancels in v) (default 1)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    return parser


def _profile(text):
    if text is None:
        return None
    pairs = []
    for item in split_list(text):
        if item.count(":") != 1:
            raise InputError("--profile", f"expected 'x:delta_v' pairs separated by commas, got {item!r}")
        pairs.append(tuple(part.strip() for part in item.split(":")))
    return pairs


def run_vmax(args: dict) -> dict:
    """The ``pdcouple vmax`` JSON object for ``args`` (keys as the argparse destinations)."""
    from pdcouple.symbolic.modeling_error import HORIZONS, vmax_report

    horizon = args.get("horizon") or "constant"
    profile = _profile(args.get("profile"))
    if profile is None and horizon not in HORIZONS:
        raise InputError("--horizon", f"must be one of {', '.join(HORIZONS)}, got {horizon!r}")
    for name in ("length", "delta", "solution"):
        if args.get(name) is None:
            raise InputError(f"--{name}", "is required")
    patches = _patches(args.get("patch"))
    one = args.get("a") is not None or args.get("b") is not None
    if patches is not None and one:
        raise InputError("--patch", "excludes --a and --b: give one patch as --patch a:b or as --a, --b")
    if patches is not None and profile is not None:
        raise InputError("--profile", "is for one patch (--a, --b)")
    if horizon == "pd" and (patches is not None or one):
        raise InputError("--horizon", "pd is the whole-bar model: give no --a, --b or --patch")
    if horizon != "pd" and patches is None:
        for name in ("a", "b"):
            if args.get(name) is None:
                raise InputError(f"--{name}", "is required (or give --patch a:b, or --horizon pd)")
    from pdcouple.symbolic.vocabulary import bc
    return vmax_report(args["length"], args.get("a"), args.get("b"), args["delta"], args["solution"],
                       bc(args.get("bc") or "mixed"), profile or horizon, args.get("E") or "1", patches)


def _patches(items):
    if not items:
        return None
    out = []
    for item in items:
        if item.count(":") != 1:
            raise InputError("--patch", f"expected 'a:b', got {item!r}")
        out.append(tuple(part.strip() for part in item.split(":")))
    return out


def add_taylor_arguments(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    parser.add_argument("--operator", required=True, help="one of " + ", ".join(TAYLOR_OPERATORS) + "; required")
    parser.add_argument("--order", default="4", help="keep terms up to (small parameter)**order (default 4)")
    parser.add_argument("--m", default=None, help="m = δ/h for pd-stencil (and for FD stencils in δ) (default none)")
    parser.add_argument("--horizon-nodes", dest="horizon_nodes", default=None,
                        help="node horizon q (in units of h) for vhcm-node (default none)")
    parser.add_argument("--variable", default=None, help="expand in 'h' or 'delta' (default: the operator's natural one)")
    parser.add_argument("--json", action="store_true", help="print one JSON object: the terms as exact strings")
    return parser


def run_taylor(args: dict) -> str:
    """The text printed by ``pdcouple taylor``."""
    return taylor_report(args)["text"]


def taylor_report(args: dict) -> dict:
    """The JSON object of ``pdcouple taylor --json``: the expansion's terms as exact strings, and its text."""
    import sympy as sp
    from pdcouple.symbolic.taylor import OPERATORS, describe, expansion_of, resolve

    name = args.get("operator")
    if name not in TAYLOR_OPERATORS:
        raise InputError("--operator", f"must be one of {', '.join(TAYLOR_OPERATORS)}, got {name!r}")
    order = parse_int(args.get("order") or "4", "--order", minimum=0, maximum=40)
    m = None if args.get("m") is None else parse_int(args["m"], "--m", minimum=1, maximum=256)
    q = None if args.get("horizon_nodes") is None else parse_int(args["horizon_nodes"], "--horizon-nodes",
                                                                 minimum=1, maximum=256)
    variable = args.get("variable")
    if variable not in (None, "h", "delta"):
        raise InputError("--variable", f"must be h or delta, got {variable!r}")
    if name == "pd-stencil" and m is None:
        raise InputError("--m", "is required for pd-stencil")
    if name == "vhcm-node" and q is None:
        raise InputError("--horizon-nodes", "is required for vhcm-node")
    if variable == "delta" and name in ("central-second", "forward", "backward") and m is None:
        raise InputError("--m", "is required to write an FD stencil in delta = m h")
    options = dict(m=m, horizon_nodes=q, in_delta=None if variable is None else variable == "delta")
    expansion = expansion_of(name, order, **options)
    resolved = resolve(name, m)
    return {"operator": resolved, "description": OPERATORS.get(resolved, resolved), "order": order, "m": m,
            "horizon_nodes": q, "variable": sp.sstr(expansion.variable), "lhs": expansion.lhs,
            "terms": [{"derivative": int(k), "coefficient": sp.sstr(c)} for k, c in expansion.terms],
            "remainder": f"O({sp.sstr(expansion.variable ** expansion.remainder)})",
            "text": describe(resolved, expansion)}
