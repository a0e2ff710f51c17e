"""Journal styling shared by the paper's figures (:mod:`pdcouple.figures`): sizes, styles, labels.

Every figure is drawn at single-column width (:data:`WIDTH`, 3.4 in) with every font at least
:data:`FONT` (8 pt) at print size, set explicitly on each text so that nothing depends on the
ambient matplotlib configuration. :data:`RC` holds the settings that can only be given as rc
parameters (TrueType fonts in the PDF, line widths); :func:`rc` applies them for the duration
of one drawing and restores the previous values.

Curves that may coincide (Δ(x) of two horizons, two m at δ fixed) differ in colour, line style
*and* marker (:func:`series`), markers staggered along each curve so that they do not sit on
top of each other. Colours are the Okabe–Ito palette, distinguishable with colour-vision
deficiencies and in greyscale together with the line styles.

Text is matplotlib mathtext: :func:`solution_tex` turns a manufactured solution (a string such
as ``"x**4"``) into ``x^{4}`` through :func:`pdcouple.symbolic.expressions.parse_expression`
and ``sympy.latex``; :func:`rational_tex` writes an exact rational as ``1/8``.
"""
from __future__ import annotations

import math
from fractions import Fraction

WIDTH = 3.4          # single-column width, inches
FONT = 8             # every text at print size, points
TITLE_FONT = 9       # the suptitle
DPI = 300

RC = {"pdf.fonttype": 42, "ps.fonttype": 42, "font.size": FONT, "axes.titlesize": FONT,
      "axes.labelsize": FONT, "xtick.labelsize": FONT, "ytick.labelsize": FONT, "legend.fontsize": FONT,
      "figure.titlesize": TITLE_FONT, "axes.linewidth": 0.6, "lines.linewidth": 1.0,
      "xtick.major.width": 0.6, "ytick.major.width": 0.6, "xtick.minor.width": 0.4, "ytick.minor.width": 0.4,
      "mathtext.fontset": "dejavusans", "axes.formatter.use_mathtext": True}

COLORS = ("#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000", "#F0E442")
LINESTYLES = ("-", "--", "-.", ":")
MARKERS = ("o", "s", "^", "D", "v", "P", "X", "<")
METHOD = {"FDM": {"color": "#000000", "marker": "o"}, "MDCM": {"color": "#0072B2", "marker": "s"},
          "MSCM": {"color": "#D55E00", "marker": "^"}, "VHCM": {"color": "#009E73", "marker": "D"}}
INTERFACE = {"color": "0.45", "lw": 0.5, "ls": (0, (2, 2)), "zorder": 0.5}


def rc():
    """A context manager applying :data:`RC` (matplotlib restores the previous values on exit)."""
    import matplotlib
    return matplotlib.rc_context(RC)


def series(i: int) -> dict:
    """Line keywords of the i-th curve of a panel: colour, line style and (staggered) open marker."""
    return {"color": COLORS[i % len(COLORS)], "ls": LINESTYLES[i % len(LINESTYLES)],
            "marker": MARKERS[i % len(MARKERS)], "ms": 3.5, "mfc": "none", "mew": 0.8,
            "markevery": (0.03 + 0.027 * i, 0.14)}


def method_style(method: str, i: int = 0) -> dict:
    """Colour and marker of a method (the same in every figure)."""
    style = METHOD.get(method, {"color": COLORS[i % len(COLORS)], "marker": MARKERS[i % len(MARKERS)]})
    return dict(style)


def bc_name(bc: str) -> str:
    return "mixed BCs" if bc == "mixed" else "Dirichlet BCs"


def rational_tex(value) -> str:
    """An exact rational as mathtext body: 1/8, -1/40, 2."""
    f = Fraction(value)
    return str(f.numerator) if f.denominator == 1 else f"{f.numerator}/{f.denominator}"


def solution_tex(solution: str) -> str:
    """The manufactured solution as mathtext body, e.g. ``x^{4}`` (never ``x**4``)."""
    import sympy as sp
    from pdcouple.symbolic.expressions import parse_expression
    return sp.latex(parse_expression(solution, "solution"))


def u_label(problem) -> str:
    return f"$u = {solution_tex(problem.solution)}$"


def interfaces(ax, problem) -> None:
    """Thin vertical lines at the interfaces a and b, labelled $a$, $b$ on a top axis (never on the data)."""
    a, b = float(problem.patch.a), float(problem.patch.b)
    for where in (a, b):
        ax.axvline(where, **INTERFACE)
    top = ax.secondary_xaxis("top")
    top.set_xticks([a, b], ["$a$", "$b$"])
    top.tick_params(direction="in", length=2.5, pad=1.5, labelsize=FONT)


def scale_y(ax, symbol: str) -> None:
    """Label the y axis ``symbol``; when the data are tiny or huge, show 10^k·symbol with plain tick numbers."""
    from matplotlib.ticker import FuncFormatter
    lo, hi = ax.get_ylim()
    top = max(abs(lo), abs(hi))
    power = math.floor(math.log10(top)) if top > 0 and math.isfinite(top) else 0
    if -1 <= power <= 3:
        ax.set_ylabel(symbol, fontsize=FONT)
        return
    factor = 10.0 ** -power
    ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _pos: f"{v * factor:.4g}".replace("-", "\N{MINUS SIGN}")))
    body = symbol.strip("$")
    ax.set_ylabel(f"$10^{{{-power}}}\\,{body}$", fontsize=FONT)


def finish_axes(ax) -> None:
    """Explicit print sizes on every text of an axes (ticks, offset text, title, labels); x ticks on round values."""
    from matplotlib.ticker import MaxNLocator
    ax.tick_params(which="both", labelsize=FONT)
    ax.xaxis.get_offset_text().set_fontsize(FONT)
    ax.yaxis.get_offset_text().set_fontsize(FONT)
    ax.title.set_fontsize(FONT)
    ax.xaxis.label.set_fontsize(FONT)
    ax.yaxis.label.set_fontsize(FONT)
    if ax.get_xscale() == "linear":
        ax.xaxis.set_major_locator(MaxNLocator(nbins=5, steps=[1, 2, 2.5, 5, 10]))
        ax.margins(x=0.02)


def to_bytes(fig) -> dict:
    """{'png': bytes, 'pdf': bytes}: PNG at :data:`DPI`, vector PDF without a creation date (byte-reproducible)."""
    import io
    out = {}
    with rc():
        for fmt in ("png", "pdf"):
            buffer = io.BytesIO()
            fig.savefig(buffer, format=fmt, dpi=DPI, metadata={"CreationDate": None} if fmt == "pdf" else None)
            out[fmt] = buffer.getvalue()
    return out
