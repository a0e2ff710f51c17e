"""Studies of section 6, checked against independent computations.

The fitted orders are checked on synthetic results whose order is known exactly, and on real
solves against the expected order 2; the m-convergence against the closed-form modeling error
v_max (section 3.2), whose distance to the h → 0 limit of Δ_max is O(δ³); the κ study against max |Δ| recomputed from the solved cases and against
the structure of the perturbation (Δ is affine in c to O(δ²), so max |Δ| is convex in c).
"""
from __future__ import annotations

from fractions import Fraction
from types import SimpleNamespace

import numpy as np
import pytest

from pdcouple import studies
from pdcouple.numeric.conditioning import loglog_slope
from pdcouple.symbolic.modeling_error import modeling_error
from pdcouple.symbolic.vocabulary import horizon_of

from paper_cases import QUARTIC, paper_case, solve
from scene_helpers import run_json, scene_text, write_scene


def _synthetic(delta: Fraction, p: float, sign: float = 1.0):
    """A result whose Δ(x) = sign δ^p g(x) and error δ^(p+1): its orders are p and p + 1 exactly."""
    x = np.linspace(0.0, 3.0, 49)
    g = np.exp(-(x - 1.5) ** 2) + 0.1 * np.sin(5 * x)
    d = sign * float(delta) ** p * g
    disc = SimpleNamespace(delta=delta, h=delta / 2, m=2)
    return SimpleNamespace(disc=disc, delta=d, delta_max=float(np.max(d)), max_error=float(delta) ** (p + 1))


@pytest.mark.parametrize("p", [1.5, 2.0, 3.0])
def test_delta_convergence_recovers_a_known_order(p):
    results = [_synthetic(Fraction(1, n), p) for n in (8, 16, 32, 64)]
    study = studies.delta_convergence(results[::-1])            # the input order does not matter
    assert [row["delta"] for row in study["rows"]] == ["1/8", "1/16", "1/32", "1/64"]
    assert study["order_delta_max"] == pytest.approx(p, abs=1e-9)
    assert study["order_max_abs_delta"] == pytest.approx(p, abs=1e-9)
    assert study["order_max_error"] == pytest.approx(p + 1, abs=1e-9)


def test_delta_convergence_uses_the_maximum_not_the_mean():
    # Δ = δ² on one node and δ³ elsewhere: the maximum converges at order 2, the mean near 3.
    results = []
    for n in (8, 16, 32, 64):
        delta = Fraction(1, n)
        d = np.full(1000, float(delta) ** 3)
        d[500] = float(delta) ** 2
        results.append(SimpleNamespace(disc=SimpleNamespace(delta=delta, h=delta / 2, m=2), delta=d,
                                       delta_max=float(d.max()), max_error=float(delta) ** 2))
    assert studies.delta_convergence(results)["order_max_abs_delta"] == pytest.approx(2, abs=1e-9)


def test_delta_convergence_is_quadratic():
    results = [solve(paper_case("MSCM", "mixed", Fraction(1, n), 2)) for n in (8, 16, 32, 64)]
    study = studies.delta_convergence(results)
    # Δ_max = v_max + O(δ³) (eq. 70 has a δ³ term): the fitted order sits slightly above 2
    assert study["order_delta_max"] == pytest.approx(2, abs=0.25)
    assert study["order_max_abs_delta"] == pytest.approx(2, abs=0.25)


def _v_max(delta: Fraction) -> float:
    """The closed-form v_max (section 3.2) of VHCM's horizon profile, Dirichlet quartic."""
    return float(modeling_error(3, 1, 2, delta, QUARTIC["dirichlet"], "dirichlet", horizon=horizon_of("VHCM")).v_max)


def test_m_convergence_study_against_the_closed_form_v_max():
    delta = Fraction(1, 8)
    exact = _v_max(delta)
    results = [solve(paper_case("VHCM", "dirichlet", delta, m)) for m in (2, 4, 8, 16)]
    study = studies.m_convergence(results, v_max=exact)
    gaps = [abs(float(r.delta_max) - exact) for r in results]          # recomputed here
    assert [row["gap_to_v_max"] for row in study["rows"]] == pytest.approx(gaps, rel=1e-12)
    assert max(gaps) / exact < 0.1                 # a wrong v_max (e.g. 10/81 δ², 16 % off) fails here
    changes = [row["change_to_next"] for row in study["rows"]]
    assert changes[-1] is None and changes[0] > changes[1] > changes[2]
    assert study["order_change"] > 1


def test_the_h_limit_of_delta_max_is_v_max_up_to_delta_cubed():
    """At fixed δ, Δ_max converges as h → 0 (order 2 in h); its limit, by Richardson extrapolation
    from m = 8 and 16, differs from the closed-form v_max (O(δ²)) by O(δ³) (eq. 70)."""
    deltas = [Fraction(1, n) for n in (8, 16, 32)]
    gaps = []
    for delta in deltas:
        d8, d16 = (float(solve(paper_case("VHCM", "dirichlet", delta, m)).delta_max) for m in (8, 16))
        limit = d16 + (d16 - d8) / 3
        gaps.append(abs(limit - _v_max(delta)))
        assert gaps[-1] / _v_max(delta) < 2 * float(delta)            # relative O(δ)
    order = loglog_slope(deltas, gaps)
    assert 2.5 < order < 3.5


def _max_abs(result) -> float:
    return float(np.max(np.abs(np.asarray(result.delta, dtype=float))))


def test_kappa_study_against_recomputed_max_abs_delta():
    delta = Fraction(1, 8)
    cs = [Fraction(c, 10) for c in range(-5, 6)]
    pairs = [(c, solve(paper_case("MDCM", "dirichlet", delta, 2,
                                     kappa_factor=studies.kappa_factor(c, delta)))) for c in cs]
    study = studies.kappa_study(pairs)
    sizes = {c: _max_abs(r) for c, r in pairs}
    best_c = min(sizes, key=sizes.get)
    assert study["best_c"] == f"{best_c.numerator}/{best_c.denominator}"
    assert study["reduction"] == pytest.approx(sizes[Fraction(0)] / sizes[best_c], rel=1e-12)
    assert study["reduction"] > 1                       # the nominal κ is not the best here
    # Δ(c) is affine in c up to O(δ²) relative (κ enters the PD rows linearly, eq. 9): the
    # second difference is at most a few δ² of the first, and max |Δ| is convex in c.
    d = {c: np.asarray(r.delta, dtype=float) for c, r in pairs}
    half = Fraction(1, 2)
    first = np.max(np.abs(d[half] - d[Fraction(0)]))
    second = np.max(np.abs(d[half] - 2 * d[Fraction(0)] + d[-half]))
    assert second <= 4 * float(delta) ** 2 * first
    values = [sizes[c] for c in cs]
    slack = 4 * float(delta) ** 2 * max(abs(b - a) for a, b in zip(values, values[1:]))
    assert all(values[i - 1] - 2 * values[i] + values[i + 1] >= -slack for i in range(1, len(cs) - 1))
    nominal = next(r for r in study["rows"] if r["c"] == "0")
    assert nominal["kappa_exact"] == "128"  # κ = 2E/δ² at δ = 1/8 (eq. 9)
    assert next(r for r in study["rows"] if r["c"] == "1/2")["kappa_exact"] == "129"


def test_kappa_study_scene_matches_direct_solves(tmp_path):
    text = scene_text(nonlocal__delta='"1/8"', nonlocal__m="2", methods__use='["MDCM", "MSCM"]',
                      output__want='["kappa_study"]') + '[kappa]\nc = ["-1/2", "0", "1/2"]\n'
    doc = run_json(write_scene(tmp_path, text))
    records = doc["results"]["kappa_study"]
    assert sorted(r["method"] for r in records) == ["MDCM", "MSCM"]
    delta = Fraction(1, 8)
    for record in records:
        sizes = {c: _max_abs(solve(paper_case(record["method"], "mixed", delta, 2,
                                                 kappa_factor=studies.kappa_factor(c, delta))))
                 for c in (Fraction(-1, 2), Fraction(0), Fraction(1, 2))}
        best = min(sizes, key=sizes.get)
        assert record["best_c"] == (str(best.numerator) if best.denominator == 1 else f"{best.numerator}/{best.denominator}")
        assert record["best_max_abs_delta"] == pytest.approx(sizes[best], rel=1e-9)
    assert sum(e["product"] == "solve" for e in doc["computed"]) == 6


def test_condition_study_exponents():
    # synthetic condition numbers with a known growth: n² and n^1.5 at h = 1/(2n), i.e. h^-2, h^-1.5
    entries = [("FDM", Fraction(1, n), Fraction(1, 2 * n), {"paper": n ** 2.0, "equilibrated": n ** 1.5})
               for n in (8, 16, 32)]
    study = studies.condition_study(entries)
    assert study["growth_exponent_in_h"]["FDM"]["paper"] == pytest.approx(-2)
    assert study["growth_exponent_in_h"]["FDM"]["equilibrated"] == pytest.approx(-1.5)
