"""cpm3prc.plot: every figure has labelled axes with units, legends, and the right data."""

import re
import subprocess
import sys

import numpy as np
import pytest

import matplotlib  # noqa: F401  (in the "test" extra: a missing install must fail, not skip)

from matplotlib.figure import Figure  # noqa: E402

from cpm3prc import TABLE1, TABLE2, paper, parasitic, plot, reproduce  # noqa: E402
from cpm3prc.design.optimize import PSOSettings, optimize  # noqa: E402
from cpm3prc.design.problem import Problem  # noqa: E402
from cpm3prc.paper import FIG15_COST, TABLE2_OPTIMUM  # noqa: E402

UNIT = re.compile(r"\[[^\]]+\]|\([^)]+\)")


@pytest.fixture(scope="module")
def runs():
    """Two short PSO runs (enough for the plots, not for the paper's optimum)."""
    settings = PSOSettings(max_iter=60)
    return [optimize(Problem(), seed=s, settings=settings, progress=False) for s in (0, 1)]


@pytest.fixture(scope="module")
def table():
    """The reproduce rows without the optimisation group (which runs ten full PSO runs)."""
    return reproduce.rows(reproduce.BUILDERS[:-1])


def main_axes(fig):
    return [ax for ax in fig.axes if ax.get_label() != "<colorbar>"]


def legend_of(ax):
    """The axes' legend, or the figure's when the axes is its only main axes (a legend
    placed outside the axes, below or above it)."""
    if ax.get_legend() is not None:
        return ax.get_legend()
    fig = ax.figure
    return fig.legends[0] if fig.legends and len(main_axes(fig)) == 1 else None


def legend_texts(ax):
    return [t.get_text() for t in legend_of(ax).get_texts()]


def check_figure(fig, *, min_entries=2, categorical=()):
    """Labels name a unit, except the categorical axes (names of constraints, fields,
    quantities), which must not carry a dummy unit such as "[-]"."""
    assert isinstance(fig, Figure), type(fig)
    axes = main_axes(fig)
    assert axes, "figure has no axes"
    for ax in axes:
        for what, text in (("xlabel", ax.get_xlabel()), ("ylabel", ax.get_ylabel())):
            assert text.strip(), f"{what} of {ax.get_title()!r} is empty"
            if text in categorical:
                assert "[-]" not in text, f"categorical {what} {text!r} has a unit"
            else:
                assert UNIT.search(text), f"{what} {text!r} has no unit in [] or ()"
        legend = legend_of(ax)
        assert legend is not None, f"axes {ax.get_title()!r} has several series but no legend"
        labels = [t.get_text() for t in legend.get_texts()]
        assert len(labels) >= min_entries and all(labels), labels
    return axes


def inside_axes(fig, legend):
    """Whether the legend's box overlaps the main axes' box (drawn, in display units)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(fig)  # the figures are built without pyplot: give one a canvas
    canvas.draw()
    renderer = canvas.get_renderer()
    box = legend.get_window_extent(renderer)
    return any(box.overlaps(ax.get_window_extent(renderer)) for ax in main_axes(fig))


@pytest.mark.parametrize("params, fea", [(TABLE1, None), (TABLE2, paper.FEA_PARASITIC_TABLE2)])
def test_parasitic_motion(params, fea):
    fig = plot.parasitic_motion(params, name="design", fea=fea)
    axes = check_figure(fig)
    assert len(axes) == (2 if fea else 1)
    lines = axes[0].get_lines()
    assert len(lines) == 4  # e1, e2, e3, u_z
    x = lines[0].get_xdata()
    assert x[-1] == pytest.approx(params.amplification * params.stroke * 1e6)  # full stroke 160 um
    e = parasitic.translations(params, x * 1e-6)
    for line, expected in zip(lines, (e.e1, e.e2, e.e3, e.u_z)):
        np.testing.assert_allclose(line.get_ydata(), expected * 1e6, rtol=1e-12, atol=1e-15)
    if fea:
        bars = [p.get_width() for p in axes[1].patches]
        for fea_um in (10.9, 0.6):  # the FEA maxima of Fig. 17 [um]
            assert any(abs(b - fea_um) < 1e-9 for b in bars), (fea_um, bars)
        assert axes[1].get_xscale() == "log"


def test_design_space_marks_table2_and_feasible_region():
    fig = plot.design_space(n=41)
    (ax,) = check_figure(fig, min_entries=4)
    labels = legend_texts(ax)
    assert not inside_axes(fig, legend_of(ax)), "the legend covers the map (and its contour labels)"
    assert any("feasible" in s for s in labels)
    assert any("2 f_{ctrl}" in s for s in labels)  # the active frequency bound is drawn
    star = [ln for ln in ax.get_lines() if ln.get_marker() == "*"]
    assert len(star) == 1
    assert (star[0].get_xdata()[0], star[0].get_ydata()[0]) == (TABLE2_OPTIMUM["a"], TABLE2_OPTIMUM["t"])
    cbar = [a for a in fig.axes if a.get_label() == "<colorbar>"]
    assert cbar and "cost" in cbar[0].get_ylabel()


def test_design_space_fixed_r_draws_validity_limit():
    fig = plot.design_space(r=2.97, n=41)
    (ax,) = check_figure(fig, min_entries=4)
    labels = legend_texts(ax)
    assert any("t/(2r)" in s for s in labels)
    assert "r = 2.97 mm" in ax.get_title()


def test_convergence(runs):
    for logy in (False, True):
        fig = plot.convergence(runs, logy=logy)
        (ax,) = check_figure(fig)
        lines = ax.get_lines()
        assert len(lines) == len(runs) + 1  # one per run and the Fig. 15 reference
        assert lines[-1].get_ydata()[0] == FIG15_COST
        h = np.asarray(runs[0].history)
        np.testing.assert_array_equal(lines[0].get_ydata()[h < 1e3], h[h < 1e3])
        assert ax.get_yscale() == ("log" if logy else "linear")
        assert ax.get_xscale() == "log"  # the flat tail of the runs is compressed
        assert not inside_axes(fig, ax.get_legend()), "the legend covers the curves"
    assert plot.convergence(runs, logx=False).axes[0].get_xscale() == "linear"


def test_swarm_spread(runs):
    fig = plot.swarm_spread(runs)
    axes = check_figure(fig)
    assert len(axes) == 2
    offsets = axes[0].collections[0].get_offsets()
    np.testing.assert_allclose(offsets, [[r.x[0], r.x[2]] for r in runs])  # (a, t) of each run
    w = sorted({f"{r.x[4]:.3f}" for r in runs})
    title = axes[0].get_title()
    if len(w) == 1:
        assert f"w = {w[0]} mm in every run" in title and " to " not in title
    else:
        assert f"w = {w[0]} to {w[-1]} mm" in title


def test_empty_results_raise():
    with pytest.raises(ValueError, match="at least one"):
        plot.convergence([])


def test_paper_vs_model(table):
    fig = plot.paper_vs_model(table)
    (ax,) = check_figure(fig)
    with_paper = [r for r in table if r.rel_error is not None]
    ticks = [t.get_text() for t in ax.get_yticklabels()]
    for r in with_paper:  # quantity names, not the internal row ids
        assert any(t.startswith(r.quantity) for t in ticks), r.quantity
        assert r.id not in ticks and not any(t.startswith(r.id + " ") for t in ticks)
    points = [x for ln in ax.get_lines() if ln.get_marker() == "o" for x in ln.get_xdata()]
    assert sorted(points) == pytest.approx(sorted(100 * r.rel_error for r in with_paper))
    assert len(ax.get_yticklabels()) == len(with_paper)


def test_write_figures(tmp_path, runs, table):
    paths = plot.write_figures(tmp_path / "figs", results=runs, table=table, dpi=60)
    assert [p.name for p in paths] == [
        "parasitic_table1.png", "parasitic_table2.png", "design_space.png",
        "convergence.png", "swarm_spread.png", "paper_vs_model.png",
    ]
    for p in paths:
        data = p.read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n", p
        assert len(data) > 5000, (p, len(data))


def test_import_does_not_need_matplotlib():
    code = "import sys, cpm3prc.plot; assert 'matplotlib' not in sys.modules, 'imported at import time'"
    subprocess.run([sys.executable, "-c", code], check=True)


def test_missing_matplotlib_message(monkeypatch):
    monkeypatch.setitem(sys.modules, "matplotlib.figure", None)  # makes the import fail
    with pytest.raises(ImportError, match=r"pip install \"cpm3prc\[plot\]\""):
        plot.parasitic_motion(TABLE1)


def test_tolerance_study_figure():
    from cpm3prc import TABLE2
    from cpm3prc.design import tolerance

    res = tolerance.study(TABLE2, {"t": tolerance.plus_minus(0.01e-3)}, samples=5000, seed=1)
    fig = plot.tolerance_study(res)
    left, right = fig.axes[:2]
    check_figure(fig, categorical=("constraint of Section 7", "design field"))
    assert left.get_ylabel() == "constraint of Section 7" and right.get_xlabel() == "design field"
    assert "[%]" in left.get_xlabel() and "[-]" in right.get_ylabel()  # numeric axes keep units
    widths = [p.get_width() for p in left.patches]
    assert widths[-1] == 100 * res.p_any_violation and widths[1] == 100 * res.p_violation["freq_low"]
