"""The modeling error v(x) of section 3.2, exactly, for any polynomial manufactured solution.

In Ω_δ = (a, b) the peridynamic operator with κ̄ = 2E/δ_v(x)² (eqs. 5, 9, 27, 28) applied to a
polynomial u is, exactly (:mod:`symbolic.taylor`), ``-E u'' - Σ_{k≥2} c_k E δ_v(x)^(2k-2) u^(2k)``
with c_k = 2/(k (2k)!). The modeling error v = (coupled solution) - u then solves the two-point
problem of eq. (16) with all terms of the expansion:

    -E v'' = Σ_{k≥2} c_k E δ_v(x)^(2k-2) u^(2k)(x) on (a, b),   -E v'' = 0 on (0, a) ∪ (b, ℓ),
    v, E v' continuous at a and b,   v(0) = 0,   v'(ℓ) = 0 (mixed) or v(ℓ) = 0 (dirichlet).

E cancels. The horizon profile is constant δ (MDCM, MSCM), eq. (26) (VHCM) or any piecewise-linear
profile, so v is piecewise polynomial; it is integrated exactly (:func:`solve_two_point`) and its
extrema are exact rationals or algebraic numbers, or closed forms in the symbol δ. Main entry
points: :func:`modeling_error` and, for the CLI, :func:`vmax_report`. Several patches (a_i, b_i)
(docs/discretization.md) add their sources, zero in between; the whole-bar model PD (docs/discretization.md) has the
source on all of [0, ℓ] with δ_v(x) = min(x, δ, ℓ - x) (``horizon='pd'``). :func:`discrete_prediction`
replaces c_k δ_v^(2k-2) by the PD stencil's modified equation minus the FD reference's
: what Δ_max of a discrete scheme tends to at fixed m.
"""
from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import sympy as sp

from .cost import MAX_VMAX_DEGREE, check_cost, polynomial
from .errors import InputError
from .expressions import delta, parse_expression, x
from .numbers import fraction_str, parse_rational
from .taylor import discrete_source_coefficient, pd_coefficient
from .vocabulary import BCS, COUPLINGS
from .extrema import Extremum, at_delta, best, sign_of, symbolic_best

_t = sp.Symbol("t", real=True)
_dv = sp.Symbol("delta_v", nonnegative=True)
HORIZONS = ("constant", "variable", "pd")


def relative_error(delta_max, v_max) -> float | None:
    """E_r = |Δ_max − v_max| / |v_max| (eq. 67) as a float; None when v_max = 0."""
    v = float(v_max)
    return abs(float(delta_max) - v) / abs(v) if v else None


@dataclass(frozen=True)
class HorizonProfile:
    """δ_v(x) on [a, b], linear between ``nodes`` ((a, δ_0), ..., (b, δ_n))."""

    name: str
    nodes: tuple[tuple[sp.Expr, sp.Expr], ...]

    def pieces(self) -> tuple[tuple[sp.Expr, sp.Expr, sp.Expr], ...]:
        out = []
        for (x0, d0), (x1, d1) in zip(self.nodes, self.nodes[1:]):
            out.append((x0, x1, sp.expand(d0 + (d1 - d0) * (x - x0) / (x1 - x0))))
        return tuple(out)


def constant_profile(a, b, d) -> HorizonProfile:
    return HorizonProfile("constant", ((a, d), (b, d)))


def variable_profile(a, b, d) -> HorizonProfile:
    """Eq. (26): x - a, then δ, then b - x; for 2δ ≥ b - a the tent min(x - a, b - x)."""
    if d.is_Symbol or 2 * d < b - a:
        return HorizonProfile("variable", ((a, 0 * d), (a + d, d), (b - d, d), (b, 0 * d)))
    return HorizonProfile("variable", ((a, 0), ((a + b) / 2, (b - a) / 2), (b, 0)))


def profile_from_points(points, a, b, length) -> HorizonProfile:
    """A user profile: (x_i, δ_i) pairs with x_0 = a < x_1 < ... < x_n = b and 0 ≤ δ_i."""
    try:
        nodes = tuple((_rational(p, "--profile"), _rational(q, "--profile")) for p, q in points)
    except (TypeError, ValueError):
        raise InputError("--profile", "must be a list of (x, delta_v) pairs") from None
    if len(nodes) < 2 or nodes[0][0] != a or nodes[-1][0] != b:
        raise InputError("--profile", f"nodes must start at a = {a} and end at b = {b}")
    if any(x1 <= x0 for (x0, _), (x1, _) in zip(nodes, nodes[1:])):
        raise InputError("--profile", "node positions must increase strictly")
    for xi, di in nodes:
        if di < 0 or xi - di < 0 or xi + di > length:
            raise InputError("--profile", f"need 0 ≤ δ_v and [x - δ_v, x + δ_v] inside [0, ℓ]; fails at x = {xi}")
    return HorizonProfile("profile", nodes)


def _rational(value, argument: str) -> sp.Rational:
    if isinstance(value, sp.Basic):
        if not value.is_Rational:
            raise InputError(argument, f"must be an exact rational number, got {value}")
        return value
    f = parse_rational(value, argument)
    return sp.Rational(f.numerator, f.denominator)


def pd_source(u: sp.Expr, profile: HorizonProfile, coefficient=None) -> tuple:
    """Pieces (lo, hi, s) of s/E = Σ_{k≥2} c_k δ_v^(2k-2) u^(2k) on the profile's pieces.

    ``coefficient(k, δ_v)`` replaces c_k δ_v^(2k-2) (used by :func:`discrete_prediction`); it must
    be a polynomial in δ_v. The sum is formed in polynomial arithmetic (``sympy.Poly``, powers of
    the linear δ_v(x) computed once), which is much faster than expanding expression trees for
    high degrees; u = 0 gives s = 0.
    """
    poly = sp.Poly(u, x)
    degree = max(poly.degree(), 0)
    coefficient = coefficient or (lambda k, dv: pd_coefficient(k) * dv ** (2 * k - 2))
    out = []
    for lo, hi, dv in profile.pieces():
        powers = [sp.Poly(1, x, domain=poly.domain)]
        for _ in range(max(degree - 2, 0)):
            powers.append(powers[-1] * sp.Poly(dv, x))
        s = sp.Poly(0, x, domain=poly.domain)
        for k in range(2, degree // 2 + 1):
            weight = sp.Poly(coefficient(k, _dv), _dv)
            factor = sum((c * powers[e] for (e,), c in weight.terms()), sp.Poly(0, x, domain=poly.domain))
            s = s + factor * poly.diff((x, 2 * k))
        out.append((lo, hi, sp.expand(s.as_expr())))
    return tuple(out)


def solve_two_point(source, length, bc: str) -> tuple:
    """Exact v on [0, ℓ] for -v'' = s (pieces (lo, hi, s) covering [a, b], 0 elsewhere).

    v(x) = C x - ∫_0^x (x - t) s(t) dt, with C = ∫ s (mixed: v'(ℓ) = 0) or
    C = ∫ (ℓ - t) s / ℓ (dirichlet: v(ℓ) = 0). Breakpoints may be symbolic (e.g. a + δ).
    """
    a, b = source[0][0], source[-1][1]
    pieces = ((sp.Integer(0), a, sp.Integer(0)),) + tuple(source) + ((b, length, sp.Integer(0)),)
    ints = []
    for lo, hi, s in pieces:
        poly = sp.Poly(s, x)
        s_int, ts_int = poly.integrate(), (poly * sp.Poly(x, x)).integrate()
        m0 = sp.expand(s_int.eval(hi) - s_int.eval(lo))
        m1 = sp.expand(ts_int.eval(hi) - ts_int.eval(lo))
        q = sp.Poly(x, x) * (s_int - s_int.eval(lo)) - (ts_int - ts_int.eval(lo))
        ints.append((m0, m1, q))
    total0 = sum(m0 for m0, _, _ in ints)
    total1 = sum(m1 for _, m1, _ in ints)
    slope = total0 if bc == "mixed" else total0 - total1 / length
    out, before = [], sp.Integer(0)
    for (lo, hi, _), (m0, m1, q) in zip(pieces, ints):
        out.append((lo, hi, sp.expand(slope * x - before - q.as_expr())))
        before = before + x * m0 - m1
    return tuple(out)


@dataclass(frozen=True)
class ModelingError:
    """v(x) of eqs. (16)-(19) generalized, with its exact extrema (see the module docstring)."""

    length: sp.Rational
    a: sp.Rational
    b: sp.Rational
    delta: sp.Expr
    bc: str
    horizon: str
    solution: sp.Expr
    source: tuple
    pieces: tuple
    v: sp.Piecewise
    maximum: Extremum
    minimum: Extremum
    valid_for: str
    probes: tuple = ()
    patches: tuple = ()      # the (a_i, b_i); () for the whole-bar PD model

    v_max = property(lambda self: self.maximum.value)
    x_max = property(lambda self: self.maximum.x)
    x_max_set = property(lambda self: self.maximum.where)
    v_min = property(lambda self: self.minimum.value)
    x_min = property(lambda self: self.minimum.x)
    x_min_set = property(lambda self: self.minimum.where)

    @property
    def extreme(self) -> Extremum:
        """The extremum of largest magnitude (the maximum on a tie), for δ → 0+ if symbolic."""
        probe = {delta: self.probes[-1]} if self.probes else {}
        bigger = sign_of(abs(self.v_max.subs(probe)) - abs(self.v_min.subs(probe)))
        return self.maximum if bigger >= 0 else self.minimum

    def at(self, point) -> sp.Expr:
        """v at an exact point of [0, ℓ]."""
        for lo, hi, v in self.pieces:
            if sign_of(sp.sympify(point) - hi) <= 0:
                return sp.expand(v.subs(x, point))
        raise ValueError(f"{point} outside [0, {self.length}]")


def parse_solution(solution, argument: str = "--solution") -> sp.Expr:
    """A polynomial in x with rational coefficients (a string is parsed safely), of degree at most
    :data:`symbolic.cost.MAX_VMAX_DEGREE` (checked on the tree before anything is expanded)."""
    u = parse_expression(solution, argument) if isinstance(solution, str) else sp.sympify(solution)
    if not u.free_symbols <= {x} or not u.is_polynomial(x):
        raise InputError(argument, f"must be a polynomial in x, got {u}")
    check_cost(u, argument, max_degree=MAX_VMAX_DEGREE, derivatives=0,
               purpose="for the closed-form modeling error v_max")
    poly = polynomial(u)
    if poly is None or poly.domain not in (sp.ZZ, sp.QQ):
        raise InputError(argument, f"coefficients must be exact rationals, got {u}")
    return poly.as_expr()


def _geometry(length, a, b, delta_value, bc, E):
    length, a, b = _rational(length, "--length"), _rational(a, "--a"), _rational(b, "--b")
    for ok, argument, rule in ((0 < a, "--a", f"must satisfy 0 < a, got {a}"),
                               (a < b, "--a", f"must satisfy a < b, got a = {a}, b = {b}"),
                               (b < length, "--b", f"must satisfy b < length, got b = {b}, length = {length}")):
        if not ok:
            raise InputError(argument, rule)
    return length, a, b, _delta_of(delta_value, bc, E)


def _delta_of(delta_value, bc, E):
    """δ (a positive rational or the symbol), after checking the boundary condition and E."""
    for ok, argument, rule in ((bc in BCS, "--bc", f"must be one of {', '.join(BCS)}, got {bc!r}"),
                               (_rational(E, "--E") > 0, "--E", f"must be positive, got {E}")):
        if not ok:
            raise InputError(argument, rule)
    if isinstance(delta_value, str) and delta_value.strip() == "delta" or delta_value == delta:
        d = delta
    else:
        d = _rational(delta_value, "--delta")
        if d <= 0:
            raise InputError("--delta", f"must be positive, got {d}")
    return d


def modeling_error(length, a, b, delta_value, solution, bc: str = "mixed", horizon="constant",
                   E=1, coefficient=None, name: str | None = None, patches=None) -> ModelingError:
    """v(x), v_max, x_max, v_min ... for the bar [0, ℓ] (eqs. 16-21, 70, 73-75 generalized).

    ``delta_value`` is an exact number or the symbol δ (closed form, assuming δ ≤ min(a, ℓ - b)
    for a constant horizon, 2δ ≤ b - a for eq. 26); ``horizon`` is 'constant', 'variable' or a
    list of (x, δ_v) pairs; E is checked but cancels. ``patches`` (a and b then None) or
    ``horizon='pd'`` go to :func:`modeling_error_patches`.
    """
    if patches is not None or horizon == "pd":
        if a is not None or b is not None:
            raise InputError("--patch", "give the patches (or the PD model) or a and b, not both")
        return modeling_error_patches(length, patches or (), delta_value, solution, bc, horizon, E, coefficient)
    length, a, b, d = _geometry(length, a, b, delta_value, bc, E)
    u = parse_solution(solution)
    if horizon == "constant":
        if d != delta and (d > a or d > length - b):
            raise InputError("--delta", f"the overlaps (a - δ, a), (b, b + δ) must lie in [0, ℓ]: "
                             f"need δ ≤ {min(a, length - b)}, got {d}")
        profile = constant_profile(a, b, d)
        valid = f"delta <= {sp.Min(a, length - b)}" if d == delta else "exact"
    elif horizon == "variable":
        profile = variable_profile(a, b, d)
        valid = f"delta <= {(b - a) / 2} (eq. 26: a + delta <= b - delta)" if d == delta else "exact"
    elif isinstance(horizon, HorizonProfile):
        profile = horizon
        valid = f"delta <= {(b - a) / 2}" if d == delta else "exact"
    elif isinstance(horizon, str):
        raise InputError("--horizon", f"must be one of {', '.join(HORIZONS)} or a list of points, got {horizon!r}")
    else:
        if d == delta:
            raise InputError("--delta", "a user profile needs numeric node values")
        profile, valid = profile_from_points(horizon, a, b, length), "exact"
    cap = sp.Min(a, length - b) if horizon == "constant" else (b - a) / 2
    return _solved(length, a, b, d, bc, name or profile.name, u, pd_source(u, profile, coefficient), valid, cap,
                   ((a, b),))


def _solved(length, a, b, d, bc, name, u, source, valid, cap, patches=()) -> ModelingError:
    """v from the source pieces, and its extrema (in closed form for the symbol δ ≤ ``cap``)."""
    pieces = tuple(p for p in solve_two_point(source, length, bc) if p[0] != p[1])
    v = sp.Piecewise(*[(piece, x <= hi) for lo, hi, piece in pieces])
    probes = ()
    if d == delta:
        probes = (cap / 8, cap / 1024)
        maximum, minimum = symbolic_best(pieces, 1, probes[1]), symbolic_best(pieces, -1, probes[1])
        check = at_delta(pieces, probes[0])
        agree = all(sign_of(e.value.subs(delta, probes[0]) - best(check, s)[0].value) == 0
                    for e, s in ((maximum, 1), (minimum, -1)))
        valid += (f"; extremum branch chosen as delta -> 0+ (at delta = {probes[1]}), "
                  f"{'confirmed' if agree else 'NOT the extremum'} at delta = {probes[0]}")
    else:
        (maximum, _), (minimum, _) = best(pieces, 1), best(pieces, -1)
    return ModelingError(length, a, b, d, bc, name, u, source, pieces, v, maximum, minimum, valid, probes,
                         patches)


def modeling_error_patches(length, patches, delta_value, solution, bc: str = "mixed", horizon="constant",
                           E=1, coefficient=None) -> ModelingError:
    """v(x) for several patches (a_i, b_i) (docs/discretization.md), or for the whole-bar PD model (§4).

    ``horizon`` 'constant' or 'variable' gives each patch its profile (δ, or eq. 26 on (a_i, b_i)); the
    source is the sum of the patches' sources, zero between them. ``horizon='pd'`` takes no patches:
    the source lies on [0, ℓ] with δ_v = min(x, δ, ℓ - x) (node horizon min(k, n - k, m) h).
    """
    if horizon not in HORIZONS:
        raise InputError("--horizon", f"must be one of {', '.join(HORIZONS)}, got {horizon!r}")
    length = _rational(length, "--length")
    if horizon == "pd":
        if patches:
            raise InputError("--patch", "the PD model covers the whole bar: give no patch")
        d, u = _delta_of(delta_value, bc, E), parse_solution(solution)
        if length <= 0 or d != delta and 2 * d > length:
            raise InputError("--delta", f"the PD model needs 0 < 2 delta <= length = {length}, got {d}")
        profile = HorizonProfile("pd", ((0 * length, 0 * d), (d, d), (length - d, d), (length, 0 * d)))
        valid = f"delta <= {length / 2}" if d == delta else "exact"
        return _solved(length, sp.Integer(0), length, d, bc, "pd", u, pd_source(u, profile, coefficient),
                       valid, length / 2)
    if not patches:
        raise InputError("--patch", "give at least one patch a:b")
    spans = []
    for item in patches:
        if isinstance(item, (str, bytes)) or len(item) != 2:
            raise InputError("--patch", f"each patch is a pair (a, b), got {item!r}")
        length, a, b, d = _geometry(length, item[0], item[1], delta_value, bc, E)
        if spans and a <= spans[-1][1]:
            raise InputError("--patch", f"patches must be ordered and apart: ({a}, {b}) starts by {spans[-1][1]}")
        spans.append((a, b))
    first, last = spans[0][0], spans[-1][1]
    if horizon == "constant" and d != delta and (d > first or d > length - last):
        raise InputError("--delta", f"the overlaps must lie in [0, ℓ]: need δ ≤ {min(first, length - last)}, got {d}")
    u, source = parse_solution(solution), []
    for i, (a, b) in enumerate(spans):
        profile = constant_profile(a, b, d) if horizon == "constant" else variable_profile(a, b, d)
        if i:
            source.append((spans[i - 1][1], a, sp.Integer(0)))
        source.extend(pd_source(u, profile, coefficient))
    cap = sp.Min(first, length - last) if horizon == "constant" else sp.Min(*[(b - a) / 2 for a, b in spans])
    valid = f"delta <= {cap}" if d == delta else "exact"
    return _solved(length, first, last, d, bc, horizon, u, tuple(source), valid, cap, tuple(spans))


def discrete_prediction(length, a, b, delta_value, m: int, solution, bc: str = "mixed",
                        method: str = "MDCM", E=1) -> ModelingError:
    """Leading behaviour of the discrete Δ(x) = u_CM - u_FDM at fixed m = δ/h.

    The source c_k δ_v^(2k-2) becomes h^(2k-2) (A_k(δ_v/h) - A_k(1)): the trapezoidal PD stencil's
    modified equation minus that of the FD reference (:func:`symbolic.taylor.pd_stencil_coefficient`).
    MDCM/MSCM use δ_v = δ; VHCM eq. (26) sampled at the nodes (node a + k h has horizon min(k, m) h),
    interpolated linearly with δ_v = h, i.e. no source, on [a, a + h] and [b - h, b] where the
    three-point Laplacian (q = 1) equals the FD reference. Interface rows contribute O(δ³), so
    Δ_max = (this v_max) + O(δ³); for k = 2 the factor is 1 - 1/m².
    """
    if method not in COUPLINGS:
        raise InputError("--method", f"must be one of {', '.join(COUPLINGS)}, got {method!r}")
    if not isinstance(m, int) or m < 1:
        raise InputError("--m", f"must be a positive integer, got {m!r}")
    d = delta if delta_value in (delta, "delta") else _rational(delta_value, "--delta")
    step, horizon = d / m, "constant"
    if method == "VHCM":
        a_, b_ = _rational(a, "--a"), _rational(b, "--b")
        if d != delta and 2 * d > b_ - a_:
            raise InputError("--delta", f"VHCM needs 2 delta <= b - a = {b_ - a_}")
        nodes = ((a_, step), (a_ + step, step), (a_ + d, d), (b_ - d, d), (b_ - step, step), (b_, step))
        horizon = HorizonProfile("variable", tuple(p for i, p in enumerate(nodes) if m > 1 or i in (0, 5)))
    return modeling_error(length, a, b, delta_value, solution, bc, horizon, E,
                          coefficient=lambda k, dv: discrete_source_coefficient(k, dv, step),
                          name=f"{method} m={m} (discrete prediction)")


def relative_error_limit(m: int) -> sp.Rational:
    """lim_{δ→0} E_r at fixed m for every method when the δ² part of v_max is nonzero: 1/m²."""
    return sp.Rational(1, m * m)


def exact_str(value) -> str:
    value = sp.sympify(value)
    return fraction_str(Fraction(int(value.p), int(value.q))) if value.is_Rational else sp.sstr(value)


def _float(value):
    value = sp.sympify(value)
    return None if value.free_symbols else float(value)


def _set_floats(where: sp.Set):
    parts = where.args if isinstance(where, sp.Union) else (where,)
    out = []
    for part in parts:
        if isinstance(part, sp.Interval):
            out.append([_float(part.start), _float(part.end)])
        else:
            out.extend([_float(r), _float(r)] for r in part)
    return out


def vmax_report(length, a, b, delta_value, solution, bc: str = "mixed", horizon="constant", E=1,
                patches=None) -> dict:
    """The ``pdcouple vmax`` JSON (exact strings, floats); a, b: outer ends of the patches, 0 and ℓ for PD."""
    me = modeling_error(length, a, b, delta_value, solution, bc, horizon, E, patches=patches)
    ext = me.extreme
    report = {"bc": me.bc, "horizon": me.horizon, "length": exact_str(me.length), "a": exact_str(me.a),
              "b": exact_str(me.b), "delta": exact_str(me.delta), "E": exact_str(_rational(E, "--E")),
              "solution": sp.sstr(me.solution)}
    for label, e in (("max", me.maximum), ("min", me.minimum), ("extreme", ext)):
        report.update({f"v_{label}": exact_str(e.value), f"v_{label}_float": _float(e.value),
                       f"x_{label}": exact_str(e.x), f"x_{label}_float": _float(e.x),
                       f"x_{label}_set": sp.sstr(e.where), f"x_{label}_set_float": _set_floats(e.where)})
    report["v"] = sp.sstr(me.v)
    report["source"] = sp.sstr(sp.Piecewise((0, x < me.a), *[(s, x <= hi) for lo, hi, s in me.source], (0, True)))
    report["valid_for"] = me.valid_for
    if len(me.patches) > 1:
        report["patches"] = [[exact_str(pa), exact_str(pb)] for pa, pb in me.patches]
    return report
