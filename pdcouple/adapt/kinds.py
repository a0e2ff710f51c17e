"""Product kinds of the scene outputs ``adapt`` and ``adapt_figure`` (docs/adaptivity.md).

==============  =============================================  ==========================================
kind            parameters                                     needs
==============  =============================================  ==========================================
adapt_run       bc, method, variant, delta, m, tol, verify     –  (:func:`pdcouple.adapt.loop.adapt`)
adapt           as adapt_run                                   adapt_run
adapt_figure    as adapt_run                                   adapt_run
==============  =============================================  ==========================================

One ``adapt_run`` per problem of the scene (one per boundary condition): the scene's bar, load and
boundary condition, its one method, δ and m, and ``[adapt]`` tol and verify
(:mod:`pdcouple.adapt.section`). An ``adapt`` record is exactly the object ``pdcouple adapt --json``
prints for the same problem (:func:`pdcouple.adapt.cli.record`); an ``adapt_figure`` value is an
:class:`AdaptFigure`, drawn only when its files are written (:mod:`pdcouple.adapt.figure`).
:func:`markdown_table` and :func:`csv_records` are the text forms ``pdcouple run`` prints and writes.
"""
from __future__ import annotations

from pathlib import Path

from pdcouple.products import Key, key, register
from pdcouple.symbolic.errors import InputError


def keys(kind: str):
    """The products of output ``kind``: one per problem (boundary condition) of the scene."""
    def of(s, ctx):
        method, delta, m = s.methods[0], s.deltas[0], s.ms[0]
        return [key(kind, bc=p.bc, method=method, variant=s.variant(method, m), delta=delta, m=m,
                    tol=s.adapt.tol, verify=s.adapt.verify) for p in s.problems]
    return of


def _run_key(k) -> Key:
    return Key("adapt_run", k.params)


@register("adapt_run", weight=lambda k, ctx: float(ctx.scene.length * k["m"] / k["delta"]))
def _adapt_run(k, ctx, values):
    from pdcouple.vocabulary import worded
    from .loop import adapt
    s = ctx.scene
    problem = next(p for p in s.problems if p.bc == k["bc"])
    try:
        return adapt(problem, k["method"], k["delta"], k["m"], k["tol"], variant=k["variant"], verify=k["verify"])
    except InputError as exc:
        raise worded(exc, "scene", Path(s.path).name) from None


@register("adapt", needs=lambda k, ctx: [_run_key(k)])
def _adapt(k, ctx, values):
    from .cli import record
    return record(values[_run_key(k)])


class AdaptFigure:
    """The figure of one adaptive run: drawn only when written (:meth:`render`)."""

    def __init__(self, k, scene, result):
        self.key, self.scene, self.result = k, scene, result
        variant = f"_{k['variant']}" if k["variant"] else ""
        self.stem = f"adapt_{k['method']}{variant}_{k['bc']}"

    def draw(self):
        from .figure import draw
        return draw(self.result, self.scene.title)

    def render(self) -> dict:
        from .figure import render
        return render(self.result, self.scene.title)


@register("adapt_figure", needs=lambda k, ctx: [_run_key(k)])
def _adapt_figure(k, ctx, values):
    return AdaptFigure(k, ctx.scene, values[_run_key(k)])


def unmet(runner) -> list[str]:
    """The reasons of the runs whose tolerance was not met (``pdcouple run`` exits 3 with them)."""
    return [f"{value.method}, {value.problem.right}: {value.reason}" for k, value in runner.values.items()
            if k.kind == "adapt_run" and not value.met]


def markdown_table(records: list[dict]) -> str:
    """Per run: the errors, then the patches and the iterations of the loop."""
    from pdcouple.records import markdown
    blocks = []
    for r in records:
        head = [f"{r['method']}{' ' + r['variant'] if r['variant'] else ''}", f"{r['bc']}",
                f"δ = {r['delta']}", f"m = {r['m']}", f"τ = {r['tol']:g}", "met" if r["met"] else "NOT MET"]
        errors = ["estimated_error", "predicted_error", "true_error", "effectivity", "nonlocal_fraction"]
        parts = ["#### " + ", ".join(head),
                 markdown(errors, [[_number(r.get(name), name) for name in errors]]),
                 markdown(["patch", "a", "b", "b − a"],
                          [[i + 1, a, b, _length(a, b)] for i, (a, b) in enumerate(r["patches"])]),
                 markdown(["iteration", "patches", "predicted", "estimated"],
                          [[i + 1, " ".join(f"[{a}, {b}]" for a, b in it["patches"]),
                            _number(it["predicted_error"]), _number(it["estimated_error"])]
                           for i, it in enumerate(r["history"])])]
        if r.get("reason"):
            parts.append(f"Not met: {r['reason']}")
        blocks.append("\n\n".join(parts))
    return "\n\n".join(blocks)


def _number(value, name: str = "") -> str:
    """Errors with 4 significant digits in scientific notation, ratios with 4 decimals."""
    if value is None:
        return "n/a"
    return f"{value:.4f}" if name in ("effectivity", "nonlocal_fraction") else f"{value:.4e}"


def _length(a: str, b: str) -> str:
    from fractions import Fraction
    from pdcouple.symbolic.numbers import fraction_str
    return fraction_str(Fraction(b) - Fraction(a))


def csv_records(records: list[dict]) -> list[dict]:
    """One row per patch with the run's scalars (the iterations are in the JSON)."""
    rows = []
    for r in records:
        base = {k: v for k, v in r.items() if not isinstance(v, (list, dict))}
        for i, (a, b) in enumerate(r["patches"] or [(None, None)]):
            rows.append(base | {"patch": i + 1 if a is not None else None, "a": a, "b": b})
    return rows
