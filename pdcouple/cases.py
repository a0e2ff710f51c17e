"""One combination (method, BC, δ, m, arithmetic) solved end to end: the core workflow.

:class:`Case` holds exact inputs; :func:`grid_sizes` checks them against the rules of section 5.1
and of the method's layout; :func:`kernel` finds the generated module (shipped, or generated into
the cache); :func:`solve_reference` solves the FDM reference (shared by all methods on one grid);
:func:`run_case` solves the coupled system, computes Δ (eq. 65), Δ_max (eq. 66) and the error
against the manufactured solution, and times each stage.

In float64 Δ is computed by default by the cancellation-safe path of :mod:`numeric.delta`
(``Case.delta_method = "stable"``): the FDM reference is refined to double-double accuracy and the
coupled solution is solved for its correction D = U − P u_FDM, so Δ keeps its relative accuracy
even when it is 1e-7 of u (docs/stability.md). ``delta_method = "naive"`` keeps the plain float
solve and subtraction for comparison. Exact and mpmath arithmetic subtract directly.

Size guard: :func:`max_unknowns` (env ``PDCOUPLE_MAX_UNKNOWNS``, default :data:`MAX_UNKNOWNS`;
``PDCOUPLE_MAX_EXACT_UNKNOWNS`` for exact/mpmath, default :data:`MAX_EXACT_UNKNOWNS`) and
:func:`check_unknowns` refuse a system before anything is allocated.
"""
from __future__ import annotations

import os
import time
from contextlib import nullcontext
from dataclasses import dataclass, field, replace
from fractions import Fraction
from functools import lru_cache

import numpy as np

from pdcouple.numeric import assemble, load_kernel, shipped_kernel, solve
from pdcouple.numeric import delta as stable
from pdcouple.numeric.solve import SegmentedLU, uses_segmented
from pdcouple.numeric.delta import DELTA_METHODS, delta as delta_of, max_abs, signed_max
from pdcouple.symbolic.errors import InputError
from pdcouple.symbolic.layouts import build_layout, check_sizes, dof_count
from pdcouple.symbolic.numbers import fraction_str

ARITHMETICS = ("float64", "exact", "mpmath")
FLOAT_RANGE = (1e-150, 1e150)   # E, δ, ℓ: E/h² and its products stay finite and normal in float64
MAX_UNKNOWNS = 20_000_000
MAX_EXACT_UNKNOWNS = 200_000
LIMIT_VARIABLES = {"float64": "PDCOUPLE_MAX_UNKNOWNS", "exact": "PDCOUPLE_MAX_EXACT_UNKNOWNS",
                   "mpmath": "PDCOUPLE_MAX_EXACT_UNKNOWNS"}


def max_unknowns(arithmetic: str = "float64", environ=None) -> int:
    """The largest system :func:`check_unknowns` accepts, read from the environment each call.

    float64 uses ``PDCOUPLE_MAX_UNKNOWNS`` (default :data:`MAX_UNKNOWNS`); exact and mpmath use
    ``PDCOUPLE_MAX_EXACT_UNKNOWNS`` (default :data:`MAX_EXACT_UNKNOWNS`, the rational elimination
    grows faster than linearly with N).
    """
    environ = os.environ if environ is None else environ
    variable = LIMIT_VARIABLES.get(arithmetic, "PDCOUPLE_MAX_UNKNOWNS")
    default = MAX_UNKNOWNS if variable == "PDCOUPLE_MAX_UNKNOWNS" else MAX_EXACT_UNKNOWNS
    text = environ.get(variable)
    if text is None or not text.strip():
        return default
    text = text.strip().replace("_", "")
    if not text.isdigit() or int(text) < 1:
        raise InputError(variable, f"must be a positive integer number of unknowns, got {environ.get(variable)!r}")
    return int(text)


def check_unknowns(unknowns: int, arithmetic: str = "float64", limit: int | None = None,
                   argument: str = "--delta", what: str = "") -> None:
    """Raise InputError when a system of ``unknowns`` unknowns exceeds the limit (see :func:`max_unknowns`)."""
    limit = max_unknowns(arithmetic) if limit is None else limit
    if unknowns > limit:
        variable = LIMIT_VARIABLES.get(arithmetic, "PDCOUPLE_MAX_UNKNOWNS")
        raise InputError(argument, f"{what + ' ' if what else ''}the system would have {unknowns} unknowns, more than "
                                   f"the limit of {limit} for {arithmetic} arithmetic (raise it with {variable}=N, "
                                   f"or use a larger δ or smaller m)")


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
    delta_method: str = "stable"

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
    """(n1, nd, n2) of eq. (30), after checking every rule the method's layout imposes.

    ``build_layout`` checks the method, BC, variant and m; ``check_sizes`` the rules derived from
    the layout (symbolic.layouts.size_rules).
    """
    layout = build_layout(case.method, case.bc, case.m, case.variant)
    if case.delta_method not in DELTA_METHODS:
        raise InputError("--delta-method", f"unknown value {case.delta_method!r}; choose from {', '.join(DELTA_METHODS)}")
    low, high = (Fraction(bound) for bound in FLOAT_RANGE)
    for value, argument in ((case.length, "--length"), (case.delta, "--delta"), (case.E, "--E")):
        if value <= 0:
            raise InputError(argument, f"must be positive, got {fraction_str(value)}")
        if case.arithmetic == "float64" and not low <= value <= high:
            shown = fraction_str(value) if len(fraction_str(value)) <= 40 else ("≈ 0" if value < low else "too large")
            raise InputError(argument, f"must lie in [{FLOAT_RANGE[0]:g}, {FLOAT_RANGE[1]:g}] for float64 arithmetic, "
                                       f"got {shown} (use --arithmetic exact or mpmath:50)")
    if not 0 < case.a < case.b < case.length:
        raise InputError("--a" if not 0 < case.a < case.length else "--b",
                         f"the interfaces must satisfy 0 < a < b < ℓ, got a = {fraction_str(case.a)}, "
                         f"b = {fraction_str(case.b)}, ℓ = {fraction_str(case.length)}")
    h = case.h
    n = _on_grid(case.length, h, "--delta", "ℓ")
    n1 = _on_grid(case.a, h, "--a", "a")
    nb = _on_grid(case.b, h, "--b", "b")
    check_unknowns(n + 1, case.arithmetic, what=f"h = {fraction_str(h)}:")
    if case.method != "FDM":
        if case.a < case.delta:
            raise InputError("--a", f"the overlap [a − δ, a] must lie in the bar: a = {fraction_str(case.a)} must be "
                                    f"≥ δ = {fraction_str(case.delta)} for {case.method}")
        if case.b > case.length - case.delta:
            raise InputError("--b", f"the overlap [b, b + δ] must lie in the bar: b = {fraction_str(case.b)} must be "
                                    f"≤ ℓ − δ = {fraction_str(case.length - case.delta)} for {case.method}")
    sizes = (n1, nb - n1, n - nb)
    check_sizes(layout, *sizes)
    check_unknowns(dof_count(layout, *sizes), case.arithmetic, what=f"{case.method} with h = {fraction_str(h)}:")
    return sizes


@lru_cache(maxsize=256)
def kernel(method: str, bc: str, m: int, variant: str = "text"):
    """The generated module: shipped under numeric/_generated, else generated into the cache."""
    module = shipped_kernel(method, bc, m, variant)
    if module is None:
        from pdcouple.symbolic.codegen import ensure_cached
        module = load_kernel(ensure_cached(method, bc, m, variant))
    return module


@lru_cache(maxsize=64)
def manufactured_solution(solution: str, E: Fraction):
    """The parsed manufactured solution with f_b and g (symbolic.manufactured), cached.

    Failures inside sympy on extreme literals (e.g. ``1e99999``: Python's limit on integer string
    conversion) and complex-valued solutions (``sqrt(-1)*x``) become one InputError.
    """
    from pdcouple.symbolic.manufactured import manufactured
    try:
        man = manufactured(solution, E)
        complex_valued = man.u.has(_imaginary_unit())
    except InputError:
        raise
    except (ValueError, OverflowError, RecursionError, MemoryError) as exc:
        raise InputError("--solution", f"cannot be handled: {type(exc).__name__}: {str(exc)[:120]}") from None
    if complex_valued:
        raise InputError("--solution", f"{solution!r} is complex-valued; the displacement must be real")
    return man


def _imaginary_unit():
    import sympy
    return sympy.I


def _finite_loads(case: Case, data: "Loads") -> "Loads":
    """Refuse data that are not finite real numbers at the nodes (e.g. 1/x at 0, exp(1000 x))."""
    if case.arithmetic == "float64":
        values = np.concatenate((data.fb, data.u, [data.g, data.u0, data.ul]))
        bad = ~np.isfinite(values)
        if bad.any():
            raise InputError("--solution", f"{case.solution!r} gives non-finite values in float64 at "
                                           f"{int(bad.sum())} of the nodes or boundary data (try mpmath:50 or another solution)")
        return data
    import mpmath
    for value in (*data.fb, *data.u, data.g, data.u0, data.ul):
        if case.arithmetic == "mpmath" and not (isinstance(value, mpmath.mpf) and mpmath.isfinite(value)):
            raise InputError("--solution", f"{case.solution!r} is not a finite real number at every node ({value})")
    return data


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
    """f_b, g, u(0), u(ℓ) and u at the nodes, checked finite (:func:`_finite_loads`)."""
    try:
        with np.errstate(all="ignore"):
            return _finite_loads(case, _loads(case, n))
    except (ZeroDivisionError, OverflowError, ValueError, TypeError) as exc:
        if isinstance(exc, InputError):
            raise
        detail = f": {str(exc)[:120]}" if str(exc) else ""
        raise InputError("--solution", f"{case.solution!r} cannot be evaluated at the nodes "
                                       f"({type(exc).__name__}{detail})") from None


def _loads(case: Case, n: int) -> Loads:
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


def _solve_method(case: Case, method: str, sizes, data: Loads, timings: dict, prefix: str = "", factors=None,
                  need_solution: bool = True):
    """Assemble and solve. With ``factors`` (a list), in float64, ``(lu, x)`` is appended to it: the
    float LU factors used (``numeric.solve.SegmentedLU``, the solver of ``solve_banded_segmented``;
    None for small or tridiagonal systems, which go to ``solve``) and the solution in the unknowns'
    order, for reuse by the refinement of the stable Δ; the solution is the same as
    ``solve(system)``'s. ``need_solution=False`` (with factors) only factors when it can: the
    stable Δ recomputes u_CM from u_FDM + Δ; the returned grid solution is then None."""
    mod = kernel(method, case.bc, case.m, case.variant)
    t0 = time.perf_counter()
    system = assemble(mod, *sizes, case.h, case.E, data.fb, data.g, data.u0, data.ul,
                      case.arithmetic, case.kappa_factor if method != "FDM" else 1)
    t1 = time.perf_counter()
    lu = x = None
    if factors is not None and case.arithmetic == "float64" and uses_segmented(system.ab, system.lower, system.upper):
        lu = SegmentedLU(system.ab, system.lower, system.upper)
        x = lu.solve(system.rhs) if need_solution else None
    else:
        x = solve(system)
    if factors is not None:
        factors.append((lu, x))
    u = system.to_grid(x) if x is not None else None
    t2 = time.perf_counter()
    timings[prefix + "assemble"] = timings.get(prefix + "assemble", 0.0) + t1 - t0
    timings[prefix + "solve"] = timings.get(prefix + "solve", 0.0) + t2 - t1
    return system, u


class Reference:
    """The FDM solution on one grid (shared by all methods with the same grid, BC and data).

    In float64 ``u`` is the refined solution (double-double ``u + u_lo`` solves the FDM system with
    its exact coefficients to ~1e-25 relative, :func:`numeric.delta.refine`); ``u_naive`` is the
    plain float64 solve, kept for the naive Δ. In exact/mpmath arithmetic ``u_lo``/``u_naive`` are None.

    The refinement is lazy: :func:`solve_reference` only solves in float64, and the first access to
    ``u``, ``u_lo``, ``u_dd`` or ``refinement`` refines (``timings["refine"]``), so the naive Δ
    never pays for it.
    """

    def __init__(self, sizes, loads, u, timings, u_lo=None, u_naive=None, refinement=None, refine=None):
        self.sizes, self.loads, self.timings = sizes, loads, timings
        self._u, self._u_lo, self.u_naive, self._refinement = u, u_lo, u_naive, refinement
        self._refine = refine

    @property
    def refined(self) -> bool:
        return self._refine is None

    def ensure_refined(self) -> float:
        """Run the pending refinement; returns the seconds it took (0 when already done)."""
        if self._refine is None:
            return 0.0
        t0 = time.perf_counter()
        self._u, self._u_lo, self._refinement = self._refine()
        self._refine = None
        elapsed = time.perf_counter() - t0
        self.timings["refine"] = elapsed
        return elapsed

    @property
    def u(self) -> np.ndarray:
        self.ensure_refined()
        return self._u

    @property
    def u_lo(self) -> np.ndarray | None:
        self.ensure_refined()
        return self._u_lo

    @property
    def refinement(self) -> dict | None:
        self.ensure_refined()
        return self._refinement

    @property
    def u_dd(self) -> tuple[np.ndarray, np.ndarray]:
        return self.u, self.u_lo if self.u_lo is not None else np.zeros(len(self.u))

    def __repr__(self) -> str:
        return f"Reference(sizes={self.sizes}, refined={self.refined})"


def _load_vector_dd(mod, sizes, data: Loads):
    return stable.dd_rhs(mod, *sizes, data.fb, data.g, data.u0, data.ul)


def solve_reference(case: Case) -> Reference:
    sizes = grid_sizes(replace(case, method="FDM"))
    timings: dict = {}
    with _precision(case):
        t0 = time.perf_counter()
        data = loads(case, sum(sizes))
        timings["loads"] = time.perf_counter() - t0
        factors = [] if case.arithmetic == "float64" else None
        system, u = _solve_method(case, "FDM", sizes, data, timings, factors=factors)
    if case.arithmetic != "float64":
        return Reference(sizes, data, u, timings)
    h, E = case.h, case.E
    lu, x0 = factors[0]

    def refine():
        ref = stable.refined_solve(system.kernel, *sizes, h, E, E, system.ab,
                                   _load_vector_dd(system.kernel, sizes, data), lu=lu, x0=x0,
                                   tol=stable.REFERENCE_TOL, overwrite_ab=True, estimate_noise=True)
        hi, lo = stable.two_sum(system.to_grid(ref.hi), system.to_grid(ref.lo))
        return hi, lo, ref.info()

    return Reference(sizes, data, u, timings, None, u, None, refine)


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
    refinement: dict | None = None

    @property
    def x_at_delta_max(self) -> Fraction:
        return self.index_at_max * self.case.h


def _stable_delta(case: Case, sizes, system, reference: Reference, timings: dict, lu=None):
    """Δ by the correction D = U − P u_FDM (numeric.delta.stable_delta), and u_CM = u_FDM + Δ.
    ``run_case`` has refined the reference before the coupled system was assembled."""
    t0 = time.perf_counter()
    if reference.u_lo is None:
        raise ValueError("the reference was not refined: solve it with solve_reference in float64")
    d, ref = stable.stable_delta(system.kernel, sizes, case.h, case.E, case.E * case.kappa_factor, system.ab,
                                 _load_vector_dd(system.kernel, sizes, reference.loads),   # freed inside
                                 reference.u_dd, lu=lu, overwrite_ab=True,
                                 reference_error=reference.refinement["error"])
    timings["refine"] = time.perf_counter() - t0
    info = ref.info()
    info["reference"] = reference.refinement
    return d, reference.u + (reference.u_lo + d), info


def run_case(case: Case, reference: Reference | None = None) -> CaseResult:
    """Solve one case; ``reference`` (from :func:`solve_reference`) is reused when given.

    float64 with ``delta_method = "stable"`` (the default) computes Δ cancellation-safe; the
    result's ``refinement`` records the iterations and ``converged`` of both refinements.
    """
    start = time.perf_counter()
    sizes = grid_sizes(case)
    timings: dict = {}
    if reference is None:
        reference = solve_reference(case)
        timings.update({f"reference_{k}": v for k, v in reference.timings.items()})
    info = None
    with _precision(case):
        stable_path = case.arithmetic == "float64" and case.delta_method != "naive"
        factors = [] if stable_path else None
        if stable_path:                 # the lazy reference refinement, as its own stage; first, so
            pending = reference.ensure_refined()    # the FDM band and factors are freed before the
            if pending:                             # coupled ones are allocated (peak memory)
                timings["reference_refine"] = timings.get("reference_refine", 0.0) + pending
        system, u_cm = _solve_method(case, case.method, sizes, reference.loads, timings, factors=factors,
                                     need_solution=not stable_path)
        u_fdm = None
        t0 = time.perf_counter()
        if case.arithmetic != "float64":
            d = delta_of(u_cm, reference.u)
        elif case.delta_method == "naive":
            u_fdm = reference.u_naive if reference.u_naive is not None else reference.u
            d = delta_of(u_cm, u_fdm)
        else:
            d, u_cm, info = _stable_delta(case, sizes, system, reference, timings, lu=factors[0][0])
        dmax, imax = signed_max(d)
        err = max_abs(u_cm - reference.loads.u)
        timings["delta"] = time.perf_counter() - t0
    timings["total"] = time.perf_counter() - start
    return CaseResult(case, sizes, system.size, reference.loads.x, u_cm, reference.u if u_fdm is None else u_fdm, d, dmax, imax, err, timings,
                      info)
