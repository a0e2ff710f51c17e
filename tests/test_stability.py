"""Cancellation-safe Δ (numeric.delta, docs/stability.md) against exact-rational references.

Two references, both independent of the double-double code under test:

* ``solve_exact`` (banded rational elimination, python-flint) where it is affordable (N ≲ 1500);
* :func:`exact_refined`: iterative refinement whose residuals ``b − A x`` are evaluated *exactly*
  in integer arithmetic (x held as integers × 2^-S, the matrix as integers × 1/Q, the data f_b(x_k)
  as exact Fractions). Each step reduces the error by eps·cond(A); when the correction falls to
  2^-120 |x|, x equals the exact discrete solution of the exact-data problem to ~1e-36 relative,
  at O(N · bandwidth) big-integer operations per step instead of the superlinear cost of the
  rational elimination (214 s for one MSCM system at δ = 1/256, m = 8).

Tolerances: the float path must give Δ_max to 1e-8 relative. What remains after the
stable path is the rounding of the data f_b(x_k) and of the float64 nodes (common to both models,
entering Δ only through (S_CM − S_FDM) δf), measured at ≤ 3e-13 relative.
"""
from __future__ import annotations

import math
from fractions import Fraction
from types import SimpleNamespace

import numpy as np
import pytest

from banded_lu import BandedLU
from paper_cases import changed, grid_sizes, nodal, paper_case, reference, solve
from pdcouple.kernels import kernel
from pdcouple.model import make_options
from pdcouple.numeric.assemble import assemble
from pdcouple.numeric.delta import copy_nodes
from pdcouple.numeric.residual import dd_matrix
from pdcouple.symbolic.errors import InputError

S_BITS = 1140  # x = X · 2^-S: every double's bits (exponent ≥ -1074) land on integers
VARIANTS = (("MDCM", "text"), ("MSCM", "text"), ("MSCM", "published"), ("VHCM", "text"))
BCS = ("mixed", "dirichlet")


def _to_scaled_int(values: np.ndarray) -> np.ndarray:
    """Exact integers X with values = X · 2^-S (object array)."""
    mant, expo = np.frexp(values)
    ints = (mant * 2.0 ** 53).astype(np.int64).astype(object)
    shifts = (expo.astype(np.int64) - 53 + S_BITS).astype(object)
    assert all(s >= 0 for s in shifts)
    return np.array([int(i) << int(s) for i, s in zip(ints, shifts)], dtype=object)


def _int_matvec(ab: np.ndarray, lower: int, upper: int, X: np.ndarray) -> np.ndarray:
    n = ab.shape[1]
    acc = np.zeros(n, dtype=object)
    acc[:] = 0
    for d in range(lower + upper + 1):
        shift = d - upper
        j0, j1 = max(0, -shift), min(n, n - shift)
        if j0 < j1 and any(v != 0 for v in ab[d, j0:j1]):
            acc[j0 + shift:j1 + shift] += ab[d, j0:j1] * X[j0:j1]
    return acc


def exact_refined_solve(mod, sizes, h, E, kf, fb_exact, g, u0, ul, float_ab, offset=None, max_iter=40):
    """Exact-residual iterative refinement; returns (X, S) with the solution = X · 2^-S exactly
    to the last correction (below 2^-120 |x|). ``offset`` (integers at scale S) is added to x."""
    V = mod.values(Fraction(1), Fraction(h), Fraction(kf), Fraction, E=Fraction(E))
    Q = math.lcm(*(v.denominator for v in V))
    ones = np.ones(sum(sizes) + 1, dtype=object)
    lower, upper = mod.bands(*sizes)
    size = mod.size(*sizes)
    ab = np.zeros((lower + upper + 1, size), dtype=object)
    ab[:] = 0
    mod.banded(*sizes, np.array([int(v * Q) for v in V], dtype=object), ones, ab)
    b = np.zeros(size, dtype=object)
    b[:] = Fraction(0)
    mod.rhs(*sizes, np.asarray(fb_exact, dtype=object), Fraction(g), Fraction(u0), Fraction(ul), b)
    D = math.lcm(*(Fraction(v).denominator for v in b))
    B = np.array([int(Fraction(v) * D * Q) << S_BITS for v in b], dtype=object)
    denominator = D * Q << S_BITS
    X = np.zeros(size, dtype=object)
    X[:] = 0
    if offset is not None:
        X = X + offset
    lu = BandedLU(float_ab, lower, upper)
    for _ in range(max_iter):
        R = B - D * _int_matvec(ab, lower, upper, X)
        r = np.array([int(v) / denominator if v else 0.0 for v in R], dtype=float)
        d = lu.solve(r)
        X = X + _to_scaled_int(d)
        scale = max(abs(int(v)) for v in X) / (1 << S_BITS)
        if np.max(np.abs(d)) <= 2.0 ** -120 * scale:
            return X
    raise AssertionError("exact-residual refinement did not converge")


def exact_refined(case):
    """(Δ as floats, Δ_max) of ``case`` for exact data, by :func:`exact_refined_solve`."""
    p, d = case.problem, case.disc
    h, E = d.h, p.E
    fdm = changed(case, method="FDM")
    fsizes = grid_sizes(fdm)
    data = nodal(changed(case, arithmetic="exact"))
    ref = reference(case)
    fmod = kernel("FDM", p.bc, d.m)
    fab = assemble(fmod, fsizes, h, E, ref.data.fb, arithmetic="float64").ab
    XF = exact_refined_solve(fmod, fsizes, h, E, 1, data.fb, data.g, data.u0, data.ul, fab)
    XF = fmod.to_grid(*fsizes, XF)
    cmod = kernel(d.method, p.bc, d.m, d.kernel_variant)
    sizes = grid_sizes(case)
    cab = assemble(cmod, sizes, h, E, ref.data.fb, arithmetic="float64", kappa_factor=d.kappa_factor).ab
    offset = XF[copy_nodes(cmod, sizes)]
    XC = exact_refined_solve(cmod, sizes, h, E, d.kappa_factor, data.fb, data.g, data.u0,
                             data.ul, cab, offset=offset)
    diff = cmod.to_grid(*sizes, XC) - XF
    values = np.array([int(v) / (1 << S_BITS) for v in diff], dtype=float)
    return values, int(max(diff)) / (1 << S_BITS)


def _grid(deltas, ms):
    return [(method, variant, bc, delta, m) for method, variant in VARIANTS for bc in BCS
            for delta in deltas for m in ms]


def _relative(a, b):
    return abs(float(a) - float(b)) / abs(float(b))


# --- the reference itself, against the rational elimination --------------------------------------

@pytest.mark.parametrize("method,variant", VARIANTS)
@pytest.mark.parametrize("bc", BCS)
def test_exact_refined_reference_equals_rational_elimination(method, variant, bc):
    case = paper_case(method, bc, Fraction(1, 16), 4, variant)
    exact = solve(changed(case, arithmetic="exact"))
    values, dmax = exact_refined(case)
    assert dmax == pytest.approx(float(exact.delta_max), rel=1e-15)
    assert np.max(np.abs(values - np.array(exact.delta, dtype=float))) <= 1e-15 * abs(float(exact.delta_max))


def _layout_nodes(method, bc, m, variant, sizes):
    """The grid node of every unknown, from the copies of the symbolic layout."""
    from pdcouple.symbolic.layouts import build_layout
    anchors = {"0": 0, "a": sizes[0], "b": sizes[0] + sizes[1], "l": sum(sizes)}
    layout = build_layout(method, bc, m, variant)
    return np.concatenate([np.arange(anchors[c.first.anchor] + c.first.offset,
                                     anchors[c.last.anchor] + c.last.offset + 1)
                           for c in layout.copies])


def _without_copy_map(mod):
    """The kernel as one generated before kernels stated their copy map."""
    return SimpleNamespace(size=mod.size, to_grid=mod.to_grid)


def test_copy_nodes_match_the_layout():
    for method, variant in VARIANTS + (("FDM", "text"),):
        for bc in BCS:
            for m in (1, 2, 5, 8):
                case = paper_case(method, bc, Fraction(1, 8), m, variant)
                sizes = grid_sizes(case)
                expected = _layout_nodes(method, bc, m, variant, sizes)
                mod = kernel(method, bc, m, variant)
                assert np.array_equal(copy_nodes(mod, sizes), expected), (method, bc, m)


def test_copy_nodes_takes_the_kernels_own_map():
    case = paper_case("MSCM", "mixed", Fraction(1, 8), 2)
    sizes = grid_sizes(case)
    mod = kernel("MSCM", "mixed", 2)
    stated, asked = _layout_nodes("MSCM", "mixed", 2, "text", sizes)[::-1].copy(), []
    stating = SimpleNamespace(size=mod.size, to_grid=mod.to_grid,
                              copy_nodes=lambda *args: asked.append(args) or stated)
    assert np.array_equal(copy_nodes(stating, sizes), stated) and asked == [sizes]


def test_double_double_matrix_is_the_exact_matrix_rounded():
    case = paper_case("VHCM", "mixed", Fraction(1, 24), 3)
    sizes = grid_sizes(case)
    mod = kernel("VHCM", "mixed", 3)
    h, E = case.disc.h, case.problem.E
    A = dd_matrix(mod, sizes, h, E, 1)
    exact = assemble(mod, sizes, h, E, np.zeros(sum(sizes) + 1, dtype=object), arithmetic="exact").ab
    for d in range(exact.shape[0]):
        for j in range(0, exact.shape[1], 7):
            err = Fraction(A.hi[d, j]) + Fraction(A.lo[d, j]) - exact[d, j]
            assert abs(err) <= abs(exact[d, j]) * Fraction(1, 2 ** 104)


# --- the float path against the references -------------------------------------------------------

@pytest.mark.parametrize("method,variant,bc,delta,m", _grid([Fraction(1, 8), Fraction(1, 16)], (2, 4, 8)))
def test_stable_delta_max_matches_rational_elimination(method, variant, bc, delta, m):
    case = paper_case(method, bc, delta, m, variant)
    exact = solve(changed(case, arithmetic="exact"))
    result = solve(case)
    assert result.refinement["converged"] and result.refinement["reference"]["converged"]
    assert _relative(result.delta_max, exact.delta_max) <= 1e-8
    assert result.index_at_max == exact.index_at_max or \
        abs(float(exact.delta[result.index_at_max]) - float(exact.delta_max)) <= 1e-12 * abs(float(exact.delta_max))


@pytest.mark.parametrize("bc", BCS)
@pytest.mark.parametrize("delta,m", [(Fraction(1, 8), 4), (Fraction(1, 16), 8), (Fraction(1, 128), 8)])
def test_stable_delta_of_the_table3_variant(bc, delta, m):
    """The ``table3`` MSCM variant through the same cancellation-safe path, against the
    exact-residual reference."""
    case = paper_case("MSCM", bc, delta, m, "table3")
    values, dmax = exact_refined(case)
    result = solve(case)
    assert result.disc.variant == "table3" and result.converged
    assert _relative(result.delta_max, dmax) <= 1e-8
    assert np.max(np.abs(result.delta - values)) <= 1e-8 * abs(dmax)


@pytest.mark.parametrize("method,variant,bc,delta,m", _grid([Fraction(1, 32), Fraction(1, 128), Fraction(1, 256)], (2, 4, 8)))
def test_stable_delta_max_small_delta(method, variant, bc, delta, m):
    case = paper_case(method, bc, delta, m, variant)
    values, dmax = exact_refined(case)
    result = solve(case)
    assert _relative(result.delta_max, dmax) <= 1e-8
    assert np.max(np.abs(result.delta - values)) <= 1e-8 * abs(dmax)


@pytest.mark.slow
@pytest.mark.parametrize("method,variant,bc,delta,m",
                         _grid([Fraction(1, 512), Fraction(1, 1024), Fraction(1, 2048)], (2, 4, 8)))
def test_stable_delta_max_smallest_delta(method, variant, bc, delta, m):
    case = paper_case(method, bc, delta, m, variant)
    values, dmax = exact_refined(case)
    result = solve(case)
    assert result.refinement["converged"]
    assert _relative(result.delta_max, dmax) <= 1e-8
    assert np.max(np.abs(result.delta - values)) <= 1e-8 * abs(dmax)


def test_naive_path_loses_digits_that_the_stable_path_keeps():
    """At δ = 1/256, m = 8 the naive subtraction is off by ≳ 1e-6 relative for MDCM (docs table)."""
    case = paper_case("MDCM", "dirichlet", Fraction(1, 256), 8)
    _, dmax = exact_refined(case)
    stable, naive = solve(case), solve(changed(case, delta_method="naive"))
    assert _relative(stable.delta_max, dmax) <= 1e-12
    assert _relative(naive.delta_max, dmax) > 1e3 * _relative(stable.delta_max, dmax)


def test_stable_and_naive_agree_for_large_delta():
    case = paper_case("MSCM", "mixed", Fraction(1, 8), 2)
    assert _relative(solve(changed(case, delta_method="naive")).delta_max, solve(case).delta_max) <= 1e-9


def test_kappa_factor_goes_through_the_stable_path():
    case = paper_case("MDCM", "mixed", Fraction(1, 16), 2, kappa_factor=Fraction(9, 10))
    exact = np.array(solve(changed(case, arithmetic="exact")).delta, dtype=float)
    assert np.max(np.abs(solve(case).delta - exact)) <= 1e-10 * np.max(np.abs(exact))


def test_unknown_delta_method_is_refused():
    with pytest.raises(InputError) as caught:
        make_options(delta_method="fast")
    assert caught.value.argument == "delta_method" and "stable" in caught.value.rule
    with pytest.raises(InputError) as caught:
        changed(paper_case("MDCM", "mixed", Fraction(1, 8), 2), delta_method="fast")
    assert caught.value.argument == "delta_method"


def test_stable_path_does_not_import_sympy():
    import subprocess
    import sys
    code = ("import sys, pdcouple.numeric.delta, pdcouple.numeric.refine, pdcouple.numeric.residual, "
            "pdcouple.numeric.dd, pdcouple.numeric.segmented; "
            "assert 'sympy' not in sys.modules, 'sympy imported'")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
