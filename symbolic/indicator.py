"""Where the local model departs from the nonlocal one: the flux defect of PD against FD with E(x).

The rows of both discrete models at a node x (extensions §1, §4) are one formula,

    L_q[u](x) = Σ_{s=±1} Σ_{j=1..q} ω_j/(j h) · (E(x) + E(x + s j h))/(q h)² · (u(x) − u(x + s j h)),

with trapezoid weights ω_j = h (j < q), h/2 (j = q): q = m is the peridynamic row of horizon δ = q h
and q = 1 the finite-difference row −[E_{k+½}(u_{k+1} − u_k) − E_{k−½}(u_k − u_{k−1})]/h², since then
E_{k±½} = (E_k + E_{k±1})/2. The nonlocal model adds D_q = L_q − L_1.

Taylor (e_a = E^(a)(x), u_b = u^(b)(x), S_p(q) = Σ_{j<q} j^p + q^p/2 the trapezoid power sum):

    L_q[u] = −(2/q²) Σ_{n even ≥ 2} h^(n−2) S_{n−1}(q) P_n,   P_n = Σ_{a+b=n, b≥1} C_a u_b / b!,
    C_0 = 2 e_0,  C_a = e_a / a!,

so D_q = −2 Σ_{n ≥ 4} h^(n−2) (S_{n−1}(q)/q² − S_{n−1}(1)) P_n (the n = 2 terms agree: both models
are consistent). Both rows conserve momentum, so D_q = −dΨ_q/dx for a *flux defect* Ψ_q, the bond
force of the nonlocal model across a section minus the local stress there; its leading term is

    Ψ_q = (q² − 1) h²/24 · (E u‴ + E′ u″ + 2 E″ u′) + O(h⁴).

With E constant and u a cubic, every term vanishes (the a = 0 terms need u_b with b = n ≥ 4): the two
models agree exactly, which is the degree of precision three of the couplings. Otherwise the defect
is generated where E varies (extensions §6).

On the local solution the derivatives of u follow from equilibrium (E u′)′ = −f_b and the stress
σ = E u′: u′ = σ/E and, differentiating, u^(k+1) = −(f_b^(k−1) + Σ_{i≥1} C(k, i) E^(i) u^(k+1−i))/E.
:func:`local_source` and :func:`local_flux_defect` are D_q and Ψ_q written in x and σ for a given
E(x) and f_b(x), evaluated on the local solution's stress by ``pdcouple.adapt``.

The indicator is D_q on the local solution (:func:`local_source`): it vanishes exactly for cubics
with constant E. Its integral over a stretch of rows is a difference of Ψ_q (:func:`local_flux_defect`),
which is how ``pdcouple.adapt`` integrates it.

Main entry points: :func:`row`, :func:`expansion`, :func:`source`, :func:`flux_defect`,
:func:`local_source`, :func:`local_flux_defect`.
"""
from __future__ import annotations

from functools import lru_cache

import sympy as sp

from .expressions import x
from .stencils import h, trapezoid_weights
from .taylor import trapezoid_power_sum

q = sp.Symbol("q", positive=True, integer=True)
sigma = sp.Symbol("sigma", real=True)
JET = 12                                    # derivatives carried in the jets e_a, u_b
e = sp.symbols(f"e0:{JET}", real=True)     # E^(a)(x)
du = sp.symbols(f"u0:{JET}", real=True)    # u^(b)(x)


def row(nodes: int, E, u, at=x, step=h) -> sp.Expr:
    """L_q[u] at ``at`` with q = ``nodes``, exactly (``E`` and ``u`` callables of one argument)."""
    total = sp.Integer(0)
    for j, w in enumerate(trapezoid_weights(nodes), start=1):
        for s in (1, -1):
            y = at + s * j * step
            total += w * step / (j * step) * (E(at) + E(y)) / (nodes * step) ** 2 * (u(at) - u(y))
    return total


def _moment(n: int) -> sp.Expr:
    """P_n = Σ_{a+b=n, b≥1} C_a u_b / b! of the module docstring."""
    return sp.Add(*[(2 * e[0] if a == 0 else e[a] / sp.factorial(a)) * du[n - a] / sp.factorial(n - a)
                    for a in range(0, n)])


@lru_cache(maxsize=None)
def expansion(order: int, nodes=q) -> dict[int, sp.Expr]:
    """The terms of D_q = L_q − L_1 up to h^order: {power of h: polynomial in e_a, u_b} (q symbolic
    by default, or an integer)."""
    terms = {}
    for n in range(4, order + 3, 2):
        factor = trapezoid_power_sum(n - 1).subs(sp.Symbol("q", real=True), nodes) / nodes ** 2 \
            - trapezoid_power_sum(n - 1).subs(sp.Symbol("q", real=True), 1)
        terms[n - 2] = sp.expand(-2 * sp.factor(factor) * _moment(n))
    return terms


def total_derivative(expr: sp.Expr) -> sp.Expr:
    """d/dx of a polynomial in the jets: e_a → e_{a+1}, u_b → u_{b+1}."""
    return sp.expand(sum(sp.diff(expr, e[a]) * e[a + 1] for a in range(JET - 1))
                     + sum(sp.diff(expr, du[b]) * du[b + 1] for b in range(JET - 1)))


@lru_cache(maxsize=None)
def flux_defect(order: int = 2, nodes=q) -> sp.Expr:
    """Ψ_q up to h^order with D_q = −dΨ_q/dx, found among the polynomials in e_a, u_b of the right
    weight (one fewer derivative than D's term) and checked to differentiate back to it."""
    psi = sp.Integer(0)
    for power, term in expansion(order, nodes).items():
        n = power + 2
        monomials = [e[a] * du[b] for a in range(n) for b in range(1, n) if a + b == n - 1]
        coeffs = sp.symbols(f"c0:{len(monomials)}")
        guess = sp.Add(*[c * mono for c, mono in zip(coeffs, monomials)])
        residual = sp.Poly(total_derivative(guess) + term, *e[:n + 1], *du[:n + 1])
        solution = sp.solve(residual.coeffs(), coeffs, dict=True)
        if not solution:
            raise ArithmeticError(f"the h^{power} term of D_q is not a total derivative")
        psi += h ** power * sp.expand(guess.subs(solution[0]).subs({c: 0 for c in coeffs}))
    return psi


def derivatives_from_stress(E_expr: sp.Expr, f_expr: sp.Expr, count: int) -> list[sp.Expr]:
    """[u′, u″, …] up to u^(count) in x and σ = E u′, from (E u′)′ = −f_b."""
    Ed = [E_expr] + [sp.diff(E_expr, x, k) for k in range(1, count + 1)]
    fd = [f_expr] + [sp.diff(f_expr, x, k) for k in range(1, count + 1)]
    out = [sigma / E_expr]
    for k in range(1, count):
        known = sum(sp.binomial(k, i) * Ed[i] * out[k - i] for i in range(1, k + 1))
        out.append(-(fd[k - 1] + known) / E_expr)
    return out


def on_local_solution(expr: sp.Expr, E_expr, f_expr) -> sp.Expr:
    """A polynomial in the jets written in x, σ and h on the local solution: e_a = E^(a)(x) and u_b
    from :func:`derivatives_from_stress`."""
    used = max([b for b in range(JET) if expr.has(du[b])] + [1])
    moduli = max([a for a in range(JET) if expr.has(e[a])] + [0])
    derivs = derivatives_from_stress(sp.sympify(E_expr), sp.sympify(f_expr), used)
    values = {du[b]: derivs[b - 1] for b in range(1, used + 1)}
    values.update({e[a]: sp.diff(E_expr, x, a) for a in range(moduli + 1)})
    return expr.subs(values)


def source(order: int = 2, nodes=q) -> sp.Expr:
    """D_q = L_q − L_1 up to h^order: the indicator, Σ_p h^p · :func:`expansion` terms."""
    return sp.Add(*[h ** p * term for p, term in expansion(order, nodes).items()])


def local_source(E_expr, f_expr, nodes, order: int = 2) -> sp.Expr:
    """D_q (up to h^order) on the local solution, as an expression in x, σ and h: the indicator."""
    return on_local_solution(source(order, nodes), E_expr, f_expr)


def local_flux_defect(E_expr, f_expr, nodes, order: int = 2) -> sp.Expr:
    """Ψ_q (up to h^order) on the local solution, as an expression in x, σ and h."""
    return on_local_solution(flux_defect(order, nodes), E_expr, f_expr)
