"""The figure of an adaptive run: E(x), the indicator, the chosen patches and the error against τ.

Three panels stacked on one column (:mod:`pdcouple.figure_style`: 3.4 in wide, every text ≥ 8 pt,
curves told apart by colour, line style and marker), sharing x, the chosen patches shaded grey in
each:

1. the modulus E(x) on the indicator's sample grid;
2. the indicator |η| = |D_q(x)| and the flux defect |Ψ_m(x)| on the local solution
   (``result.indicator``, the bar without patches; η = −dΨ/dx), log scale, down to
   :data:`DECADES` of the peak;
3. |e(x)| on the grid nodes x = k h, log scale: the verified true error |u_CM − u_PD| (when the
   run was verified) and the a-posteriori estimate (``result.error_profile``), against the
   tolerance τ as a horizontal line.

:func:`draw` builds the :class:`matplotlib.figure.Figure` (no pyplot), :func:`render` returns the
PNG (300 dpi) and PDF bytes. Grids finer than :data:`POINTS` nodes are drawn through the maximum
of |e| over blocks of nodes, so the peaks stay visible.
"""
from __future__ import annotations

import math

import numpy as np

from pdcouple import figure_style as st

POINTS = 4000          # curve points at most per panel
SHADE = {"color": "0.86", "lw": 0, "zorder": 0}
ROW = 1.25             # inches per panel
DECADES = 1e-12        # the indicator is drawn down to this fraction of its peak (the Gaussian tails fall far lower)


def _blocks(x: np.ndarray, y: np.ndarray) -> tuple:
    """(x, y) with at most POINTS points: the largest y of each block of nodes, at its node."""
    if x.size <= POINTS:
        return x, y
    size = -(-x.size // POINTS)
    pad = (-x.size) % size
    yy = np.concatenate((y, np.full(pad, -np.inf))).reshape(-1, size)
    pick = np.argmax(yy, axis=1) + np.arange(yy.shape[0]) * size
    return x[pick], y[pick]


def _positive(y: np.ndarray) -> np.ndarray:
    """|y| with zeros masked (a log axis cannot show them)."""
    a = np.abs(np.asarray(y, dtype=float))
    return np.where(a > 0, a, np.nan)


def _shade(ax, patches) -> None:
    for a, b in patches:
        ax.axvspan(float(a), float(b), **SHADE)


def draw(result, title: str = ""):
    """The matplotlib Figure of one :class:`pdcouple.adapt.loop.Adapted` (module docstring)."""
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch
    ind = result.indicator
    h = float(result.delta) / result.m
    with st.rc():
        fig = Figure(layout="constrained")
        fig.get_layout_engine().set(h_pad=0.02, w_pad=0.02, hspace=0.03, wspace=0.03)
        axes = fig.subplots(3, 1, sharex=True)
        for ax in axes:
            _shade(ax, result.patches)

        ax = axes[0]
        ax.plot(*_blocks(ind.x, ind.E), color=st.COLORS[0], ls="-", lw=1.0, label="$E(x)$")
        ax.set_title("modulus and the chosen patches")
        st.scale_y(ax, "$E(x)$")

        ax = axes[1]
        eta, psi = _positive(ind.eta), _positive(ind.psi)
        ax.semilogy(*_blocks(ind.x, eta), color=st.COLORS[2], ls="-", lw=1.0, label=r"indicator $|\eta| = |D_q|$")
        ax.semilogy(*_blocks(ind.x, psi), color=st.COLORS[4], ls="-.", lw=1.0, label=r"flux defect $|\Psi_m|$")
        peak = max(np.nanmax(eta) if np.isfinite(eta).any() else 0.0, np.nanmax(psi) if np.isfinite(psi).any() else 0.0)
        if peak > 0:
            ax.set_ylim(peak * DECADES, peak * 10)
        ax.set_title("indicator on the local solution")
        ax.set_ylabel(r"$|\eta|$, $|\Psi_m|$")

        ax = axes[2]
        nodes = np.arange(np.size(result.error_profile)) * h
        if result.verified and result.true_profile is not None:
            ax.semilogy(*_blocks(nodes, _positive(result.true_profile)), color="k", ls="-", lw=1.0, marker="o",
                        ms=3.2, mfc="none", mew=0.8, markevery=(0.02, 0.09),
                        label=r"true error $|u_{\mathrm{CM}} - u_{\mathrm{PD}}|$")
        ax.semilogy(*_blocks(nodes, _positive(result.error_profile)), color=st.COLORS[1], ls="--", lw=1.0,
                    marker="s", ms=3.0, mfc="none", mew=0.8, markevery=(0.065, 0.09), label="a-posteriori estimate")
        ax.axhline(result.tol, color=st.COLORS[3], ls=":", lw=1.2, label=r"tolerance $\tau$")
        ax.set_title(_error_title(result))
        ax.set_ylabel(r"$|e(x)|$")
        ax.set_xlabel("$x$")

        handles, labels = [Patch(facecolor=SHADE["color"], edgecolor="none")], ["patches"]
        for a in axes:
            for handle, label in zip(*a.get_legend_handles_labels()):
                handles.append(handle)
                labels.append(label)
        fig.legend(handles, labels, loc="outside lower center", ncols=2, fontsize=st.FONT, frameon=False,
                   handlelength=2.2, columnspacing=0.9, handletextpad=0.4, borderaxespad=0.2, borderpad=0.2)
        lines = [title] if title else []
        variant = f" {result.variant}" if result.variant else ""
        lines.append(rf"{result.method}{variant}, {st.bc_name(result.problem.bc)}, "
                     rf"$\delta = {st.rational_tex(result.delta)}$, $m = {result.m}$, $\tau = {_tex(result.tol)}$")
        if not result.met:
            lines.append("TOLERANCE NOT MET")
        fig.suptitle("\n".join(lines), fontsize=st.TITLE_FONT, color="black" if result.met else "red")
        fig.set_size_inches(st.WIDTH, 3 * ROW + 3 * st.FONT / 72 * 1.6 + len(lines) * 0.24)
        for ax in axes:
            st.finish_axes(ax)
    return fig


def _tex(value: float) -> str:
    """1e-06 as 10^{-6}, 2.5e-07 as 2.5 · 10^{-7}; plain between 0.01 and 1000."""
    power = math.floor(math.log10(value))
    if -2 <= power <= 2:
        return f"{value:.3g}"
    mantissa = f"{value / 10.0 ** power:.3g}"
    if mantissa == "10":
        mantissa, power = "1", power + 1
    return rf"10^{{{power}}}" if mantissa == "1" else rf"{mantissa} \cdot 10^{{{power}}}"


def _error_title(result) -> str:
    if result.verified and result.true_error is not None:
        ratio = f", est./true = {result.effectivity:.3f}" if result.effectivity is not None else ""
        return rf"$\max|e|$ = {result.true_error:.3g}{ratio}"
    return rf"$\max|e|$ ≈ {result.estimated_error:.3g} (estimate, not verified)"


def render(result, title: str = "") -> dict:
    """{'png': bytes, 'pdf': bytes}: PNG at 300 dpi, vector PDF (byte-reproducible)."""
    return st.to_bytes(draw(result, title))
