"""What a person reads in the figures: every axis has its unit, legends cover no data and
list only drawn lines, the errors figure has a panel per unit, the models keep their
colours (report and reproduction figures from real paper-disk runs)."""

from __future__ import annotations

import json
import re
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.colors import to_rgba
from matplotlib.legend import Legend

from compare import schema
from compare.analyse.comparison import compare
from compare.output import plots
from compare.output.report import figures
from compare.run import scenario

REPORTS = Path(__file__).resolve().parents[2] / "reports"


@pytest.fixture(scope="module", params=["kinematic", "replay"])
def run(request):
    """A paper-disk comparison: kinematic (MuJoCo's τ all NaN) and replay (both τ)."""
    return request.param, compare(scenario.load("paper-disk"), request.param)


@pytest.fixture(scope="module")
def figs(run):
    """Every figure a report page and the reproduction show, made as they make them."""
    mode, out = run
    a, b, size = out.analytic, out.mujoco, scenario.load("paper-disk").system.obj.size
    events = out.summary["analytic"]["events"]
    made = {
        "series": plots.fig_timeseries(b, events, mode, overlay=a, model="mujoco"),
        "errors": figures._errors_figure(a, b, size, mode),
        "modes": figures._modes_figure(a, b, mode),
        "reproduction series": plots.fig_timeseries(a, events, mode),
        "paths": plots.fig_paths(scenario.load("paper-disk").system, a, [0.0, 0.5], mode),
    }
    yield made
    for fig in made.values():
        plt.close(fig)


def _has_data(ax) -> bool:
    return bool(ax.lines or ax.collections)


def _xlabel(ax) -> str:
    """The x label of ``ax`` or of an axes sharing its x axis (the bottom one)."""
    return " ".join(s.get_xlabel() for s in ax.get_shared_x_axes().get_siblings(ax)).strip()


def _categorical(ax) -> bool:
    """Whether the y ticks are category names (modes, contacts), not numbers."""
    texts = [t.get_text() for t in ax.get_yticklabels()]
    return bool(texts) and all(re.search(r"[a-z]", t) for t in texts)


def _legends(fig) -> list:
    return list(fig.legends) + [
        c for ax in fig.axes for c in ax.get_children() if isinstance(c, Legend)
    ]


def _overlap(p, q) -> float:
    """The area (px²) two display boxes share."""
    w = min(p.x1, q.x1) - max(p.x0, q.x0)
    h = min(p.y1, q.y1) - max(p.y0, q.y0)
    return max(w, 0.0) * max(h, 0.0)


def check_readable(fig) -> None:
    """Units on every axis with data; legends outside every axes, inside the figure,
    naming only lines with data."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    drawn = [ax for ax in fig.axes if _has_data(ax)]
    assert drawn
    for ax in drawn:
        assert re.search(r"\(.+\)", _xlabel(ax)), ax.get_title()
        y = ax.get_ylabel()
        assert y, ax.get_title()
        assert re.search(r"\(.+\)", y) or _categorical(ax), y
    lines = [line for ax in fig.axes for line in ax.lines]
    for leg in _legends(fig):
        box = leg.get_window_extent(renderer)
        for ax in fig.axes:
            assert _overlap(box, ax.get_window_extent(renderer)) < 1.0, [
                t.get_text() for t in leg.texts
            ]
        fb = fig.bbox
        assert fb.x0 - 1 <= box.x0 and box.x1 <= fb.x1 + 1, "legend outside the figure"
        assert fb.y0 - 1 <= box.y0 and box.y1 <= fb.y1 + 1, "legend outside the figure"
        labels = {t.get_text() for t in leg.texts}
        for line in lines:
            if line.get_label() in labels:
                y = np.asarray(line.get_ydata(), dtype=float)
                assert np.isfinite(y).any(), f"legend names all-NaN line {line.get_label()}"


@pytest.mark.parametrize("name", ["series", "errors", "modes", "reproduction series", "paths"])
def test_figures_are_readable(figs, name):
    check_readable(figs[name])


def test_errors_figure_has_a_panel_per_unit(figs):
    fig = figs["errors"]
    units = {schema.unit(s) for s in figures.ERROR_SIGNALS}
    assert len(fig.axes) == len(units) == 2
    assert {re.search(r"\(([^)]+)\)$", ax.get_ylabel()).group(1) for ax in fig.axes} == units
    per_panel = [len(ax.lines) for ax in fig.axes]
    assert sum(per_panel) == len(figures.ERROR_SIGNALS)


def test_errors_figure_clips_a_spike_and_survives_nan(run):
    _, out = run
    a, b = out.analytic, dict(out.mujoco)
    b["psi"] = b["psi"].copy()
    b["psi"][200] += 5.0  # a one-sample spike of 5 rad
    b["cx"] = b["cx"].copy()
    b["cx"][:40] = np.nan  # undefined samples
    fig = figures._errors_figure(a, b, 0.03, "spike")
    rad, sizes = fig.axes
    lo, hi = rad.get_ylim()
    assert hi < 1.0 and np.isfinite(lo)  # the spike does not set the scale
    (note,) = [t.get_text() for t in rad.texts]
    spike = float(b["psi"][200] - a["psi"][200])  # 5 rad on the run's own error there
    assert note.startswith("clipped") and f"max {spike:.3g} rad" in note
    assert np.all(np.isfinite(sizes.get_ylim()))  # the NaN samples set nothing
    # A clip of the c panel (kinematic: the one-sample jump of |Δc| at the first
    # analytic event's duplicated sample) names the largest |Δc| of the defined samples.
    c = np.hypot(b["cx"] - a["cx"], b["cy"] - a["cy"]) / 0.03
    for text in (t.get_text() for t in sizes.texts):
        assert f"max {np.nanmax(c):.3g} object sizes" in text, text
    check_readable(fig)
    plt.close(fig)


def test_clip_spikes_leaves_a_smooth_series_alone():
    fig, ax = plt.subplots()
    t = np.linspace(0, 1, 500)
    y = np.sin(6 * t)
    y[::7] = np.nan
    ax.plot(t, y)
    assert not plots.clip_spikes(ax, t, [y], "rad")
    assert not plots.clip_spikes(ax, t, [np.full_like(t, np.nan)], "rad")
    assert not ax.texts
    plt.close(fig)


def test_series_colours_and_tau(run, figs):
    """Analytic blue, MuJoCo orange, never a mode strip's colour; a kinematic MuJoCo
    run's NaN τ is neither drawn nor listed, and the τ panel says why."""
    mode, _ = run
    fig = figs["series"]
    top, tau, strips = fig.axes
    colours = {plots.MODEL_LABELS[m]: to_rgba(c) for m, c in plots.MODEL_COLOURS.items()}
    for ax in (top, tau):
        for line in ax.lines:
            label = line.get_label()
            if label.startswith(("θ", "ψ", "τ")):
                assert to_rgba(line.get_color()) == colours[label.split()[-1]], label
    strip_colours = {tuple(c) for coll in strips.collections for c in coll.get_facecolors()}
    line_colours = {to_rgba(line.get_color()) for ax in fig.axes for line in ax.lines}
    assert strip_colours and not strip_colours & line_colours
    assert "MuJoCo" in strips.get_ylabel()
    assert [t.get_text() for t in strips.get_yticklabels()] == ["contact 1", "contact 2"]
    tau_labels = {line.get_label() for line in tau.lines if line.get_label().startswith("τ")}
    if mode == "kinematic":
        assert tau_labels == {"τ₁ analytic", "τ₂ analytic"}
        assert tau.get_legend().get_title().get_text() == "MuJoCo τ: none\n(kinematic drive)"
    else:
        assert tau_labels == {"τ₁ analytic", "τ₂ analytic", "τ₁ MuJoCo", "τ₂ MuJoCo"}


def test_series_of_a_run_without_tau_says_so(run):
    _, out = run
    b = dict(out.mujoco, tau1=np.full(len(out.mujoco["t"]), np.nan))
    b["tau2"] = b["tau1"]
    fig = plots.fig_timeseries(b, [], "no τ", model="mujoco")
    tau = fig.axes[1]
    assert not tau.lines and tau.get_legend() is None
    assert [t.get_text() for t in tau.texts] == ["τ: none (kinematic drive)"]
    check_readable(fig)
    plt.close(fig)


def test_modes_figure_styles(figs):
    fig = figs["modes"]
    for n, ax in enumerate(fig.axes, start=1):
        assert f"contact {n}" in ax.get_ylabel() and "mode" in ax.get_ylabel()
        (ana, mj) = ax.lines
        assert to_rgba(ana.get_color()) == to_rgba(plots.MODEL_COLOURS["analytic"])
        assert to_rgba(mj.get_color()) == to_rgba(plots.MODEL_COLOURS["mujoco"])
        assert (ana.get_linestyle(), mj.get_linestyle()) == ("-", "--")


@pytest.mark.skipif(
    not (REPORTS / "converge-paper-disk.json").exists(), reason="no convergence study"
)
def test_converge_figure_is_readable():
    """The figure of the convergence study the repository ships (its run takes minutes)."""
    result = json.loads((REPORTS / "converge-paper-disk.json").read_text())
    fig = figures._converge_figure(result)
    check_readable(fig)
    plt.close(fig)
