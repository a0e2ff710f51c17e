"""The paper's figures by name, drawn with matplotlib (Agg canvas) from products of the graph.

========  ===========================================================================  ==============
name      content                                                                      products used
========  ===========================================================================  ==============
fig3      modeling error v_N / v_D of eqs. (18)–(19) (and eq. 26's profile with VHCM)  v_max
fig10     solutions for the cubic manufactured solutions (63)–(64), δ, m fixed        solve
fig11–13  Δ(x) of eq. (65): rows MDCM/MSCM/VHCM; left δ-convergence (m fixed),         solve
          right m-convergence (δ fixed) – Figures 11, 12, 13 differ only by scene
fig14     Δ(x) for κ = (2E/δ²)(1 + c δ²), rows methods, columns BCs (section 6.3)        kappa_study
fig15     Cond₂ vs δ, FDM/MDCM/MSCM/VHCM, as written (solid) and equilibrated (dashed)   condition_study
========  ===========================================================================  ==============

:func:`figure_needs` lists the products a figure uses; :func:`render` returns PNG and PDF bytes.
fig11–13 draw the scene's first problem; the fixed m and δ come from ``[study]``.
"""
from __future__ import annotations

import io
from fractions import Fraction

import numpy as np

from .products import register
from .vocabulary import FIGURES

STYLE = {"FDM": "k", "MDCM": "tab:blue", "MSCM": "tab:orange", "VHCM": "tab:green"}


def figure_needs(name: str, scene, b) -> list:
    from .products import key
    s = scene
    if name == "fig3":
        horizons = ["MDCM"] + (["VHCM"] if "VHCM" in s.methods else [])
        keys = (b.vmax_key(method, p, s.fixed_delta) for p in s.problems for method in horizons)
        return [k for k in keys if k is not None]
    if name == "fig10":
        return [b.solve_key(method, p, s.fixed_delta, s.fixed_m) for p in s.problems for method in s.methods]
    if name in ("fig11", "fig12", "fig13"):
        p = s.problems[0]
        left = [b.solve_key(method, p, d, s.fixed_m) for method in s.methods for d in s.deltas]
        right = [b.solve_key(method, p, s.fixed_delta, m) for method in s.methods for m in s.ms]
        return list(dict.fromkeys(left + right))
    if name == "fig14":
        return [key("kappa_study", method=method, variant=s.variant(method, s.fixed_m), bc=p.bc, solution=p.solution,
                    delta=s.fixed_delta, m=s.fixed_m) for method in s.kappa_methods for p in s.problems]
    if name == "fig15":
        return [key("condition_study", bc=p.bc, m=s.conditioning_ms[0]) for p in s.problems]
    raise KeyError(name)


def _title(p) -> str:
    return f"{'mixed' if p.bc == 'mixed' else 'Dirichlet'} BCs, u = {p.solution}"


def _fig3(ax_row, s, b, values):
    import sympy as sp
    from pdcouple.symbolic.expressions import x as X
    for ax, p in zip(ax_row, s.problems):
        for method, label in (("MDCM", "constant horizon"), ("VHCM", "variable horizon (26)")):
            k = b.vmax_key(method, p, s.fixed_delta)
            if k not in values:
                continue
            me = values[k]
            for lo, hi, piece in me.pieces:
                xs = np.linspace(float(lo), float(hi), 60)
                ys = np.broadcast_to(sp.lambdify(X, piece, "numpy")(xs), xs.shape)
                ax.plot(xs, ys, color="tab:blue" if method == "MDCM" else "tab:green",
                        label=label if lo == me.pieces[0][0] else None)
            ax.axhline(float(me.v_max), color="grey", lw=0.5, ls=":")
        ax.set_title(("$v_N$" if p.bc == "mixed" else "$v_D$") + f", δ = {s.fixed_delta}")
        ax.set_xlabel("x")
        ax.legend(fontsize=7)


def _fig10(ax_row, s, b, values):
    for ax, p in zip(ax_row, s.problems):
        ref = values[b.reference_key(p.bc, p.solution, s.fixed_delta / s.fixed_m)]
        x = np.array(ref.data.x, dtype=float)
        ax.plot(x, np.array(ref.data.u, dtype=float), "k-", lw=1, label="exact")
        for i, method in enumerate(s.methods):
            r = values[b.solve_key(method, p, s.fixed_delta, s.fixed_m)]
            ax.plot(x[i::3], np.array(r.u_cm, dtype=float)[i::3], "o", ms=3, color=STYLE[method], label=method)
        ax.set_title(_title(p), fontsize=8)
        ax.set_xlabel("x")
        ax.legend(fontsize=7)


def _delta_grid(axes, s, b, values):
    p = s.problems[0]
    for row, method in zip(axes, s.methods):
        for d in s.deltas:
            r = values[b.solve_key(method, p, d, s.fixed_m)]
            row[0].plot(np.array(r.x, float), np.array(r.delta, float), lw=1, label=f"δ = {d}")
        for m in s.ms:
            r = values[b.solve_key(method, p, s.fixed_delta, m)]
            row[1].plot(np.array(r.x, float), np.array(r.delta, float), lw=1, label=f"m = {m}")
        row[0].set_ylabel(f"{method}: Δ(x)")
        row[0].set_title(f"δ-convergence, m = {s.fixed_m}", fontsize=8)
        row[1].set_title(f"m-convergence, δ = {s.fixed_delta}", fontsize=8)
        for ax in row:
            ax.legend(fontsize=6)
    for ax in axes[-1]:
        ax.set_xlabel("x")


def _fig14(axes, s, b, values):
    keys = iter(figure_needs("fig14", s, b))  # ordered by method, then problem
    for row, method in zip(axes, s.kappa_methods):
        for ax, p in zip(row, s.problems):
            k = next(keys)
            study, cs = values[k], b.kappa_cs()
            picks = {cs[i] for i in np.linspace(0, len(cs) - 1, min(5, len(cs))).astype(int)}
            picks |= {c for c in cs if c == 0 or str(c) == study["best_c"]}
            for c, n in zip(cs, b.needs(k)):
                if c in picks:
                    r = values[n]
                    style = "k-" if c == 0 else ("r--" if str(c) == study["best_c"] else "-")
                    ax.plot(np.array(r.x, float), np.array(r.delta, float), style, lw=1,
                            label=f"c = {c}" + (" (nominal)" if c == 0 else " (best)" if str(c) == study["best_c"] else ""))
            ax.set_title(f"{method}, {_title(p)}", fontsize=8)
            ax.legend(fontsize=6)


def _fig15(ax_row, s, b, values):
    for ax, k in zip(ax_row, figure_needs("fig15", s, b)):
        study = values[k]
        for method in dict.fromkeys(row["method"] for row in study["rows"]):
            rows = [row for row in study["rows"] if row["method"] == method]
            d = [float(Fraction(row["delta"])) for row in rows]
            ax.loglog(d, [row["paper"] for row in rows], "o-", color=STYLE[method], label=method)
            ax.loglog(d, [row["equilibrated"] for row in rows], "s--", color=STYLE[method], alpha=0.6,
                      label=f"{method} (equilibrated)")
        ax.set_xlabel("δ")
        ax.set_ylabel("Cond₂")
        ax.set_title(("mixed" if k["bc"] == "mixed" else "Dirichlet") + f" BCs, m = {k['m']}", fontsize=8)
        ax.legend(fontsize=6)


def render(name: str, scene, b, values) -> dict:
    """Draw figure ``name``; return {'png': bytes, 'pdf': bytes}."""
    from matplotlib.figure import Figure  # no pyplot: no global backend or figure state
    s = scene
    if name in ("fig11", "fig12", "fig13"):
        fig = Figure(figsize=(9, 2.6 * len(s.methods)))
        axes = fig.subplots(len(s.methods), 2, squeeze=False)
        _delta_grid(axes, s, b, values)
    elif name == "fig14":
        fig = Figure(figsize=(4.5 * len(s.problems), 3 * len(s.kappa_methods)))
        axes = fig.subplots(len(s.kappa_methods), len(s.problems), squeeze=False)
        _fig14(axes, s, b, values)
    else:
        fig = Figure(figsize=(4.5 * len(s.problems), 3.4))
        axes = fig.subplots(1, len(s.problems), squeeze=False)
        {"fig3": _fig3, "fig10": _fig10, "fig15": _fig15}[name](axes[0], s, b, values)
    unconverged = [v for v in values.values() if getattr(v, "converged", None) is False
                   and getattr(v, "problem", None) in s.problems]
    fig.suptitle(f"{s.title}" + (f" — NOT CONVERGED: {len(unconverged)} Δ may be inaccurate" if unconverged else ""),
                 fontsize=9, color="red" if unconverged else "black")
    fig.tight_layout()
    out = {}
    for fmt in ("png", "pdf"):
        buffer = io.BytesIO()
        fig.savefig(buffer, format=fmt, dpi=120, metadata={"CreationDate": None} if fmt == "pdf" else None)
        out[fmt] = buffer.getvalue()
    return out


class Figure:
    """A figure product: drawn only when its files are written (:meth:`render`), never otherwise."""

    def __init__(self, name: str, scene, ctx, values: dict):
        self.name, self.scene, self.ctx = name, scene, ctx
        self.values = values          # the run's products; the figure reads those it needs

    def render(self) -> dict:
        """{'png': bytes, 'pdf': bytes}."""
        return render(self.name, self.scene, self.ctx, self.values)


@register("figure", needs=lambda k, ctx: figure_needs(k["name"], ctx.scene, ctx))
def _figure(k, ctx, values):
    return Figure(k["name"], ctx.scene, ctx, values)
