"""The paper's figures by name, drawn with matplotlib (no pyplot) from products of the graph.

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

Every figure is one column wide (:mod:`pdcouple.figure_style`: 3.4 in, fonts ≥ 8 pt, mathtext,
curves told apart by colour, line style and marker) and shows every boundary condition of its
scene: fig3, fig10 and fig15 stack one panel per BC; fig11–13 stack one block of method rows
per BC; fig14 has one column per BC. Each panel names its BC; wherever v(x), u(x) or Δ(x) is
plotted the interfaces a and b are thin labelled vertical lines. Legends shared by several
panels sit outside the axes, below them. When some Δ did not converge the suptitle turns red
and says so.

:func:`figure_needs` lists the products a figure uses; :func:`draw` builds the
:class:`matplotlib.figure.Figure` (for inspection and tests); :func:`render` returns its PNG
(300 dpi) and PDF bytes (vector, TrueType fonts, no creation date: byte-reproducible).
The fixed m and δ of fig11–14 come from ``[study]``.
"""
from __future__ import annotations

from fractions import Fraction

import numpy as np

from . import figure_style as st
from .products import register
from .vocabulary import FIGURES

__all__ = ["FIGURES", "Figure", "draw", "figure_needs", "render"]

ROW_HEIGHT = 1.55     # inches per row of panels (axes, title, tick and axis labels)
TALL_ROW = 1.3        # the same when more than three rows are stacked: the figure stays within a page
LEGEND_ROW = 0.17     # inches per row of a legend below the panels
HEADER = 0.24         # inches per line of suptitle


def figure_needs(name: str, scene, b) -> list:
    from .products import key
    s = scene
    if name == "fig3":
        keys = (b.vmax_key(method, p, s.fixed_delta) for p in s.problems for method in _fig3_horizons(s))
        return [k for k in keys if k is not None]
    if name == "fig10":
        return [b.solve_key(method, p, s.fixed_delta, s.fixed_m) for p in s.problems for method in s.methods]
    if name in ("fig11", "fig12", "fig13"):
        keys = []
        for p in s.problems:
            keys += [b.solve_key(method, p, d, s.fixed_m) for method in s.methods for d in s.deltas]
            keys += [b.solve_key(method, p, s.fixed_delta, m) for method in s.methods for m in s.ms]
        return list(dict.fromkeys(keys))
    if name == "fig14":
        return [key("kappa_study", method=method, variant=s.variant(method, s.fixed_m), bc=p.bc, solution=p.solution,
                    delta=s.fixed_delta, m=s.fixed_m) for method in s.kappa_methods for p in s.problems]
    if name == "fig15":
        return [key("condition_study", bc=p.bc, m=s.conditioning_ms[0]) for p in s.problems]
    raise KeyError(name)


def _fig3_horizons(s) -> list[str]:
    return ["MDCM"] + (["VHCM"] if "VHCM" in s.methods else [])


def _floats(values) -> np.ndarray:
    return np.array(values, dtype=float)


def _legend_below(fig, handles, labels, ncols: int, title: str | None = None):
    return fig.legend(handles, labels, loc="outside lower center", ncols=ncols, fontsize=st.FONT,
                      title=title, title_fontsize=st.FONT, frameon=False, handlelength=2.2,
                      columnspacing=0.9, handletextpad=0.4, borderaxespad=0.2, borderpad=0.2)


def _dedupe(axes_list) -> tuple[list, list]:
    """Legend handles and labels of several axes, each label once, in first-seen order."""
    seen = {}
    for ax in axes_list:
        for handle, label in zip(*ax.get_legend_handles_labels()):
            seen.setdefault(label, handle)
    return list(seen.values()), list(seen.keys())


def _fig3(axes, s, b, values):
    for ax, p in zip(axes, s.problems):
        name = "v_N" if p.bc == "mixed" else "v_D"
        for i, method in enumerate(_fig3_horizons(s)):
            k = b.vmax_key(method, p, s.fixed_delta)
            if k not in values:
                continue
            me = values[k]
            xs, ys = _pieces(me.pieces)
            style = st.method_style(method) | {"ms": 3.5, "mfc": "none", "markevery": (0.03 + 0.05 * i, 0.12),
                                               "ls": st.LINESTYLES[i]}
            ax.plot(xs, ys, label="constant horizon" if method == "MDCM" else "variable horizon (26)", **style)
            ax.axhline(float(me.v_max), color=style["color"], lw=0.6, ls=":",
                       label=r"$v_{\max}$" + ("" if method == "MDCM" else " (26)"))
        st.interfaces(ax, p)
        ax.set_title(f"${name}$: {st.bc_name(p.bc)}, {st.u_label(p)}")
        ax.set_xlabel("$x$")
        st.scale_y(ax, f"${name}(x)$")
    return _dedupe(axes), 2


def _pieces(pieces):
    """One curve through the exact pieces (lo, hi, v) of a modeling error."""
    import sympy as sp
    from pdcouple.symbolic.expressions import x as X
    xs, ys = [], []
    for lo, hi, piece in pieces:
        grid = np.linspace(float(lo), float(hi), 60)
        xs.append(grid)
        ys.append(np.broadcast_to(sp.lambdify(X, piece, "numpy")(grid), grid.shape).astype(float))
    return np.concatenate(xs), np.concatenate(ys)


def _fig10(axes, s, b, values):
    for ax, p in zip(axes, s.problems):
        ref = values[b.reference_key(p.bc, p.solution, s.fixed_delta / s.fixed_m, s.fixed_m)]
        x = _floats(ref.data.x)
        ax.plot(x, _floats(ref.data.u), color="k", lw=0.9, label="exact")
        stride = len(s.methods)
        for i, method in enumerate(s.methods):
            r = values[b.solve_key(method, p, s.fixed_delta, s.fixed_m)]
            ax.plot(x[i::stride], _floats(r.u_cm)[i::stride], ls="none", ms=3.2, mfc="none", mew=0.8,
                    label=method, **st.method_style(method, i))
        st.interfaces(ax, p)
        ax.set_title(f"{st.bc_name(p.bc)}, {st.u_label(p)}")
        ax.set_xlabel("$x$")
        st.scale_y(ax, "$u(x)$")
    return _dedupe(axes), 1 + len(s.methods)


def _delta_grid(columns, s, b, values):
    """Columns of Δ(x) panels: rows (BC, method); left δ-convergence (m fixed), right m-convergence (δ fixed)."""
    left, right = columns
    rows = [(p, method) for p in s.problems for method in s.methods]
    for (p, method), ax_l, ax_r in zip(rows, left, right):
        for i, d in enumerate(s.deltas):
            r = values[b.solve_key(method, p, d, s.fixed_m)]
            ax_l.plot(_floats(r.x), _floats(r.delta), label=rf"$\delta = {st.rational_tex(d)}$", **st.series(i))
        for i, m in enumerate(s.ms):
            r = values[b.solve_key(method, p, s.fixed_delta, m)]
            ax_r.plot(_floats(r.x), _floats(r.delta), label=f"$m = {m}$", **st.series(i))
        for ax in (ax_l, ax_r):
            st.interfaces(ax, p)
            ax.set_title(f"{method}, {st.bc_name(p.bc)}")
            ax.set_xlabel("$x$")
            st.scale_y(ax, r"$\Delta(x)$")


def _fig14(axes, s, b, values):
    keys = iter(figure_needs("fig14", s, b))  # ordered by method, then problem
    cs = b.kappa_cs()
    picks = [cs[i] for i in dict.fromkeys(np.linspace(0, len(cs) - 1, min(5, len(cs))).astype(int))]
    picks += [c for c in cs if c == 0 and c not in picks]
    others = [c for c in picks if c != 0]
    for row, method in zip(axes, s.kappa_methods):
        for ax, p in zip(row, s.problems):
            k = next(keys)
            study = values[k]
            best = Fraction(study["best_c"])
            for c, n in zip(cs, b.needs(k)):
                if c not in picks and c != best:
                    continue
                r = values[n]
                if c == best:
                    style, label = {"color": "#E41A1C", "ls": "--", "lw": 1.3}, r"best $c$ (in title)"
                elif c == 0:
                    style, label = {"color": "k", "ls": "-"}, r"$c = 0$ (nominal $\kappa$)"
                else:
                    style, label = st.series(others.index(c)), f"$c = {st.rational_tex(c)}$"
                ax.plot(_floats(r.x), _floats(r.delta), label=label, zorder=3 if c == best else 2, **style)
            st.interfaces(ax, p)
            ax.set_title(f"{method}, {st.bc_name(p.bc)}\nbest $c = {st.rational_tex(best)}$")
            ax.set_xlabel("$x$")
            st.scale_y(ax, r"$\Delta(x)$")
    handles, labels = _dedupe([ax for row in axes for ax in row])
    order = sorted(range(len(labels)), key=lambda i: ("best" in labels[i], _c_of(labels[i])))
    return ([handles[i] for i in order], [labels[i] for i in order]), 2


def _c_of(label: str) -> Fraction:
    text = label.split("$")[1].split("=")[-1].strip() if label.startswith("$c") else "0"
    return Fraction(text)


def _fig15(axes, s, b, values):
    from matplotlib.lines import Line2D
    from matplotlib.ticker import NullLocator
    methods = []
    for ax, k in zip(axes, figure_needs("fig15", s, b)):
        study, deltas = values[k], set()
        for i, method in enumerate(dict.fromkeys(row["method"] for row in study["rows"])):
            methods += [method] if method not in methods else []
            rows = [row for row in study["rows"] if row["method"] == method]
            d = [float(Fraction(row["delta"])) for row in rows]
            style = st.method_style(method, i)
            ax.loglog(d, [row["paper"] for row in rows], ls="-", ms=4.2, mfc="none", mew=0.9, zorder=3, **style)
            ax.loglog(d, [row["equilibrated"] for row in rows], ls="--", ms=2.8, mfc="none", mew=0.7, **style)
            deltas |= {Fraction(row["delta"]) for row in rows}
        ax.set_xticks([float(d) for d in sorted(deltas)], [f"${st.rational_tex(d)}$" for d in sorted(deltas)])
        ax.xaxis.set_minor_locator(NullLocator())
        ax.set_xlabel(r"$\delta$")
        ax.set_ylabel(r"$\mathrm{Cond}_2$")
        ax.set_title(f"{st.bc_name(k['bc'])}, $m = {k['m']}$")
    handles = [Line2D([], [], ls="none", ms=4.2, mfc="none", mew=0.9, **st.method_style(m, i))
               for i, m in enumerate(methods)]
    handles += [Line2D([], [], color="0.3", ls="-", marker="o", ms=4.2, mfc="none", mew=0.9),
                Line2D([], [], color="0.3", ls="--", marker="o", ms=2.8, mfc="none", mew=0.7)]
    return (handles, methods + ["as written", "equilibrated"]), 3


def _suptitle(fig, name, s, values):
    unconverged = [v for v in values.values() if getattr(v, "converged", None) is False
                   and getattr(v, "problem", None) in s.problems]
    lines = [s.title]
    if name in ("fig11", "fig12", "fig13", "fig14"):
        lines += [f"{st.bc_name(p.bc)}: {st.u_label(p)}" for p in s.problems]
    if name == "fig3":
        lines[0] += rf", $\delta = {st.rational_tex(s.fixed_delta)}$"
    if unconverged:
        lines.append(rf"NOT CONVERGED: {len(unconverged)} $\Delta$ may be inaccurate")
    fig.suptitle("\n".join(lines), fontsize=st.TITLE_FONT, color="red" if unconverged else "black")
    return len(lines)


def _layout_delta_grid(fig, s, ctx, values, titles: int) -> list:
    """fig11–13: two columns (δ- and m-convergence) of (BC, method) rows, one legend under each column."""
    rows = len(s.problems) * len(s.methods)
    legend_rows = max(len(s.deltas), len(s.ms)) // 2 + 2
    row_height = ROW_HEIGHT if rows <= 3 else TALL_ROW
    fig.set_size_inches(st.WIDTH, rows * row_height + legend_rows * LEGEND_ROW + titles * HEADER)
    columns = [list(sub.subplots(rows, 1, squeeze=False)[:, 0]) for sub in fig.subfigures(1, 2, wspace=0.0)]
    _delta_grid(columns, s, ctx, values)
    headers = (rf"$\delta$-convergence, $m = {s.fixed_m}$",
               rf"$m$-convergence, $\delta = {st.rational_tex(s.fixed_delta)}$")
    for sub, column, title in zip(fig.subfigs, columns, headers):
        _legend_below(sub, *_dedupe(column), ncols=2, title=title)
    return [ax for column in columns for ax in column]


def _layout_panels(fig, name, s, ctx, values, titles: int) -> list:
    """fig14: rows methods × columns BCs; fig3, fig10, fig15: one panel per BC, stacked. One legend below."""
    if name == "fig14":
        axes = fig.subplots(len(s.kappa_methods), len(s.problems), squeeze=False)
        (handles, labels), ncols = _fig14(axes, s, ctx, values)
        row_height = ROW_HEIGHT + 0.15
    else:
        axes = fig.subplots(len(s.problems), 1, squeeze=False)
        panels = {"fig3": _fig3, "fig10": _fig10, "fig15": _fig15}[name]
        (handles, labels), ncols = panels(axes[:, 0], s, ctx, values)
        row_height = ROW_HEIGHT + 0.3
    legend_rows = -(-len(labels) // ncols)
    fig.set_size_inches(st.WIDTH, axes.shape[0] * row_height + legend_rows * LEGEND_ROW + 0.2 + titles * HEADER)
    _legend_below(fig, handles, labels, ncols=ncols)
    return list(axes.flat)


def draw(name: str, scene, ctx, values: dict):
    """The matplotlib Figure of figure ``name`` (not saved); ``ctx`` names the products in ``values``."""
    from matplotlib.figure import Figure as MplFigure  # no pyplot: no global backend or figure state
    if name not in FIGURES:
        raise KeyError(name)
    with st.rc():
        fig = MplFigure(layout="constrained")
        fig.get_layout_engine().set(h_pad=0.02, w_pad=0.02, hspace=0.03, wspace=0.03)
        titles = _suptitle(fig, name, scene, values)
        if name in ("fig11", "fig12", "fig13"):
            axes = _layout_delta_grid(fig, scene, ctx, values, titles)
        else:
            axes = _layout_panels(fig, name, scene, ctx, values, titles)
        for ax in axes:
            st.finish_axes(ax)
    return fig


def render(name: str, scene, b, values) -> dict:
    """Draw figure ``name``; return {'png': bytes, 'pdf': bytes} (PNG at 300 dpi, vector PDF)."""
    return st.to_bytes(draw(name, scene, b, values))


class Figure:
    """A figure product: drawn only when its files are written (:meth:`render`), never otherwise."""

    def __init__(self, name: str, scene, ctx, values: dict):
        self.name, self.scene, self.ctx = name, scene, ctx
        self.values = values          # the run's products; the figure reads those it needs

    def draw(self):
        """The matplotlib Figure, not saved."""
        return draw(self.name, self.scene, self.ctx, self.values)

    def render(self) -> dict:
        """{'png': bytes, 'pdf': bytes}."""
        return render(self.name, self.scene, self.ctx, self.values)


@register("figure", needs=lambda k, ctx: figure_needs(k["name"], ctx.scene, ctx))
def _figure(k, ctx, values):
    return Figure(k["name"], ctx.scene, ctx, values)
