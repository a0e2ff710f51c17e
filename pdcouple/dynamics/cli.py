"""The ``pdcouple dispersion`` and ``pdcouple reflect`` commands (docs/dynamics.md).

``dispersion --operator fd|pd|pd-continuous --m 4 [--json]`` prints one JSON object: ω(θ), the
group and phase velocities, ω_max, the θ where it is reached and the explicit step limit
Δt ≤ 2/ω_max (:mod:`pdcouple.symbolic.dispersion`), exact strings beside floats for the given
E, ρ and h.

``reflect --method MDCM,MSCM,VHCM [--variant ...] --m 4 --delta 1/4 --width 1 --theta LIST``
prints one JSON line per (method, variant, θ) with r, t, R, T and R + T − 1
(:mod:`pdcouple.dynamics.reflection`). θ are expressions without symbols (``pi/4``), parsed
safely and checked to lie in (0, π) exactly. Bad input raises InputError naming the flag.
Entry points: :func:`add_dispersion_arguments`, :func:`run_dispersion`,
:func:`add_reflect_arguments`, :func:`run_reflect`.
"""
from __future__ import annotations

import json

from pdcouple.symbolic.errors import InputError

FLAGS = {"rho": "--rho", "theta": "--theta", "width": "--width", "operator": "--operator", "h": "--h",
         "m": "--m", "delta": "--delta", "method": "--method", "variant": "--variant", "E": "--E",
         "arithmetic": "--arithmetic"}


def _flagged(exc: InputError) -> InputError:
    return InputError(FLAGS.get(exc.argument, exc.argument), exc.rule)


def add_dispersion_arguments(parser) -> None:
    parser.add_argument("--operator", default="pd", help="fd, pd (trapezoidal stencil, eq. 36) or pd-continuous "
                                                         "(eq. 5) (default pd)")
    parser.add_argument("--m", default="4", help="m = δ/h (default 4; fd does not depend on it)")
    parser.add_argument("--E", default="1", help="Young's modulus for the float values (default 1)")
    parser.add_argument("--rho", default="1", help="density ρ for the float values (default 1)")
    parser.add_argument("--h", default="1", help="grid spacing h for the float values (default 1)")
    parser.add_argument("--json", action="store_true", help="print one JSON object (default: text)")


def _positive(text, name: str):
    from pdcouple.symbolic.numbers import parse_positive
    return parse_positive(text, name)


def dispersion_record(operator: str, m, E="1", rho="1", h="1") -> dict:
    """The JSON object of ``pdcouple dispersion`` (module docstring)."""
    import sympy as sp
    from pdcouple.model import MAX_M
    from pdcouple.symbolic import dispersion as disp
    from pdcouple.symbolic.numbers import parse_int
    values = {disp.E: _positive(E, "E"), disp.rho: _positive(rho, "rho"), disp.h: _positive(h, "h")}
    if operator not in disp.OPERATORS:
        raise InputError("operator", f"unknown operator {operator!r}; choose from {', '.join(disp.OPERATORS)}")
    m_value = None if operator == "fd" else parse_int(m, "m", 1, min(MAX_M, 512))
    d = disp.dispersion(operator, m_value)
    subs = {k: sp.Rational(v.numerator, v.denominator) for k, v in values.items()}

    def number(expr):
        return None if expr is None else float(expr.subs(subs))

    record = {"operator": operator, "m": m_value, "E": str(E), "rho": str(rho), "h": str(h),
              "omega_squared": f"rho*omega**2*h**2/E = {sp.sstr(d.omega2)}",
              "omega": sp.sstr(d.omega), "group_velocity": sp.sstr(d.group_velocity),
              "phase_velocity": sp.sstr(d.phase_velocity),
              "omega_max": None if d.omega_max is None else sp.sstr(d.omega_max),
              "omega_max_value": number(d.omega_max),
              "theta_max": None if d.theta_max is None else sp.sstr(d.theta_max),
              "theta_max_value": number(d.theta_max),
              "dt_max": None if d.dt_max is None else sp.sstr(d.dt_max), "dt_max_value": number(d.dt_max),
              "closed_form": d.closed_form,
              "zero_group_velocity_theta": [sp.sstr(s) for s in d.stationary],
              "zero_group_velocity_theta_value": [float(s) for s in d.stationary],
              "bounded": d.omega_max2 is not None}
    if operator == "pd":
        theta_c = disp.cutoff(m_value)
        record.update(cutoff_theta=sp.sstr(theta_c), cutoff_theta_value=float(theta_c))
    return record


def run_dispersion(args) -> int:
    try:
        record = dispersion_record(args.operator, args.m, args.E, args.rho, args.h)
    except InputError as exc:
        raise _flagged(exc) from None
    if args.json:
        print(json.dumps(record, allow_nan=False))
    else:
        print("\n".join(f"{k}: {v}" for k, v in record.items()))
    return 0


def add_reflect_arguments(parser) -> None:
    parser.add_argument("--method", default="MDCM,MSCM,VHCM", help="couplings, comma-separated (default all)")
    parser.add_argument("--variant", default="text", help="MSCM variant or rule: text, published, table3, paper, "
                                                          "paper-table3; comma-separated for several (default text)")
    parser.add_argument("--m", default="4", help="m = δ/h (default 4)")
    parser.add_argument("--delta", default="1/4", help="horizon δ, exact (default 1/4); h = δ/m")
    parser.add_argument("--width", default="1", help="patch width W, a multiple of h (default 1); patch [0, W]")
    parser.add_argument("--theta", default="pi/16,pi/4,pi/2", help="wavenumbers θ = k h in (0, π), "
                                                                   "comma-separated expressions (default pi/16,pi/4,pi/2)")
    parser.add_argument("--E", default="1", help="Young's modulus (default 1)")
    parser.add_argument("--rho", default="1", help="density ρ > 0 (default 1)")
    parser.add_argument("--arithmetic", default="float64", help="float64 or mpmath:DIGITS (default float64)")
    parser.add_argument("--json", action="store_true", help="one JSON object per (method, θ) (default: a table)")


def parse_theta(text: str):
    """A θ expression without symbols, exactly inside (0, π): (sympy value, float)."""
    import sympy as sp
    from pdcouple.symbolic.expressions import parse_expression
    expr = parse_expression(text, "theta", symbols=())
    if not expr.is_real or expr.free_symbols:
        raise InputError("theta", f"θ = {text!r} must be a real number such as pi/4")
    inside = sp.Gt(expr, 0), sp.Lt(expr, sp.pi)
    if not all(isinstance(b, sp.logic.boolalg.BooleanAtom) and bool(b) for b in inside):
        raise InputError("theta", f"the wavenumber θ = k h must lie in (0, π), got {text!r}")
    return expr, float(expr)


def reflect_records(methods: str, variant: str, m, delta, width, thetas: str, E="1", rho="1",
                    arithmetic="float64") -> list[dict]:
    """One record per (method, variant, θ) (module docstring)."""
    from pdcouple.model import MAX_M
    from pdcouple.symbolic import vocabulary as words
    from pdcouple.symbolic.codegen import check_generation
    from pdcouple.symbolic.numbers import fraction_str, parse_int, parse_rational, split_list
    from .reflection import COUPLINGS, scattering, window_sizes
    names = [words.method(v) for v in split_list(methods)] or ["MDCM", "MSCM", "VHCM"]
    if any(n not in COUPLINGS for n in names):
        raise InputError("method", f"reflection needs couplings ({', '.join(COUPLINGS)}), got {methods!r}")
    rules = [words.variant(v) for v in split_list(variant)] or ["text"]
    m = parse_int(m, "m", 1, MAX_M)
    delta, width, E = _positive(delta, "delta"), _positive(width, "width"), _positive(E, "E")
    rho = parse_rational(rho, "rho")
    if rho <= 0:
        raise InputError("rho", f"the density ρ must be positive, got {fraction_str(rho)}")
    name, dps = words.arithmetic(arithmetic)
    if name == "exact":
        raise InputError("arithmetic", "reflection needs float64 or mpmath:DIGITS (e^{iθk} is not rational)")
    parsed = [parse_theta(t) for t in split_list(thetas)]
    if not parsed:
        raise InputError("theta", "give at least one wavenumber θ in (0, π)")
    combos = []
    for method in names:
        check_generation(method, m, "m")
        variants = list(dict.fromkeys(words.variant_for(method, m, r) for r in rules))
        combos += [(method, v) for v in variants]
    for method, v in combos:
        _check_window(method, m, v, delta, width, name, dps, window_sizes)
    records = []
    for method, v in combos:
        for expr, value in parsed:
            if name == "float64":
                theta = value
            else:
                theta = _mp_theta(expr)
            records.append(scattering(method, m, delta, width, theta, variant=v, E=E, rho=rho,
                                      arithmetic=name, dps=dps).record())
    return records


def _check_window(method, m, variant, delta, width, arithmetic, dps, window_sizes) -> None:
    """Size rules, and the unknown and time limits of :mod:`pdcouple.limits`, before any solve."""
    from pdcouple.limits import check_cost, check_unknowns
    n1, nw, n2 = window_sizes(method, m, variant, delta, width)
    unknowns = n1 + nw + n2 + 4 * m + 6
    check_unknowns(unknowns, arithmetic, argument="width", what=f"the window of {method} with W/h = {nw}:")
    if arithmetic == "mpmath":
        check_cost(method, unknowns, nw + 2 * m + 1, m, "mpmath", dps, argument="width",
                   what=f"{method}, W/h = {nw}:")


def _mp_theta(expr):
    import mpmath
    import sympy as sp
    f = sp.lambdify((), expr, "mpmath")

    def at(dps):
        with mpmath.workdps(dps + 10):
            value = f()
        return +mpmath.mpf(value)
    return at


def run_reflect(args) -> int:
    try:
        records = reflect_records(args.method, args.variant, args.m, args.delta, args.width, args.theta,
                                  args.E, args.rho, args.arithmetic)
    except InputError as exc:
        raise _flagged(exc) from None
    if args.json:
        for record in records:
            print(json.dumps(record, allow_nan=False))
        return 0
    print("| method | variant | θ | ω | R | T | R + T − 1 |")
    print("|---|---|---|---|---|---|---|")
    for r in records:
        print(f"| {r['method']} | {r['variant'] or ''} | {r['theta']:.6g} | {r['omega']:.6g} | {r['R']:.6e} | "
              f"{r['T']:.6e} | {r['balance']:.3e} |")
    return 0
