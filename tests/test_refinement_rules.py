"""The pieces of the cancellation-safe Δ that decide its cost: the paired residual runs, the
in-place double-double update, the LDLᵀ tridiagonal runs, the noise-floor estimate and the
stopping rules built on it (numeric.residual, numeric.dd, numeric.segmented, numeric.refine)."""
from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
import scipy.linalg

from pdcouple.numeric import dd, refine
from pdcouple.numeric import delta as delta_path
from pdcouple.numeric.residual import dd_matrix, pair_runs, run_plan
from pdcouple.numeric.segmented import SegmentedLU
from pdcouple.numeric.residual import dd_rhs
from paper_cases import grid_sizes, nodal, paper_case, solve, system as system_of


def _system(method, bc, m, delta, solution="x**4", variant="text"):
    case = paper_case(method, bc, delta, m, variant, solution=solution)
    data = nodal(case)
    return case, grid_sizes(case), data, system_of(case, data)


def _constants(case):
    """h, E and the κ scaling of the case (K = κδ²/2 = kappa_factor · E; 1 for FDM)."""
    return case.disc.h, case.problem.E, case.disc.kappa_factor if case.disc.method != "FDM" else 1


def _entries(singles, pairs):
    """{(row, column): (hi, lo)} from a run plan split by ``pair_runs``."""
    out = {}
    for r0, length, col, a, lo, _ in singles:
        for i in range(r0, r0 + length):
            assert (i, col + i - r0) not in out
            out[i, col + i - r0] = (a, lo)
    for r0, length, k, a, lo, _ in pairs:
        for i in range(r0, r0 + length):
            for j in (i + k, i - k):
                assert (i, j) not in out
                out[i, j] = (a, lo)
    return out


@pytest.mark.parametrize("method,variant", [("FDM", "text"), ("MDCM", "text"), ("MSCM", "text"),
                                            ("MSCM", "published"), ("VHCM", "text")])
@pytest.mark.parametrize("bc", ["mixed", "dirichlet"])
@pytest.mark.parametrize("m", [1, 2, 5, 8])
def test_paired_runs_cover_the_band_once(method, variant, bc, m):
    case, sizes, _, system = _system(method, bc, m, Fraction(m, 40), variant=variant)
    A = dd_matrix(system.kernel, sizes, *_constants(case))
    plan, segments = run_plan(A.hi, A.lo, A.lower, A.upper)
    assert not segments
    singles, pairs = pair_runs(plan)
    assert _entries(singles, pairs) == _entries(plan, [])
    if method != "FDM" or bc == "dirichlet":
        assert pairs, "the symmetric stencils give pairs"


def test_paired_residual_is_double_double_accurate():
    case, sizes, _, system = _system("VHCM", "mixed", 6, Fraction(1, 10))
    h, E, kf = _constants(case)
    A = dd_matrix(system.kernel, sizes, h, E, kf)
    assert A._diagonals()[1]
    exact_ab = np.zeros(A.hi.shape, dtype=object)
    system.kernel.banded(*sizes, system.kernel.values(Fraction(1), h, kf, Fraction, E=E),
                         np.ones(sum(sizes) + 1, dtype=object), exact_ab)
    rng = np.random.default_rng(3)
    xh = rng.standard_normal(A.size)
    xl = xh * 2.0 ** -60 * rng.standard_normal(A.size)
    bh = rng.standard_normal(A.size) * 1e3
    s, c = A.residual(bh, np.zeros(A.size), xh, xl)
    for i in range(A.size):
        exact, scale = Fraction(bh[i]), abs(Fraction(bh[i]))
        for j in range(max(0, i - A.lower), min(A.size, i + A.upper + 1)):
            v = exact_ab[A.upper + i - j, j]
            if v:
                exact -= v * (Fraction(xh[j]) + Fraction(xl[j]))
                scale += abs(v * Fraction(xh[j]))
        assert abs(Fraction(s[i]) + Fraction(c[i]) - exact) <= scale * Fraction(1, 2 ** 103)


def test_in_place_update_is_two_sum_then_quick_two_sum():
    rng = np.random.default_rng(7)
    n = 3 * dd.BLOCK_ROWS + 5
    xh = rng.standard_normal(n) * 1e3
    xl = xh * 2.0 ** -55 * rng.standard_normal(n)
    d = rng.standard_normal(n) * 1e-4
    sh, se = dd.two_sum(xh, d)
    want_h, want_l = dd.quick_two_sum(sh, se + xl)
    size, scale = dd.accumulate(xh, xl, d.copy())
    assert np.array_equal(xh, want_h) and np.array_equal(xl, want_l)
    assert size == np.max(np.abs(d)) and scale == np.max(np.abs(want_h))


def test_finite_difference_runs_get_ldlt_and_solve_like_lapack():
    _, _, _, system = _system("MSCM", "mixed", 8, Fraction(1, 256))
    lu = SegmentedLU(system.ab, system.lower, system.upper)
    assert lu.runs and all(run[2].kind == "pt" for run in lu.runs)
    x = lu.solve(system.rhs)
    ref = scipy.linalg.solve_banded((system.lower, system.upper), system.ab, system.rhs)
    assert np.max(np.abs(x - ref)) <= 1e-9 * np.max(np.abs(ref))


def test_asymmetric_tridiagonal_run_falls_back_to_lu():
    n = 3000
    ab = np.zeros((3, n))
    ab[0, 1:] = 1.0          # A[i, i + 1]
    ab[1, :] = -4.0
    ab[2, :-1] = 2.0         # A[i + 1, i]: not symmetric
    ab[0, 1], ab[1, 0], ab[2, 0] = 0.0, 1.0, 0.0
    wide = np.zeros((5, n))
    wide[1:4] = ab           # padded to a (2, 2) band so that SegmentedLU splits it into runs
    wide[4, n - 3] = 0.5     # one wide row at the end: the core
    lu = SegmentedLU(wide, 2, 2)
    assert lu.runs and lu.runs[0][2].kind == "gt"
    b = np.arange(n, dtype=float)
    assert np.allclose(lu.solve(b), scipy.linalg.solve_banded((2, 2), wide, b), rtol=1e-12, atol=0)


def test_noise_floor_predicts_where_refinement_stagnates():
    """Refined well past convergence, the FDM reference's corrections settle at the noise of the
    double-double residual; the one-solve estimate must be of that size."""
    case, sizes, data, system = _system("FDM", "mixed", 8, Fraction(8, 3 * 10 ** 5))
    lu = SegmentedLU(system.ab, system.lower, system.upper)
    A = dd_matrix(system.kernel, sizes, *_constants(case))
    b = dd_rhs(system.kernel, sizes, data.fb, data.g, data.u0, data.ul)
    xh, xl = np.zeros(A.size), np.zeros(A.size)
    corrections, noise = [], None
    for step in range(9):
        rh, rl = A.residual(b[0], b[1], xh, xl)
        if step == 1:
            noise = refine.noise_floor(lu, rl)
        d = lu.solve(rh + rl)
        corrections.append(dd.accumulate(xh, xl, d)[0])
    floor = np.median(corrections[-4:])
    assert 0.05 * noise <= floor <= 20 * noise, (corrections, noise)


def test_early_stops_lose_nothing_above_the_noise_floor(monkeypatch):
    """The default stopping (reference to its noise floor, correction to the reference's error)
    against both refinements run to 2^-100 with no early stop, at δ = 1/2048, m = 8."""
    case = paper_case("MSCM", "mixed", Fraction(1, 2048), 8)
    fast = solve(case)
    noise = fast.refinement["reference"]["noise"]
    assert fast.refinement["converged"] and fast.refinement["reference"]["converged"]
    assert noise > 0

    original, calls = refine.refine, []

    def to_the_end(*args, **kwargs):
        kwargs.update(tol=2.0 ** -100, floor=0.0, estimate_noise=False)
        calls.append(kwargs)
        return original(*args, **kwargs)

    monkeypatch.setattr(refine, "refine", to_the_end)        # the reference (refined_solve)
    monkeypatch.setattr(delta_path, "refine", to_the_end)    # the correction (stable_delta)
    slow = solve(case)
    monkeypatch.undo()
    assert len(calls) == 2, "both refinements ran without early stops"
    assert slow.refinement["iterations"] >= fast.refinement["iterations"]
    assert np.max(np.abs(fast.delta - slow.delta)) <= 20 * noise + 2.0 ** -45 * abs(slow.delta_max)


def _large(method, bc, m, cells, variant="text"):
    return paper_case(method, bc, Fraction(m, cells), m, variant)


def _predicted(case):
    from pdcouple.symbolic.modeling_error import discrete_prediction
    p, d = case.problem, case.disc
    return float(discrete_prediction(p.length, p.patch.a, p.patch.b, d.delta, d.m, p.solution,
                                     p.bc, method=d.method, E=p.E).v_max)


@pytest.mark.parametrize("bc", ["mixed", "dirichlet"])
def test_mdcm_refinement_contracts_at_a_million_unknowns(bc):
    """MDCM's rows differ in scale by E/h² (displacement rows 1, peridynamic rows E/h²): without
    the row scaling of the core before gbtrf its correction contracted by only ~1e-2 per step at
    10⁶ unknowns (6 steps) and stagnated from 3·10⁶ on."""
    case = _large("MDCM", bc, 8, 333334)
    result = solve(case)
    assert result.refinement["converged"] and result.refinement["iterations"] <= 4
    assert result.delta_max == pytest.approx(_predicted(case), rel=1e-4)


@pytest.mark.slow
@pytest.mark.parametrize("method,variant", [("MDCM", "text"), ("MSCM", "text"), ("MSCM", "published"),
                                            ("VHCM", "text")])
@pytest.mark.parametrize("bc", ["mixed", "dirichlet"])
@pytest.mark.parametrize("m", [2, 8, 32])
def test_stable_delta_converges_at_three_million_unknowns(method, variant, bc, m):
    case = _large(method, bc, m, 10 ** 6, variant)
    result = solve(case)
    assert result.refinement["converged"] and result.refinement["reference"]["converged"]
    assert result.delta_max == pytest.approx(_predicted(case), rel=1e-4)
