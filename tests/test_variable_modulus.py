"""A modulus E(x) that varies along the bar (docs/discretization.md).

Finite-difference rows with the midpoint averages E_{k±½} = (E_k + E_{k±1})/2, peridynamic rows with
the bond stiffness κ_{k,l} = (E_k + E_l)/δ_k², stress rows E_k · D u; manufactured solutions get
f_b = −(E u′)′ and g = E(ℓ) u′(ℓ). Checked: the assembled entries against those formulas, exactly;
exactness for a linear E and a quadratic u (every row is then exact); second-order convergence of
FDM in h and of every coupling and PD in δ at fixed m; the cancellation-safe Δ against mpmath; and
the refusal of moduli that are not positive and finite on the closed bar.
"""
from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
import sympy as sp

import pdcouple
from paper_cases import paper_case, system
from pdcouple.cli import main
from pdcouple.model import make_problem
from pdcouple.symbolic.errors import InputError
from pdcouple.symbolic.expressions import x
from pdcouple.symbolic.manufactured import manufactured
from pdcouple.symbolic.stencils import trapezoid_weights

METHODS = ("FDM", "MDCM", "MSCM", "VHCM", "PD")
SMOOTH = "1 + x/4 + sin(2*x)/8"
SOLUTIONS = {"mixed": "sin(x) + x**2", "dirichlet": "sin(x)*(3 - x)"}


def _E(t: Fraction) -> Fraction:
    return 1 + t / 4 + t * t / 9


def test_manufactured_data_are_derived_with_the_modulus():
    man = manufactured("sin(x)", "1 + x**2")
    E = 1 + x**2
    assert sp.simplify(man.fb - (-sp.diff(E * sp.cos(x), x))) == 0
    assert sp.simplify(man.traction(3) - 10 * sp.cos(3)) == 0
    assert sp.expand(manufactured("x**4", 3).fb + 36 * x**2) == 0   # constant E: −E u″


@pytest.mark.parametrize("method", ["FDM", "PD"])
def test_assembled_rows_use_the_nodal_moduli(method):
    """FD row k: −E_{k−½}, E_{k−½} + E_{k+½}, −E_{k+½} (over h²); PD row k with horizon q h: bond
    entries −ω_j/(j h) · (E_k + E_{k±j})/δ_k² and the centre the negated sum, exactly."""
    delta = Fraction(1, 4)
    case = paper_case(method, "mixed", delta, 3, solution="x**2", E="1 + x/4 + x**2/9", arithmetic="exact")
    sysm = system(case)
    ab, upper = sysm.ab, sysm.upper
    h = case.disc.h
    entry = lambda i, j: ab[upper + i - j, j]
    n = sysm.n
    for k in (1, 2, 5, n // 2, n - 2):
        if method == "FDM":
            lo, hi = (_E(k * h) + _E((k - 1) * h)) / 2, (_E(k * h) + _E((k + 1) * h)) / 2
            assert (entry(k, k - 1), entry(k, k), entry(k, k + 1)) == (-lo / h**2, (lo + hi) / h**2, -hi / h**2)
            continue
        q = min(k, n - k, 3)
        weights = trapezoid_weights(q)
        bonds = {}
        for j in range(1, q + 1):
            for l in (k - j, k + j):
                bonds[l] = -Fraction(weights[j - 1]) * h / (j * h) * (_E(k * h) + _E(l * h)) / (q * h) ** 2
                assert entry(k, l) == bonds[l]
        assert entry(k, k) == -sum(bonds.values())
        assert all(entry(k, l) == 0 for l in range(max(0, k - upper), k + sysm.lower + 1) if l not in bonds and l != k
                   and 0 <= l <= n)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("bc,solution", [("mixed", "x**2 - x + 1"), ("dirichlet", "x*(3 - x)")])
def test_linear_modulus_and_quadratic_solution_exact(method, bc, solution):
    """E linear, u quadratic: the midpoint fluxes and the bond sums are exact, so is every solution."""
    solved = pdcouple.solve(method=method, delta="1/4", m=3, bc=bc, solution=solution, E="1 + x/4",
                            arithmetic="exact")
    assert solved.max_error == 0


def _slope(hs, errors) -> float:
    return float(np.polyfit(np.log(hs), np.log(errors), 1)[0])


@pytest.mark.parametrize("bc", ["mixed", "dirichlet"])
@pytest.mark.parametrize("method", METHODS)
def test_second_order_with_variable_modulus(method, bc):
    """max |u_method − u| over three δ (m = 2 fixed; FDM in h): observed order within 0.15 of 2."""
    deltas = [Fraction(1, 8), Fraction(1, 16), Fraction(1, 32)]
    errors = [pdcouple.solve(method=method, delta=d, m=1 if method == "FDM" else 2, bc=bc,
                             solution=SOLUTIONS[bc], E=SMOOTH).max_error for d in deltas]
    assert abs(_slope([float(d) for d in deltas], errors) - 2) <= 0.15, errors


@pytest.mark.parametrize("method,reference", [("MDCM", "FDM"), ("MSCM", "FDM"), ("VHCM", "PD"), ("PD", "FDM")])
def test_stable_delta_with_variable_modulus_matches_mpmath(method, reference):
    """The refinement's residuals use E_k as double-doubles from a 40-digit evaluation: Δ keeps its digits."""
    kw = dict(method=method, delta=Fraction(1, 32), m=4, E="1 - (1/2)*exp(-200*(x - 3/2)**2)",
              solution="sin(x) + x**2", reference=reference)
    stable = pdcouple.solve(**kw)
    precise = pdcouple.solve(**kw, arithmetic="mpmath:40")
    target = np.array([float(v) for v in precise.delta])
    scale = np.max(np.abs(target))
    assert scale > 1e-6 and stable.converged
    assert np.max(np.abs(stable.delta - target)) <= 1e-12 * scale


def test_constant_expression_is_the_rational():
    assert make_problem(length=3, E="3/2").E == Fraction(3, 2)
    assert make_problem(length=3, E=" 1 + x/4 ").E == "1 + x/4"
    one = pdcouple.solve(method="MSCM", delta="1/8", m=2, E="1")
    assert one.record()["E"] == "1"


@pytest.mark.parametrize("E,where", [("1 - x", "x = 1"), ("1/x", "x = 0"), ("log(x - 1)", "x = 0"),
                                     ("sqrt(x - 1)", "x = 0")])
def test_modulus_not_positive_on_the_bar_is_refused(E, where):
    with pytest.raises(InputError) as info:
        make_problem(length=3, E=E)
    rule = info.value.rule
    assert info.value.argument == "E" and where in rule and ("positive" in rule or "finite" in rule)


@pytest.mark.parametrize("E", ["1 - x", "y + 1", "exp(1000*x)", "0", "-2"])
def test_cli_refuses_a_bad_modulus_in_one_line(E, capsys):
    assert main(["solve", "--method=MDCM", "--delta=1/8", "--m=2", f"--E={E}", "--json"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("pdcouple: error: --E: ")


def test_exact_arithmetic_needs_a_rational_modulus(capsys):
    assert main(["solve", "--method=MDCM", "--delta=1/8", "--m=2", "--E=1 + exp(x)", "--arithmetic=exact"]) == 2
    assert "--arithmetic" in capsys.readouterr().err


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("bc", ["mixed", "dirichlet"])
def test_constant_modulus_through_the_nodal_path_gives_the_constant_numbers(method, bc):
    """E = 3/2 written as an expression of x goes through the nodal moduli (float matrix from E_k,
    double-double E_k in the residuals): Δ and u agree with the constant-E run to 1e-13 relative."""
    kw = dict(method=method, delta=Fraction(1, 32), m=4, bc=bc, solution=SOLUTIONS[bc])
    nodal = pdcouple.solve(**kw, E="3/2 + 0*x")
    constant = pdcouple.solve(**kw, E="3/2")
    assert nodal.problem.constant_E is None and constant.problem.constant_E == Fraction(3, 2)
    scale = max(np.max(np.abs(constant.delta)), 1e-300)
    assert np.max(np.abs(nodal.delta - constant.delta)) <= 1e-13 * scale or method == "FDM"
    assert np.max(np.abs(nodal.u_cm - constant.u_cm)) <= 1e-13 * np.max(np.abs(constant.u_cm))
