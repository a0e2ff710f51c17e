"""The paper's figures from their bundled scenes: structure fit for a journal, not pixels.

Each bundled figure scene is run (a copy with fewer δ, m or c where the bundled one is slow) and
its matplotlib Figure (:func:`pdcouple.figures.draw`) is inspected: single-column width, labels on
every axis, mathtext instead of ``**``, fonts ≥ 8 pt, one Line2D per expected curve plus the two
interface lines, curves told apart without colour, every BC of the scene drawn and named, the
red suptitle when a Δ did not converge, and PNG/PDF bytes (300 dpi, vector, reproducible).
"""
from __future__ import annotations

import re
import struct
from fractions import Fraction
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from matplotlib.text import Text

from pdcouple import figure_style, figures
from pdcouple.products import key
from pdcouple.scene_cli import run_loaded
from pdcouple.scenes import load_scene

SCENES = Path(__file__).resolve().parents[1] / "scenes"
BC_WORDS = {"mixed": "mixed BCs", "dirichlet": "Dirichlet BCs"}
TWO_BCS = {'solution = "x**4"': 'solution = { neumann = "x**4", dirichlet = "16/81*x**2*(3-x)**2" }',
           'right = "neumann"': 'right = ["neumann", "dirichlet"]'}
SMALLER = {
    "fig11": {'delta = ["1/8", "1/16", "1/32", "1/64"]': 'delta = ["1/8", "1/16", "1/32"]'},
    "fig12": {'delta = ["1/8", "1/16", "1/32", "1/64"]': 'delta = ["1/8", "1/16"]', "m = [2, 4, 8]": "m = [2, 4]"},
    "fig13": {'delta = ["1/8", "1/16", "1/32", "1/64"]': 'delta = ["1/8", "1/16"]'},
    "fig14": {"count = 81": "count = 9"},
    "fig15": {'"1/64", "1/128", "1/256", "1/512"]': ']', "dense_max = 1000": "dense_max = 400"},
}


def _run(tmp_path_factory, name: str, changes: dict, figure: str | None = None):
    text = (SCENES / f"{name}.toml").read_text()
    for old, new in changes.items():
        assert old in text, (name, old)
        text = text.replace(old, new)
    path = tmp_path_factory.mktemp(name) / f"{name}.toml"
    path.write_text(text)
    scene, runner, _ = run_loaded(load_scene(str(path)))
    product = runner.values[runner.requested[figure or name][0]]
    return SimpleNamespace(name=figure or name, scene=scene, runner=runner, product=product, fig=product.draw())


@pytest.fixture(scope="module", params=["fig3", "fig10", "fig11", "fig12", "fig13", "fig14", "fig15"])
def drawn(request, tmp_path_factory):
    return _run(tmp_path_factory, request.param, SMALLER.get(request.param, {}))


@pytest.fixture(scope="module")
def two_bcs(tmp_path_factory):
    """Figure 11's scene with both boundary conditions (the quartic solutions of Tables 1 and 2)."""
    return _run(tmp_path_factory, "fig11", SMALLER["fig11"] | TWO_BCS)


def _texts(fig):
    fig.draw_without_rendering()        # creates the tick labels
    return [t for t in fig.findobj(Text) if t.get_visible() and t.get_text()]


def _interfaces(ax, problem):
    at = {float(problem.patch.a), float(problem.patch.b)}
    return [ln for ln in ax.lines if len(set(ln.get_xdata())) == 1 and float(ln.get_xdata()[0]) in at
            and list(ln.get_ydata()) == [0, 1]]


def _curves(ax, problem=None):
    skip = _interfaces(ax, problem) if problem is not None else []
    return [ln for ln in ax.lines if ln not in skip]


def _panel_text(ax) -> str:
    legend = ax.get_legend()
    return ax.get_title() + " ".join(t.get_text() for t in (legend.get_texts() if legend else []))


def _expected_panels(d):
    """[(axes, problem or None, expected curves)] for figure d, from the scene alone."""
    s, fig = d.scene, d.fig
    if d.name == "fig3":
        horizons = 1 + ("VHCM" in s.methods)                               # v(x) and its v_max level each
        return [(ax, p, 2 * horizons) for ax, p in zip(fig.axes, s.problems)]
    if d.name == "fig10":
        return [(ax, p, 1 + len(s.methods)) for ax, p in zip(fig.axes, s.problems)]
    if d.name in ("fig11", "fig12", "fig13"):
        rows = [p for p in s.problems for _ in s.methods]
        left, right = (sub.axes for sub in fig.subfigs)
        return ([(ax, p, len(s.deltas)) for ax, p in zip(left, rows)]
                + [(ax, p, len(s.ms)) for ax, p in zip(right, rows)])
    if d.name == "fig14":
        cs = d.runner.context.kappa_cs()
        picks = {cs[i] for i in np.linspace(0, len(cs) - 1, 5).astype(int)} | {Fraction(0)}
        out = []
        for ax, k in zip(fig.axes, figures.figure_needs("fig14", s, d.runner.context)):
            best = Fraction(d.runner.values[k]["best_c"])
            out.append((ax, s.problem(k["bc"], k["solution"]), len(picks | {best})))
        return out
    if d.name == "fig15":
        return [(ax, None, 2 * (1 + len(s.methods))) for ax in fig.axes]
    raise KeyError(d.name)


def test_single_column_width_and_one_panel_group_per_bc(drawn):
    s, fig = drawn.scene, drawn.fig
    width, height = fig.get_size_inches()
    assert width == pytest.approx(figure_style.WIDTH) and height < 9.5
    panels = _expected_panels(drawn)
    assert len(panels) == len(fig.axes)
    per_bc = {"fig11": 2 * len(s.methods), "fig12": 2 * len(s.methods), "fig13": 2 * len(s.methods),
              "fig14": len(s.kappa_methods)}.get(drawn.name, 1)
    assert len(fig.axes) == per_bc * len(s.problems)


def test_every_axis_labelled(drawn):
    for ax in drawn.fig.axes:
        assert ax.get_xlabel().strip() and ax.get_ylabel().strip(), ax.get_title()
        assert ax.get_xlabel().startswith("$") and "$" in ax.get_ylabel()     # symbols in mathtext


def test_text_is_mathtext_and_at_least_8_pt(drawn):
    texts = _texts(drawn.fig)
    assert texts
    for t in texts:
        assert "**" not in t.get_text(), t.get_text()
        assert t.get_fontsize() >= 8, (t.get_text(), t.get_fontsize())
        assert not re.search(r"[δΔκ]", t.get_text()), t.get_text()            # Greek letters in mathtext


def test_curves_per_panel_and_interfaces(drawn):
    for ax, problem, expected in _expected_panels(drawn):
        if problem is not None:
            assert len(_interfaces(ax, problem)) == 2, ax.get_title()
            labels = [t.get_text() for t in ax.child_axes[0].get_xticklabels()]
            assert labels == ["$a$", "$b$"]
        assert len(_curves(ax, problem)) == expected, ax.get_title()


def test_curves_distinguishable_without_colour(drawn):
    """Coinciding curves (m = 4, 8 of MSCM; MSCM and VHCM in Figure 15) differ in line style or marker."""
    for ax, problem, _ in _expected_panels(drawn):
        looks = [(ln.get_linestyle(), ln.get_marker(), ln.get_markersize(), ln.get_linewidth())
                 for ln in _curves(ax, problem)]
        assert len(set(looks)) == len(looks), (ax.get_title(), looks)


def test_each_panel_names_its_bc(drawn):
    s = drawn.scene
    for ax, problem, _ in _expected_panels(drawn):
        words = [w for w in BC_WORDS.values() if w in _panel_text(ax)]
        assert len(words) == 1, ax.get_title()
        if problem is not None:
            assert words == [BC_WORDS[problem.bc]]
    named = {w for ax in drawn.fig.axes for w in BC_WORDS.values() if w in ax.get_title()}
    assert named == {BC_WORDS[p.bc] for p in s.problems}


def test_solution_typeset_with_sympy_latex(drawn):
    if drawn.name == "fig15":
        pytest.skip("Figure 15 depends on the matrices only")
    texts = " ".join(t.get_text() for t in _texts(drawn.fig))
    for p in drawn.scene.problems:
        assert f"$u = {figure_style.solution_tex(p.solution)}$" in texts
    assert "x^{" in texts


def test_png_and_pdf_bytes(drawn):
    files = drawn.product.render()
    png, pdf = files["png"], files["pdf"]
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and pdf[:5] == b"%PDF-"
    width_px = struct.unpack(">I", png[16:20])[0]
    assert width_px >= figure_style.WIDTH * 300 - 1                    # ≥ 300 dpi at 3.4 in
    assert b"/Subtype /Image" not in pdf and b"/FontFile2" in pdf       # vector, TrueType fonts embedded


def test_pdf_byte_reproducible(tmp_path_factory):
    product = _run(tmp_path_factory, "fig3", {}).product
    first = product.render()["pdf"]
    assert b"CreationDate" not in first
    assert product.render()["pdf"] == first


def test_two_bcs_draw_both(two_bcs):
    s, fig = two_bcs.scene, two_bcs.fig
    assert [p.bc for p in s.problems] == ["mixed", "dirichlet"]
    left, right = (sub.axes for sub in fig.subfigs)
    assert len(left) == len(right) == 2 * len(s.methods)
    for column in (left, right):
        assert [BC_WORDS["mixed"] in ax.get_title() for ax in column] == [True] * 3 + [False] * 3
        assert [BC_WORDS["dirichlet"] in ax.get_title() for ax in column] == [False] * 3 + [True] * 3
    dirichlet_last = left[-1].lines[0]
    assert abs(dirichlet_last.get_ydata()[-1]) < 1e-12          # Δ(ℓ) = 0 with Dirichlet BCs at ℓ
    for ax, problem, expected in _expected_panels(two_bcs):
        assert len(_curves(ax, problem)) == expected and len(_interfaces(ax, problem)) == 2


def test_unconverged_warning_in_red(two_bcs):
    ctx, values = two_bcs.runner.context, dict(two_bcs.runner.values)
    ok = figures.draw("fig11", two_bcs.scene, ctx, values)
    assert ok._suptitle.get_color() == "black" and "NOT CONVERGED" not in ok._suptitle.get_text()
    values[key("solve", method="stand-in")] = SimpleNamespace(converged=False, problem=two_bcs.scene.problems[1])
    warned = figures.draw("fig11", two_bcs.scene, ctx, values)
    assert warned._suptitle.get_color() == "red"
    assert "NOT CONVERGED: 1" in warned._suptitle.get_text()


def test_unknown_figure_name(two_bcs):
    with pytest.raises(KeyError):
        figures.draw("fig99", two_bcs.scene, two_bcs.runner.context, two_bcs.runner.values)
