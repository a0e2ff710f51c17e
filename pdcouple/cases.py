"""One combination (method, BC, δ, m, arithmetic) solved end to end: the core workflow.

:class:`Case` holds exact inputs; :func:`grid_sizes` checks them against the rules of section 5.1
and of the method's layout; :func:`kernel` finds the generated module (shipped, or generated into
the cache); :func:`solve_reference` solves the FDM reference (shared by all methods on one grid);
:func:`run_case` solves the coupled system, computes Δ (eq. 65), Δ_max (eq. 66) and the error
against the manufactured solution, and times each stage.
"""
from __future__ import annotations

import time
from contextlib import nullcontext
from dataclasses import dataclass, field, replace
from fractions import Fraction
from functools import lru_cache

import numpy as np

from numeric import assemble, load_kernel, shipped_kernel, solve
from numeric.delta import delta as delta_of, max_abs, signed_max
from symbolic.errors import InputError
from symbolic.layouts import BCS, METHODS, VARIANTS, build_layout, check_sizes
from symbolic.numbers import fraction_str

ARITHMETICS = ("float64", "exact", "mpmath")
MAX_UNKNOWNS = 20_000_000


@dataclass(frozen=True)
class Case:
    method: str
    bc: str
    length: Fraction
    a: Fraction
    b: Fraction
    delta: Fraction
    m: int
    solution: str
    E: Fraction = Fraction(1)
    variant: str = "text"
    arithmetic: str = "float64"
    dps: int = 50
    kappa_factor: Fraction = Fraction(1)

    @property
    def h(self) -> Fraction:
        return self.delta / self.m


def parse_arithmetic(text: str) -> tuple[str, int]:
    """'float64', 'exact' or 'mpmath:DIGITS' → (name, digits)."""
    name, _, digits = str(text).partition(":")
    if name not in ARITHMETICS or (digits and name != "mpmath"):
        raise InputError("--arithmetic", f"must be float64, exact or mpmath:DIGITS, got {text!r}")
    if name == "mpmath":
        if not digits:
            return name, 50
        if not digits.isdigit() or not 15 <= int(digits) <= 10000:
            raise InputError("--arithmetic", f"mpmath digits must be an integer in [15, 10000], got {digits!r}")
        return name, int(digits)
    return name, 0


def _on_grid(value: Fraction, h: Fraction, argument: str, name: str) -> int:
    ratio = value / h
    if ratio.denominator != 1:
        raise InputError(argument, f"{name} = {fraction_str(value)} must lie on the grid h = δ/m = {fraction_str(h)} "
                                   f"({name}/h = {fraction_str(ratio)} is not an integer)")
    return int(ratio)


def grid_sizes(case: Case) -> tuple[int, int, int]:
    """(n1, nd, n2) of eq. (30), after checking every rule the method's layout imposes."""
    if case.method not in METHODS:
        raise InputError("--method", f"unknown method {case.method!r}; choose from {', '.join(METHODS)}")
    if case.bc not in BCS:
        raise InputError("--bc", f"unknown boundary condition {case.bc!r}; choose from {', '.join(BCS)}")
    if case.variant not in VARIANTS:
        raise InputError("--variant", f"unknown variant {case.variant!r}; choose from {', '.join(VARIANTS)}")
    if case.m < 1:
        raise InputError("--m", f"m = δ/h must be an integer ≥ 1, got {case.m}")
    for value, argument in ((case.length, "--length"), (case.delta, "--delta"), (case.E, "--E")):
        if value <= 0:
            raise InputError(argument, f"must be positive, got {fraction_str(value)}")
    if not 0 < case.a < case.b < case.length:
        raise InputError("--a" if not 0 < case.a < case.length else "--b",
                         f"the interfaces must satisfy 0 < a < b < ℓ, got a = {fraction_str(case.a)}, "
                         f"b = {fraction_str(case.b)}, ℓ = {fraction_str(case.length)}")
    h = case.h
    n = _on_grid(case.length, h, "--delta", "ℓ")
    n1 = _on_grid(case.a, h, "--a", "a")
    nb = _on_grid(case.b, h, "--b", "b")
    if n + 1 > MAX_UNKNOWNS:
        raise InputError("--delta", f"the grid has {n + 1} nodes; the limit is {MAX_UNKNOWNS} (h = {fraction_str(h)})")
    if case.method != "FDM":
        if case.a < case.delta:
            raise InputError("--a", f"the overlap [a − δ, a] must lie in the bar: a = {fraction_str(case.a)} must be "
                                    f"≥ δ = {fraction_str(case.delta)} for {case.method}")
        if case.b > case.length - case.delta:
            raise InputError("--b", f"the overlap [b, b + δ] must lie in the bar: b = {fraction_str(case.b)} must be "
                                    f"≤ ℓ − δ = {fraction_str(case.length - case.delta)} for {case.method}")
    sizes = (n1, nb - n1, n - nb)
    if n < 3 and case.bc == "mixed":
        raise InputError("--delta", "the Neumann row needs at least 4 grid nodes (ℓ ≥ 3h)")
    check_sizes(build_layout(case.method, case.bc, case.m, case.variant), *sizes)
    return sizes


@lru_cache(maxsize=256)
def kernel(method: str, bc: str, m: int, variant: str = "text"):
    """The generated module: shipped under numeric/_generated, else generated into the cache."""
    module = shipped_kernel(method, bc, m, variant)
    if module is None:
        from symbolic.codegen import ensure_cached
        module = load_kernel(ensure_cached(method, bc, m, variant))
    return module


@lru_cache(maxsize=64)
def manufactured_solution(solution: str, E: Fraction):
    """The parsed manufactured solution with f_b and g (symbolic.manufactured), cached."""
    from symbolic.manufactured import manufactured
    return manufactured(solution, E)


def _precision(case: Case):
    if case.arithmetic != "mpmath":
        return nullcontext()
    import mpmath
    return mpmath.workdps(case.dps)


@dataclass
class Loads:
    """Nodes, f_b at the nodes, g, u(0), u(ℓ) and u at the nodes, in the case's arithmetic."""

    x: np.ndarray
    fb: np.ndarray
    g: object
    u0: object
    ul: object
    u: np.ndarray


def loads(case: Case, n: int) -> Loads:
    man = manufactured_solution(case.solution, case.E)
    nodes = [k * case.h for k in range(n + 1)] if case.arithmetic != "float64" else None
    if case.arithmetic == "float64":
        xs = np.arange(n + 1) * float(case.h)
        fu, ff, fd = man.numpy(man.u), man.numpy(man.fb), man.numpy(man.du)
        return Loads(xs, ff(xs), float(case.E) * float(fd(np.array([float(case.length)]))[0]),
                     float(fu(np.array([0.0]))[0]), float(fu(np.array([float(case.length)]))[0]), fu(xs))
    if case.arithmetic == "exact":
        fu, ff, fd = man.exact(man.u), man.exact(man.fb), man.exact(man.du)
        conv = lambda t: t
    else:
        import mpmath
        fu, ff, fd = man.mpmath(man.u), man.mpmath(man.fb), man.mpmath(man.du)
        conv = lambda t: mpmath.mpf(t.numerator) / t.denominator
    xs = np.array([conv(t) for t in nodes], dtype=object)
    L = conv(case.length)
    return Loads(xs, np.array([ff(t) for t in xs], dtype=object), conv(case.E) * fd(L), fu(conv(Fraction(0))), fu(L),
                 np.array([fu(t) for t in xs], dtype=object))


def _solve_method(case: Case, method: str, sizes, data: Loads, timings: dict, prefix: str = ""):
    mod = kernel(method, case.bc, case.m, case.variant)
    t0 = time.perf_counter()
    system = assemble(mod, *sizes, case.h, case.E, data.fb, data.g, data.u0, data.ul,
                      case.arithmetic, case.kappa_factor if method != "FDM" else 1)
    t1 = time.perf_counter()
    u = system.to_grid(solve(system))
    t2 = time.perf_counter()
    timings[prefix + "assemble"] = timings.get(prefix + "assemble", 0.0) + t1 - t0
    timings[prefix + "solve"] = timings.get(prefix + "solve", 0.0) + t2 - t1
    return system, u


@dataclass
class Reference:
    """The FDM solution on one grid (shared by all methods with the same grid, BC and data)."""

    sizes: tuple[int, int, int]
    loads: Loads
    u: np.ndarray
    timings: dict


def solve_reference(case: Case) -> Reference:
    sizes = grid_sizes(replace(case, method="FDM"))
    timings: dict = {}
    with _precision(case):
        t0 = time.perf_counter()
        data = loads(case, sum(sizes))
        timings["loads"] = time.perf_counter() - t0
        _, u = _solve_method(case, "FDM", sizes, data, timings)
    return Reference(sizes, data, u, timings)


@dataclass
class CaseResult:
    case: Case
    sizes: tuple[int, int, int]
    dofs: int
    x: np.ndarray
    u_cm: np.ndarray
    u_fdm: np.ndarray
    delta: np.ndarray
    delta_max: object
    index_at_max: int
    max_error: object
    timings: dict = field(default_factory=dict)

    @property
    def x_at_delta_max(self) -> Fraction:
        return self.index_at_max * self.case.h


def run_case(case: Case, reference: Reference | None = None) -> CaseResult:
    """Solve one case; ``reference`` (from :func:`solve_reference`) is reused when given."""
    start = time.perf_counter()
    sizes = grid_sizes(case)
    timings: dict = {}
    if reference is None:
        reference = solve_reference(case)
        timings.update({f"reference_{k}": v for k, v in reference.timings.items()})
    with _precision(case):
        system, u_cm = _solve_method(case, case.method, sizes, reference.loads, timings)
        t0 = time.perf_counter()
        d = delta_of(u_cm, reference.u)
        dmax, imax = signed_max(d)
        err = max_abs(u_cm - reference.loads.u)
        timings["delta"] = time.perf_counter() - t0
    timings["total"] = time.perf_counter() - start
    return CaseResult(case, sizes, system.size, reference.loads.x, u_cm, reference.u, d, dmax, imax, err, timings)
