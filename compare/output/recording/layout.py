"""The blueprint saved in the file: the scenes, the error views (a tab per kind), the
models' signals, the contact-mode lanes, the summary, the events, the key and the
residuals, each time-series view titled with its unit and colours."""

from __future__ import annotations

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
from rerun.blueprint.encodings import TextLogColumn, TextLogColumnKind

from analytic.kinematics import view_box
from compare import schema
from compare.analyse.horizon import ENVELOPE
from compare.output import style
from compare.output.recording.common import (
    MODELS,
    RESIDUAL_VIEWS,
    SERIES_VIEWS,
    _colour_key,
    _symbol,
)
from compare.output.recording.errors import _error_colours, _error_groups
from compare.output.recording.scene import FORCE_SCALE


def _no_legend() -> rrb.PlotLegend:
    return rrb.PlotLegend(visible=False)


def _model_view(
    title: str, cols: tuple[str, ...], envelope: bool = False, models=MODELS
) -> rrb.TimeSeriesView:
    """The models' ``cols`` in one view, titled with the unit and the colours (and the
    analytic ensemble's envelope where ``envelope`` and the columns have one)."""
    second = "c_y" if cols[-1] == "cy" else "finger/contact 2"
    two = f" ({second} lighter)" if len(cols) > 1 else ""
    env = [c for c in cols if c in ENVELOPE] if envelope else []
    key = "; analytic ensemble's envelope thin light blue" if env else ""
    return rrb.TimeSeriesView(
        name=f"{title} ({schema.unit(cols[0])}): {_colour_key(models)}{two}{key}; "
        "divergence onsets red",
        contents=[f"/{m}/series/{c}" for m in models for c in cols]
        + [f"/ensemble/series/{c}/{side}" for c in env for side in ("lo", "hi")]
        + [f"/onsets/{m}/{c}" for m in models[1:] for c in cols],
        plot_legend=_no_legend(),
    )


def _error_view(
    kind: str, names: list[str], engine: str = "mujoco", axis=(1.0, None), note: str = ""
) -> rrb.TimeSeriesView:
    """One kind's errors at their own scale, with the tolerance (±, dark grey, where
    drawn) and the onsets (red dots)."""
    colours = _error_colours(names)
    key = ", ".join(f"Δ{_symbol(n)} {colours[n][1]}" for n in names)
    unit = axis[1] or schema.TOLERANCES[kind].unit
    tol = "" if "(not drawn)" in note else "; tolerance ± dark grey"
    return rrb.TimeSeriesView(
        name=f"error {style.MODEL_LABELS[engine]} − analytic ({unit}): {key}{tol}, "
        f"onsets red{note}",
        contents=[f"/diff/{n}" for n in names]
        + [f"/tolerance/{kind}/{side}" for side in ("hi", "lo")]
        + [f"/onsets/diff/{n}" for n in names],
        plot_legend=_no_legend(),
    )


def residual_units(runs: dict) -> dict[str, tuple[float, str]]:
    """Per residual column, (factor, printed unit) of its view: the prefix the view's
    largest |value| reads in (an energy residual of 1e-13 J in fJ, not as
    ``0.000 000 000 0001``)."""
    out = {}
    for model, cols in runs.items():
        for _, names in RESIDUAL_VIEWS.get(model, ()):
            present = [c for c in names if c in cols]
            if not present:
                continue
            largest = max(
                float(np.nanmax(np.abs(np.asarray(cols[c], float)), initial=0.0)) for c in present
            )
            axis = style.axis_unit(schema.unit(present[0]), largest)
            out |= {f"{model}/{c}": axis for c in present}
    return out


def _residual_views(models=MODELS, units: dict | None = None) -> list[rrb.TimeSeriesView]:
    units = units or {}

    def unit(model, cols):
        return units.get(f"{model}/{cols[0]}", (1.0, schema.unit(cols[0])))[1]

    return [
        rrb.TimeSeriesView(
            name=f"{style.MODEL_LABELS[model]} {title} ({unit(model, cols)}): "
            + style.MODEL_COLOUR_NAMES[model]
            + (", contact 2 lighter" if len(cols) > 1 else ""),
            contents=[f"/{model}/residuals/{c}" for c in cols],
            plot_legend=_no_legend(),
        )
        for model in models
        for title, cols in RESIDUAL_VIEWS[model]
    ]


def _scene_bounds(system) -> rrb.VisualBounds2D:
    """The one frame of every scene view (flipped y): the hand's view box."""
    centre, half = view_box(system.hand)
    x, y = centre[0], -centre[1]
    return rrb.VisualBounds2D(x_range=[x - half, x + half], y_range=[y - half, y + half])


def blueprint(
    system,
    error_signals=(),
    envelope: bool = False,
    models=MODELS,
    axes: dict | None = None,
    first_onset: float | None = None,
    notes: dict | None = None,
    exaggerate: float | None = None,
    render: bool = False,
    residuals: dict | None = None,
) -> rrb.Blueprint:
    """The layout saved in the file: the scenes on the left (the overlay above, each
    model below, one shared frame), on the right the errors of the first engine (a
    tab per kind, each at its own scale: ``axes``, :func:`error_axes`; ``notes``: a
    view's extra title), the models' signals (a tab per signal), the contact-mode
    lanes, and the summary, the events and the key.  ``models``: the analytic model
    and the engines that ran.  The time panel opens on ``sim_time``, with the time
    around ``first_onset`` (s) selected.  ``exaggerate``: the exaggerated-error
    scene's factor k (:func:`exaggeration`), a view beside the models' scenes.
    ``render``: MuJoCo's own render is in the file (:mod:`compare.output.render`), a
    tab beside the overlay."""
    bounds = _scene_bounds(system)
    arrows = f"arrows: force on the object, {1e3 * FORCE_SCALE:g} mm per N"
    lines = ", ".join(
        f"{style.MODEL_LABELS[m]} {style.MODEL_COLOUR_NAMES[m]} line" for m in models[1:]
    )
    overlay = rrb.Spatial2DView(
        origin="/scene",
        name=f"overlay: analytic blue band, {lines}; {arrows}",
        visual_bounds=bounds,
    )
    if render:
        overlay = rrb.Tabs(
            overlay,
            rrb.Spatial2DView(origin="/render/mujoco", name="MuJoCo's own render (camera grasp)"),
        )
    scenes = rrb.Vertical(
        overlay,
        rrb.Horizontal(
            *(
                rrb.Spatial2DView(
                    origin=f"/scene/{m}", name=style.MODEL_LABELS[m], visual_bounds=bounds
                )
                for m in models
            ),
            *(
                [
                    rrb.Spatial2DView(
                        origin="/exaggerated",
                        name=f"exaggerated: {style.MODEL_LABELS[models[1]]}'s object at the "
                        f"analytic pose + {exaggerate:g} × its error in c and ψ",
                        visual_bounds=bounds,
                    )
                ]
                if exaggerate is not None and len(models) > 1
                else []
            ),
        ),
        row_shares=[3, 2],
    )
    engine = models[1] if len(models) > 1 else "mujoco"
    axes, notes = axes or {}, notes or {}
    errors = [
        _error_view(kind, names, engine, axes.get(kind, (1.0, None)), notes.get(kind, ""))
        for kind, names in _error_groups(error_signals).items()
    ]
    lanes = [f"/modes/contact{n}/{m}" for n in schema.CONTACTS for m in models]
    text = rrb.TextLogView(
        origin="/events",
        name="events (model · contact · transition)",
        columns=rrb.TextLogColumns(
            text_log_columns=[
                TextLogColumn(TextLogColumnKind.Body, visible=True),
                TextLogColumn(TextLogColumnKind.EntityPath, visible=False),
                TextLogColumn(TextLogColumnKind.LogLevel, visible=False),
            ]
        ),
    )
    right = rrb.Vertical(
        *([rrb.Tabs(*errors)] if errors else []),
        rrb.Tabs(*(_model_view(title, cols, envelope, models) for title, cols in SERIES_VIEWS)),
        # (onset markers: each model view shows its signals' onsets, _model_view)
        rrb.StateTimelineView(
            # The viewer orders the lanes by entity path, not as listed: each lane is
            # named by its path (…/contact1/mujoco), so the title claims no order.
            name="contact modes: a lane per contact and model ("
            + ", ".join(style.MODEL_LABELS[m] for m in models)
            + "; each named by its path; the engines' smoothed over 11 samples)",
            contents=lanes,
        ),
        rrb.Tabs(
            rrb.TextDocumentView(origin="/info/summary", name="summary: why and where"),
            text,
            rrb.TextDocumentView(origin="/info/key", name="key"),
            *_residual_views(models, residuals),
        ),
        row_shares=([3] if errors else []) + [3, 2.4, 1.6],
    )
    time = {"timeline": "sim_time", "state": "collapsed", "play_state": "paused"}
    if first_onset is not None:  # the first onset, selected: where to look first
        lo, hi = max(0.0, first_onset - ONSET_WINDOW), first_onset + ONSET_WINDOW
        time["time_selection"] = rr.encodings.AbsoluteTimeRange(
            min=rr.encodings.TimeInt(seq=round(lo * 1e9)),
            max=rr.encodings.TimeInt(seq=round(hi * 1e9)),
        )
    return rrb.Blueprint(
        rrb.Horizontal(scenes, right, column_shares=[1, 1]),
        rrb.TimePanel(**time),
        collapse_panels=True,
    )


#: The time selected around the first onset when the recording opens, s either side.
ONSET_WINDOW = 0.02
