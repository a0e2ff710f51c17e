"""The lazy product graph behind both front ends: a scene's outputs pull only what they need.

Every intermediate result is a *product* named by a :class:`~pdcouple.products.Key`; its kind
(registered in :mod:`pdcouple.kinds`, :mod:`pdcouple.figures`, :mod:`pdcouple.dynamics.kinds` and
:mod:`pdcouple.adapt.kinds`)
says what it needs and how it is made. :data:`OUTPUTS` maps each output a scene may ask for to
the keys it needs directly; :meth:`Runner.plan` closes that set under the kinds' needs in
dependency order, so a run
computes each product once and nothing else (the FDM reference once per grid h, BC and
arithmetic, whatever the methods). Every product computed is recorded in ``computed`` with its
own wall time. ``pdcouple solve`` is a scene built from flags (:mod:`pdcouple.solve_cli`), so
both front ends go through :class:`Runner` and build their records with :mod:`pdcouple.records`.
Main entry point: :class:`Runner`.
"""
from __future__ import annotations

import sys
import time

from . import figures, kinds, stiffness  # noqa: F401  (register their product kinds)
from .adapt import kinds as adapt_kinds
from .dynamics import kinds as dynamics_kinds  # noqa: F401
from .products import REGISTRY, Context, Key, key


def _combos(s):
    return [(method, p, d, m) for p in s.problems for d in s.deltas for m in s.ms for method in s.methods]


def _solves(s, ctx):
    return [ctx.solve_key(method, p, d, m) for method, p, d, m in _combos(s)]


def _cases(s, ctx):
    return [key("relative_error", **{k: v for k, v in ctx.solve_key(method, p, d, m).params if k != "kappa_factor"})
            for method, p, d, m in _combos(s)]


def _waves(kind):
    """One product per (method, δ, m) of the time domain; reflection needs a coupling (FDM has no patch)."""
    def keys(s, ctx):
        return [key(kind, method=method, variant=s.variant(method, m), delta=d, m=m)
                for d in s.deltas for m in s.ms for method in s.methods if kind != "reflection" or method != "FDM"]
    return keys


def _reflections(s, ctx):
    return [key("reflection", **dict(k.params), theta=text) for k in _waves("reflection")(s, ctx)
            for text, _ in s.dynamics.thetas]


def _vmaxes(s, ctx):
    keys = (ctx.vmax_key(method, p, d) for method, p, d, _ in _combos(s))
    return list(dict.fromkeys(k for k in keys if k is not None))


OUTPUTS = {
    "solution": _solves,
    "delta": _solves,
    "delta_max": _solves,
    "v_max": _vmaxes,
    "relative_error": _cases,
    "condition_number": lambda s, ctx: list(dict.fromkeys(key("condition_study", bc=p.bc, m=m)
                                                          for p in s.problems for m in s.conditioning_ms)),
    "delta_convergence": lambda s, ctx: [
        key("delta_convergence", method=method, variant=s.variant(method, m), bc=p.bc, solution=p.solution, m=m)
        for p in s.problems for m in s.ms for method in s.methods],
    "m_convergence": lambda s, ctx: [key("m_convergence", method=method, bc=p.bc, solution=p.solution, delta=d)
                                     for p in s.problems for d in s.deltas for method in s.methods],
    "kappa_study": lambda s, ctx: [
        key("kappa_study", method=method, variant=s.variant(method, s.fixed_m), bc=p.bc, solution=p.solution,
            delta=s.fixed_delta, m=s.fixed_m) for p in s.problems for method in s.kappa_methods],
    "generated_code": lambda s, ctx: list(dict.fromkeys(
        key("generated_code", method=method, variant=s.variant(method, m), bc=p.bc, m=m)
        for p in s.problems for m in s.ms for method in s.methods)),
    "energy": _waves("energy"),
    "reflection": _reflections,
    "spacetime": _waves("spacetime"),
    "stiffness_drop": lambda s, ctx: [key("stiffness_study", bc=p.bc, delta=d, m=m)
                                      for p in s.problems for d in s.deltas for m in s.ms],
    "adapt": adapt_kinds.keys("adapt"),
    "adapt_figure": adapt_kinds.keys("adapt_figure"),
} | {name: (lambda s, ctx, name=name: [key("figure", name=name)]) for name in figures.FIGURES}


class Progress:
    """A one-line progress bar on stderr, advanced by the estimated work of each product."""

    def __init__(self, total: float, enabled: bool):
        self.total, self.enabled, self.done = max(total, 1e-12), enabled, 0.0

    def step(self, weight: float, label: str, last: bool = False):
        self.done += weight
        self._draw(self.done, label, last)

    def within(self, weight: float, label: str):
        """A callback ``(done, total)`` that advances the bar inside one product of ``weight``."""
        return lambda done, total: self._draw(self.done + weight * done / max(total, 1), label, False)

    def _draw(self, done: float, label: str, last: bool):
        if self.enabled:
            share = min(done / self.total, 1.0)
            filled = int(30 * share)
            sys.stderr.write(f"\r[{'#' * filled}{'.' * (30 - filled)}] {100 * share:5.1f}% {label:<18}")
            if last:
                sys.stderr.write("\n")
            sys.stderr.flush()


class Runner:
    """Plans and computes the products a scene's outputs need; see the module docstring."""

    def __init__(self, scene, progress: bool = False):
        self.scene = scene
        self.context = Context(scene)
        self.progress = progress
        self.values: dict[Key, object] = {}
        self.computed: list[dict] = []
        self.requested = {name: OUTPUTS[name](scene, self.context) for name in scene.outputs}

    def needs(self, k: Key) -> list[Key]:
        return self.context.needs(k)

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
                    stack.extend((n, False) for n in reversed(self.needs(k)) if n not in seen)
        return order

    def run(self) -> dict[str, list]:
        """Compute the plan; return {output name: [(key, value), ...]}."""
        plan = self.plan()
        weights = [REGISTRY[k.kind].weight(k, self.context) for k in plan]
        heavy = sum(k.kind in ("solve", "condition_number") for k in plan)
        exact = self.scene.options.arithmetic != "float64"
        bar = Progress(sum(weights), self.progress and (heavy > 1 or exact))
        start = time.perf_counter()
        for i, (k, weight) in enumerate(zip(plan, weights)):
            self.context.progress = bar.within(weight, k.kind) if bar.enabled and exact else None
            t0 = time.perf_counter()
            self.values[k] = REGISTRY[k.kind].make(k, self.context, self.values)
            self.computed.append(k.label() | {"seconds": time.perf_counter() - t0})
            bar.step(weight, k.kind, last=i == len(plan) - 1)
        self.total_seconds = time.perf_counter() - start
        return {name: [(k, self.values[k]) for k in keys] for name, keys in self.requested.items()}
