"""Properties of the adaptive placement of nonlocal patches (extensions §6).

1. The indicator's derivation (``symbolic.indicator``): the PD row minus the FD row vanishes exactly
   for cubics with constant E, its Taylor terms are what the exact rows give, the flux defect Ψ
   differentiates back to them (D = −dΨ/dx), and the remainder after the h² and h⁴ terms is O(h⁶).
2. Generated problems (one or two smooth drops of E at random places, loads of degree ≤ 1, both
   boundary conditions, MSCM, MDCM and VHCM): the verified true error of the adaptive placement is
   at most τ, or the loop says why not (and then even the widest placement misses τ).
3. The size rules of the placement are the geometry's, and minimality: the adaptive placement is
   at most 1.5 times as long as the shortest placement meeting τ, found by exhaustive search on a
   coarse grid (δ = 1/8, m = 2: every single patch for one defect; every pair of patches, each
   holding one defect centre, for two) and, for one defect, on the grid of 2. among the single
   patches holding the defect centre.
"""
from __future__ import annotations

import math
import random
import warnings
from dataclasses import dataclass
from fractions import Fraction
from functools import lru_cache

import numpy as np
import pytest
import sympy as sp

from pdcouple import model
from pdcouple.adapt import loop
from pdcouple.symbolic import indicator as ind
from pdcouple.symbolic.errors import InputError

X, H = ind.x, ind.h
LENGTH = 3
METHODS = ("MSCM", "MDCM", "VHCM")
BCS = ("mixed", "dirichlet")


# ---------------------------------------------------------------- 1. the indicator, symbolically

A = sp.symbols("a0:6", real=True)
E0, E1 = sp.symbols("E0 E1", real=True)


def _poly(degree):
    return lambda y: sum(A[i] * y ** i for i in range(degree + 1))


def _jets(E, u, at=X):
    """e_a = E^(a)(at), u_b = u^(b)(at) for the symbols of ``symbolic.indicator``."""
    Ex, ux = E(X), u(X)
    values = {ind.e[a]: sp.diff(Ex, X, a) for a in range(ind.JET)}
    values.update({ind.du[b]: sp.diff(ux, X, b) for b in range(ind.JET)})
    if at is not X:
        values = {k: v.subs(X, at) for k, v in values.items()}
    return values


def _difference(q, E, u, **kw):
    return sp.expand(ind.row(q, E, u, **kw) - ind.row(1, E, u, **kw))


def _series(q, E, u, order=4):
    """Σ h^p T_p of ``expansion(order, q)`` on the jets of E and u at x."""
    jets = _jets(E, u)
    return sp.expand(sum(H ** p * t.subs(jets) for p, t in ind.expansion(order, q).items()))


@pytest.mark.parametrize("q", range(1, 9))
def test_pd_and_fd_rows_agree_exactly_on_cubics_with_constant_E(q):
    assert _difference(q, lambda y: E0, _poly(3)) == 0


@pytest.mark.parametrize("q", range(2, 9))
def test_rows_differ_for_a_quartic_or_a_linear_E(q):
    quartic = _difference(q, lambda y: E0, _poly(4))
    linear_E = _difference(q, lambda y: E0 + E1 * y, _poly(3))
    assert quartic != 0 and linear_E != 0
    # both series end at h²: the difference is exactly its leading Taylor term
    assert sp.expand(quartic - _series(q, lambda y: E0, _poly(4), order=2)) == 0
    assert sp.expand(linear_E - _series(q, lambda y: E0 + E1 * y, _poly(3), order=2)) == 0
    assert sp.expand(quartic + (q * q - 1) * E0 * A[4] * H ** 2) == 0     # −(q² − 1)/24 E u⁗ h²


@pytest.mark.parametrize("q", [2, 3, 5, 8])
def test_expansion_is_exact_where_the_series_ends(q):
    """E of degree ≤ 1 and u of degree ≤ 5: P_n = 0 for n ≥ 7, so D_q = h² T₂ + h⁴ T₄ exactly."""
    E = lambda y: E0 + E1 * y
    u = _poly(5)
    assert sp.expand(_difference(q, E, u) - _series(q, E, u, order=4)) == 0
    assert sp.expand(_difference(q, E, u) - _series(q, E, u, order=2)) != 0


def test_flux_defect_differentiates_back():
    psi = sp.expand(ind.flux_defect(4))
    terms = ind.expansion(4)
    assert set(terms) == {2, 4}
    for power in (2, 4):
        coeff = psi.coeff(H, power)
        assert coeff != 0
        assert sp.expand(ind.total_derivative(coeff) + terms[power]) == 0
    assert sp.expand(psi - psi.coeff(H, 2) * H ** 2 - psi.coeff(H, 4) * H ** 4) == 0
    e, u, q = ind.e, ind.du, ind.q
    leading = (q ** 2 - 1) / 24 * (e[0] * u[3] + e[1] * u[2] + 2 * e[2] * u[1])
    assert sp.expand(psi.coeff(H, 2) - leading) == 0
    # an integer horizon is the symbolic one at that q
    assert sp.expand(ind.flux_defect(4, 3) - psi.subs(q, 3)) == 0


def test_taylor_remainder_is_sixth_order():
    E = lambda y: 1 + y ** 2 / 3
    u = sp.sin
    q, at = 3, sp.Rational(1, 3)
    jets = _jets(E, u, at)
    terms = {p: t.subs(jets) for p, t in ind.expansion(4, q).items()}
    remainders = []
    for step in (sp.Rational(1, 20), sp.Rational(1, 40), sp.Rational(1, 80)):
        exact = (ind.row(q, E, u, at=at, step=step) - ind.row(1, E, u, at=at, step=step)).evalf(60)
        series = sum(step ** p * t for p, t in terms.items()).evalf(60)
        r = abs(exact - series)
        assert 0 < r < 1e-2 * abs((step ** 4 * terms[4]).evalf(60))
        remainders.append(r)
    orders = [float(sp.log(r0 / r1, 2)) for r0, r1 in zip(remainders, remainders[1:])]
    assert all(abs(p - 6) < 0.3 for p in orders), orders


# ---------------------------------------------------------------- generated problems

@dataclass(frozen=True)
class Generated:
    """A bar with smooth drops of E and a load of degree ≤ 1."""

    seed: int
    bc: str
    drops: tuple          # ((c, K, x0), ...)
    body_force: str
    traction: Fraction | None

    @property
    def E(self) -> str:
        return "1" + "".join(f" - ({c})*exp(-{K}*(x - {x0})**2)" for c, K, x0 in self.drops)

    @property
    def centres(self):
        return tuple(x0 for _, _, x0 in self.drops)

    def problem(self) -> model.Problem:
        kw = {} if self.traction is None else {"traction": self.traction}
        return model.make_problem(length=LENGTH, bc=self.bc, E=self.E, body_force=self.body_force, **kw)

    def __str__(self):
        load = f"f = {self.body_force}" + (f", g = {self.traction}" if self.traction is not None else "")
        return f"seed {self.seed}, {self.bc}, E = {self.E}, {load}"


def generate(seed: int, bc: str, count: int, h: Fraction, apart=Fraction(4, 5)) -> Generated:
    """Drops at grid points x0 = k h at least 1/2 from the ends and ``apart`` from each other;
    c ∈ [1/5, 3/5] and K ∈ {200, 400}; mixed: f = 0 with g = 1, or f = p + q x with a traction;
    Dirichlet: f = p + q x ≠ 0."""
    rng = random.Random(seed)
    lo, hi = math.ceil(Fraction(1, 2) / h), math.floor((LENGTH - Fraction(1, 2)) / h)
    while True:
        ks = sorted(rng.randint(lo, hi) for _ in range(count))
        if all((b - a) * h >= apart for a, b in zip(ks, ks[1:])):
            break
    drops = tuple((Fraction(rng.randint(4, 12), 20), rng.choice((200, 400)), k * h) for k in ks)
    if bc == "mixed" and rng.random() < 0.4:
        return Generated(seed, bc, drops, "0", Fraction(1))
    p = q = Fraction(0)
    while p == 0 and q == 0:
        p, q = Fraction(rng.randint(-4, 4), 4), Fraction(rng.randint(-3, 3), 10)
    traction = Fraction(rng.randint(1, 4), 4) if bc == "mixed" else None
    return Generated(seed, bc, drops, f"({p}) + ({q})*x", traction)


def _names(placement):
    return [f"[{a}, {b}]" for a, b in placement]


def _steps(result) -> str:
    """The loop's iterations, for a failure message."""
    return "; ".join(f"{step['patches']}: estimate {step['estimated_error']:.3g}" for step in result.iterations)


def _total(placement) -> Fraction:
    return sum((b - a for a, b in placement), Fraction(0))


@lru_cache(maxsize=None)
def _no_patch_error(case: Generated, method: str, delta: Fraction, m: int) -> float:
    disc = model.make_discretization(method=method, delta=delta, m=m)
    return loop.true_error(case.problem(), disc)[0]


def _widest(problem, disc):
    """The widest single patch [a, b] on the grid that model.geometry accepts."""
    h, n = disc.h, int(problem.length / disc.h)
    for width in range(n - 1, 0, -1):
        for ka in range(1, n - width):
            try:
                model.geometry(loop._problem_with(problem, ((ka * h, (ka + width) * h),)), disc)
                return ((ka * h, (ka + width) * h),)
            except InputError:
                continue
    return ()


# ---------------------------------------------------------------- 2. the verified tolerance

FINE = dict(delta=Fraction(1, 16), m=4)
COARSE = dict(delta=Fraction(1, 8), m=2)
CENTRES = COARSE["delta"] / COARSE["m"]     # drops on the coarse grid, so also on the fine one
FACTORS = (1e-2, 1e-4)


def _cases(seeds, combos):
    out = []
    for seed, (method, bc, count) in zip(seeds, combos):
        case = generate(seed, bc, count, CENTRES)
        for factor in FACTORS:
            out.append(pytest.param(case, method, factor, id=f"{method}-{bc}-{count}drop-{factor:g}-s{seed}"))
    return out


DEFAULT = _cases(range(1, 7), [("MSCM", "mixed", 1), ("MDCM", "dirichlet", 1), ("VHCM", "mixed", 2),
                               ("MSCM", "dirichlet", 2), ("MDCM", "mixed", 2), ("VHCM", "dirichlet", 1)])
MORE = _cases(range(100, 124), [(method, bc, count) for count in (1, 2) for method in METHODS for bc in BCS] * 2)


def _check_tolerance(case: Generated, method: str, factor: float):
    problem = case.problem()
    disc = model.make_discretization(method=method, **FINE)
    e0 = _no_patch_error(case, method, FINE["delta"], FINE["m"])
    assert e0 > 0, f"{case}: the defect makes no modeling error"
    tau = factor * e0
    result = loop.adapt(problem, method, FINE["delta"], FINE["m"], tau, verify=True)
    met, reason, true, estimate, effectivity = (result.met, result.reason, result.true_error,
                                                result.estimated_error, result.effectivity)
    where = (f"{case}; {method}; τ = {tau:.3g} ({factor:g} of the no-patch error {e0:.3g}); "
             f"placement {_names(result.patches)}, true error {true}, estimate {estimate}, met {met}; "
             f"iterations {_steps(result)}")
    assert result.verified and true is not None, where
    assert estimate >= 0, where
    if met:
        assert true <= tau, where
        assert reason is None, where
        assert effectivity is not None and math.isfinite(effectivity) and effectivity > 0, where
        return
    assert isinstance(reason, str) and reason, f"{where}: unmet without a reason"
    widest = _widest(problem, disc)
    reach = loop.true_error(loop._problem_with(problem, widest), disc)[0]
    assert reach > tau, f"{where}: refused ({reason}), but the widest patch {_names(widest)} reaches {reach:.3g}"
    warnings.warn(f"{where}: τ cannot be met even by the widest patch ({reach:.3g}); refused with {reason!r}")


@pytest.mark.parametrize("case, method, factor", DEFAULT)
def test_generated_problems_meet_the_tolerance(case, method, factor):
    _check_tolerance(case, method, factor)


@pytest.mark.slow
@pytest.mark.parametrize("case, method, factor", MORE)
def test_more_generated_problems_meet_the_tolerance(case, method, factor):
    _check_tolerance(case, method, factor)


# ---------------------------------------------------------------- 3. minimality by brute force

SLACK = Fraction(3, 2)
AGREE, AGREE_REL = 1e-11, 1e-6     # float64 coupled solve against loop.true_error on the coarse grid


GRIDS = {"coarse": COARSE, "fine": FINE}


class Bar:
    """The PD solution of a problem on one grid once, and the error of any placement against it.

    The error of a placement is ‖u_CM − u_PD‖∞ from the float64 coupled solve and the refined PD
    solution; on these grids it agrees with ``loop.true_error`` to rounding (AGREE), which the tests
    check on the placements they conclude from; within that of τ the true error decides."""

    def __init__(self, case: Generated, method: str, grid: str):
        from pdcouple.pipeline import solve_reference
        self.case, self.method, self.grid_name = case, method, grid
        self.problem = case.problem()
        self.disc = model.make_discretization(method=method, **GRIDS[grid])
        self.h, self.n = self.disc.h, int(self.problem.length / self.disc.h)
        reference = solve_reference(self.problem, self.h, model.SolverOptions(reference="PD"), m=self.disc.m)
        self.data, self.u_pd = reference.data, np.asarray(reference.u, dtype=float)
        self.options = model.SolverOptions(delta_method="naive")
        self.cache = {}

    def error(self, placement):
        """Error of a placement in grid indices ((ka, kb), ...), or None when it is not valid."""
        if placement not in self.cache:
            try:
                u = loop.coupled_solution(loop._problem_with(self.problem, self.patches(placement)), self.disc,
                                          self.options, self.data)[0]
            except InputError:
                self.cache[placement] = None
            else:
                self.cache[placement] = float(np.max(np.abs(u - self.u_pd)))
        return self.cache[placement]

    def decided(self, placement, err: float, tau: float) -> float:
        """``err``, or the true error where rounding could put ``err`` on the wrong side of τ."""
        return self.true(placement) if abs(err - tau) <= AGREE + AGREE_REL * tau else err

    def true(self, placement) -> float:
        return loop.true_error(loop._problem_with(self.problem, self.patches(placement)), self.disc)[0]

    def patches(self, placement):
        return tuple((ka * self.h, kb * self.h) for ka, kb in placement)

    def grid(self, patches):
        return tuple((int(a / self.h), int(b / self.h)) for a, b in patches)


@pytest.mark.parametrize("m", [2, 4, 8])
@pytest.mark.parametrize("bc", BCS)
@pytest.mark.parametrize("method", METHODS)
def test_size_rules_are_the_geometry_rules(method, bc, m):
    """The placement's least sizes (Rules, in grid spacings) are exactly those model.geometry accepts:
    a placement within the rules always solves, and the searches lose nothing to them."""
    from pdcouple.adapt.placement import Rules
    disc = model.make_discretization(method=method, delta=Fraction(m, 32), m=m)
    problem = model.make_problem(length=LENGTH, bc=bc, E="1 - (1/2)*exp(-400*(x - 3/2)**2)", body_force="1")
    h, n = disc.h, int(LENGTH / disc.h)

    def valid(placement):
        try:
            model.geometry(loop._problem_with(problem, tuple((a * h, b * h) for a, b in placement)), disc)
        except InputError:
            return False
        return True

    mid = n // 2
    found = Rules(left=min(a for a in range(1, mid) if valid(((a, mid),))),
                  length=min(d for d in range(1, mid) if valid(((mid, mid + d),))),
                  gap=min(g for g in range(1, mid) if valid(((4 * m, 4 * m + 6), (4 * m + 6 + g, 4 * m + 12 + g)))),
                  right=n - max(b for b in range(mid + 1, n) if valid(((mid, b),))))
    rules = Rules.of(method, bc, m, disc.kernel_variant)
    assert rules == found, f"{method}, {bc}, m = {m}: Rules.of gives {rules}, model.geometry accepts {found}"


@lru_cache(maxsize=None)
def _bar(case: Generated, method: str, grid: str = "coarse") -> Bar:
    return Bar(case, method, grid)


@lru_cache(maxsize=None)
def _singles(case: Generated, method: str):
    """Every valid single patch on the coarse grid with its error: {((ka, kb),): error}."""
    bar = _bar(case, method)
    table = {}
    for ka in range(1, bar.n):
        for kb in range(ka + 1, bar.n):
            err = bar.error(((ka, kb),))
            if err is not None:
                table[((ka, kb),)] = err
    return table


def _shortest_single(case, method, tau, grid):
    """The shortest single patch meeting τ among all of them (coarse grid)."""
    table = _singles(case, method)
    bar = _bar(case, method)
    for total, p in sorted((kb - ka, p) for p in table for ka, kb in p):
        err = bar.decided(p, table[p], tau)
        if err <= tau:
            return (p, err), len(table)
    return None, len(table)


def _shortest_around(case, method, tau, grid):
    """The shortest single patch holding the defect centre strictly inside that meets τ: patches
    tried by length, so every shorter one of that set is checked to miss τ."""
    bar = _bar(case, method, grid)
    c = int(case.centres[0] / bar.h)
    tried = 0
    for total, p in sorted((kb - ka, ((ka, kb),)) for ka in range(1, c) for kb in range(c + 1, bar.n)):
        err = bar.error(p)
        if err is None:
            continue
        tried += 1
        err = bar.decided(p, err, tau)
        if err <= tau:
            return (p, err), tried
    return None, tried


def _shortest_pair(case, method, tau, grid):
    """The shortest pair of patches, each holding one defect centre strictly inside, meeting τ: pairs
    are tried by total length, so every shorter pair of that set is checked to miss τ."""
    bar = _bar(case, method, grid)
    (c1, c2) = (int(c / bar.h) for c in case.centres)
    around = lambda c: [(ka, kb) for ka in range(1, c) for kb in range(c + 1, bar.n)]
    gap = int((2 * bar.disc.delta + bar.h) / bar.h)
    pairs = sorted(((p1[1] - p1[0]) + (p2[1] - p2[0]), p1, p2)
                   for p1 in around(c1) for p2 in around(c2) if p2[0] - p1[1] >= gap)
    tried = 0
    for total, p1, p2 in pairs:
        err = bar.error((p1, p2))
        if err is None:
            continue
        tried += 1
        err = bar.decided((p1, p2), err, tau)
        if err <= tau:
            return ((p1, p2), err), tried
    return None, tried


def _check_minimal(case: Generated, method: str, factor: float, grid: str = "coarse"):
    bar = _bar(case, method, grid)
    delta, m = GRIDS[grid]["delta"], GRIDS[grid]["m"]
    e0 = _no_patch_error(case, method, delta, m)
    tau = factor * e0
    if len(case.drops) == 2:
        search = _shortest_pair
    else:
        search = _shortest_single if grid == "coarse" else _shortest_around
    best, tried = search(case, method, tau, grid)
    result = loop.adapt(bar.problem, method, delta, m, tau, verify=True)
    placement, met, reason, true = bar.grid(result.patches), result.met, result.reason, result.true_error
    total = _total(result.patches)
    where = (f"{case}; {method}; {grid} grid h = {bar.h}; τ = {tau:.3g} ({factor:g} of {e0:.3g}); adaptive "
             f"{_names(result.patches)} (length {total}, true error {true:.3g}, met {met})")
    if best is None:
        # nothing of the searched set meets τ: a refusal with its reason is then the right answer
        if met:
            assert true <= tau, where
        else:
            assert isinstance(reason, str) and reason, where
        warnings.warn(f"{where}: no placement of the searched set ({tried}) meets τ")
        return
    optimum, err = best
    # the search's errors are the true errors
    assert bar.true(optimum) == pytest.approx(err, rel=AGREE_REL, abs=AGREE) and bar.true(optimum) <= tau
    shortest = sum(kb - ka for ka, kb in optimum) * bar.h
    where += (f"; brute force ({tried} placements): shortest {_names(bar.patches(optimum))} length {shortest}, "
              f"true error {err:.3g}")
    assert met, f"{where}: refused ({reason}); iterations {_steps(result)}"
    assert true <= tau, where
    if bar.cache.get(placement) is not None:
        assert true == pytest.approx(bar.cache[placement], rel=AGREE_REL, abs=AGREE), where
    assert total <= SLACK * shortest, f"{where}; iterations {_steps(result)}"


def _minimal_cases(seeds, combos, count):
    out = []
    for seed, (method, bc, factor) in zip(seeds, combos):
        # two drops far enough apart that patches around each have room on the coarse grid
        case = generate(seed, bc, count, CENTRES, Fraction(4, 5) if count == 1 else Fraction(5, 4))
        out.append(pytest.param(case, method, factor, id=f"{method}-{bc}-{count}drop-{factor:g}-s{seed}"))
    return out


# the one-defect problems of DEFAULT (seeds 1, 2, 6): their indicator is derived once for both grids
MINIMAL = _minimal_cases([1, 1, 2, 2, 6, 6],
                         [("MSCM", "mixed", 1e-2), ("MSCM", "mixed", 1e-4),
                          ("MDCM", "dirichlet", 1e-2), ("MDCM", "dirichlet", 1e-4),
                          ("VHCM", "dirichlet", 1e-2), ("VHCM", "dirichlet", 1e-4)], 1)
MINIMAL_MORE = _minimal_cases(
    [s for s in range(200, 212) for _ in range(2)],
    [(method, bc, factor) for method in METHODS for bc in BCS for _ in range(2) for factor in FACTORS], 1)
PAIRS = _minimal_cases(
    [s for s in range(300, 306) for _ in range(2)],
    [(method, bc, factor) for method in METHODS for bc in BCS for factor in (1e-1, 1e-2)], 2)


@pytest.mark.parametrize("case, method, factor", MINIMAL)
def test_one_defect_placement_is_near_the_shortest(case, method, factor):
    _check_minimal(case, method, factor)


@pytest.mark.slow
@pytest.mark.parametrize("case, method, factor", MINIMAL_MORE)
def test_more_one_defect_placements_are_near_the_shortest(case, method, factor):
    _check_minimal(case, method, factor)


@pytest.mark.slow
@pytest.mark.parametrize("case, method, factor", PAIRS)
def test_two_defect_placement_is_near_the_shortest_pair(case, method, factor):
    _check_minimal(case, method, factor)


ONE_DEFECT = [p for p in DEFAULT if len(p.values[0].drops) == 1]
ONE_DEFECT_MORE = [p for p in MORE if len(p.values[0].drops) == 1]


@pytest.mark.parametrize("case, method, factor", ONE_DEFECT)
def test_one_defect_placement_is_near_the_shortest_on_the_fine_grid(case, method, factor):
    """δ = 1/16, m = 4: against the shortest single patch around the defect centre."""
    _check_minimal(case, method, factor, "fine")


@pytest.mark.slow
@pytest.mark.parametrize("case, method, factor", ONE_DEFECT_MORE)
def test_more_one_defect_placements_are_near_the_shortest_on_the_fine_grid(case, method, factor):
    _check_minimal(case, method, factor, "fine")
