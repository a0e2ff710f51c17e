"""The one table of ``pdcouple solve``'s options: name, help, default, parser.

Each entry parses a raw string (or a sequence) into the exact value the cases use, raising
``InputError`` that names the argument; the argparse parser and the solve report are built from
it. Scene files have their own schema, checked against TOML types (:mod:`pdcouple.scenes`).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from pdcouple.symbolic.errors import InputError
from pdcouple.symbolic.layouts import BCS, METHODS, VARIANTS
from pdcouple.symbolic.numbers import parse_int, parse_positive, parse_rational, split_list

from .cases import DELTA_METHODS, parse_arithmetic


def _choices(name: str, allowed: tuple[str, ...]):
    def parse(text):
        items = split_list(text) if isinstance(text, str) else list(text)
        if not items:
            raise InputError(name, f"needs at least one of {', '.join(allowed)}")
        for item in items:
            if item not in allowed:
                raise InputError(name, f"unknown value {item!r}; choose from {', '.join(allowed)}")
        return items
    return parse


def _one_of(name: str, allowed: tuple[str, ...]):
    def parse(text):
        if text not in allowed:
            raise InputError(name, f"unknown value {text!r}; choose from {', '.join(allowed)}")
        return text
    return parse


def _list(name: str, parse_item):
    """A comma-separated list (or a sequence), each item parsed by ``parse_item(item, name)``."""
    def parse(text):
        items = split_list(text) if isinstance(text, str) else list(text)
        if not items:
            raise InputError(name, "needs at least one value")
        return [parse_item(item, name) for item in items]
    return parse


def _ratio(item, name):
    return parse_int(item, name, minimum=1, maximum=4096)


@dataclass(frozen=True)
class Option:
    name: str
    help: str
    default: object
    parse: Callable


SOLVE_OPTIONS = (
    Option("--method", "comma-separated methods: " + ", ".join(METHODS), "MDCM,MSCM,VHCM", _choices("--method", METHODS)),
    Option("--bc", "boundary conditions: " + " or ".join(BCS), "mixed", _one_of("--bc", BCS)),
    Option("--solution", "manufactured solution u(x), e.g. 'x**4'", "x**4", lambda t: t),
    Option("--length", "bar length ℓ (exact rational)", "3", lambda t: parse_positive(t, "--length")),
    Option("--a", "left interface a", "1", lambda t: parse_rational(t, "--a")),
    Option("--b", "right interface b", "2", lambda t: parse_rational(t, "--b")),
    Option("--delta", "comma-separated horizons δ, e.g. 1/8,1/16", "1/8", _list("--delta", parse_positive)),
    Option("--m", "comma-separated ratios m = δ/h", "2", _list("--m", _ratio)),
    Option("--E", "modulus of elasticity", "1", lambda t: parse_positive(t, "--E")),
    Option("--variant", "MSCM discretization: text or published", "text", _one_of("--variant", VARIANTS)),
    Option("--arithmetic", "float64, exact or mpmath:DIGITS", "float64", parse_arithmetic),
    Option("--delta-method", "float64 Δ: stable (correction solve with refinement) or naive (subtract two solves)",
           "stable", _one_of("--delta-method", DELTA_METHODS)),
)
