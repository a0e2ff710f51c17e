"""Exact Taylor expansions of the peridynamic operators and of the discrete stencils.

Everything is derived by integrating (or summing) the Taylor series of u term by term; nothing is
copied from the paper, so its misprints show up as failing identities (docs/modeling-error.md):

* :func:`pd_continuous` — the integral of eq. (5) with κ = 2E/δ² (eq. 9):
  ``E Σ_{k≥1} c_k δ^(2k-2) u^(2k)`` with the general coefficient :func:`pd_coefficient`
  ``c_k = 2/(k (2k)!)`` (1, 1/24, 1/1080, 1/80640, ...). Eqs. (6)-(7) print u''' where u'''' is
  meant; eq. (8) is right.
* :func:`stress` — the stress integrals σ± of eq. (10) under several readings, and the
  corrected eq. (11): ``σ - Eδ²/24 u'''`` (eq. 11 without its stray factor δ/2), which is exact up
  to quartics.
* :func:`stencil_expansion` — the modified equation of any :class:`symbolic.stencils.Stencil`
  in h, or in δ with h = δ/m; :func:`pd_stencil_coefficient` gives the trapezoidal PD stencil's
  coefficients as polynomials in the node horizon q (Faulhaber), used for the discrete prediction
  of ``symbolic.modeling_error``.
* :func:`expansion_of` / :data:`OPERATORS` — one table of named operators for ``pdcouple taylor``;
  an :class:`Expansion` renders itself as text.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import sympy as sp

from .expressions import delta, x
from .stencils import Stencil, central_second, h, one_sided_first, pd_trapezoid, u

E = sp.Symbol("E", positive=True)
_xi, _eta, _zeta, _q = sp.symbols("xi eta zeta q", real=True)


def derivative(k: int) -> sp.Expr:
    """u^(k)(x) as a sympy object (u(x) for k = 0)."""
    return u(x) if k == 0 else sp.Derivative(u(x), (x, k))


@dataclass(frozen=True)
class Expansion:
    """``lhs = Σ coefficient_k u^(k)(x) + O(variable**remainder)``; terms are (k, coefficient)."""

    lhs: str
    terms: tuple[tuple[int, sp.Expr], ...]
    variable: sp.Symbol
    remainder: int

    @property
    def expr(self) -> sp.Expr:
        return sp.Add(*[c * derivative(k) for k, c in self.terms])

    def coefficient(self, k: int) -> sp.Expr:
        return dict(self.terms).get(k, sp.Integer(0))

    def __str__(self) -> str:
        parts = []
        for k, c in self.terms:
            name = "u" + "'" * k if k <= 4 else f"u^({k})"
            text = name if c == 1 else f"-{name}" if c == -1 else f"{sp.sstr(c)}*{name}"
            if parts and not text.startswith("-"):
                text = "+ " + text
            elif parts:
                text = "- " + text[1:]
            parts.append(text)
        body = " ".join(parts) if parts else "0"
        return f"{self.lhs} = {body} + O({sp.sstr(self.variable ** self.remainder)})"


def coefficients(expr: sp.Expr) -> dict[int, sp.Expr]:
    """Split Σ c_k u^(k)(x) into {k: c_k}, whatever symbol the derivatives are taken in."""
    out: dict[int, sp.Expr] = {}
    for term in sp.Add.make_args(sp.expand(expr)):
        ders = [f for f in term.atoms(sp.Derivative) if f.expr.func == u]
        funcs = [f for f in term.atoms(sp.Function) if f.func == u]
        if ders:
            (d,) = ders
            k, base = d.derivative_count, d
        elif funcs:
            k, base = 0, funcs[0]
        else:
            raise ValueError(f"term {term} does not contain u")
        out[k] = out.get(k, sp.Integer(0)) + term / base
    return {k: sp.factor(c) for k, c in sorted(out.items()) if c != 0}


def _expansion(lhs: str, coeffs: dict[int, sp.Expr], variable: sp.Symbol, order: int) -> Expansion:
    """Keep the terms whose power of ``variable`` is ≤ order; the remainder is the next power."""
    kept, rest = [], []
    for k, c in sorted(coeffs.items()):
        power = sp.degree(sp.numer(sp.together(c)), variable) - sp.degree(sp.denom(sp.together(c)), variable)
        (kept if power <= order else rest).append((k, c, power))
    remainder = min((p for *_, p in rest), default=order + 1)
    return Expansion(lhs, tuple((k, c) for k, c, _ in kept), variable, remainder)


@lru_cache(maxsize=None)
def pd_coefficient(k: int) -> sp.Rational:
    """c_k of ∫κ(u(y)-u(x))/|y-x|dy = E Σ c_k δ^(2k-2) u^(2k), κ = 2E/δ² (eqs. 5, 9).

    Derived: ∫_{-δ}^{δ} κ ξ^(2k)/((2k)! |ξ|) dξ = 2κ δ^(2k)/((2k) (2k)!), so c_k = 2/(k (2k)!).
    """
    if k < 1:
        raise ValueError("k ≥ 1")
    return sp.Rational(2, k * sp.factorial(2 * k))


@lru_cache(maxsize=None)
def pd_continuous(order: int, kappa: sp.Expr | None = None) -> Expansion:
    """Eq. (5)'s integral with the Taylor series (6) integrated term by term, up to δ**order."""
    kappa = 2 * E / delta ** 2 if kappa is None else kappa
    coeffs = {}
    for n in range(1, order + 5):
        moment = sp.integrate(_xi ** (n - 1), (_xi, 0, delta)) - sp.integrate(_xi ** (n - 1), (_xi, -delta, 0))
        c = sp.expand(kappa * moment / sp.factorial(n))
        if c != 0:
            coeffs[n] = c
    return _expansion("∫κ(u(y)-u(x))/|y-x|dy", coeffs, delta, order)


def _divided(n: int) -> sp.Expr:
    """(η^n - ζ^n)/(η - ζ), a polynomial."""
    return sp.Add(*[_eta ** i * _zeta ** (n - 1 - i) for i in range(n)])


STRESS_READINGS = {
    # name: (z range, inner limits (lo, hi) as functions of ζ, overall sign, description)
    "plus": ((-delta, 0), lambda z: (0, z + delta), 1, "eq. (10), sigma+: z in (x-d, x), y in (x, z+d)"),
    "minus": ((0, delta), lambda z: (z - delta, 0), -1,
              "sigma- as meant: z in (x, x+d), y in (z-d, x), kappa (u(z)-u(y))/|z-y|"),
    "minus-printed": ((-delta, 0), lambda z: (0, z - delta), 1, "eq. (10) as printed: y from x to z-d"),
}


@lru_cache(maxsize=None)
def stress(reading: str, order: int, corrected: bool = False) -> Expansion:
    """σ±(u)(x) of eq. (10) expanded to δ**order; ``corrected`` subtracts κδ⁴/48 u''' (eq. 11).

    Readings (:data:`STRESS_READINGS`): ``plus`` gives E Σ c_k δ^(2k-2) u^(2k-1) (same c_k as
    eq. 5; no δ³ term at all); ``minus`` is σ- as meant (bonds from z > x to y < x), identical to
    σ+; ``minus-printed`` takes eq. (10)'s upper limit z - δ literally and has an -Eδ u'' term.
    """
    if reading not in STRESS_READINGS:
        raise ValueError(f"unknown reading {reading!r}; choose from {sorted(STRESS_READINGS)}")
    (z_lo, z_hi), limits, sign, _ = STRESS_READINGS[reading]
    kappa = 2 * E / delta ** 2
    coeffs = {}
    for n in range(1, order + 4):
        lo, hi = limits(_zeta)
        inner = _oriented_side(n, sp.sympify(lo), sp.sympify(hi), z_lo, z_hi)
        c = sp.expand(sign * kappa * sp.integrate(sp.expand(inner), (_zeta, z_lo, z_hi)) / sp.factorial(n))
        if c != 0:
            coeffs[n] = c
    if corrected:
        coeffs[3] = sp.expand(coeffs.get(3, 0) - kappa * delta ** 4 / 48)
        coeffs = {k: c for k, c in coeffs.items() if c != 0}
    name = {"plus": "sigma+", "minus": "sigma-", "minus-printed": "sigma-(printed)"}[reading]
    return _expansion(name + (" - kappa*delta**4/48*u'''" if corrected else ""), coeffs, delta, order)


def _oriented_side(n: int, lo: sp.Expr, hi: sp.Expr, z_lo: sp.Expr, z_hi: sp.Expr) -> sp.Expr:
    """∫_lo^hi (η^n - ζ^n)/|η - ζ| dη for ζ in (z_lo, z_hi); each limit stays on one side of ζ there.

    sign(η - ζ) (Q(η) - Q(ζ)), Q an antiderivative of the divided difference, is an antiderivative
    of the integrand that is continuous at η = ζ, so the oriented integral is exact.
    """
    big_q = sp.integrate(_divided(n), _eta)
    mid = (z_lo + z_hi) / 2

    def antiderivative(y):
        side = sp.sign((y - _zeta).subs(_zeta, mid).subs(delta, 1))
        return side * (big_q.subs(_eta, y) - big_q.subs(_eta, _zeta))
    return antiderivative(hi) - antiderivative(lo)


def stencil_expansion(stencil: Stencil, order: int, m: int | None = None) -> Expansion:
    """Modified equation of a stencil: in h, or in δ with h = δ/m when m is given."""
    coeffs = coefficients(stencil.expansion(order + 2 * stencil.derivative + 2))
    variable = h
    if m is not None:
        coeffs = {k: sp.expand(c.subs(h, delta / m)) for k, c in coeffs.items()}
        variable = delta
    return _expansion(f"{stencil.name}[u]", coeffs, variable, order)


@lru_cache(maxsize=None)
def trapezoid_power_sum(p: int) -> sp.Expr:
    """S_p(q) = Σ_{j<q} j^p + q^p/2 as a polynomial in q (Faulhaber)."""
    j = sp.Symbol("j", integer=True, positive=True)
    return sp.expand(sp.summation(j ** p, (j, 1, _q)) - _q ** p / 2)


@lru_cache(maxsize=None)
def pd_stencil_coefficient(k: int) -> sp.Expr:
    """A_k(q): the PD trapezoid stencil with horizon q h is Σ_k A_k(q) h^(2k-2) u^(2k).

    A_k(q) = 4 S_{2k-1}(q) / ((2k)! q²), a polynomial in q; A_1 = 1, A_2 = (q² + 1)/24, and
    A_k(1) = 2/(2k)! is the central second difference.
    """
    return sp.expand(sp.cancel(4 * trapezoid_power_sum(2 * k - 1) / (sp.factorial(2 * k) * _q ** 2)))


def discrete_source_coefficient(k: int, horizon: sp.Expr, step: sp.Expr) -> sp.Expr:
    """h^(2k-2) (A_k(δ_v/h) - A_k(1)): PD stencil minus FD reference, per u^(2k), in δ_v and h."""
    poly = sp.Poly(pd_stencil_coefficient(k) - pd_stencil_coefficient(k).subs(_q, 1), _q)
    return sp.expand(sum(c * horizon ** e * step ** (2 * k - 2 - e) for (e,), c in poly.terms()))


OPERATORS = {
    "pd-continuous": "eq. (5) with kappa = 2E/delta^2 (eq. 9)",
    "sigma-plus": "stress sigma+ of eq. (10)",
    "sigma-minus": "stress sigma- of eq. (10), as meant (mirror of sigma+)",
    "sigma-minus-printed": "stress sigma- of eq. (10) with its limits read literally",
    "sigma-corrected": "eq. (11) corrected: sigma+ - kappa delta^4/48 u'''",
    "central-second": "central second difference (eqs. 34, 38)",
    "forward": "one-sided third-order first derivative, forward (eqs. 43, 61)",
    "backward": "one-sided third-order first derivative, backward (eqs. 39, 45, 62)",
    "pd-stencil": "trapezoidal PD stencil with horizon delta = m h (eq. 36 for m = 2); needs m",
    "vhcm-node": "VHCM node stencil with horizon q h (eqs. 54-56); needs horizon_nodes",
}


def resolve(name: str, m: int | None) -> str:
    """``pd`` names the stencil when m is given, the continuous operator otherwise."""
    if name == "pd":
        return "pd-stencil" if m is not None else "pd-continuous"
    return name


def expansion_of(name: str, order: int, m: int | None = None, horizon_nodes: int | None = None,
                 in_delta: bool | None = None) -> Expansion:
    """The expansion of a named operator of :data:`OPERATORS` up to (small parameter)**order."""
    name = resolve(name, m)
    if name == "pd-continuous":
        return pd_continuous(order)
    if name.startswith("sigma"):
        reading = {"sigma-plus": "plus", "sigma-minus": "minus", "sigma-minus-printed": "minus-printed",
                   "sigma-corrected": "plus"}.get(name)
        if reading is None:
            raise ValueError(f"unknown operator {name!r}")
        return stress(reading, order, corrected=name == "sigma-corrected")
    stencils = {"central-second": central_second, "forward": lambda: one_sided_first("forward"),
                "backward": lambda: one_sided_first("backward")}
    if name in stencils:
        return stencil_expansion(stencils[name](), order, m if in_delta else None)
    if name == "pd-stencil":
        if m is None:
            raise ValueError("pd-stencil needs m")
        return stencil_expansion(pd_trapezoid(m), order, None if in_delta is False else m)
    if name == "vhcm-node":
        if horizon_nodes is None:
            raise ValueError("vhcm-node needs horizon_nodes")
        return stencil_expansion(pd_trapezoid(horizon_nodes), order, horizon_nodes if in_delta else None)
    raise ValueError(f"unknown operator {name!r}; choose from {sorted(OPERATORS)}")


def render(name: str, order: int, **options) -> str:
    """Text for ``pdcouple taylor``: the operator's description and its expansion."""
    name = resolve(name, options.get("m"))
    return describe(name, expansion_of(name, order, **options))


def describe(name: str, expansion: Expansion) -> str:
    """``name: description`` and the expansion, the text :func:`render` prints (``name`` resolved)."""
    return f"{name}: {OPERATORS.get(name, name)}\n{expansion}"
