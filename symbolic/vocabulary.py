"""The words of the toolkit: methods, boundary conditions, MSCM variants, Δ methods, arithmetics.

One list per concept, shared by the CLI flags, the scene keys, the Python API and the JSON
records, with the older spellings accepted as aliases (a scene's ``right = "neumann"`` is the
boundary condition ``mixed``). Plain Python, so every layer and the CLI's start-up can import it.

Variant rules. MSCM has three discretizations (docs/discretization.md): ``text`` (eqs. 40–48),
``published`` (the one behind the m = 4 and 8 entries of Tables 1–2) and ``table3`` (below).
The rule ``paper`` picks ``text`` for m < 4 and ``published`` for m ≥ 4, so each table of the
paper is one command; the default stays ``text``. ``table3`` is the discretization behind the
MSCM m = 4 and 8 entries of Table 3 (a ≠ 1): the published left side, and on the right the
stress matched at b and b + 2h … b + δ with the displacement matched at b + h; the rule
``paper-table3`` picks it for m ≥ 4 and ``text`` below. Methods other than MSCM have no
variant: :func:`variant_for` returns None for them.
"""
from __future__ import annotations

from .errors import InputError

COUPLINGS = ("MDCM", "MSCM", "VHCM")
# PD: peridynamics on the whole bar (docs/discretization.md), the fine model a coupling approximates.
NONLOCAL = ("PD",)
METHODS = ("FDM",) + COUPLINGS + NONLOCAL
# Methods on one copy of the whole bar, without a patch: sizes (n, 0, 0).
WHOLE_BAR = ("FDM",) + NONLOCAL
REFERENCES = ("FDM", "PD")
BCS = ("mixed", "dirichlet")
BC_ALIASES = {"mixed": "mixed", "neumann": "mixed", "dirichlet": "dirichlet"}
VARIANTS = ("text", "published", "table3")
# (smallest m, variant), largest m first
VARIANT_RULES = {"paper": ((4, "published"), (1, "text")), "paper-table3": ((4, "table3"), (1, "text"))}
DELTA_METHODS = ("stable", "naive")
ARITHMETICS = ("float64", "exact", "mpmath")
DEFAULT_DPS = 50


def right_end(bc: str) -> str:
    """The scene word for a BC's right end: ``neumann`` (mixed) or ``dirichlet``."""
    return "neumann" if bc == "mixed" else "dirichlet"


def choose(value, allowed, field: str, aliases: dict | None = None) -> str:
    """``value`` if it is one of ``allowed`` (or an alias of one), else InputError naming ``field``."""
    text = value.strip() if isinstance(value, str) else value
    if aliases and text in aliases:
        return aliases[text]
    if text not in allowed:
        words = list(allowed) + [a for a in (aliases or {}) if a not in allowed]
        raise InputError(field, f"unknown value {value!r}; choose from {', '.join(words)}")
    return text


def method(value) -> str:
    return choose(value, METHODS, "method")


def bc(value) -> str:
    return choose(value, BCS, "bc", BC_ALIASES)


def variant(value) -> str:
    """A variant or the name of a variant rule (``paper``)."""
    return choose(value, VARIANTS + tuple(VARIANT_RULES), "variant")


def reference(value) -> str:
    """The model Δ is measured against: ``FDM`` (eq. 65) or ``PD`` (docs/discretization.md)."""
    return choose(value, REFERENCES, "reference")


def delta_method(value) -> str:
    return choose(value, DELTA_METHODS, "delta_method")


def variant_for(method_name: str, m: int, rule) -> str | None:
    """The MSCM variant used at this m under ``rule``; None for the methods without variants.

    ``rule`` is a variant, a rule name, or a tuple of (m or "default", variant) pairs.
    """
    if method_name != "MSCM":
        return None
    if isinstance(rule, tuple):
        table = dict(rule)
        rule = table.get(str(m), table.get("default", "text"))
    if rule in VARIANT_RULES:
        return next(v for smallest, v in VARIANT_RULES[rule] if m >= smallest)
    return rule


def arithmetic(text) -> tuple[str, int]:
    """'float64', 'exact' or 'mpmath:DIGITS' → (name, digits); digits 0 unless mpmath."""
    name, _, digits = str(text).strip().partition(":")
    if name not in ARITHMETICS or (digits and name != "mpmath"):
        raise InputError("arithmetic", f"must be float64, exact or mpmath:DIGITS, got {text!r}")
    if name != "mpmath":
        return name, 0
    if not digits:
        return name, DEFAULT_DPS
    if not (digits.isascii() and digits.isdigit() and len(digits) <= 5 and 15 <= int(digits) <= 10000):
        raise InputError("arithmetic", f"mpmath digits must be an integer in [15, 10000], got {digits!r}")
    return name, int(digits)


def arithmetic_name(name: str, dps: int) -> str:
    return f"mpmath:{dps}" if name == "mpmath" else name


def horizon_of(method_name: str) -> str:
    """The horizon profile of a method's modeling error: ``variable`` (eq. 26) for VHCM, ``pd`` (min(x, δ, ℓ − x)
    on the whole bar) for PD, else ``constant``."""
    return {"VHCM": "variable", "PD": "pd"}.get(method_name, "constant")


def structure(variant: str | None, m: int) -> str:
    """The rows a variant assembles at m: ``published`` is defined for m ≥ 4 and is the text
    structure for m < 4, as in the authors' m = 2 scripts (extensions §1); no variant is text."""
    if variant is None or (variant == "published" and m < 4):
        return "text"
    return variant
