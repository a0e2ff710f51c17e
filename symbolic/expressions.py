"""Safe parsing of user expressions (manufactured solutions, body forces) into sympy.

``sympify``/``parse_expr`` evaluate Python, so user text never reaches them. A small
recursive-descent parser reads numbers (integers and exact decimals), the allowed symbols (``x`` by
default), ``pi``, ``e``, the arithmetic operators ``+ - * / ** ^``, parentheses and a whitelist of
functions, and builds the sympy expression directly. Anything else is rejected with an
``InputError`` naming the argument. Main entry point: :func:`parse_expression`.
"""
from __future__ import annotations

import re
from fractions import Fraction

import sympy as sp

from .errors import InputError

x = sp.Symbol("x", real=True)
delta = sp.Symbol("delta", positive=True)

FUNCTIONS = {
    "sin": sp.sin, "cos": sp.cos, "tan": sp.tan, "exp": sp.exp, "log": sp.log, "sqrt": sp.sqrt,
    "sinh": sp.sinh, "cosh": sp.cosh, "tanh": sp.tanh, "asin": sp.asin, "acos": sp.acos,
    "atan": sp.atan,
}
CONSTANTS = {"pi": sp.pi, "e": sp.E}
SYMBOLS = {"x": x, "delta": delta}

MAX_LENGTH = 2000
MAX_DEPTH = 60
MAX_EXPONENT = 64
MAX_DIGITS = 400

_SPACES = " \t\n\r\f\v"
# re.ASCII: \d and \w must not match other scripts' digits ("x**٤" is not x**4).
_TOKEN = re.compile(r"\s*(?:(?P<num>(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?)|(?P<name>[A-Za-z_]\w*)|(?P<op>\*\*|[-+*/^(),]))",
                    re.ASCII)


def _tokens(text: str, argument: str) -> list[tuple[str, str]]:
    out, pos = [], 0
    while pos < len(text):
        if text[pos:].strip(_SPACES) == "":
            break
        match = _TOKEN.match(text, pos)
        if match is None:
            raise InputError(argument, f"unexpected character {text[pos:].lstrip(_SPACES)[:1]!r} in {text!r}; "
                             "use numbers, x, + - * / ** ( ) and the functions " + ", ".join(sorted(FUNCTIONS)))
        kind = match.lastgroup
        out.append((kind, match.group(kind)))
        pos = match.end()
    return out


class _Parser:
    def __init__(self, text: str, argument: str, symbols: dict):
        self.text, self.argument, self.symbols = text, argument, symbols
        self.toks = _tokens(text, argument)
        self.pos = 0
        self.depth = 0

    def fail(self, why: str):
        raise InputError(self.argument, f"{why} in {self.text!r}")

    def peek(self):
        return self.toks[self.pos] if self.pos < len(self.toks) else (None, None)

    def take(self, value=None):
        tok = self.peek()
        if tok[0] is None or (value is not None and tok[1] != value):
            self.fail(f"expected {value!r}" if value else "unexpected end of expression")
        self.pos += 1
        return tok

    def parse(self):
        if not self.toks:
            self.fail("empty expression")
        result = self.expr()
        if self.pos != len(self.toks):
            self.fail(f"unexpected {self.peek()[1]!r}")
        return result

    def nested(self, method):
        self.depth += 1
        if self.depth > MAX_DEPTH:
            self.fail("expression nested too deeply")
        try:
            return method()
        finally:
            self.depth -= 1

    def expr(self):
        value = self.term()
        while self.peek()[1] in ("+", "-"):
            op = self.take()[1]
            rhs = self.term()
            value = value + rhs if op == "+" else value - rhs
        return value

    def term(self):
        value = self.unary()
        while self.peek()[1] in ("*", "/"):
            op = self.take()[1]
            rhs = self.unary()
            if op == "/" and rhs == 0:
                self.fail("division by zero")
            value = value * rhs if op == "*" else value / rhs
        return value

    def unary(self):
        if self.peek()[1] in ("+", "-"):
            op = self.take()[1]
            operand = self.nested(self.unary)
            return operand if op == "+" else -operand
        return self.power()

    def power(self):
        base = self.atom()
        if self.peek()[1] in ("**", "^"):
            self.take()
            exponent = self.nested(self.unary)
            if exponent.is_number and (not exponent.is_real or abs(exponent) > MAX_EXPONENT):
                self.fail(f"exponent {exponent} outside [-{MAX_EXPONENT}, {MAX_EXPONENT}]")
            if not exponent.is_number:
                self.fail("only numeric exponents are allowed")
            if base == 0 and exponent <= 0:
                self.fail("division by zero")
            if base.is_Rational and base != 0:
                digits = abs(exponent) * max(sp.log(abs(base.p), 10), sp.log(base.q, 10))
                if digits > MAX_DIGITS:
                    self.fail(f"number too large (more than {MAX_DIGITS} digits)")
            return base ** exponent
        return base

    def atom(self):
        kind, value = self.take()
        if kind == "num":
            mantissa, _, exp = value.lower().partition("e")
            if exp and abs(int(exp)) > MAX_DIGITS:
                self.fail(f"number {value!r} too large (more than {MAX_DIGITS} digits)")
            number = Fraction(value)
            return sp.Rational(number.numerator, number.denominator)
        if kind == "name":
            if value in FUNCTIONS:
                self.take("(")
                arg = self.nested(self.expr)
                self.take(")")
                return FUNCTIONS[value](arg)
            if value in CONSTANTS:
                return CONSTANTS[value]
            if value in self.symbols:
                return self.symbols[value]
            allowed = ", ".join(sorted(self.symbols))
            self.fail(f"unknown name {value!r} (allowed symbols: {allowed}; functions: "
                      + ", ".join(sorted(FUNCTIONS)) + ")")
        if value == "(":
            inner = self.nested(self.expr)
            self.take(")")
            return inner
        self.fail(f"unexpected {value!r}")


def parse_expression(text, argument: str = "--solution", symbols=("x",)) -> sp.Expr:
    """Parse ``text`` into a finite sympy expression in the given symbols, safely."""
    if not isinstance(text, str):
        raise InputError(argument, f"must be an expression string, got {text!r}")
    if len(text) > MAX_LENGTH:
        raise InputError(argument, f"expression longer than {MAX_LENGTH} characters")
    table = {name: SYMBOLS[name] for name in symbols}
    result = _Parser(text, argument, table).parse()
    result = sp.sympify(result)
    if result.has(sp.zoo, sp.oo, -sp.oo, sp.nan):
        raise InputError(argument, f"{text!r} is not finite (division by zero or infinity)")
    return result
