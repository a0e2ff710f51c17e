"""The space–time figure of one simulation: u(x, t) as an image, the patch and its overlaps marked.

Drawn in the style of the paper's figures (:mod:`pdcouple.figure_style`: one column wide, 8 pt
mathtext, 300 dpi PNG and a vector PDF without a creation date) with matplotlib's object
interface (no pyplot, no global state). The colour scale is symmetric about 0, fixed by the
initial field's peak and logarithmic above 10⁻³ of it, so a reflected packet of amplitude
√R ≈ 10⁻² shows beside the transmitted one; the
interfaces a and b are the thin vertical lines of every figure, the overlaps [a − δ, a] and
[b, b + δ] are shaded. Main entry points: :func:`draw`, :func:`render`.
"""
from __future__ import annotations


import numpy as np

from pdcouple import figure_style as st

HEIGHT = 2.6      # inches
LINEAR = 1e-3     # the colour scale is linear below this fraction of the peak, logarithmic above


def draw(snapshots: np.ndarray, x: np.ndarray, times: np.ndarray, scene, delta, title: str):
    """A matplotlib Figure (not saved): rows of ``snapshots`` are u at ``times`` on the nodes ``x``."""
    from matplotlib.colors import SymLogNorm
    from matplotlib.figure import Figure
    with st.rc():
        fig = Figure(layout="constrained", figsize=(st.WIDTH, HEIGHT))
        ax = fig.add_subplot()
        scale = float(np.abs(snapshots[0]).max()) or 1.0
        t_last = float(times[-1]) if len(times) > 1 else 1.0
        norm = SymLogNorm(linthresh=LINEAR * scale, vmin=-scale, vmax=scale, base=10)
        image = ax.imshow(snapshots, aspect="auto", origin="lower", cmap="RdBu_r", norm=norm,
                          interpolation="nearest", extent=(float(x[0]), float(x[-1]), 0.0, t_last))
        a, b, d = float(scene.a), float(scene.b), float(delta)
        for lo, hi in ((a - d, a), (b, b + d)):
            ax.axvspan(lo, hi, color="0.5", alpha=0.15, lw=0)
        for where, name, side in ((a, "$a$", "right"), (b, "$b$", "left")):
            ax.axvline(where, **st.INTERFACE)
            ax.text(where, 1.01, name, transform=ax.get_xaxis_transform(), ha=side, va="bottom", fontsize=st.FONT)
        ax.set_xlabel("$x$", fontsize=st.FONT)
        ax.set_ylabel("$t$", fontsize=st.FONT)
        ax.tick_params(labelsize=st.FONT)
        bar = fig.colorbar(image, ax=ax, pad=0.02, fraction=0.05)
        bar.set_label("$u(x, t)$ (symmetric log scale)", fontsize=st.FONT)
        bar.ax.tick_params(labelsize=st.FONT)
        fig.suptitle(title, fontsize=st.TITLE_FONT)
    return fig


def render(fig) -> dict:
    """{'png': bytes, 'pdf': bytes} of a figure from :func:`draw`."""
    return st.to_bytes(fig)
