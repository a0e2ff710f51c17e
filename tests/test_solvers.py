"""The three solvers agree: exact (python-flint and the Fraction fallback), mpmath and float64."""
from __future__ import annotations

from fractions import Fraction

import mpmath
import numpy as np
import pytest

from pdcouple.numeric.assemble import assemble
from pdcouple.numeric.exact import PROGRESS_CALLS, exact_split
from pdcouple.numeric.solve import have_flint, solve, solve_exact, solve_float, solve_mpmath
from pdcouple.numeric.kernels import shipped_kernel as kernel


def _system(arithmetic, method="MSCM", variant="published", m=4, outer=9):
    n1, nd, n2 = 8 * m // 2 + 4, 10, outer
    h = Fraction(1, 3 * m)
    xs = [k * h for k in range(n1 + nd + n2 + 1)]
    fb = [-12 * t * t + Fraction(1, 7) for t in xs]
    return assemble(kernel(method, "mixed", m, variant), (n1, nd, n2), h, Fraction(5, 3), fb, Fraction(9, 2),
                    Fraction(1, 3), 0, arithmetic)


@pytest.mark.skipif(not have_flint(), reason="python-flint not installed")
def test_flint_and_fraction_fallback_agree_exactly():
    system = _system("exact")
    a = solve_exact(system, use_flint=True)
    b = solve_exact(system, use_flint=False)
    assert all(isinstance(v, Fraction) for v in a)
    assert list(a) == list(b)


def test_exact_solution_satisfies_the_system():
    system = _system("exact", "VHCM", "text", 3)
    U = solve_exact(system, use_flint=False)
    dense = [[Fraction(0)] * system.size for _ in range(system.size)]
    for d in range(system.lower + system.upper + 1):
        for j in range(system.size):
            i = j + d - system.upper
            if 0 <= i < system.size:
                dense[i][j] = system.ab[d, j]
    for i in range(system.size):
        assert sum(dense[i][j] * U[j] for j in range(system.size)) == system.rhs[i]


@pytest.mark.parametrize("dps", [30, 60])
def test_mpmath_matches_exact_to_its_precision(dps):
    exact = solve_exact(_system("exact"))
    with mpmath.workdps(dps):
        approx = solve_mpmath(_system("mpmath"))
        worst = max(abs(a - mpmath.mpf(e.numerator) / e.denominator) / max(1, abs(e)) for a, e in zip(approx, exact))
        assert worst < mpmath.mpf(10) ** (6 - dps)


def test_float_matches_exact():
    exact = np.array([float(v) for v in solve_exact(_system("exact"))])
    assert np.allclose(solve_float(_system("float64")), exact, rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("method,variant,bc,m", [("MSCM", "text", "mixed", 8), ("MSCM", "published", "dirichlet", 3),
                                                 ("VHCM", "text", "mixed", 5), ("MDCM", "text", "dirichlet", 1),
                                                 ("FDM", "text", "mixed", 1)])
def test_segmented_lu_matches_lapack_on_large_systems(method, variant, bc, m):
    """The segmented LU (tridiagonal runs folded into a banded core) is backward stable like LAPACK gbsv:
    the normwise backward error ‖A x − b‖ / (‖A‖ ‖x‖ + ‖b‖) stays a modest multiple of eps for both."""
    import scipy.linalg
    from pdcouple.numeric.segmented import SegmentedLU
    rng = np.random.default_rng(7)
    n1, nd, n2 = 1500 + m, 1200, 1700
    h = Fraction(1, 900)
    system = assemble(kernel(method, bc, m, variant), (n1, nd, n2), h, 2.0, rng.standard_normal(n1 + nd + n2 + 1),
                      0.3, 0.1, -0.2)
    assert system.size > 2048
    ref = scipy.linalg.solve_banded((system.lower, system.upper), system.ab, system.rhs)
    ab_before = system.ab.copy()
    lu = SegmentedLU(system.ab, system.lower, system.upper)
    A = system.sparse()
    norm_a = np.max(np.abs(A).sum(axis=1))

    def backward_error(x, b):
        return np.max(np.abs(A @ x - b)) / (norm_a * np.max(np.abs(x)) + np.max(np.abs(b)))

    for rhs in (system.rhs, rng.standard_normal(system.size)):
        got = lu.solve(rhs)
        expect = scipy.linalg.solve_banded((system.lower, system.upper), system.ab, rhs)
        assert backward_error(got, rhs) <= 50 * np.finfo(float).eps
        assert backward_error(got, rhs) <= 10 * max(backward_error(expect, rhs), np.finfo(float).eps)
    assert np.array_equal(system.ab, ab_before)
    assert np.allclose(solve_float(system), ref, rtol=1e-6, atol=1e-9 * np.max(np.abs(ref)))


def _recorder():
    calls = []
    return calls, lambda done, total: calls.append((done, total))


def _check_reports(calls, size):
    """At most PROGRESS_CALLS reports, rows strictly increasing, the last one (size, size)."""
    assert 1 <= len(calls) <= PROGRESS_CALLS
    assert all(total == size for _, total in calls)
    done = [d for d, _ in calls]
    assert done == sorted(set(done)) and done[-1] == size and all(0 < d < size for d in done[:-1])


@pytest.mark.parametrize("use_flint", [True, False] if have_flint() else [False])
@pytest.mark.parametrize("outer", [9, 400])
def test_exact_progress_reports_rows_and_changes_nothing(use_flint, outer):
    system = _system("exact", outer=outer)
    assert exact_split(system.ab, system.lower, system.upper) is not None   # both ends eliminated
    calls, report = _recorder()
    with_progress = solve_exact(system, use_flint=use_flint, progress=report)
    _check_reports(calls, system.size)
    if system.size > PROGRESS_CALLS:
        assert len(calls) >= PROGRESS_CALLS // 2, "reports spread over the rows, not only the last"
    assert list(with_progress) == list(solve_exact(system, use_flint=use_flint))


def test_solve_passes_progress_to_exact_and_mpmath_only():
    for arithmetic in ("exact", "mpmath"):
        system = _system(arithmetic, "VHCM", "text", 3)
        calls, report = _recorder()
        with mpmath.workdps(30):
            solve(system, progress=report)
        _check_reports(calls, system.size)
    calls, report = _recorder()
    solve(_system("float64"), progress=report)
    assert calls == []
