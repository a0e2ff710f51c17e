"""Property-based tests: random rational configurations.

* Degree of precision three (section 6.1): any cubic with rational coefficients is reproduced
  exactly by the exact path: u_CM = u_FDM = u at every node, Δ == 0 as Fractions.
* Float path within a bound from the condition number. For a cubic the exact Δ is 0, so the float
  Δ is pure error. Perturbation theory for A x = b (Higham, *Accuracy and Stability of Numerical
  Algorithms*, 2nd ed., Thm. 7.2 and §9.4) gives ‖x̂ − x‖₂ ≤ cond₂(A) · η · ‖x‖₂ / (1 − cond₂ η)
  for a normwise backward error η; banded LU with partial pivoting, the rounding of the matrix
  entries and of the data f_b(x_k) give η ≤ c_n eps with c_n a small multiple of the bandwidth
  (growth factors stay O(1) here). So the naive Δ obeys
      ‖Δ‖_∞ ≤ ‖Δ‖₂ ≤ c eps (cond₂(A_CM) ‖U‖₂ + cond₂(A_FDM) ‖u‖₂),   c = 4 (l + u + 1).
  The stable path solves A D = b − A P u_FDM with an exact residual: the only error left is the
  data rounding, ‖Δ‖₂ ≤ c eps (‖A_CM⁻¹‖₂ + ‖A_FDM⁻¹‖₂) ‖b‖₂, far below the naive bound
  (cond₂ from pdcouple.numeric.conditioning, dense SVD at these sizes).
"""
from __future__ import annotations

from fractions import Fraction

import numpy as np
from hypothesis import HealthCheck, assume, given, settings, strategies as st

from pdcouple.numeric.assemble import assemble
from pdcouple.numeric.conditioning import cond2_dense
from paper_cases import changed, grid_sizes, nodal, paper_case, solve
from pdcouple.kernels import kernel
from pdcouple.symbolic.errors import InputError
from pdcouple.symbolic.vocabulary import VARIANTS as MSCM_VARIANTS

EPS = np.finfo(float).eps
VARIANTS = (("MDCM", "text"),) + tuple(("MSCM", v) for v in MSCM_VARIANTS) + (("VHCM", "text"),)
PROPERTY = settings(max_examples=40, deadline=None, database=None, suppress_health_check=[HealthCheck.too_slow])

small_rationals = st.builds(Fraction, st.integers(-9, 9), st.integers(1, 9))


@st.composite
def configurations(draw, degree=3):
    method, variant = draw(st.sampled_from(VARIANTS))
    bc = draw(st.sampled_from(("mixed", "dirichlet")))
    m = draw(st.integers(1, 4))
    delta = Fraction(1, draw(st.integers(2, 12))) * draw(st.sampled_from([1, 1, Fraction(3, 2), 2]))
    h = delta / m
    n1 = draw(st.integers(m + 3, 3 * m + 8))
    nd = draw(st.integers(2 * m + 2, 4 * m + 8))
    n2 = draw(st.integers(m + 3, 3 * m + 8))
    coeffs = [draw(small_rationals) for _ in range(degree + 1)]
    coeffs[degree] = coeffs[degree] or Fraction(1)
    solution = " + ".join(f"({c.numerator}/{c.denominator})*x**{k}" for k, c in enumerate(coeffs))
    E = draw(st.sampled_from([Fraction(1), Fraction(3, 7), Fraction(1000), Fraction(1, 1000)]))
    case = paper_case(method, bc, delta, m, variant, length=(n1 + nd + n2) * h, a=n1 * h, b=(n1 + nd) * h,
                      solution=solution, E=E)
    try:
        grid_sizes(case)
    except InputError:
        assume(False)
    return case


@PROPERTY
@given(case=configurations())
def test_cubic_reproduced_exactly(case):
    result = solve(changed(case, arithmetic="exact"))
    assert result.max_error == 0
    assert all(v == 0 for v in result.delta)


def _matrices(case):
    """The float64 systems of the coupled method and of FDM (matrices only)."""
    out = {}
    for method in (case.disc.method, "FDM"):
        other = changed(case, method=method)
        sizes = grid_sizes(other)
        mod = kernel(method, case.problem.bc, case.disc.m, other.disc.kernel_variant)
        out[method] = assemble(mod, sizes, case.disc.h, case.problem.E, np.zeros(sum(sizes) + 1))
    return out


@PROPERTY
@given(case=configurations())
def test_float_error_within_condition_bound(case):
    stable = solve(case)
    naive = solve(changed(case, delta_method="naive"))
    systems = _matrices(case)
    cm, fdm = systems[case.disc.method], systems["FDM"]
    c = 4 * (cm.lower + cm.upper + 1)
    A_cm, A_f = cm.dense(), fdm.dense()
    cond_cm, cond_f = cond2_dense(A_cm), cond2_dense(A_f)
    u = np.asarray(stable.u_fdm, dtype=float)
    norm_U = np.sqrt(2.0) * np.linalg.norm(u)  # every node is held by at most two copies
    naive_bound = c * EPS * (cond_cm * norm_U + cond_f * np.linalg.norm(u))
    assert np.max(np.abs(naive.delta)) <= naive_bound
    data = nodal(case)
    b_norm = np.linalg.norm(np.concatenate((data.fb, [data.g, data.u0, data.ul])))
    inv_norms = cond_cm / np.linalg.norm(A_cm, 2) + cond_f / np.linalg.norm(A_f, 2)
    stable_bound = c * EPS * inv_norms * b_norm
    assert np.max(np.abs(stable.delta)) <= stable_bound
    assert stable_bound <= naive_bound


@PROPERTY
@given(case=configurations(degree=4))
def test_quartic_float_delta_matches_exact(case):
    exact = np.array(solve(changed(case, arithmetic="exact")).delta, dtype=float)
    result = solve(case)
    scale = np.max(np.abs(exact))
    assume(scale > 0)
    assert np.max(np.abs(result.delta - exact)) <= 1e-10 * scale
