"""The lazy product graph behind ``pdcouple run``: a scene's outputs pull only what they need.

Every intermediate result is a *product* named by a :class:`Key` (a kind and its parameters):

==================  =====================================================  ==========================
kind                parameters                                             needs
==================  =====================================================  ==========================
reference           bc, solution, h, arithmetic                            –  (FDM solve, shared)
solve               method, variant, bc, solution, delta, m, arithmetic,   reference
                    kappa_factor
v_max               bc, solution, delta, horizon                           –  (symbolic only)
relative_error      method, variant, bc, solution, delta, m, arithmetic    solve, v_max
system              method, variant, bc, delta, m                          –  (float64 assembly)
condition_number    method, variant, bc, delta, m                          system
condition_study     bc, m                                                  condition_number ×(method, δ)
delta_convergence   method, variant, bc, solution, m                       solve ×δ
m_convergence       method, bc, solution, delta                            solve ×m, v_max
kappa_study         method, variant, bc, solution, delta, m                solve ×c
generated_code      method, variant, bc, m                                 –
figure              name                                                   (see pdcouple.figures)
==================  =====================================================  ==========================

:func:`output_keys` maps each requested output to its keys; :meth:`Runner.plan` closes that set
under the "needs" column in dependency order, so a run computes each product once and nothing
else (the FDM reference once per grid h, BC and arithmetic, whatever the methods). Every product
computed is recorded in ``computed`` with its own wall time. Main entry point: :class:`Runner`.
"""
from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from fractions import Fraction

from pdcouple.symbolic.modeling_error import horizon_of, relative_error as relative_error_float
from pdcouple.symbolic.numbers import fraction_str

from . import studies
from .cases import Case, grid_sizes, kernel, run_case, solve_reference
from .scenes import FIGURES, Problem, Scene


@dataclass(frozen=True)
class Key:
    kind: str
    params: tuple

    def __getitem__(self, name):
        return dict(self.params)[name]

    def label(self) -> dict:
        show = lambda v: fraction_str(v) if isinstance(v, Fraction) else v
        return {"product": self.kind} | {k: show(v) for k, v in self.params}


def key(kind: str, **params) -> Key:
    return Key(kind, tuple(params.items()))


class Builders:
    """Per kind: ``needs(key)`` (keys of the products it uses) and ``make(key, values)``."""

    def __init__(self, scene: Scene):
        self.scene = scene

    def problem(self, k: Key) -> Problem:
        return Problem(k["bc"], k["solution"])

    def solve_key(self, method, problem, delta, m, kappa_factor=Fraction(1)) -> Key:
        s = self.scene
        return key("solve", method=method, variant=s.variant(method, m), bc=problem.bc, solution=problem.solution,
                   delta=delta, m=m, arithmetic=s.arithmetic, kappa_factor=kappa_factor)

    def vmax_key(self, method, problem, delta) -> Key:
        return key("v_max", bc=problem.bc, solution=problem.solution, delta=delta, horizon=horizon_of(method))

    def system_key(self, method, bc, delta, m) -> Key:
        if method == "FDM":  # the FDM matrix depends on h only
            delta, m = delta / m, 1
        return key("system", method=method, variant=self.scene.variant(method, m), bc=bc, delta=delta, m=m)

    # -- needs --------------------------------------------------------------------------------
    def needs(self, k: Key) -> list[Key]:
        s = self.scene
        if k.kind == "solve":
            return [key("reference", bc=k["bc"], solution=k["solution"], h=k["delta"] / k["m"],
                        arithmetic=k["arithmetic"])]
        if k.kind == "relative_error":
            p = self.problem(k)
            return [self.solve_key(k["method"], p, k["delta"], k["m"]), self.vmax_key(k["method"], p, k["delta"])]
        if k.kind == "condition_number":
            return [key("system", **dict(k.params))]
        if k.kind == "condition_study":
            return [key("condition_number", **dict(self.system_key(method, k["bc"], d, k["m"]).params))
                    for method in ("FDM",) + s.methods for d in s.deltas]
        if k.kind == "delta_convergence":
            return [self.solve_key(k["method"], self.problem(k), d, k["m"]) for d in s.deltas]
        if k.kind == "m_convergence":
            p = self.problem(k)
            return [self.solve_key(k["method"], p, k["delta"], m) for m in s.ms] + \
                   [self.vmax_key(k["method"], p, k["delta"])]
        if k.kind == "kappa_study":
            p = self.problem(k)
            return [self.solve_key(k["method"], p, k["delta"], k["m"], studies.kappa_factor(c, k["delta"]))
                    for c in self.kappa_cs()]
        if k.kind == "figure":
            from .figures import figure_needs
            return figure_needs(k["name"], s, self)
        return []

    def kappa_cs(self) -> list[Fraction]:
        return sorted(set(self.scene.kappa_c) | {Fraction(0)})

    # -- make ---------------------------------------------------------------------------------
    def make(self, k: Key, values: dict):
        s = self.scene
        if k.kind == "reference":
            case = Case("FDM", k["bc"], s.length, s.a, s.b, k["h"], 1, k["solution"], s.E, "text", k["arithmetic"],
                        s.dps or 50)
            return solve_reference(case)
        if k.kind == "solve":
            case = Case(k["method"], k["bc"], s.length, s.a, s.b, k["delta"], k["m"], k["solution"], s.E, k["variant"],
                        k["arithmetic"], s.dps or 50, k["kappa_factor"])
            return run_case(case, values[self.needs(k)[0]])
        if k.kind == "v_max":
            from pdcouple.symbolic.modeling_error import modeling_error
            return modeling_error(s.length, s.a, s.b, k["delta"], k["solution"], k["bc"], horizon=k["horizon"], E=s.E)
        if k.kind == "relative_error":
            solved, me = (values[n] for n in self.needs(k))
            return relative_error(solved.delta_max, me.v_max)
        if k.kind == "system":
            return assemble_matrix(s, k)
        if k.kind == "condition_number":
            from pdcouple.numeric.conditioning import condition_numbers
            return condition_numbers(values[self.needs(k)[0]], s.dense_max)
        if k.kind == "condition_study":
            pairs = [(method, d) for method in ("FDM",) + s.methods for d in s.deltas]
            entries = [(method, d, d / k["m"], values[n]) for (method, d), n in zip(pairs, self.needs(k))]
            return studies.condition_study(entries)
        if k.kind == "delta_convergence":
            return studies.delta_convergence([values[n] for n in self.needs(k)])
        if k.kind == "m_convergence":
            *solved, me = (values[n] for n in self.needs(k))
            return studies.m_convergence(solved, float(me.v_max))
        if k.kind == "kappa_study":
            return studies.kappa_study(list(zip(self.kappa_cs(), (values[n] for n in self.needs(k)))), s.E)
        if k.kind == "generated_code":
            from pdcouple.symbolic.codegen import generate
            return generate(k["method"], k["bc"], k["m"], k["variant"])
        if k.kind == "figure":
            from .figures import render
            return render(k["name"], s, self, values)
        raise KeyError(k.kind)


def relative_error(delta_max, v_max) -> dict:
    """E_r = |Δ_max − v_max| / |v_max| (eq. 67); exact when both inputs are exact."""
    import sympy as sp
    exact = isinstance(delta_max, Fraction) and sp.sympify(v_max).is_Rational
    if exact:
        value = abs(sp.Rational(delta_max.numerator, delta_max.denominator) - v_max) / abs(v_max) if v_max else None
        return {"value": float(value) if value is not None else None,
                "exact": str(value) if value is not None else None}
    return {"value": relative_error_float(delta_max, v_max)}


def assemble_matrix(scene: Scene, k: Key):
    """The float64 stiffness matrix (sparse CSR), rows as the paper writes them; no load needed."""
    import numpy as np
    from pdcouple.numeric import assemble
    case = Case(k["method"], k["bc"], scene.length, scene.a, scene.b, k["delta"], k["m"], "0", scene.E, k["variant"])
    sizes = grid_sizes(case)
    system = assemble(kernel(case.method, case.bc, case.m, case.variant), *sizes, case.h, case.E,
                      np.zeros(sum(sizes) + 1))
    return system.sparse()


def output_keys(scene: Scene, name: str, b: Builders) -> list[Key]:
    """The products one requested output needs directly."""
    s = scene
    combos = [(method, p, d, m) for p in s.problems for d in s.deltas for m in s.ms for method in s.methods]
    if name in ("solution", "delta", "delta_max"):
        return [b.solve_key(method, p, d, m) for method, p, d, m in combos]
    if name == "v_max":
        return list(dict.fromkeys(b.vmax_key(method, p, d) for method, p, d, _ in combos))
    if name == "relative_error":
        return [key("relative_error", **{k: v for k, v in b.solve_key(method, p, d, m).params if k != "kappa_factor"})
                for method, p, d, m in combos]
    if name == "condition_number":
        return list(dict.fromkeys(key("condition_study", bc=p.bc, m=m) for p in s.problems for m in s.conditioning_ms))
    if name == "delta_convergence":
        return [key("delta_convergence", method=method, variant=s.variant(method, m), bc=p.bc, solution=p.solution, m=m)
                for p in s.problems for m in s.ms for method in s.methods]
    if name == "m_convergence":
        return [key("m_convergence", method=method, bc=p.bc, solution=p.solution, delta=d)
                for p in s.problems for d in s.deltas for method in s.methods]
    if name == "kappa_study":
        return [key("kappa_study", method=method, variant=s.variant(method, s.fixed_m), bc=p.bc, solution=p.solution,
                    delta=s.fixed_delta, m=s.fixed_m) for p in s.problems for method in s.kappa_methods]
    if name == "generated_code":
        return list(dict.fromkeys(key("generated_code", method=method, variant=s.variant(method, m), bc=p.bc, m=m)
                                  for p in s.problems for m in s.ms for method in s.methods))
    if name in FIGURES:
        return [key("figure", name=name)]
    raise KeyError(name)


class Progress:
    """A one-line progress bar on stderr for sweeps; silent unless enabled (TTY and not --quiet)."""

    def __init__(self, total: int, enabled: bool):
        self.total, self.enabled, self.done = total, enabled and total > 1, 0

    def step(self, label: str):
        self.done += 1
        if self.enabled:
            filled = int(30 * self.done / self.total)
            sys.stderr.write(f"\r[{'#' * filled}{'.' * (30 - filled)}] {self.done}/{self.total} {label:<18}")
            if self.done == self.total:
                sys.stderr.write("\n")
            sys.stderr.flush()


class Runner:
    """Plans and computes the products a scene's outputs need; see the module docstring."""

    def __init__(self, scene: Scene, progress: bool = False):
        self.scene = scene
        self.builders = Builders(scene)
        self.progress = progress
        self.values: dict[Key, object] = {}
        self.computed: list[dict] = []
        self.requested = {name: output_keys(scene, name, self.builders) for name in scene.outputs}

    def plan(self) -> list[Key]:
        """Every product needed, each once, dependencies first (iterative depth-first order)."""
        order, seen = [], set()
        for keys in self.requested.values():
            for root in keys:
                stack = [(root, False)]
                while stack:
                    k, expanded = stack.pop()
                    if k in seen and not expanded:
                        continue
                    if expanded:
                        order.append(k)
                        continue
                    seen.add(k)
                    stack.append((k, True))
                    stack.extend((n, False) for n in reversed(self.builders.needs(k)) if n not in seen)
        return order

    def run(self) -> dict[str, list]:
        """Compute the plan; return {output name: [(key, value), ...]}."""
        plan = self.plan()
        solves = sum(k.kind in ("solve", "condition_number") for k in plan)
        bar = Progress(len(plan), self.progress and solves > 1)
        for k in plan:
            start = time.perf_counter()
            self.values[k] = self.builders.make(k, self.values)
            self.computed.append(k.label() | {"seconds": time.perf_counter() - start})
            bar.step(k.kind)
        return {name: [(k, self.values[k]) for k in keys] for name, keys in self.requested.items()}
