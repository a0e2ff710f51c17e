"""The one table of ``pdcouple solve``'s options: flag, model field, help, default, parser.

Each entry parses a raw string (or a sequence) into the exact value the problem model takes
(:mod:`pdcouple.model`), raising ``InputError`` that names the model field; the CLI words it as
the flag. The argparse parser and the scene built from the flags both come from this table.
Plain Python (no numpy, scipy or sympy), so ``pdcouple --help`` starts fast.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from pdcouple.symbolic import vocabulary as words
from pdcouple.symbolic.errors import InputError
from pdcouple.symbolic.numbers import parse_int, parse_positive, parse_rational, split_list


def _items(text, name: str) -> list:
    items = split_list(text) if isinstance(text, str) else list(text)
    if not items:
        raise InputError(name, "needs at least one value")
    return items


def _methods(text):
    return list(dict.fromkeys(words.method(item) for item in _items(text, "method")))


def _deltas(text):
    return list(dict.fromkeys(parse_positive(item, "delta") for item in _items(text, "delta")))


def _patch(text) -> tuple:
    """``A:B`` → (a, b), exact."""
    parts = str(text).split(":")
    if len(parts) != 2:
        raise InputError("patches", f"a patch is written A:B, e.g. 1/2:1, got {text!r}")
    return tuple(parse_rational(part.strip(), "patches") for part in parts)


def _patches(items):
    return [_patch(item) for item in ([items] if isinstance(items, str) else items)]


def _ms(text):
    return list(dict.fromkeys(parse_int(item, "m", minimum=1, maximum=4096) for item in _items(text, "m")))


@dataclass(frozen=True)
class Option:
    flag: str
    field: str
    help: str
    default: object
    parse: Callable
    repeat: bool = False


SOLVE_OPTIONS = (
    Option("--method", "method", "comma-separated methods: " + ", ".join(words.METHODS), "MDCM,MSCM,VHCM", _methods),
    Option("--bc", "bc", "boundary conditions: mixed (alias neumann) or dirichlet", "mixed", words.bc),
    Option("--solution", "solution", "manufactured solution u(x), e.g. 'x**4' (default x**4 unless --load is given)",
           None, lambda t: t),
    Option("--load", "body_force", "a given body force f_b(x) instead of a solution (u(0) = 0, u(ℓ) = 0 or the "
           "traction at ℓ; no exact solution, so no errors against one)", None, lambda t: t),
    Option("--traction", "traction", "traction g at ℓ of the mixed problem with --load (default 0)", None,
           lambda t: parse_rational(t, "traction")),
    Option("--length", "length", "bar length ℓ (exact: 3, 7/2 or 3.5)", "3", lambda t: parse_positive(t, "length")),
    Option("--a", "a", "left interface a of the nonlocal patch", "1", lambda t: parse_rational(t, "a")),
    Option("--b", "b", "right interface b of the nonlocal patch", "2", lambda t: parse_rational(t, "b")),
    Option("--patch", "patches", "a nonlocal patch A:B, e.g. 1/2:1; repeat for several (docs/discretization.md), instead of "
           "--a/--b", None, _patches, repeat=True),
    Option("--delta", "delta", "comma-separated horizons δ, e.g. 1/8,1/16", "1/8", _deltas),
    Option("--m", "m", "comma-separated ratios m = δ/h", "2", _ms),
    Option("--E", "E", "modulus of elasticity: a positive rational or an expression E(x), e.g. '1 + x/4'", "1",
           lambda t: t),
    Option("--variant", "variant", "MSCM discretization: text, published, or paper (text for m < 4, published "
           "for m ≥ 4, as the paper's tables)", "text", words.variant),
    Option("--arithmetic", "arithmetic", "float64, exact or mpmath:DIGITS", "float64", lambda t: t),
    Option("--reference", "reference", "what Δ is measured against: FDM (the local model, eq. 65) or PD (the "
           "whole-bar peridynamic model of the same δ and m)", "FDM", words.reference),
    Option("--delta-method", "delta_method", "float64 Δ: stable (correction solve with refinement) or naive "
           "(subtract two solves)", "stable", words.delta_method),
)


def parse_options(values: dict) -> dict:
    """{field: parsed value} from {field: raw string} (defaults filled in)."""
    out = {}
    several = values.get("patches") is not None
    if several and (values.get("a") is not None or values.get("b") is not None):
        raise InputError("patches", "give the patches (--patch) or a and b (--a/--b), not both")
    for opt in SOLVE_OPTIONS:
        raw = values.get(opt.field) if values.get(opt.field) is not None else opt.default
        if several and opt.field in ("a", "b"):
            raw = None
        out[opt.field] = None if raw is None else opt.parse(raw)
    return out
