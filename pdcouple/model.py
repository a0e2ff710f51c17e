"""The problem model: what is solved, how it is discretized, and in which arithmetic.

Three small frozen, keyword-only dataclasses, built by every front end (CLI flags, scene files,
the Python API) from its own input and checked here, in one place each:

* :class:`Problem` — the bar [0, ℓ], its modulus E (a positive rational, or an expression E(x)
  positive and finite on the closed bar, docs/discretization.md), the manufactured solution u(x) (f_b =
  −(E u′)′ and g = E(ℓ) u′(ℓ) follow, eqs. 1–3) or instead a given body force f_b(x) with the
  traction g (mixed) and u(0) = 0, u(ℓ) = 0 (docs/discretization.md; then no exact solution exists), the
  boundary conditions (``mixed``: u(0) given and the
  traction at ℓ; ``dirichlet``: u(0) and u(ℓ) given) and the nonlocal patches (a, b) where
  peridynamics is wanted: one patch as in the paper, or several (docs/discretization.md), each coupled as
  the single patch, by the kernel of P patches (``symbolic.layouts``, sizes (n1, nd1, ng1, …, n2)).
* :class:`Discretization` — the method (FDM, MDCM, MSCM, VHCM), the MSCM variant (None for the
  other methods), the horizon δ, m = δ/h and the κ scaling of section 6.3.
* :class:`SolverOptions` — float64, exact or mpmath arithmetic, the Δ method in float64, and the
  reference Δ is measured against: the FDM solution (eq. 65) or the whole-bar PD one (docs/discretization.md).

Every value inside is exact (``fractions.Fraction``). Errors are
:class:`~pdcouple.symbolic.errors.InputError` naming the *field* (``a``, ``delta``, ``method``, …);
each front end words the field its own way (:mod:`pdcouple.vocabulary`).

:func:`geometry` checks a (problem, discretization, options) triple against section 5.1 (grid,
overlaps, the gaps between patches) and the size rules of the method's layout, and returns the sizes
(n1, nd, n2) of eq. (30), or (n1, nd1, ng1, nd2, …, n2) for several patches.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction
from functools import lru_cache

from pdcouple.symbolic import vocabulary as words
from pdcouple.symbolic.errors import InputError
from pdcouple.symbolic.numbers import fraction_str, parse_int, parse_positive, parse_rational

FLOAT_RANGE = (1e-150, 1e150)   # E, δ, ℓ: E/h² and its products stay finite and normal in float64
MAX_M = 4096


@dataclass(frozen=True, kw_only=True)
class Patch:
    """A nonlocal patch (a, b): peridynamics on [a, b], coupled to finite differences outside."""

    a: Fraction
    b: Fraction


@dataclass(frozen=True, kw_only=True)
class Problem:
    length: Fraction
    bc: str = "mixed"
    E: Fraction | str = Fraction(1)
    solution: str | None = "x**4"
    patches: tuple[Patch, ...] = ()
    body_force: str | None = None
    traction: Fraction = Fraction(0)

    @property
    def right(self) -> str:
        return words.right_end(self.bc)

    @property
    def constant_E(self) -> Fraction | None:
        """E when it is a constant, None when it is an expression of x."""
        return self.E if isinstance(self.E, Fraction) else None

    @property
    def given_load(self) -> bool:
        """A body force is given (docs/discretization.md): no exact solution to compare with."""
        return self.body_force is not None

    @property
    def patch(self) -> Patch:
        """The first patch (the one patch of section 5)."""
        return self.patches[0]

    def patch_count(self, method: str) -> int:
        """Patches of the kernel of ``method``: none counted for FDM and PD (they cover the whole bar)."""
        return 1 if method in words.WHOLE_BAR else len(self.patches)


@dataclass(frozen=True, kw_only=True)
class Discretization:
    method: str
    delta: Fraction
    m: int
    variant: str | None = None
    kappa_factor: Fraction = Fraction(1)

    @property
    def h(self) -> Fraction:
        return self.delta / self.m

    @property
    def kernel_variant(self) -> str:
        """The structure the kernel assembles (:func:`pdcouple.symbolic.vocabulary.structure`)."""
        return words.structure(self.variant, self.m)


@dataclass(frozen=True, kw_only=True)
class SolverOptions:
    arithmetic: str = "float64"
    dps: int = words.DEFAULT_DPS
    delta_method: str = "stable"
    reference: str = "FDM"

    @property
    def name(self) -> str:
        return words.arithmetic_name(self.arithmetic, self.dps)


@dataclass(frozen=True)
class Geometry:
    """Sizes (n1, nd, n2) of eq. (30) in grid spacings ((n1, nd1, ng1, …, ndP, n2) for P patches) and
    the unknown count of the method."""

    sizes: tuple[int, ...]
    unknowns: int = field(compare=False)

    @property
    def n(self) -> int:
        return sum(self.sizes)


def _rational(value, name: str, positive: bool = False) -> Fraction:
    if isinstance(value, Fraction):
        result = value
    elif isinstance(value, int) and not isinstance(value, bool):
        result = Fraction(value)
    elif isinstance(value, str):
        return parse_positive(value, name) if positive else parse_rational(value, name)
    else:
        raise InputError(name, f"must be an exact rational such as '1/8' or an integer, got {value!r}")
    if positive and result <= 0:
        raise InputError(name, f"must be positive, got {fraction_str(result)}")
    return result


def _integer(value, name: str) -> int:
    if isinstance(value, int) and not isinstance(value, bool):
        text = str(value)
    elif isinstance(value, str):
        text = value
    else:
        raise InputError(name, f"must be an integer, got {value!r}")
    return parse_int(text, name, minimum=1, maximum=MAX_M)


def _modulus(E, length: Fraction) -> Fraction | str:
    """A positive rational, or the text of an expression E(x) checked positive and finite on [0, ℓ]."""
    if isinstance(E, str):
        try:
            return parse_positive(E, "E")
        except InputError:
            if E.strip() and all(c.isdigit() or c in " ./+-eE" for c in E.strip()):
                raise
        from pdcouple.symbolic.manufactured import modulus
        from .loads import guarded
        guarded(modulus, "E", E, length)
        return E.strip()
    return _rational(E, "E", positive=True)


def make_problem(*, length, bc="mixed", E=1, solution=None, patches=None, a=None, b=None, body_force=None,
                 traction=None) -> Problem:
    """A :class:`Problem` from exact values or strings that parse ('3', '1/8'); ``a``/``b`` give one patch.

    ``solution`` (default ``x**4``) or ``body_force`` (with ``traction`` for the mixed problem, default 0),
    not both. ``E`` may be an expression of x."""
    names = ("a", "b")
    if patches is None:
        patches = () if a is None and b is None else ((a, b),)
    elif a is not None or b is not None:
        raise InputError("patches", "give the patches or a and b, not both")
    else:
        names = ("patches", "patches")
    items = []
    for item in patches:
        if not isinstance(item, Patch) and (isinstance(item, (str, bytes)) or len(item) != 2):
            raise InputError("patches", f"each patch is a pair (a, b), got {item!r}")
        pa, pb = (item.a, item.b) if isinstance(item, Patch) else item
        items.append(Patch(a=_rational(pa, names[0]), b=_rational(pb, names[1])))
    if solution is not None and body_force is not None:
        raise InputError("body_force", "a manufactured solution and a given load exclude each other: give one")
    if body_force is None:
        solution = "x**4" if solution is None else solution
        if not isinstance(solution, str):
            raise InputError("solution", f"must be an expression string such as 'x**4', got {solution!r}")
        if traction is not None:
            raise InputError("traction", "goes with a given load; with a manufactured solution g = E(ℓ) u′(ℓ)")
    elif not isinstance(body_force, str):
        raise InputError("body_force", f"must be an expression string such as '1', got {body_force!r}")
    bc = words.bc(bc)
    traction = Fraction(0) if traction is None else _rational(traction, "traction")
    if traction and bc != "mixed":
        raise InputError("traction", "applies to the mixed problem (a traction at ℓ); the Dirichlet problem has "
                                     "u(ℓ) = 0")
    length = _rational(length, "length", positive=True)
    return Problem(length=length, bc=bc, E=_modulus(E, length), solution=solution, patches=tuple(items),
                   body_force=body_force.strip() if body_force is not None else None, traction=traction)


def make_discretization(*, method, delta, m, variant=None, kappa_factor=1) -> Discretization:
    """A :class:`Discretization`; ``variant`` may be a variant, a rule name (``paper``) or None (``text``)."""
    name = words.method(method)
    m = _integer(m, "m")
    rule = words.variant(variant) if isinstance(variant, str) else variant
    return Discretization(method=name, delta=_rational(delta, "delta", positive=True), m=m,
                          variant=words.variant_for(name, m, rule if rule is not None else "text"),
                          kappa_factor=_rational(kappa_factor, "kappa_factor"))


def make_options(*, arithmetic="float64", delta_method="stable", reference="FDM") -> SolverOptions:
    name, dps = words.arithmetic(arithmetic)
    return SolverOptions(arithmetic=name, dps=dps or words.DEFAULT_DPS, delta_method=words.delta_method(delta_method),
                         reference=words.reference(reference))


def _on_grid(value: Fraction, h: Fraction, field_name: str, name: str) -> int:
    ratio = value / h
    if ratio.denominator != 1:
        raise InputError(field_name, f"{name} = {fraction_str(value)} must lie on the grid h = δ/m = "
                                     f"{fraction_str(h)} ({name}/h = {fraction_str(ratio)} is not an integer)")
    return int(ratio)


def _float_range(problem: Problem, disc: Discretization) -> None:
    low, high = (Fraction(bound) for bound in FLOAT_RANGE)
    values = ((problem.length, "length"), (disc.delta, "delta"), (problem.constant_E, "E"))
    for value, name in ((v, n) for v, n in values if v is not None):
        if not low <= value <= high:
            shown = fraction_str(value) if len(fraction_str(value)) <= 40 else ("≈ 0" if value < low else "too large")
            raise InputError(name, f"must lie in [{FLOAT_RANGE[0]:g}, {FLOAT_RANGE[1]:g}] for float64 arithmetic, "
                                   f"got {shown} (use arithmetic exact or mpmath:50)")
    if problem.constant_E is None:
        modulus_in_float_range(problem.E, problem.length)


@lru_cache(maxsize=64)
def modulus_in_float_range(E: str, length: Fraction) -> None:
    """E(x) itself within the float64 range on the bar (symbolic.regularity.check_magnitude)."""
    from pdcouple.symbolic.expressions import parse_expression
    from pdcouple.symbolic.regularity import check_magnitude
    check_magnitude({"E": parse_expression(E, "E")}, length, "E")


def _named(p: Patch) -> str:
    return f"[{fraction_str(p.a)}, {fraction_str(p.b)}]"


def _patch_rules(problem: Problem, disc: Discretization) -> tuple[Patch, ...]:
    """0 < a < b < ℓ and both overlaps in the bar (section 5.1); with several patches (docs/discretization.md)
    a_1 < b_1 < a_2 < … and between two patches a_{i+1} − b_i ≥ 2δ + h: the finite-difference region
    holds both closed overlaps, disjoint, and finite-difference rows between them."""
    if not problem.patches:
        raise InputError("patches", f"{disc.method} couples nonlocal patches: give at least one (a, b)")
    length, delta = problem.length, disc.delta
    if len(problem.patches) == 1:
        p = problem.patch
        if not 0 < p.a < p.b < length:
            raise InputError("a" if not 0 < p.a < length else "b",
                             f"the interfaces must satisfy 0 < a < b < ℓ, got a = {fraction_str(p.a)}, "
                             f"b = {fraction_str(p.b)}, ℓ = {fraction_str(length)}")
    for p in problem.patches if len(problem.patches) > 1 else ():
        if not 0 < p.a < p.b < length:
            raise InputError("patches", f"patch {_named(p)}: the interfaces must satisfy 0 < a < b < ℓ = "
                                        f"{fraction_str(length)}")
    first, last = problem.patches[0], problem.patches[-1]
    several = len(problem.patches) > 1
    if first.a < delta:
        raise InputError("patches" if several else "a",
                         (f"patch {_named(first)}: " if several else "") +
                         f"the overlap [a − δ, a] must lie in the bar: a = {fraction_str(first.a)} must be "
                         f"≥ δ = {fraction_str(delta)} for {disc.method}")
    if last.b > length - delta:
        raise InputError("patches" if several else "b",
                         (f"patch {_named(last)}: " if several else "") +
                         f"the overlap [b, b + δ] must lie in the bar: b = {fraction_str(last.b)} must be "
                         f"≤ ℓ − δ = {fraction_str(length - delta)} for {disc.method}")
    for i, (p, q) in enumerate(zip(problem.patches, problem.patches[1:]), start=1):
        pair = f"patches {_named(p)} and {_named(q)}"
        if q.a <= p.b:
            raise InputError("patches", f"{pair}: must be ordered along the bar without touching, "
                                        f"a1 < b1 < a2 < …")
        if q.a - p.b < 2 * delta + disc.h:
            raise InputError("patches", f"{pair}: the finite-difference region between them must hold both "
                                        f"overlaps and at least one finite-difference row: a{i + 1} − b{i} = "
                                        f"{fraction_str(q.a - p.b)} must be ≥ 2δ + h = "
                                        f"{fraction_str(2 * delta + disc.h)} for {disc.method}")
    return problem.patches


def geometry(problem: Problem, disc: Discretization, options: SolverOptions = SolverOptions()) -> Geometry:
    """(n1, nd, n2) of eq. (30) after every rule of section 5.1 and of the method's layout.

    FDM and PD ignore the patches: their one copy covers the whole bar, sizes (n, 0, 0).
    """
    from .limits import check_unknowns
    if options.arithmetic == "float64":
        _float_range(problem, disc)
    h = disc.h
    n = _on_grid(problem.length, h, "delta", "ℓ")
    check_unknowns(n + 1, options.arithmetic, argument="delta", what=f"h = {fraction_str(h)}:")
    if disc.method in words.WHOLE_BAR:
        sizes = (n, 0, 0)
    else:
        patches = _patch_rules(problem, disc)
        one = len(patches) == 1
        ends = [0]
        for p in patches:
            ends += [_on_grid(p.a, h, "a" if one else "patches", "a"), _on_grid(p.b, h, "b" if one else "patches", "b")]
        ends.append(n)
        sizes = tuple(hi - lo for lo, hi in zip(ends, ends[1:]))
    count = problem.patch_count(disc.method)
    pd_nodes = sum(sizes[1::2]) + count * (2 * disc.m + 1)
    _resources(disc, options, n + 1 + (count * (2 * disc.m + 3) if disc.method != "FDM" else 0), pd_nodes)
    unknowns = _size_rules(disc, problem.bc, sizes, count)
    check_unknowns(unknowns, options.arithmetic, argument="delta",
                   what=f"{disc.method} with h = {fraction_str(h)}:")
    return Geometry(sizes, unknowns)


def band_bound(method: str, m: int) -> int:
    """Diagonals on either side of the main one in every layout of ``method`` (≤ m + 4; FDM 3).

    A bound the resource guards use before any layout is built (building a VHCM layout for large
    m is itself costly); tests check it against the band widths of the generated kernels.
    """
    return 3 if method == "FDM" else m + 4


def _resources(disc: Discretization, options: SolverOptions, unknowns: int, pd_nodes: int) -> None:
    """Memory (band × unknowns) and, in exact or mpmath arithmetic, time: refused before anything is built."""
    from .limits import check_cost, check_memory
    band = band_bound(disc.method, disc.m)
    what = f"{disc.method} with δ = {fraction_str(disc.delta)}, m = {disc.m}:"
    check_memory(unknowns, band, band, options.arithmetic, options.delta_method, what=what)
    if options.arithmetic != "float64":
        pd_nodes = {"FDM": 0, "PD": unknowns}.get(disc.method, pd_nodes)
        check_cost(disc.method, unknowns, pd_nodes, disc.m, options.arithmetic, options.dps, what=what)


@lru_cache(maxsize=512)
def _layout(method: str, bc: str, m: int, variant: str, patches: int = 1):
    from pdcouple.symbolic.layouts import build_layout
    return build_layout(method, bc, m, variant, patches)


def _size_rules(disc: Discretization, bc: str, sizes: tuple[int, ...], patches: int = 1) -> int:
    """The unknown count, after the size rules that the layout derives (symbolic.layouts.size_rules)."""
    from pdcouple.symbolic.codegen import check_generation
    from pdcouple.symbolic.layouts import check_sizes, dof_count
    check_generation(disc.method, disc.m, "m")
    layout = _layout(disc.method, bc, disc.m, disc.kernel_variant, patches)
    check_sizes(layout, *sizes)
    return dof_count(layout, *sizes)


@dataclass(frozen=True, kw_only=True)
class Case:
    """One combination to solve: a problem, its discretization and the solver options."""

    problem: Problem
    disc: Discretization
    options: SolverOptions = SolverOptions()


def make_case(*, method, delta, m, length=3, a=1, b=2, bc="mixed", solution=None, E=1, variant=None,
              arithmetic="float64", delta_method="stable", kappa_factor=1, patches=None, reference="FDM",
              body_force=None, traction=None) -> Case:
    """A checked :class:`Case` from keyword arguments (exact values or strings that parse)."""
    if patches is not None:
        a = b = None
    problem = make_problem(length=length, bc=bc, E=E, solution=solution, a=a, b=b, patches=patches,
                           body_force=body_force, traction=traction)
    disc = make_discretization(method=method, delta=delta, m=m, variant=variant, kappa_factor=kappa_factor)
    options = make_options(arithmetic=arithmetic, delta_method=delta_method, reference=reference)
    geometry(problem, disc, options)
    return Case(problem=problem, disc=disc, options=options)
