"""Exact rational parameters: parse "1/8", "3", "0.125", "7/2" into ``fractions.Fraction``.

Parameters such as δ, a, b, ℓ and E stay exact rationals from the command line or scene file until
the numeric layer converts them. A decimal literal is read exactly ("0.1" is 1/10, not the binary
float nearest to it). This module does not import sympy.
"""
from __future__ import annotations

import math
import re
from fractions import Fraction

from .errors import InputError

# re.ASCII: only the digits 0-9 are digits (Python's int() would read "٤" as 4).
_RATIONAL = re.compile(r"^\s*([+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?)\s*(?:/\s*(\d+(?:\.\d*)?|\.\d+)\s*)?$",
                       re.ASCII)


def parse_rational(text, argument: str) -> Fraction:
    """Return ``text`` (a string, int or Fraction) as an exact Fraction, or raise InputError."""
    if isinstance(text, bool):
        raise InputError(argument, f"must be a rational number such as 1/8, got {text!r}")
    if isinstance(text, (int, Fraction)):
        return Fraction(text)
    if isinstance(text, float):
        if not math.isfinite(text):
            raise InputError(argument, f"must be a finite rational number, got {text!r}")
        return Fraction(str(text))
    if not isinstance(text, str):
        raise InputError(argument, f"must be a rational number such as 1/8, got {text!r}")
    match = _RATIONAL.match(text)
    if match is None or len(text) > 200:
        raise InputError(argument, f"must be a rational number such as 1/8 or 0.125, got {text!r}")
    num = Fraction(match.group(1))
    den = Fraction(match.group(2)) if match.group(2) is not None else Fraction(1)
    if den == 0:
        raise InputError(argument, f"division by zero in {text!r}")
    return num / den


def parse_positive(text, argument: str) -> Fraction:
    value = parse_rational(text, argument)
    if value <= 0:
        raise InputError(argument, f"must be positive, got {value}")
    return value


def parse_int(text, argument: str, minimum: int = 1, maximum: int | None = None) -> int:
    """An integer ≥ ``minimum`` (and ≤ ``maximum``), given as int or decimal string."""
    if isinstance(text, bool):
        raise InputError(argument, f"must be an integer, got {text!r}")
    if isinstance(text, int):
        value = text
    elif isinstance(text, str) and re.fullmatch(r"\s*[+-]?\d{1,9}\s*", text, re.ASCII):
        value = int(text)
    else:
        raise InputError(argument, f"must be an integer, got {text!r}")
    if value < minimum:
        raise InputError(argument, f"must be an integer ≥ {minimum}, got {value}")
    if maximum is not None and value > maximum:
        raise InputError(argument, f"must be an integer ≤ {maximum}, got {value}")
    return value


def split_list(text: str) -> list[str]:
    """Split a comma-separated CLI list, dropping empty items."""
    return [item.strip() for item in str(text).split(",") if item.strip()]


def fraction_str(value: Fraction) -> str:
    """Canonical exact string: "3", "-3/1024"."""
    value = Fraction(value)
    return str(value.numerator) if value.denominator == 1 else f"{value.numerator}/{value.denominator}"
