"""The adaptive loop: patches placed, merged and grown until ‖u_CM − u_PD‖∞ ≤ τ (extensions §6).

1. The indicator η = D_q on the local solution (``pdcouple.adapt.indicator``) gives an a priori error
   for any placement; :func:`pdcouple.adapt.placement.place` finds the shortest placement whose
   predicted error, times the calibration c, is at most τ / SAFETY; the first one is placed for
   τ / (SAFETY · FIRST_MARGIN). Where δ is small against the scale of E the prediction is close
   but low (what the leading Taylor terms and the interfaces leave out: 1.6 times on the benchmark
   bar of docs/performance.md), and the margin lets one solve confirm the placement at a cost of a
   few percent of its length; step 3 finds a shorter one when the calibrated prediction says it is
   more than a tenth shorter. Where δ is not small (the bundled bar: the prediction is 8 times low)
   the calibration does the work.
2. That placement is solved (float64) and the a posteriori estimate at the coupled solution
   (``pdcouple.adapt.estimate.posterior``) computed; c becomes posterior / predicted, which
   corrects what the leading Taylor terms of η miss when δ is not small against the scale of E.
3. From then on the predictor uses the sources of that solution (discrete, no Taylor truncation:
   :meth:`~pdcouple.adapt.indicator.Indicator.sharpened`). Repeat with the new c while it changes
   the placement by more than a tenth of its length (at most MAX_ITERATIONS solves), growing c
   past every calibration that failed, and keep the shortest placement whose posterior estimate is
   ≤ τ / SAFETY. When the prediction is right (δ small against the scale of E) one solve does; on
   grids too large to tighten by solves (more than TIGHTEN_MAX_INTERVALS) the calibrated prediction
   is trusted once a placement passes.
   Where the calibrated family jumps past the shortest placement (δ not small against the scale
   of E), a bisection along the growth from the nearest miss follows, and on small grids each end
   is then moved inwards while the estimate holds (a solve per step).

SAFETY = 1.25 covers an effectivity (estimate / true error) down to 0.8, the range the tests check
on the bundled and generated problems. A placement passes when its estimate plus the estimate's
float noise floor (how much it moves in the last refinement step of the coupled solve) is at most
τ / SAFETY; a τ below that floor is refused as one that cannot be certified. With ``verify`` the
true error of the accepted placement is computed from a fine (PD everywhere) solve with the
cancellation-safe difference
(``pdcouple.pipeline.run`` with reference PD); while it exceeds τ the calibration takes the true
error instead and the placement grows, so a verified placement always meets τ. When even the widest
placement the size rules allow cannot meet τ, the result says so (``met`` False) with what it
reaches. Entry point: :func:`adapt`.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from fractions import Fraction


from pdcouple import model
from pdcouple.symbolic.errors import InputError

from .estimate import Bar, posterior, predicted
from .indicator import Indicator
from .placement import Rules, between, length, place, tighten, widest as longest_placement

SAFETY = 1.25
FIRST_MARGIN = 2          # the first placement is predicted at budget / FIRST_MARGIN (module docstring)
MAX_ITERATIONS = 10
MAX_VERIFY = 4
TIGHTEN_MAX_INTERVALS = 20000     # up to this grid size the ends are tightened by coupled solves
TIGHTEN_SOLVES = 32


@dataclass
class Adapted:
    """The outcome of :func:`adapt`."""

    problem: model.Problem
    method: str
    variant: str | None
    delta: Fraction
    m: int
    tol: float
    patches: tuple            # ((a, b) Fractions)
    estimated_error: float
    predicted_error: float
    met: bool
    reason: str | None
    iterations: list
    timings: dict
    indicator: Indicator
    u: object = None
    estimate: object = None       # the Profile of the estimated e (pdcouple.adapt.estimate)
    true_error: float | None = None
    true_profile: object = None
    verified: bool = False
    noise_floor: float = 0.0

    def record(self) -> dict:
        """The JSON object of ``pdcouple adapt`` (:func:`pdcouple.adapt.cli.record`)."""
        from .cli import record
        return record(self)

    @property
    def error_profile(self):
        """The estimated e at the grid nodes (None before an estimate)."""
        return None if self.estimate is None else self.estimate.full()

    @property
    def nonlocal_fraction(self) -> float:
        return float(sum(b - a for a, b in self.patches) / self.problem.length)

    @property
    def effectivity(self) -> float | None:
        if self.true_error is None or self.true_error == 0:
            return None
        return self.estimated_error / self.true_error


def _problem_with(problem: model.Problem, patches) -> model.Problem:
    from dataclasses import replace
    return replace(problem, patches=tuple(model.Patch(a=a, b=b) for a, b in patches))


def _fractions(placement, h: Fraction):
    return tuple((ka * h, kb * h) for ka, kb in placement)


def coupled_solution(problem, disc, options, data) -> tuple:
    """(u_CM, u₀) on the grid nodes in float64: the finite-difference runs solved in flux form and one
    correction step (``numeric.solve.solve_flux_float``; the a posteriori estimate reads differences
    of u across the interfaces, which an elimination of the stored float rows would swamp at 10⁶
    unknowns), u₀ the solve before that step (how much the estimate still moves is its noise floor);
    FDM where there is no patch."""
    from pdcouple.pipeline import solve_on_grid
    if not problem.patches:
        disc = model.Discretization(method="FDM", delta=disc.h, m=1)
    return solve_on_grid(problem, disc, options, data, flux=True)


def true_error(problem, disc) -> tuple:
    """(‖u_CM − u_PD‖∞, e at the nodes) by the cancellation-safe difference against a PD solve of
    horizon δ = m h (FDM where there is no patch)."""
    from pdcouple.pipeline import run, solve_reference
    options = model.SolverOptions(reference="PD")
    reference = solve_reference(problem, disc.h, options, m=disc.m)
    if not problem.patches:
        disc = model.Discretization(method="FDM", delta=disc.h, m=1)
    solved = run(problem, disc, options, reference=reference)
    return float(solved.max_abs_delta), solved.delta


def adapt(problem: model.Problem, method: str, delta, m: int, tol: float, variant: str | None = None,
          verify: bool = False) -> Adapted:
    """Adapt the patches of ``method`` on ``problem`` (its own patches are ignored) to ``tol``."""
    from pdcouple.loads import nodal_data
    if not tol > 0:
        raise InputError("tol", f"the tolerance must be a positive number, not {tol!r}")
    if method not in ("MDCM", "MSCM", "VHCM"):
        raise InputError("method", f"adapt places the patches of a coupling method (MDCM, MSCM, VHCM), not {method!r}")
    t0 = time.perf_counter()
    disc = model.make_discretization(method=method, delta=delta, m=m, variant=variant)
    base = _problem_with(problem, ())
    options = model.SolverOptions(delta_method="naive")
    model.geometry(base, model.Discretization(method="PD", delta=disc.delta, m=disc.m), options)
    h, n = disc.h, int(problem.length / disc.h)
    timings = {}
    indicator = Indicator.build(base, h, disc.m)
    rules = Rules.of(method, problem.bc, disc.m, disc.kernel_variant)
    data = nodal_data(base, h, n, options)
    bar = Bar.of(data.E, data.fb, h, n, disc.m, problem.bc, indicator.cubic_exact)
    timings["indicator"] = time.perf_counter() - t0
    budget = tol / SAFETY
    iterations, seen = [], {}
    clock = {"solves": 0.0, "estimates": 0.0}

    def evaluate(placement):
        """(estimate, its float noise floor) of a placement: one coupled solve, remembered. The floor
        is how much the estimate moved in the last refinement step (``coupled_solution``)."""
        if placement not in seen:
            t1 = time.perf_counter()
            u, u_previous = coupled_solution(_problem_with(base, _fractions(placement, h)), disc, options, data)
            t2 = time.perf_counter()
            est, profile = posterior(u, bar, placement)
            _, previous = posterior(u_previous, bar, placement)
            floor = profile.max_difference(previous)
            clock["solves"] += t2 - t1
            clock["estimates"] += time.perf_counter() - t2
            seen[placement] = (est, u, profile, floor)
            iterations.append({"patches": [[str(a), str(b)] for a, b in _fractions(placement, h)],
                               "predicted_error": predicted(indicator, placement), "estimated_error": est,
                               "noise_floor": floor})
        return seen[placement][0] + seen[placement][3]

    first, _ = place(indicator, budget / FIRST_MARGIN, rules)
    widest = longest_placement(rules, n) or ()
    timings["placement"] = time.perf_counter() - t0 - timings["indicator"]
    best = first if evaluate(first) <= budget else None
    source = indicator.sharpened(seen[first][1], bar)
    pred = predicted(source, first)
    scale = seen[first][0] / pred if pred > 0 and seen[first][0] > 0 else 1.0
    low, high = 0.0, (scale if best is not None else None)   # largest failing, smallest passing calibration
    for _ in range(8 * MAX_ITERATIONS):
        if len(seen) >= MAX_ITERATIONS:
            break
        trial, _ = place(source, budget / scale, rules)
        calibrated = None
        if trial in seen:
            passed = seen[trial][0] + seen[trial][3] <= budget
        elif best is not None and length(trial) >= 0.9 * length(best):
            passed = True                       # not shorter than the best by a tenth: not worth a solve
        else:
            passed = evaluate(trial) <= budget
            pred = predicted(source, trial)
            if pred > 0 and seen[trial][0] > 0:
                calibrated = seen[trial][0] / pred
            if passed and (best is None or length(trial) < length(best)):
                best = trial
        if passed:
            high = scale if high is None else min(high, scale)
        else:
            if trial == widest:
                break                           # even the widest placement does not meet it
            low = max(low, scale)
        if high is None:
            scale = max(4 * scale, calibrated or 0.0)        # nothing passed yet: grow
        elif low == 0.0:
            if seen[best][0] + seen[best][3] > budget / 2 or n > TIGHTEN_MAX_INTERVALS:
                break                           # close to the budget, or the calibrated prediction trusted
            scale = high / 4                    # far below it: look for shorter patches
        elif high / low < 1.05:
            break
        else:
            scale = (low * high) ** 0.5         # bracketed: bisect
    if best is None and widest not in seen and evaluate(widest) <= budget:
        best = widest
    failures = [p for p in seen if p and seen[p][0] + seen[p][3] > budget and best and length(p) < length(best)]
    if failures:                                # the family jumped: bisect along the growth from a failure
        nearest = min(seen[p][0] + seen[p][3] for p in failures)
        short = min((p for p in failures if seen[p][0] + seen[p][3] <= 1.5 * nearest), key=length)  # nearest miss
        lo, hi = 0.0, 1.0
        while len(seen) < 2 * MAX_ITERATIONS and length(best) > 1.1 * length(short) and hi - lo > 1 / 64:
            t = (lo + hi) / 2
            trial = between(short, best, t, rules, n)
            if trial is None or trial in seen or not trial:
                break
            if evaluate(trial) <= budget:
                best, hi = trial, 1.0
                short_len = length(short)
                lo = 0.0
                if length(best) <= 1.1 * short_len:
                    break
            else:
                short, lo, hi = trial, 0.0, 1.0
    if best and n <= TIGHTEN_MAX_INTERVALS:
        start = len(seen)                       # each end moved inwards while the estimate holds
        best = tighten(best, lambda trial: evaluate(trial) <= budget, rules,
                       lambda: len(seen) - start < TIGHTEN_SOLVES)
    timings.update(solves=clock["solves"], estimates=clock["estimates"])
    met = best is not None
    chosen = best if met else min(seen, key=lambda p: seen[p][0] + seen[p][3])
    est, u, profile, floor = seen[chosen]
    reason = None
    if not met:
        if floor > budget / 2:
            reason = (f"τ = {tol:g} cannot be certified: the float64 estimate's noise floor here is {floor:.2g} "
                      f"(estimated error {est:.3g} with the widest placement); coarser grids or a larger τ can be")
        else:
            reason = (f"τ = {tol:g} cannot be met by {method} patches within the size rules: the widest placement "
                      f"reaches an estimated {est:.3g}; only PD everywhere (the fine model) meets it")
    result = Adapted(base, method, variant, disc.delta, disc.m, tol, _fractions(chosen, h), est,
                     predicted(indicator, chosen), met, reason, iterations, timings, indicator, u, profile)
    result.noise_floor = floor
    if verify:
        _verify(result, disc, source, rules, budget, evaluate, seen)
    timings["total"] = time.perf_counter() - t0
    return result


def _verify(result: Adapted, disc, source, rules, budget: float, evaluate, seen) -> None:
    """The true error of the accepted placement; grow while it exceeds τ (module docstring)."""
    t0 = time.perf_counter()
    h = disc.h
    placement = tuple((int(a / h), int(b / h)) for a, b in result.patches)
    scale = 1.0
    for _ in range(MAX_VERIFY):
        evaluate(placement)
        true, profile = true_error(_problem_with(result.problem, _fractions(placement, h)), disc)
        result.estimated_error, result.u, result.estimate, result.noise_floor = seen[placement]
        result.patches = _fractions(placement, h)
        result.predicted_error = predicted(result.indicator, placement)
        result.true_error, result.true_profile, result.verified = true, profile, True
        result.met = true <= result.tol
        if result.met:
            result.reason = None                # the truth decides, whatever the estimate could certify
            break
        if result.reason is not None:
            break
        pred = predicted(source, placement)
        scale = max(scale * 2, true / pred if pred > 0 else scale * 2)
        grown, _ = place(source, budget / scale, rules)
        if grown == placement:
            break
        placement = grown
    if not result.met and result.reason is None:
        result.reason = (f"the verified error {result.true_error:.3g} exceeds τ = {result.tol:g} after "
                         f"{MAX_VERIFY} growth steps")
    result.timings["verify"] = time.perf_counter() - t0
