"""Reading a scene file: the TOML text, and the checker that words every rule it breaks.

:func:`read` parses the file (UTF-8 TOML; a file nested too deeply is refused, not a
``RecursionError``); :class:`Checker` turns each violated rule into one
:class:`~pdcouple.symbolic.errors.InputError` reading ``FILE: [section] key = value RULE`` and checks
the value types the schema of :mod:`pdcouple.scenes` uses.
"""
from __future__ import annotations

import tomllib
from fractions import Fraction
from pathlib import Path

from pdcouple.symbolic.errors import InputError
from pdcouple.symbolic.numbers import parse_rational


def show(value) -> str:
    if isinstance(value, list):
        return "[" + ", ".join(show(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k} = {show(v)}" for k, v in value.items()) + "}"
    if isinstance(value, bool):
        return str(value).lower()
    return str(value)


class Checker:
    """Turns rule violations into InputError('FILE', '[section] key = value RULE')."""

    def __init__(self, path: str):
        self.name = Path(path).name

    def fail(self, section: str, key: str, value, rule: str):
        where = f"[{section}] " if section else ""
        shown = f" = {show(value)}" if value is not None else ""
        raise InputError(self.name, f"{where}{key}{shown} {rule}")

    def rational(self, section, key, value) -> Fraction:
        if isinstance(value, float):
            self.fail(section, key, value, "must be an exact rational written as a string, e.g. \"1/8\" "
                                           "(TOML floats are rejected: they are binary approximations)")
        if not isinstance(value, (str, int)) or isinstance(value, bool):
            self.fail(section, key, value, "must be a rational number such as \"1/8\" or an integer")
        try:
            return parse_rational(value, key)
        except InputError as exc:
            self.fail(section, key, value, exc.rule)

    def integer(self, section, key, value) -> int:
        if not isinstance(value, int) or isinstance(value, bool):
            self.fail(section, key, value, "must be a TOML integer such as 2")
        if not 1 <= value <= 4096:
            self.fail(section, key, value, "must be an integer in [1, 4096]")
        return value

    def listed(self, section, key, value, item, strict: bool = False):
        if strict and not isinstance(value, list):
            self.fail(section, key, value, f"must be a list, e.g. {key} = [{show(value)!r}]".replace("'", '"'))
        items = value if isinstance(value, list) else [value]
        if not items:
            self.fail(section, key, value, "needs at least one value")
        return [item(section, key, v) for v in items]

    def choice(self, section, key, value, allowed) -> str:
        if not isinstance(value, str) or value not in allowed:
            self.fail(section, key, value, f"must be one of {', '.join(allowed)}")
        return value


def read(path: str) -> dict:
    name = Path(path).name
    try:
        text = Path(path).read_bytes().decode("utf-8")
    except OSError as exc:
        raise InputError(name, f"cannot read the scene file: {exc.strerror}") from None
    except UnicodeDecodeError:
        raise InputError(name, "the scene file must be UTF-8 text") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(name, f"is not valid TOML: {exc}") from None
    except RecursionError:
        raise InputError(name, "is nested too deeply to be a scene file (arrays or tables within each other)") from None
