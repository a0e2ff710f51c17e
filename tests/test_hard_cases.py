"""Hard configurations: each solved by the float path against an exact or
high-precision reference, or refused with one clear message.

Tolerances: Δ from the stable float path carries the data rounding of f_b(x_k) (≈ eps |f|) and
the refinement limit; 1e-8 relative to max|Δ| is the project's bar, and is what the assertions
demand even where the measured agreement is far better (docs/stability.md).
"""
from __future__ import annotations

from fractions import Fraction
from functools import lru_cache

import numpy as np
import pytest

from paper_cases import changed, grid_sizes, paper_case, solve
from pdcouple.symbolic.errors import InputError
from test_stability import exact_refined

VARIANTS = (("MDCM", "text"), ("MSCM", "text"), ("MSCM", "published"), ("VHCM", "text"))
BCS = ("mixed", "dirichlet")
CUBIC = "x**3 - 2*x**2 + x/3 + 1/7"


def _max_rel(a, b) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def _accepts(case) -> bool:
    try:
        grid_sizes(case)
    except InputError:
        return False
    return True


def _refusal(case) -> InputError:
    with pytest.raises(InputError) as info:
        grid_sizes(case)
    return info.value


# --- overlaps touching the ends ------------------------------------------------------------------

@pytest.mark.parametrize("method,variant", VARIANTS)
@pytest.mark.parametrize("bc", BCS)
@pytest.mark.parametrize("m", [2, 4])
def test_overlaps_touching_the_ends_solve_exactly_or_are_refused_clearly(method, variant, bc, m):
    """a = δ and b = ℓ − δ: either the cubic is reproduced exactly and the float Δ of the quartic
    matches the exact one, or one rule is named (m = 2: the one-sided stress windows need a ≥ 3h)."""
    delta = Fraction(1, 8)
    case = paper_case(method, bc, delta, m, variant, a=delta, b=3 - delta, solution=CUBIC)
    if _accepts(case):
        result = solve(changed(case, arithmetic="exact"))
        assert result.max_error == 0 and all(v == 0 for v in result.delta)
        quartic = paper_case(method, bc, delta, m, variant, a=delta, b=3 - delta)
        exact = solve(changed(quartic, arithmetic="exact")).delta
        assert _max_rel(solve(quartic).delta, exact) <= 1e-8
    else:
        assert m == 2
        error = _refusal(case)
        assert error.argument in ("a", "b")
        assert "needs" in error.rule and ("δ" in error.rule or "h" in error.rule)
        assert "\n" not in str(error)


@pytest.mark.parametrize("side", ["a", "b"])
def test_overlap_leaving_the_bar_is_refused(side):
    delta = Fraction(1, 8)
    kw = {"a": delta - delta / 2} if side == "a" else {"b": 3 - delta + delta / 2}
    error = _refusal(paper_case("MDCM", "dirichlet", delta, 2, **kw))
    assert error.argument == side and "overlap" in error.rule


# --- the shortest regions each method allows ------------------------------------------------------

def _shortest(method, variant, bc, m, which):
    """Smallest a/h, (b − a)/h or (ℓ − b)/h that grid_sizes accepts, the others left generous."""
    h = Fraction(1, 8) / m
    for k in range(1, 6 * m + 8):
        a, b, length = 4 * m * h, 8 * m * h, 12 * m * h
        if which == "a":
            a, b, length = k * h, k * h + 4 * m * h, k * h + 8 * m * h
        elif which == "nd":
            b, length = a + k * h, a + k * h + 4 * m * h
        else:
            length = b + k * h
        case = paper_case(method, bc, m * h, m, variant, length=length, a=a, b=b, solution=CUBIC)
        if _accepts(case):
            return k, case
    raise AssertionError("no admissible size found")


@pytest.mark.parametrize("method,variant", VARIANTS)
@pytest.mark.parametrize("bc", BCS)
@pytest.mark.parametrize("which", ["a", "nd", "l-b"])
@pytest.mark.parametrize("m", [1, 2, 3])
def test_shortest_region_is_nonsingular_and_exact(method, variant, bc, which, m):
    """At the smallest admissible size the rational elimination finds every pivot (the matrix is
    nonsingular, exactly) and the cubic is reproduced exactly; one node less is refused."""
    k, case = _shortest(method, variant, bc, m, which)
    result = solve(changed(case, arithmetic="exact"))
    assert result.max_error == 0
    if k > 1:
        h, (a, b), length = case.disc.h, (case.problem.patch.a, case.problem.patch.b), case.problem.length
        smaller = {"a": dict(a=a - h, b=b - h, length=length - h),
                   "nd": dict(b=b - h, length=length - h),
                   "l-b": dict(length=length - h)}[which]
        error = _refusal(changed(case, **smaller))
        assert error.rule and "\n" not in error.rule


# --- m up to 64 --------------------------------------------------------------------------------

@pytest.mark.parametrize("method,variant,bc", [("MSCM", "text", "mixed"), ("MDCM", "text", "dirichlet"),
                                               ("VHCM", "text", "mixed")])
def test_m_16_against_exact_residual_reference(method, variant, bc):
    case = paper_case(method, bc, Fraction(1, 4), 16, variant)
    values, dmax = exact_refined(case)
    result = solve(case)
    assert result.refinement["converged"]
    assert abs(float(result.delta_max) - dmax) <= 1e-8 * abs(dmax)
    assert _max_rel(result.delta, values) <= 1e-8


def test_m_16_cubic_exact():
    case = paper_case("MSCM", "dirichlet", Fraction(1, 4), 16, "published", solution=CUBIC, arithmetic="exact")
    assert solve(case).max_error == 0


@pytest.mark.slow
@pytest.mark.parametrize("method,variant", VARIANTS)
@pytest.mark.parametrize("m", [32, 64])
def test_m_up_to_64(method, variant, m):
    case = paper_case(method, "mixed", Fraction(1, 4), m, variant)
    values, dmax = exact_refined(case)
    result = solve(case)
    assert result.refinement["converged"]
    assert abs(float(result.delta_max) - dmax) <= 1e-8 * abs(dmax)


# --- δ with large denominators, E over 15 decades ---------------------------------------------------

@pytest.mark.parametrize("delta,m", [(Fraction(1, 97), 2), (Fraction(2, 193), 2), (Fraction(3, 311), 3)])
@pytest.mark.parametrize("method,variant", VARIANTS)
def test_delta_with_large_denominators(delta, m, method, variant):
    """h = δ/m is not a binary fraction: the float nodes and data are rounded, Δ must not care."""
    case = paper_case(method, "dirichlet", delta, m, variant)
    values, dmax = exact_refined(case)
    result = solve(case)
    assert abs(float(result.delta_max) - dmax) <= 1e-8 * abs(dmax)
    assert _max_rel(result.delta, values) <= 1e-8


@pytest.mark.parametrize("E", [Fraction(1, 10 ** 6), Fraction(1, 1000), Fraction(10 ** 3), Fraction(10 ** 9)])
@pytest.mark.parametrize("method,variant", VARIANTS)
def test_modulus_over_fifteen_decades(E, method, variant):
    """u is prescribed, so f_b = −E u'' and Δ do not depend on E (exactly, eq. 1 and eq. 9 with
    κδ²/2 = E); the float path must reproduce the E = 1 value to 1e-10."""
    base = paper_case(method, "mixed", Fraction(1, 32), 4, variant)
    scaled = solve(changed(base, E=E))
    assert _max_rel(scaled.delta, _exact_delta(method, variant)) <= 1e-10
    small = changed(base, arithmetic="exact", delta=Fraction(1, 8), m=2)
    assert list(solve(changed(small, E=E)).delta) == list(solve(small).delta)


@lru_cache(maxsize=None)
def _exact_delta(method, variant):
    return tuple(solve(paper_case(method, "mixed", Fraction(1, 32), 4, variant, arithmetic="exact")).delta)


# --- irrational and non-polynomial data through mpmath -------------------------------------------

SQRT3_CUBIC = "2/(3*sqrt(3))*x*(3-2*x)*(3-x)"  # eq. (64)


@pytest.mark.parametrize("method,variant", VARIANTS)
def test_sqrt3_cubic_eq64_through_mpmath(method, variant):
    case = paper_case(method, "dirichlet", Fraction(1, 8), 2, variant, solution=SQRT3_CUBIC)
    precise = solve(changed(case, arithmetic="mpmath", dps=40))
    assert float(precise.max_error) < 1e-35
    assert max(abs(float(v)) for v in precise.delta) < 1e-35
    floats = solve(case)
    assert floats.max_error < 1e-13
    assert np.max(np.abs(floats.delta)) < 1e-14


NON_POLYNOMIAL = [
    ("sin(2*x)", "mixed"),
    ("sin(3*x) + cos(x)", "dirichlet"),
    ("tan(x/2)", "dirichlet"),
    ("exp(-50*x)", "dirichlet"),
    ("exp(-50*x)", "mixed"),
]


@pytest.mark.parametrize("solution,bc", NON_POLYNOMIAL)
@pytest.mark.parametrize("method,variant", VARIANTS)
def test_non_polynomial_against_mpmath(solution, bc, method, variant):
    case = paper_case(method, bc, Fraction(1, 16), 2, variant, solution=solution)
    precise = solve(changed(case, arithmetic="mpmath", dps=30))
    result = solve(case)
    assert _max_rel(result.delta, [float(v) for v in precise.delta]) <= 1e-8


def test_boundary_layer_inside_the_nonlocal_region():
    """exp(-50 (x − a)): the layer sits at the left interface, inside Ω_δ, where PD and FD differ most."""
    case = paper_case("MSCM", "mixed", Fraction(1, 32), 2, solution="exp(-50*(x-1))")
    precise = solve(changed(case, arithmetic="mpmath", dps=30))
    result = solve(case)
    assert _max_rel(result.delta, [float(v) for v in precise.delta]) <= 1e-8


# --- the size guard -------------------------------------------------------------------------------

def test_size_guard_function_and_environment(monkeypatch):
    from pdcouple.limits import MAX_EXACT_UNKNOWNS, MAX_UNKNOWNS, check_unknowns, max_unknowns
    monkeypatch.delenv("PDCOUPLE_MAX_UNKNOWNS", raising=False)
    monkeypatch.delenv("PDCOUPLE_MAX_EXACT_UNKNOWNS", raising=False)
    assert max_unknowns() == MAX_UNKNOWNS and max_unknowns("exact") == MAX_EXACT_UNKNOWNS
    check_unknowns(MAX_UNKNOWNS)
    with pytest.raises(InputError, match="more than the limit of 5 for float64"):
        check_unknowns(6, limit=5)
    monkeypatch.setenv("PDCOUPLE_MAX_UNKNOWNS", "1_000")
    assert max_unknowns() == 1000 and max_unknowns("mpmath") == MAX_EXACT_UNKNOWNS
    for bad in ("0", "-3", "ten", "1e6"):
        monkeypatch.setenv("PDCOUPLE_MAX_UNKNOWNS", bad)
        with pytest.raises(InputError, match="PDCOUPLE_MAX_UNKNOWNS"):
            max_unknowns()
    assert max_unknowns(environ={"PDCOUPLE_MAX_EXACT_UNKNOWNS": "7"}, arithmetic="exact") == 7


def test_size_guard_refuses_before_allocating(monkeypatch):
    monkeypatch.delenv("PDCOUPLE_MAX_UNKNOWNS", raising=False)
    huge = paper_case("MDCM", "mixed", Fraction(1, 10 ** 7), 8)
    error = _refusal(huge)
    assert error.argument == "delta" and "unknowns" in error.rule and "PDCOUPLE_MAX_UNKNOWNS" in error.rule
    monkeypatch.setenv("PDCOUPLE_MAX_EXACT_UNKNOWNS", "100")
    error = _refusal(paper_case("MSCM", "mixed", Fraction(1, 16), 2, arithmetic="exact"))
    assert "PDCOUPLE_MAX_EXACT_UNKNOWNS" in error.rule
    monkeypatch.setenv("PDCOUPLE_MAX_UNKNOWNS", "100")
    error = _refusal(paper_case("MSCM", "mixed", Fraction(1, 16), 2))
    assert "MSCM" in error.rule and "100" in error.rule
