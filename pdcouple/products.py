"""Products of the lazy graph: named by a :class:`Key`, each kind registered with its needs and maker.

A *product* is one intermediate or final result (an FDM reference, a solved case, a v_max, a
condition number, a study, a figure). Its :class:`Key` is its kind and parameters; its
:class:`Kind` says which products it needs (``needs(key, ctx)``) and how it is computed from
them (``make(key, ctx, values)``). Kinds register themselves with :func:`register`
(:mod:`pdcouple.kinds`, :mod:`pdcouple.figures`); the runner (:mod:`pdcouple.graph`) only walks
the registry, so adding a kind touches no dispatch code.

:class:`Context` is what a kind sees of the scene: the scene itself and the helpers that name
the products shared by several kinds (a solve, a v_max), so that two kinds asking for the same
product get the same key and the product is computed once.
"""
from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import Callable

from pdcouple.symbolic.vocabulary import horizon_of
from pdcouple.symbolic.numbers import fraction_str


@dataclass(frozen=True)
class Key:
    kind: str
    params: tuple

    def __getitem__(self, name):
        return dict(self.params)[name]

    def get(self, name, default=None):
        return dict(self.params).get(name, default)

    def label(self) -> dict:
        show = lambda v: fraction_str(v) if isinstance(v, Fraction) else v
        return {"product": self.kind} | {k: show(v) for k, v in self.params}


def key(kind: str, **params) -> Key:
    return Key(kind, tuple(params.items()))


@dataclass(frozen=True)
class Kind:
    name: str
    needs: Callable
    make: Callable
    weight: Callable = lambda k, ctx: 1.0


REGISTRY: dict[str, Kind] = {}


def register(name: str, needs: Callable | None = None, weight: Callable | None = None):
    """Decorator: ``@register("solve", needs=...)`` on the maker ``make(key, ctx, values)``."""
    def wrap(make):
        REGISTRY[name] = Kind(name, needs or (lambda k, ctx: []), make, weight or (lambda k, ctx: 1.0))
        return make
    return wrap


class Context:
    """The scene and the keys of shared products, as the kinds name them."""

    def __init__(self, scene, progress=None):
        self.scene = scene
        self.progress = progress     # progress(done, total) inside a long product, or None

    def solve_key(self, method, problem, delta, m, kappa_factor=Fraction(1)) -> Key:
        s = self.scene
        return key("solve", method=method, variant=s.variant(method, m), bc=problem.bc, solution=problem.solution,
                   delta=delta, m=m, arithmetic=s.options.name, delta_method=s.options.delta_method,
                   kappa_factor=kappa_factor)

    def reference_key(self, bc, solution, h, m=1) -> Key:
        """The reference on the grid h: FDM (any m), or PD of horizon m h."""
        options = self.scene.options
        m = m if options.reference == "PD" else 1
        return key("reference", bc=bc, solution=solution, h=h, arithmetic=options.name, reference=options.reference,
                   m=m)

    def vmax_key(self, method, problem, delta) -> Key | None:
        """The v_max product matching the method's horizon profile (one patch or several, docs/discretization.md;
        ``pd`` for the whole-bar model of §4, against FDM only); None where no closed form exists."""
        pd = method == "PD"
        if method == "FDM" or pd and self.scene.options.reference == "PD" or not self.scene.polynomial(problem):
            return None
        if not pd and not problem.patches:
            return None
        return key("v_max", bc=problem.bc, solution=problem.solution, delta=delta,
                   horizon="pd" if pd else horizon_of(method))

    def system_key(self, method, bc, delta, m) -> Key:
        if method == "FDM":  # the FDM matrix depends on h only
            delta, m = delta / m, 1
        return key("system", method=method, variant=self.scene.variant(method, m), bc=bc, delta=delta, m=m)

    def kappa_cs(self) -> list[Fraction]:
        return sorted(set(self.scene.kappa_c) | {Fraction(0)})

    def needs(self, k: Key) -> list[Key]:
        return REGISTRY[k.kind].needs(k, self)
