"""Properties of the adaptive placement of nonlocal patches (extensions §6).

1. The indicator's derivation (``symbolic.indicator``): the PD row minus the FD row vanishes exactly
   for cubics with constant E, its Taylor terms are what the exact rows give, the flux defect Ψ
   differentiates back to them (D = −dΨ/dx), and the remainder after the h² and h⁴ terms is O(h⁶).
2. Generated problems (one or two smooth drops of E at random places, loads of degree ≤ 1, both
   boundary conditions, MSCM, MDCM and VHCM): the verified true error of the adaptive placement is
   at most τ, or the loop says why not (and then even the widest placement misses τ).
3. Minimality: on a coarse grid the adaptive placement is at most 1.5 times as long as the shortest
   placement meeting τ, found by exhaustive search (every single patch on the grid for one defect;
   every pair of patches, each holding one defect centre, for two).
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


def generate(seed: int, bc: str, count: int, h: Fraction) -> Generated:
    """Drops at grid points x0 = k h at least 1/2 from the ends and 4/5 apart; c ∈ [1/5, 3/5] and
    K ∈ {200, 400}; mixed: f = 0 with g = 1, or f = p + q x with a traction; Dirichlet: f = p + q x ≠ 0."""
    rng = random.Random(seed)
    lo, hi = math.ceil(Fraction(1, 2) / h), math.floor((LENGTH - Fraction(1, 2)) / h)
    while True:
        ks = sorted(rng.randint(lo, hi) for _ in range(count))
        if all((b - a) * h >= Fraction(4, 5) for a, b in zip(ks, ks[1:])):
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
FACTORS = (1e-2, 1e-4)


def _cases(seeds, combos):
    out = []
    for seed, (method, bc, count) in zip(seeds, combos):
        case = generate(seed, bc, count, FINE["delta"] / FINE["m"])
        out.append(pytest.param(case, method, id=f"{method}-{bc}-{count}drop-s{seed}"))
    return out


DEFAULT = _cases(range(1, 7), [("MSCM", "mixed", 1), ("MDCM", "dirichlet", 1), ("VHCM", "mixed", 2),
                               ("MSCM", "dirichlet", 2), ("MDCM", "mixed", 2), ("VHCM", "dirichlet", 1)])
MORE = _cases(range(100, 124), [(method, bc, count) for count in (1, 2) for method in METHODS for bc in BCS] * 2)


def _check_tolerance(case: Generated, method: str):
    problem = case.problem()
    disc = model.make_discretization(method=method, **FINE)
    e0 = _no_patch_error(case, method, FINE["delta"], FINE["m"])
    assert e0 > 0, f"{case}: the defect makes no modeling error"
    for factor in FACTORS:
        tau = factor * e0
        result = loop.adapt(problem, method, FINE["delta"], FINE["m"], tau, verify=True)
        where = (f"{case}; {method}; τ = {tau:.3g} ({factor:g} of the no-patch error {e0:.3g}); "
                 f"placement {_names(result.patches)}")
        assert result.verified and result.true_error is not None, where
        assert result.estimated_error >= 0, where
        if result.met:
            assert result.true_error <= tau, f"{where}: met, but the true error is {result.true_error:.3g}"
            assert result.reason is None, f"{where}: met, yet it gives the reason {result.reason!r}"
            assert result.effectivity is not None and math.isfinite(result.effectivity) \
                and result.effectivity > 0, f"{where}: effectivity {result.effectivity}"
            continue
        assert isinstance(result.reason, str) and result.reason, f"{where}: unmet without a reason"
        widest = _widest(problem, disc)
        reach = loop.true_error(loop._problem_with(problem, widest), disc)[0]
        assert reach > tau, (f"{where}: refused with true error {result.true_error:.3g} ({result.reason}), "
                             f"but the widest patch {_names(widest)} reaches {reach:.3g} ≤ τ")
        warnings.warn(f"{where}: τ cannot be met even by the widest patch ({reach:.3g}); "
                      f"refused with {result.reason!r}")


@pytest.mark.parametrize("case, method", DEFAULT)
def test_generated_problems_meet_the_tolerance(case, method):
    _check_tolerance(case, method)


@pytest.mark.slow
@pytest.mark.parametrize("case, method", MORE)
def test_more_generated_problems_meet_the_tolerance(case, method):
    _check_tolerance(case, method)


# ---------------------------------------------------------------- 3. minimality by brute force

COARSE = dict(delta=Fraction(1, 8), m=2)
SLACK = Fraction(3, 2)


class Bar:
    """The PD solution of a coarse problem once, and the error of any placement against it.

    The error of a placement is ‖u_CM − u_PD‖∞ from the float64 coupled solve and the refined PD
    solution; on 48 intervals it agrees with ``loop.true_error`` to rounding, which the tests check
    on the placements they conclude from."""

    def __init__(self, case: Generated, method: str):
        from pdcouple.pipeline import solve_reference
        self.case, self.method = case, method
        self.problem = case.problem()
        self.disc = model.make_discretization(method=method, **COARSE)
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
                                          self.options, self.data)
            except InputError:
                self.cache[placement] = None
            else:
                self.cache[placement] = float(np.max(np.abs(u - self.u_pd)))
        return self.cache[placement]

    def true(self, placement) -> float:
        return loop.true_error(loop._problem_with(self.problem, self.patches(placement)), self.disc)[0]

    def patches(self, placement):
        return tuple((ka * self.h, kb * self.h) for ka, kb in placement)

    def grid(self, patches):
        return tuple((int(a / self.h), int(b / self.h)) for a, b in patches)


@lru_cache(maxsize=None)
def _bar(case: Generated, method: str) -> Bar:
    return Bar(case, method)


@lru_cache(maxsize=None)
def _singles(case: Generated, method: str):
    """Every valid single patch with its error: {((ka, kb),): error}."""
    bar = _bar(case, method)
    table = {}
    for ka in range(1, bar.n):
        for kb in range(ka + 1, bar.n):
            err = bar.error(((ka, kb),))
            if err is not None:
                table[((ka, kb),)] = err
    return table


def _shortest_single(case, method, tau):
    table = _singles(case, method)
    meeting = [(kb - ka, err, p) for p, err in table.items() for ka, kb in p if err <= tau]
    if not meeting:
        return None, len(table)
    length_, err, p = min(meeting)
    return (p, err), len(table)


def _shortest_pair(case, method, tau):
    """The shortest pair of patches, each holding one defect centre strictly inside, meeting τ: pairs
    are tried by total length, so every shorter pair of that set is checked to miss τ."""
    bar = _bar(case, method)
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
        if err <= tau:
            return ((p1, p2), err), tried
    return None, tried


def _check_minimal(case: Generated, method: str, factor: float):
    bar = _bar(case, method)
    e0 = _no_patch_error(case, method, COARSE["delta"], COARSE["m"])
    tau = factor * e0
    search = _shortest_single if len(case.drops) == 1 else _shortest_pair
    best, tried = search(case, method, tau)
    result = loop.adapt(bar.problem, method, COARSE["delta"], COARSE["m"], tau, verify=True)
    placement = bar.grid(result.patches)
    where = (f"{case}; {method}; coarse grid h = {bar.h}; τ = {tau:.3g} ({factor:g} of {e0:.3g}); adaptive "
             f"{_names(result.patches)} (length {_total(result.patches)}, true error {result.true_error:.3g}, "
             f"met {result.met})")
    if best is None:
        assert not result.met or result.true_error <= tau, where
        pytest.skip(f"{where}: no placement of the searched set ({tried}) meets τ")
    optimum, err = best
    # the search's errors are the true errors
    assert bar.true(optimum) == pytest.approx(err, rel=1e-8, abs=1e-13)
    shortest = sum(kb - ka for ka, kb in optimum) * bar.h
    where += (f"; brute force ({tried} placements): shortest {_names(bar.patches(optimum))} length {shortest}, "
              f"true error {err:.3g}")
    assert result.met, f"{where}: refused ({result.reason})"
    assert result.true_error <= tau, where
    if placement in bar.cache and bar.cache[placement] is not None:
        assert result.true_error == pytest.approx(bar.cache[placement], rel=1e-8, abs=1e-13), where
    assert _total(result.patches) <= SLACK * shortest, where


def _minimal_cases(seeds, combos, count):
    out = []
    for seed, (method, bc, factor) in zip(seeds, combos):
        case = generate(seed, bc, count, COARSE["delta"] / COARSE["m"])
        out.append(pytest.param(case, method, factor, id=f"{method}-{bc}-{factor:g}-s{seed}"))
    return out


MINIMAL = _minimal_cases([11, 11, 12, 12, 13, 13],
                         [("MSCM", "mixed", 1e-2), ("MSCM", "mixed", 1e-4),
                          ("MDCM", "dirichlet", 1e-2), ("MDCM", "dirichlet", 1e-4),
                          ("VHCM", "mixed", 1e-2), ("VHCM", "mixed", 1e-4)], 1)
MINIMAL_MORE = _minimal_cases(
    [s for s in range(200, 212) for _ in range(2)],
    [(method, bc, factor) for method in METHODS for bc in BCS for _ in range(2) for factor in FACTORS], 1)
PAIRS = _minimal_cases([21], [("MSCM", "mixed", 1e-1)], 2)
PAIRS_MORE = _minimal_cases(
    [s for s in range(300, 306) for _ in range(2)],
    [(method, bc, factor) for method in METHODS for bc in BCS for factor in FACTORS], 2)


@pytest.mark.parametrize("case, method, factor", MINIMAL)
def test_one_defect_placement_is_near_the_shortest(case, method, factor):
    _check_minimal(case, method, factor)


@pytest.mark.slow
@pytest.mark.parametrize("case, method, factor", MINIMAL_MORE)
def test_more_one_defect_placements_are_near_the_shortest(case, method, factor):
    _check_minimal(case, method, factor)


@pytest.mark.slow
@pytest.mark.parametrize("case, method, factor", PAIRS + PAIRS_MORE)
def test_two_defect_placement_is_near_the_shortest_pair(case, method, factor):
    _check_minimal(case, method, factor)
