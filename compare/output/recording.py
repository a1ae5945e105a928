"""One Rerun recording per comparison run (the only module that imports rerun).

Entity layout (the y axis is flipped for Rerun's y-down 2D views):

- ``/scene/analytic/**``, ``/scene/mujoco/**``: each model's hand, object outline with
  its orientation mark c → q (:meth:`analytic.shapes.Shape.mark`), contact points,
  contact-force arrows (force on the object, 20 mm per N) and the path of c, at
  50 frames/s; ``/scene`` overlays both, the analytic model as a wide translucent blue
  band under MuJoCo's thin orange line, so that both show where they coincide;
  ``/scene/scale``: a 10 mm bar.  The three scene views share one frame
  (:func:`analytic.kinematics.view_box`): a long force arrow leaves it instead of
  zooming one view out.
- ``/analytic/series/*``, ``/mujoco/series/*``: the compared signals (θ, ψ, c,
  contact forces, slips, τ), each named with its unit, in its model's colour
  (compare/output/style.py; contact 2 lighter); ``/diff/*``: their errors as the
  summary computes them (:func:`compare.analyse.comparison.error_series`: MuJoCo −
  analytic; c and the contact points as distances, NaN where MuJoCo's contact has no
  point), one view per kind, each in the SI prefix its size reads in
  (:func:`error_axes`), with ``/tolerance/{kind}/hi|lo`` (± the divergence tolerance)
  and ``/onsets/diff/{sig}`` (each onset, a red dot; also on the engine's series,
  ``/onsets/{engine}/{col}``).
- ``/exaggerated/**``: the analytic object and the engine's at the analytic pose plus
  k × its error (:func:`exaggeration`).
- ``/info/summary``: the verdict and the CLI's lines (:func:`summary_panel`).
- ``/analytic/modes/contact{1,2}``, ``/mujoco/modes/contact{1,2}``: mode codes
  (0 none, 1 stick, 2 slide−, 3 slide+) as scalars; ``/modes/contact{n}/{model}``: the
  same as named states, the lanes of the modes view.
- ``/analytic/residuals/energy_residual`` (J); ``/mujoco/residuals/*``: penetration
  (m), cone violation (N), force at a distance (N) and coupling residual (rad) per
  contact / finger — the physics laws each side should keep; one view each.
- ``/events``: every event of either model (and a MuJoCo failure) as a text log.
- ``/info/*``: scenario, resolved parameters, MuJoCo manifest, status (with a failure
  and its time), the divergence summary, the run id and a key to the colours (static).

Every time-series view names its unit and its colours in its title; legends are off,
so none covers data.  The recording id is ``{scenario}-{mode}-{run_id}``: the run's
content id (:func:`compare.io.content_id`) — two variants of a scenario, or two
modes, never share it; the same inputs give the same id, as they give the same data.

A MuJoCo run that diverged mid-way is recorded up to its failure; its errors cover
that span.

Whole series go in with ``send_columns`` (per-step logging is ~1000× slower); the
blueprint is saved in the file, so opening it shows the divergence layout.
"""

from __future__ import annotations

import contextlib
import errno
import json
import re
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
from rerun.blueprint.encodings import TextLogColumn, TextLogColumnKind

from analytic.geometry import rotation
from analytic.kinematics import SIDE, finger_joint, link_frames, palm_joints, view_box
from compare import io, schema
from compare.analyse.comparison import error_series
from compare.analyse.horizon import ENVELOPE
from compare.output import style
from compare.output import text as text_lines
from compare.run.engines import ENGINES
from compare.schema import MODE_CODE, MODE_NAMES

FRAME_RATE = 50.0  # Hz, 2D scene
FORCE_SCALE = 0.02  # m of arrow per N of contact force, 2D scene
MODELS = ("analytic", "mujoco")  # the default: a MuJoCo comparison
#: The views of both models' signals, in their tab order: (title, columns).
SERIES_VIEWS = (
    ("ψ", ("psi",)),
    ("θ", ("theta1", "theta2")),
    ("c", ("cx", "cy")),
    ("normal force f_m", ("f1m", "f2m")),
    ("tangential force f_l", ("f1l", "f2l")),
    ("slip", ("slip1", "slip2")),
    ("τ", ("tau1", "tau2")),
)
SERIES = tuple(col for _, cols in SERIES_VIEWS for col in cols if not col.startswith("tau"))
#: Each model's physics residuals, a view each: (title, columns).
_ENGINE_RESIDUALS = tuple(
    (name.replace("_", " "), (f"{name}1", f"{name}2"))
    for name in ("penetration", "cone_violation", "force_at_distance", "coupling")
)
RESIDUAL_VIEWS = {
    "analytic": (("energy residual", ("energy_residual",)),),
    **dict.fromkeys(ENGINES, _ENGINE_RESIDUALS),  # every engine's table has these
}
RESIDUALS = {m: tuple(c for _, cols in v for c in cols) for m, v in RESIDUAL_VIEWS.items()}
#: A column's place in its view (1 or 2): the second is drawn in the lighter shade —
#: finger / contact 2, or c_y beside c_x.
_PLACE = {
    col: k
    for _, cols in (*SERIES_VIEWS, *(v for views in RESIDUAL_VIEWS.values() for v in views))
    for k, col in enumerate(cols, start=1)
}
#: Scene line radii (m): the analytic band under MuJoCo's line, and the object's.
_BAND, _LINE = 0.0024, 0.0007
#: Force arrows' radius, m: thick enough that the heads show at the hand's scale.
ARROW_RADIUS = 0.0008
_SYMBOLS = {"theta": "θ", "psi": "ψ", "tau": "τ"}


def _flip(xy) -> np.ndarray:
    xy = np.asarray(xy, dtype=float)
    return np.stack([xy[..., 0], -xy[..., 1]], axis=-1)


def _contact_of(name: str) -> int | None:
    """The contact (or finger) number in a signal name, None for ψ, c."""
    digits = re.findall(r"\d", name)
    return int(digits[0]) if digits else None


def _symbol(name: str) -> str:
    """A column's display name: theta1 → θ1, psi → ψ, f1m stays."""
    for word, sym in _SYMBOLS.items():
        name = name.replace(word, sym)
    return name


def _hand_strips(system, theta) -> list[np.ndarray]:
    hand = system.hand
    o = palm_joints(hand)
    j = finger_joint(hand, theta)
    l_all, _ = link_frames(hand, theta)
    strips = [o]
    for i in (0, 1):
        tip = j[i] + SIDE[i] * hand.contact_lengths[1] * l_all[i, 1]
        strips.append(np.array([o[i], j[i], tip]))
    return [_flip(s) for s in strips]


def _contact_forces(system, cols, k: int) -> np.ndarray:
    """(2, 2) world-frame forces on the object at sample ``k``: f_l l̂ + f_m m̂ in the
    contact link's frame (l̂, m̂ of eq. (2); the components of §IV), NaN where a
    contact has no link."""
    theta = np.array([cols["theta1"][k], cols["theta2"][k]])
    lhat, mhat = link_frames(system.hand, theta)
    f = np.full((2, 2), np.nan)
    for i in (0, 1):
        link = {"upper": 0, "lower": 1}.get(str(cols[f"link{i + 1}"][k]))
        if link is not None:
            fl, fm = cols[f"f{i + 1}l"][k], cols[f"f{i + 1}m"][k]
            f[i] = fl * lhat[i, link] + fm * mhat[i, link]
    return f


# ----------------------------------------------------------------------------- layout
def _no_legend() -> rrb.PlotLegend:
    return rrb.PlotLegend(visible=False)


def _colour_key(models) -> str:
    """ "analytic blue, MuJoCo orange, Drake magenta" for the models drawn."""
    return ", ".join(f"{style.MODEL_LABELS[m]} {style.MODEL_COLOUR_NAMES[m]}" for m in models)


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


def _error_groups(signals) -> dict[str, list[str]]:
    """The error signals grouped by kind (θ1 with θ2, ψ alone, …), in SIGNALS order: a
    view each, so that each is drawn at its own scale (Δθ ~ 5e-7 rad beside Δψ ~ 5e-4
    rad was a flat line)."""
    groups: dict[str, list[str]] = {}
    for sig in schema.SIGNALS:
        if sig.name in signals:
            groups.setdefault(sig.kind, []).append(sig.name)
    return groups


#: The SI unit an error is drawn in: c and the contact points (object sizes in the
#: summary) as lengths.
_SI = {"object sizes": "m"}


#: A kind's ± tolerance lines are drawn where its largest error reaches this share of
#: the tolerance; below, the lines would squash the error flat, and the view's title
#: states the share instead.
TOLERANCE_SHOWN = 0.1


def _largest(errors: dict, names) -> float:
    return max(float(np.nanmax(np.abs(errors[n]), initial=0.0)) for n in names)


def tolerance_drawn(errors: dict, kind: str) -> bool:
    """Whether ``kind``'s view draws its ± tolerance (:data:`TOLERANCE_SHOWN`)."""
    names = _error_groups(errors)[kind]
    return _largest(errors, names) >= TOLERANCE_SHOWN * schema.KINDS[kind].value


def error_axes(errors: dict, size: float) -> dict[str, tuple[float, str]]:
    """Per kind of error signal, (factor from the summary's unit, printed unit) of its
    view's axis: the prefix its largest |error| (and its tolerance, where drawn) reads
    in (:func:`compare.output.style.axis_unit`; a length in µm or mm, not object
    sizes)."""
    out = {}
    for kind, names in _error_groups(errors).items():
        unit = schema.KINDS[kind].unit
        to_si = size if unit == "object sizes" else 1.0
        largest = _largest(errors, names)
        if tolerance_drawn(errors, kind):
            largest = max(largest, schema.KINDS[kind].value)
        factor, printed = style.axis_unit(_SI.get(unit, unit), largest * to_si)
        out[kind] = (factor * to_si, printed)
    return out


def error_notes(errors: dict, size: float, summary: dict, engine: str | None) -> dict:
    """Each error view's extra title: the tolerance's share where its lines are not
    drawn, and for c the deliberate pre-load offset at the start."""
    notes = {}
    for kind, names in _error_groups(errors).items():
        if not tolerance_drawn(errors, kind):
            tol = schema.KINDS[kind].value
            share = _largest(errors, names) / tol
            notes[kind] = (
                f"; at most {100 * share:.2g} % of its tolerance "
                f"{style.quantity(tol, schema.KINDS[kind].unit, size)} (not drawn)"
            )
    if engine and "c" in _error_groups(errors):
        notes["c"] = notes.get("c", "") + _preload_note(summary, engine)
    return notes


def _error_colours(names: list[str]) -> dict[str, tuple[tuple[int, int, int], str]]:
    """Per error signal of one view: its colour and that colour's name (contact 1
    purple, 2 green, the object grey; a second signal of a contact lighter)."""
    seen: dict[int | None, int] = {}
    out = {}
    for name in names:
        n = _contact_of(name)
        k = seen[n] = seen.get(n, 0) + 1
        rgb = style.ERROR_COLOURS[n]
        colour_name = style.ERROR_COLOUR_NAMES[n]
        out[name] = (style.shade(rgb, 2), f"light {colour_name}") if k > 1 else (rgb, colour_name)
    return out


def _error_view(
    kind: str, names: list[str], engine: str = "mujoco", axis=(1.0, None), note: str = ""
) -> rrb.TimeSeriesView:
    """One kind's errors at their own scale, with the tolerance (±, dark grey, where
    drawn) and the onsets (red dots)."""
    colours = _error_colours(names)
    key = ", ".join(f"Δ{_symbol(n)} {colours[n][1]}" for n in names)
    unit = axis[1] or schema.KINDS[kind].unit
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


# ------------------------------------------------------------------------------ data
def write_recording(
    path,
    scn,
    mode: str,
    analytic: dict,
    mujoco: dict | None,
    summary: dict,
    ensemble=None,
    drake: dict | None = None,
    render: bool = False,
) -> Path:
    """Write the comparison's ``.rrd`` atomically (a temporary file, then a rename);
    ``ensemble``: the analytic ensemble (:class:`compare.analyse.horizon.Ensemble`),
    whose envelope is drawn around the analytic lines and whose horizons are events;
    ``drake``: Drake's table, drawn beside MuJoCo's (or alone: ``mujoco`` None);
    ``render``: MuJoCo's own render of its run (:mod:`compare.output.render`) — where
    no offscreen GL exists, the file says why at ``/render/why`` and a
    :class:`RenderWarning` is issued."""
    frames = None
    if render and mujoco is not None:
        from compare.output.render import RenderUnavailableError
        from compare.output.render import frames as render_frames

        try:
            frames = render_frames(scn, mujoco)
        except RenderUnavailableError as err:
            frames = str(err)
    runs = {"analytic": analytic, "mujoco": mujoco, "drake": drake}
    runs = {k: v for k, v in runs.items() if v is not None}
    models = tuple(runs) if len(runs) > 1 else MODELS
    first = next(iter(k for k in runs if k != "analytic"), None)
    errors = {} if first is None else _errors_of(scn, analytic, runs[first])
    axes = error_axes(errors, scn.system.obj.size)
    run_id = summary.get("run_id")
    rid = f"{scn.name}-{mode}" + (f"-{run_id}" if run_id else "")
    onsets = [v["onset"] for v in _signals(summary).values() if v.get("onset") is not None]
    layout = blueprint(
        scn.system,
        tuple(errors),
        envelope=ensemble is not None,
        models=models,
        axes=axes,
        first_onset=min(onsets) if onsets else None,
        notes=error_notes(errors, scn.system.obj.size, summary, first),
        exaggerate=exaggeration(scn.system, analytic, runs[first]) if first else None,
        render=isinstance(frames, tuple),
        residuals=residual_units(runs),
    )
    with _stream(path, rid, f"{scn.name} · {mode}", layout) as rec:
        _write(rec, scn, mode, runs, summary, axes)
        if isinstance(frames, tuple):
            for t, image in zip(*frames, strict=True):
                rec.set_time("sim_time", duration=float(t))
                rec.log("/render/mujoco", rr.Image(image).compress(jpeg_quality=85))
        elif isinstance(frames, str):
            rec.log("/render/why", rr.TextDocument(f"no render: {frames}"), static=True)
            import warnings

            warnings.warn(f"the recording has no MuJoCo render: {frames}", RenderWarning, 2)
        if ensemble is not None:
            _ensemble(rec, analytic, ensemble)
    return Path(path)


class RenderWarning(UserWarning):
    """A render asked for could not be made (the recording is written without it)."""


#: How long the encoding of a recording may take, s: it is in memory (a 10 s run is
#: ~1 MB, encoded in well under a second), so a stream that has not flushed by then is
#: stuck, and is reported as an output that cannot be written.
FLUSH_TIMEOUT_S = 120.0


@contextlib.contextmanager
def _stream(path, rid: str, name: str, layout=None):
    """A recording stream whose bytes go to ``path`` when the block ends.

    Rerun encodes into memory (its binary stream), flushed with a timeout; the file is
    written by :func:`compare.io.write_atomic`.  Rerun's own file sink blocked for good
    in its flush when the disk filled, deaf to SIGINT and SIGTERM; here a full disk is
    an ``OSError`` naming ``path``, raised in Python, and the old file stays."""
    rec = rr.RecordingStream("twofinger", recording_id=rid)
    stream = rec.binary_stream()
    if layout is not None:
        # Active as well as default: Rerun 0.41's web viewer, served a file, opened it
        # on its own heuristic layout when the saved one was only the default (seen in
        # headless Chromium).
        rec.send_blueprint(layout, make_active=True, make_default=True)
    rec.send_recording_name(name)
    try:
        yield rec
        try:
            data = stream.read(flush=True, flush_timeout_sec=FLUSH_TIMEOUT_S) or b""
        except Exception as err:  # rerun's flush timeout: a stuck encoder, not a bug here
            msg = f"the recording did not flush within {FLUSH_TIMEOUT_S:g} s ({err})"
            raise OSError(errno.ETIMEDOUT, msg, str(path)) from None
    except BaseException:
        # Interrupted (Ctrl-C, SIGTERM) or failed: what was encoded is read and let go,
        # else Rerun warns on stderr that it drops the unread bytes.
        with contextlib.suppress(Exception):
            rec.disconnect()  # the batcher's last bytes into the storage, then read
            stream.read(flush=False)
        raise
    finally:
        rec.disconnect()
    io.write_atomic(path, data)


def _write(rec, scn, mode, runs: dict, summary, axes: dict) -> None:
    """Log the info documents, the runs' series, the first engine's errors with their
    tolerances and onsets, the events and the scene."""
    _info(rec, scn, mode, runs, summary)
    units = residual_units(runs)
    for name, cols in runs.items():
        _series(rec, name, cols, units)
        _modes(rec, name, cols)
    engines = [k for k in runs if k != "analytic"]
    if engines:
        _errors(rec, scn, runs["analytic"], runs[engines[0]], axes)
        _onsets(rec, scn, runs, summary, axes)
    _events(rec, summary, float(runs["analytic"]["t"][0]))
    _scene(rec, scn, runs)


def _signals(summary: dict) -> dict:
    """The first engine's divergence signals of a summary ({} without a comparison)."""
    return (summary.get("divergence") or {}).get("signals") or {}


def _preload_note(summary: dict, engine: str) -> str:
    """The c error view's note: its value at t = 0 is the engine's deliberate pre-load
    offset, not a divergence."""
    start = (summary.get(engine) or {}).get("start") or {}
    offset = start.get("offset_m")
    if offset is None:
        return ""
    return (
        f"; the start's {style.length(float(np.hypot(*offset)))} is the deliberate "
        "pre-load offset (the contact depth the analytic forces need)"
    )


def _json(obj) -> str:
    """``obj`` as indented JSON text."""
    return json.dumps(io.to_jsonable(obj), indent=2)


_KEY = """\
**Colours.** {models} (in the overlay: a wide translucent blue band under each
engine's thin line). Contact / finger 2 is the lighter shade of its model's colour.
Errors ({first} − analytic): contact 1 purple, contact 2 green, the object (ψ, c)
grey. Contact modes: stick dark grey, slide− purple, slide+ green,
none light grey.

**Units.** Every view's title names its unit: the signals in SI (angles rad,
positions m, forces N, slips m/s, torques N m); each error view in the prefix its
size reads in (µrad, µm, mN, …), the c and contact-point errors as lengths (the
object's size is {size:.4g} m); time is the simulated time in s. Scene: force arrows
{scale:g} mm per N, capped at {cap} (a capped arrow is labelled with its force); the
bar at the lower left is 10 mm; the line from the object's centre, in a darker shade
of its model's colour, is its orientation mark. The exaggerated scene draws the
engine's object at the analytic pose plus k × its error (k in its title).

**Why and where.** The summary tab gives the verdict; each error view draws its
tolerance (± dark grey, where the error comes near it) and each divergence onset as a
red dot, also on the signal's own series and as a line in the events.

**Run.** {name} in mode {mode}; run id `{run_id}`.
"""


def _info(rec, scn, mode, runs: dict, summary) -> None:
    """The static ``/info/*`` documents."""
    text = _json(summary.get("parameters", {}))
    rec.log(
        "/info/scenario", rr.TextDocument(f"{scn.name} ({mode}): {scn.description}"), static=True
    )
    key = _KEY.format(
        models=_colour_key(runs if len(runs) > 1 else MODELS),
        first=style.MODEL_LABELS[next((k for k in runs if k != "analytic"), "mujoco")],
        size=scn.system.obj.size,
        scale=1e3 * FORCE_SCALE,
        cap=f"{FORCE_CAP:g}× the analytic run's largest contact force",
        name=scn.name,
        mode=mode,
        run_id=summary.get("run_id", "—"),
    )
    rec.log("/info/key", rr.TextDocument(key, media_type="text/markdown"), static=True)
    panel = summary_panel(summary, scn.system.obj.size)
    rec.log("/info/summary", rr.TextDocument(panel, media_type="text/markdown"), static=True)
    rec.log("/info/parameters", rr.TextDocument(text, media_type="text/markdown"), static=True)
    for name in runs:
        block = summary.get(name) if name != "analytic" else None
        if block and "manifest" in block:
            man = _json(block["manifest"])
            rec.log(f"/info/{name}_manifest", rr.TextDocument(man), static=True)
    rec.log("/info/status", rr.TextDocument(_json(summary["status"])), static=True)
    if "run_id" in summary:  # the id every file of the run's output set carries
        rec.log("/info/run_id", rr.TextDocument(summary["run_id"]), static=True)
    if "divergence" in summary:
        div = {k: summary.get(k) for k in ("divergence", "goal", "residuals", "local_error")}
        rec.log("/info/divergence", rr.TextDocument(_json(div)), static=True)


def summary_panel(summary: dict, size: float) -> str:
    """The summary panel (markdown): the verdict — "no divergence", or the first onset
    and its mechanism — then the lines the CLI prints (:mod:`compare.output.text`)."""
    onsets = {k: v for k, v in _signals(summary).items() if v.get("onset") is not None}
    if not _signals(summary):
        verdict = "No comparison: no engine ran to the end of a sample."
    elif not onsets:
        verdict = (
            "**No divergence.** Every signal stayed within its tolerance over the whole "
            "run (the tolerances are the dark grey lines of the error views)."
        )
    else:
        sig, v = min(onsets.items(), key=lambda kv: kv[1]["onset"])
        verdict = (
            f"**{len(onsets)} of {len(_signals(summary))} signals diverge.** The first: "
            f"{sig}, {text_lines.onset_text(v, size)}. The time around it is selected "
            "in the time panel; each onset is a red dot on its error and its series, and "
            "a line in the events."
        )
    body = "\n".join(f"- {line}" for line in text_lines.summary_lines(summary, size))
    return f"{verdict}\n\n{body}\n"


def _times(t) -> list:
    """The ``sim_time`` index of whole series."""
    return [rr.TimeColumn("sim_time", duration=np.asarray(t, dtype=float))]


def _scalars(rec, entity: str, times: list, values, colour, label: str, width=1.5) -> None:
    """A whole series of scalars at ``entity``, with its colour and display name."""
    rec.send_columns(entity, indexes=times, columns=rr.Scalars.columns(scalars=values))
    rec.log(entity, rr.SeriesLines(colors=[colour], names=[label], widths=[width]), static=True)


def _series(rec, name: str, cols: dict, units: dict | None = None) -> None:
    """One run's signals (SI), τ, physics residuals (each in its view's unit,
    ``units``: :func:`residual_units`) and contact-mode codes."""
    times = _times(cols["t"])
    width = 3.0 if name == "analytic" else 1.5  # the analytic line shows under MuJoCo's
    model = style.MODEL_COLOURS[name]
    label = style.MODEL_LABELS[name]
    units = units or {}
    for sig in (*SERIES, "tau1", "tau2", *RESIDUALS[name]):
        if sig not in cols:
            continue
        kind = "residuals" if sig in RESIDUALS[name] else "series"
        colour = style.shade(model, _PLACE[sig])
        factor, unit = units.get(f"{name}/{sig}", (1.0, schema.unit(sig)))
        text = f"{_symbol(sig)} {label} ({unit})"
        values = factor * np.asarray(cols[sig], float)
        _scalars(rec, f"/{name}/{kind}/{sig}", times, values, colour, text, width)
    for n in schema.CONTACTS:
        codes = np.array([MODE_CODE[str(m)] for m in cols[f"mode{n}"]], dtype=float)
        text = f"contact {n} mode code {label}"
        _scalars(rec, f"/{name}/modes/contact{n}", times, codes, style.shade(model, n), text)


def _modes(rec, name: str, cols: dict) -> None:
    """``/modes/contact{n}/{model}``: the contact modes as states, logged where they
    change (the lanes of the modes view); MuJoCo's as the comparison reads them,
    smoothed over 11 samples (:func:`mujoco_model.plant.smooth_modes`; the raw codes
    are the scalars at ``/mujoco/modes``)."""
    from mujoco_model.plant import smooth_modes

    t = np.asarray(cols["t"], dtype=float)
    config = rr.StateConfiguration(
        values=list(MODE_NAMES),
        labels=list(MODE_NAMES),
        colors=[style.MODE_COLOURS[m] for m in MODE_NAMES],
    )
    for n in schema.CONTACTS:
        raw = cols[f"mode{n}"]
        modes = np.array([str(m) for m in (raw if name == "analytic" else smooth_modes(raw))])
        change = np.flatnonzero(np.r_[True, modes[1:] != modes[:-1]])
        entity = f"/modes/contact{n}/{name}"
        rec.log(entity, config, static=True)
        rec.send_columns(
            entity, indexes=_times(t[change]), columns=rr.StateChange.columns(state=modes[change])
        )


def _errors_of(scn, analytic: dict, mujoco: dict) -> dict:
    """The error series over MuJoCo's span (a failed MuJoCo run is shorter)."""
    n = len(mujoco["t"])
    a = {k: np.asarray(v)[:n] for k, v in analytic.items()}
    return error_series(a, mujoco, scn.system.obj.size)


def _errors(rec, scn, analytic: dict, mujoco: dict, axes: dict) -> None:
    """``/diff/*``: the engine − analytic, coloured as their views' titles say, in
    their view's unit (``axes``, :func:`error_axes`); ``/tolerance/{kind}/hi|lo``:
    ± the kind's divergence tolerance, a dark grey line each."""
    t = np.asarray(mujoco["t"], dtype=float)
    times = _times(t)
    errors = _errors_of(scn, analytic, mujoco)
    for kind, names in _error_groups(errors).items():
        factor, unit = axes[kind]
        for sig, (colour, _) in _error_colours(names).items():
            text = f"Δ{_symbol(sig)} ({unit})"
            _scalars(rec, f"/diff/{sig}", times, factor * errors[sig], colour, text)
        if not tolerance_drawn(errors, kind):
            continue
        tol = factor * schema.KINDS[kind].value
        ends = _times(t[[0, -1]])
        for side, sign in (("hi", 1.0), ("lo", -1.0)):
            label = f"{'+' if sign > 0 else '−'}tolerance {tol:.3g} {unit}"
            _scalars(rec, f"/tolerance/{kind}/{side}", ends, [sign * tol] * 2, TOLERANCE, label, 1)


#: The tolerance lines' and onset markers' colours.
TOLERANCE, ONSET = (90, 90, 90), (220, 30, 30)


def _onsets(rec, scn, runs: dict, summary: dict, axes: dict) -> None:
    """Each divergence onset of the first engine as a red dot: on its error
    (``/onsets/diff/{sig}``) and on the engine's own series of the signal's columns
    (``/onsets/{engine}/{col}``), named with the mechanism."""
    engine = next(k for k in runs if k != "analytic")
    cols, errors = runs[engine], _errors_of(scn, runs["analytic"], runs[engine])
    t = np.asarray(cols["t"], dtype=float)
    for sig, v in _signals(summary).items():
        if v.get("onset") is None or sig not in errors:
            continue
        k = int(np.argmin(np.abs(t - v["onset"])))
        mech = (v.get("mechanism") or {}).get("mechanism", "")
        name = f"onset of Δ{_symbol(sig)} at {v['onset']:.3f} s" + (f": {mech}" if mech else "")
        factor, _ = axes[schema.SIGNAL[sig].kind]
        _points(rec, f"/onsets/diff/{sig}", t[k], factor * float(errors[sig][k]), name)
        for col in schema.SIGNAL[sig].columns:
            if col in cols and col in _PLACE:
                _points(rec, f"/onsets/{engine}/{col}", t[k], float(cols[col][k]), name)


def _points(rec, entity: str, t: float, value: float, name: str) -> None:
    rec.send_columns(entity, indexes=_times([t]), columns=rr.Scalars.columns(scalars=[value]))
    rec.log(
        entity,
        rr.SeriesPoints(colors=[ONSET], names=[name], markers=["circle"], marker_sizes=[6.0]),
        static=True,
    )


def _events(rec, summary: dict, t0: float = 0.0) -> None:
    """``/events``: every event of either model, and an engine's failure, as a text log."""
    events = summary.get("divergence", {}).get("events", summary["analytic"]["events"])
    for name in ENGINES:  # a second engine's own events (its block's comparison)
        own = ((summary.get(name) or {}).get("divergence") or {}).get("events", [])
        events = [*events, *(e for e in own if e.get("source") == name)]
    events = sorted(events, key=lambda e: e["t"])
    for name in ENGINES:
        failed_at = summary["status"].get(f"{name}_failed_at")
        kind = f"{name}-failure"
        if failed_at is not None and not any(e["kind"] == kind for e in events):
            events = [*events, {"t": failed_at, "kind": kind, "source": name}]
    for e in events:
        rec.set_time("sim_time", duration=float(e["t"]))
        who = style.MODEL_LABELS.get(e.get("source", "analytic"), e.get("source"))
        c = e.get("contact")
        where = f" · contact {c}" if c else ""
        rec.log("/events", rr.TextLog(f"{who}{where} · {e['kind']}"))
    first = next((n for n in ENGINES if n in summary["status"]), None)
    note = _preload_note(summary, first) if first else ""
    if note:  # the start's Δc is deliberate: said where the reader meets it
        rec.set_time("sim_time", duration=t0)
        text = f"{style.MODEL_LABELS[first]} · start · {note.removeprefix('; ')}"
        rec.log("/events", rr.TextLog(text, level=rr.TextLogLevel.INFO))
    for sig, v in _signals(summary).items():  # each onset, with its why
        if v.get("onset") is not None:
            rec.set_time("sim_time", duration=float(v["onset"]))
            line = f"{sig}: {text_lines.onset_text(v)}"
            rec.log("/events", rr.TextLog(f"onset · {line}", level=rr.TextLogLevel.WARN))


def _ensemble(rec, analytic: dict, ensemble) -> None:
    """``/ensemble/series/{col}/lo|hi``: the analytic ensemble's envelope of each
    ENVELOPE column (thin, the analytic colour lightened), and each signal's horizon as
    an event (:mod:`compare.analyse.horizon`)."""
    times = _times(analytic["t"])
    colour = style.shade(style.MODEL_COLOURS["analytic"], 2)  # the lighter blue
    for col, (lo, hi) in ensemble.envelope.items():
        for side, values in (("lo", lo), ("hi", hi)):
            text = f"{_symbol(col)} analytic ensemble {'least' if side == 'lo' else 'largest'}"
            _scalars(rec, f"/ensemble/series/{col}/{side}", times, values, colour, text, 1.0)
    for sig, h in ensemble.horizon.items():
        if h is not None:
            rec.set_time("sim_time", duration=float(h))
            what = "its mode" if sig.startswith("mode") else _symbol(sig)
            rec.log(
                "/events",
                rr.TextLog(f"analytic ensemble · {sig}: {what} unpredictable from here (horizon)"),
            )


def _scale_bar(rec, system) -> None:
    """``/scene/scale``: a 10 mm bar at the lower left of the scene's frame."""
    centre, half = view_box(system.hand)
    start = centre + np.array([-0.9 * half, -0.9 * half])
    bar = np.array([start, start + np.array([0.01, 0.0])])
    rec.log(
        "/scene/scale",
        rr.LineStrips2D([_flip(bar)], colors=[(60, 60, 60)], radii=0.0006, labels=["10 mm"]),
        static=True,
    )


def _scene(rec, scn, runs) -> None:
    system = scn.system
    _scale_bar(rec, system)
    _finger_labels(rec, system)
    outline = system.obj.outline(128)
    mark = system.obj.mark()
    cap = force_cap(system, runs["analytic"])
    for name, cols in runs.items():
        if cols is None:
            continue
        _scene_of(rec, system, name, cols, outline, mark, cap)
    engines = [k for k in runs if k != "analytic"]
    if engines:
        _exaggerated(rec, system, runs["analytic"], engines[0], runs[engines[0]], outline, mark)


#: Force arrows are capped at this many times the analytic run's largest contact force
#: (a rattling engine's 170 N impulse would otherwise draw a line across the hand); a
#: capped arrow is labelled with its force.
FORCE_CAP = 2.0


def force_cap(system, analytic: dict) -> float:
    """The largest force an arrow is drawn at full length, N (:data:`FORCE_CAP`)."""
    f = np.hypot(np.asarray(analytic["f1m"], float), np.asarray(analytic["f1l"], float))
    g = np.hypot(np.asarray(analytic["f2m"], float), np.asarray(analytic["f2l"], float))
    return FORCE_CAP * max(float(np.max(f, initial=0.0)), float(np.max(g, initial=0.0)), 1e-3)


def _finger_labels(rec, system) -> None:
    """``/scene/fingers``: each finger's number at its palm joint (static)."""
    o = palm_joints(system.hand)
    rec.log(
        "/scene/fingers",
        rr.Points2D(_flip(o), radii=0.001, colors=[(60, 60, 60)], labels=["finger 1", "finger 2"]),
        static=True,
    )


def exaggeration(system, analytic: dict, engine: dict) -> float:
    """The exaggerated view's factor k: a power of ten that draws the largest |Δc| as
    at most a quarter of the object's size (1 where the error is already that big)."""
    n = len(engine["t"])
    dc = np.hypot(
        np.asarray(engine["cx"], float) - np.asarray(analytic["cx"], float)[:n],
        np.asarray(engine["cy"], float) - np.asarray(analytic["cy"], float)[:n],
    )
    largest = float(np.nanmax(dc, initial=0.0))
    if not largest > 0:
        return 1.0
    return float(10.0 ** max(0, np.floor(np.log10(0.25 * system.obj.size / largest))))


def _exaggerated(rec, system, analytic: dict, name: str, cols: dict, outline, mark) -> None:
    """``/exaggerated/**``: the analytic object, and the engine's at the analytic pose
    plus k × its error in c and ψ (:func:`exaggeration`), so that a µm difference
    shows at the hand's scale; k is stated in the view's title and here."""
    k_x = exaggeration(system, analytic, cols)
    t = np.asarray(cols["t"], dtype=float)
    step = max(1, round(1.0 / (FRAME_RATE * (t[1] - t[0])))) if len(t) > 1 else 1
    rec.log("/exaggerated/k", rr.TextDocument(f"k = {k_x:g}"), static=True)
    for k in range(0, len(t), step):
        rec.set_time("sim_time", duration=float(t[k]))
        ca = np.array([analytic["cx"][k], analytic["cy"][k]])
        cb = np.array([cols["cx"][k], cols["cy"][k]])
        pa, pb = float(analytic["psi"][k]), float(cols["psi"][k])
        for who, c, psi in (
            ("analytic", ca, pa),
            (name, ca + k_x * (cb - ca), pa + k_x * (pb - pa)),
        ):
            R = rotation(psi)
            pts = outline @ R.T + c
            band = who == "analytic"
            rgb = style.MODEL_COLOURS[who]
            rec.log(
                f"/exaggerated/{who}",
                rr.LineStrips2D(
                    [_flip(np.vstack([pts, pts[:1]])), _flip(np.array([c, c + R @ mark]))],
                    colors=[(*rgb, 110) if band else rgb],
                    radii=0.6 * (_BAND if band else _LINE),
                    draw_order=10.0 if band else 20.0,
                ),
            )


def _scene_of(rec, system, name: str, cols: dict, outline, mark, cap: float = np.inf) -> None:
    """One model's scene frames at :data:`FRAME_RATE`: the hand, the object with its
    orientation mark (a darker shade), the contact points (a flush edge's centre of
    pressure, its edge drawn as a thick segment), the force arrows (capped at ``cap``
    N, a capped one labelled) and the path of c."""
    band = name == "analytic"
    rgb = style.MODEL_COLOURS[name]
    colour = (*rgb, 110) if band else rgb  # the band translucent, the line opaque
    radius, order = (_BAND, 10.0) if band else (_LINE, 20.0)
    t = np.asarray(cols["t"], dtype=float)
    path = _flip(np.stack([cols["cx"], cols["cy"]], axis=1))
    step = max(1, round(1.0 / (FRAME_RATE * (t[1] - t[0])))) if len(t) > 1 else 1
    # Flush edges exist only in the analytic table, and only some runs have one.
    edges = "edge1" in cols and any((np.asarray(cols[f"edge{n}"]) >= 0).any() for n in (1, 2))
    for k in range(0, len(t), step):
        rec.set_time("sim_time", duration=float(t[k]))
        theta = np.array([cols["theta1"][k], cols["theta2"][k]])
        rec.log(
            f"/scene/{name}/hand",
            rr.LineStrips2D(
                _hand_strips(system, theta), colors=[colour], radii=radius, draw_order=order
            ),
        )
        c = np.array([cols["cx"][k], cols["cy"][k]])
        R = rotation(cols["psi"][k])
        pts = outline @ R.T + c
        rec.log(
            f"/scene/{name}/object",
            rr.LineStrips2D(
                [_flip(np.vstack([pts, pts[:1]])), _flip(np.array([c, c + R @ mark]))],
                colors=[colour, style.darker(rgb)],
                radii=[0.6 * radius, 0.6 * radius],
                draw_order=order + 1,
            ),
        )
        p = np.array([[cols["p1x"][k], cols["p1y"][k]], [cols["p2x"][k], cols["p2y"][k]]])
        ok = np.all(np.isfinite(p), axis=1)
        rec.log(
            f"/scene/{name}/contacts",
            rr.Points2D(_flip(p[ok]), colors=[rgb], radii=1.5 * radius, draw_order=order + 2),
        )
        if edges:  # a flush edge: the segment it lies on, p its centre of pressure
            ends = [
                _flip(c + np.array([R @ system.obj.z[int(cols[f"vertex{n}"][k])],
                                    R @ system.obj.z[int(cols[f"edge{n}"][k])]]))
                for n in (1, 2)
                if int(cols[f"edge{n}"][k]) >= 0
            ]  # fmt: skip
            rec.log(
                f"/scene/{name}/edges",
                rr.LineStrips2D(ends, colors=[rgb], radii=2.0 * radius, draw_order=order + 2),
            )
        f = _contact_forces(system, cols, k)
        ok &= np.all(np.isfinite(f), axis=1)
        size = np.linalg.norm(f[ok], axis=1)
        drawn = f[ok] * np.minimum(1.0, cap / np.where(size > 0, size, 1.0))[:, None]
        rec.log(
            f"/scene/{name}/forces",
            rr.Arrows2D(
                origins=_flip(p[ok]),
                vectors=_flip(FORCE_SCALE * drawn),
                colors=[colour],
                radii=ARROW_RADIUS,
                labels=[f"{x:.3g} N (capped)" if x > cap else "" for x in size],
                draw_order=order + 3,
            ),
        )
        rec.log(
            f"/scene/{name}/path",
            rr.LineStrips2D([path[: k + 1]], colors=[colour], radii=0.3 * radius),
        )


# ------------------------------------------------------------------------------ sweeps
def write_sweep_recording(path, table: dict, about: dict, chart: dict, png, text: str) -> Path:
    """A sweep's ``.rrd`` (atomically): its map as the rendered figure (``png``) and as
    one point per member at its (x, y) values, coloured and labelled by the map's
    value; the paragraph ``text`` and the spec, units and versions (``about``)."""
    from compare.analyse import maps
    from compare.output.maps import OUTCOME_COLOURS

    x = maps.axis_values(table, chart["x"])
    y = maps.axis_values(table, chart["y"])
    if chart["kind"] in ("gain-success", "reachable-goal"):
        kinds = maps.outcomes(table)
        colours = [OUTCOME_COLOURS[k] for k in kinds]
        labels = [maps.OUTCOMES[k] for k in kinds]
    else:
        values = (
            maps.agreement(table)["psi"]
            if chart["kind"] == "agreement"
            else np.asarray(table["goal_c_mujoco"], dtype=float)
        )
        finite = values[np.isfinite(values) & (values > 0)]
        lo, hi = (np.log(finite.min()), np.log(finite.max())) if finite.size else (0.0, 1.0)
        share = np.clip(
            (np.log(np.where(values > 0, values, np.nan)) - lo) / max(hi - lo, 1e-12), 0, 1
        )
        from matplotlib import colormaps

        viridis = colormaps["viridis"]  # the map's own scale (colour-blind safe)
        colours = [
            (128, 128, 128)
            if not np.isfinite(s)
            else tuple(round(255 * c) for c in viridis(float(s))[:3])
            for s in share
        ]
        labels = [f"{v:.3g}" for v in values]
    # Cell-sized points in map units: the axes' spans differ, so both are scaled to 1.
    span = [max(np.ptp(v), 1e-12) for v in (x, y)]
    positions = np.c_[(x - x.min()) / span[0], -(y - y.min()) / span[1]]
    n = len(table["status"])
    index = table.get("index", range(n))
    labels = [f"#{i}: {lab}" for i, lab in zip(index, labels, strict=True)]
    rid = f"sweep-{about.get('base', 'sweep')}-{chart['kind']}"
    layout = rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial2DView(origin="/map/figure", name="the map (as in the report)"),
            rrb.Vertical(
                rrb.Spatial2DView(
                    origin="/map/members",
                    name=f"members at ({chart['x']}, {chart['y']}): hover one for its value",
                ),
                rrb.Tabs(
                    rrb.TextDocumentView(origin="/map/what", name="what it shows"),
                    rrb.TextDocumentView(origin="/map/table", name="every member"),
                    rrb.TextDocumentView(origin="/map/axes", name="axes"),
                ),
                row_shares=[3, 2],
            ),
            column_shares=[3, 2],
        ),
        collapse_panels=True,
    )
    with _stream(path, rid, f"sweep · {chart['kind']}", layout) as rec:
        rec.log(
            "/map/table",
            rr.TextDocument(_member_table(table), media_type="text/markdown"),
            static=True,
        )
        rec.log("/map/figure", rr.EncodedImage(path=png), static=True)
        rec.log(
            "/map/members",
            rr.Points2D(
                positions, colors=colours, labels=labels, radii=0.5 / max(len(np.unique(x)), 1)
            ),
            static=True,
        )
        rec.log("/map/what", rr.TextDocument(text, media_type="text/markdown"), static=True)
        axes = (
            f"x: {chart['x']} from {x.min():g} to {x.max():g}; "
            f"y: {chart['y']} from {y.min():g} to {y.max():g} (drawn downwards)"
        )
        rec.log("/map/axes", rr.TextDocument(axes), static=True)
        rec.log("/info/sweep", rr.TextDocument(_json(about)), static=True)
    return Path(path)


def _member_table(table: dict) -> str:
    """Every member of a sweep as a markdown table: its swept values, status, goal
    errors, first onset and the folder its row is in."""
    fields = [k for k in table if str(k).startswith("value:")]
    head = ["#", *(f[6:] for f in fields), "mode", "status", "ψ − ψ_d analytic (mrad)",
            "ψ − ψ_d MuJoCo (mrad)", "first onset"]  # fmt: skip
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]

    def num(v, k=1.0):
        v = float(v)
        return "—" if not np.isfinite(v) else f"{k * v:+.3g}"

    n = len(table["status"])
    nan = [float("nan")] * n
    blank = {"index": list(range(n)), "mode": ["—"] * n, "onset_signal": ["—"] * n}
    blank |= dict.fromkeys(("goal_psi_analytic", "goal_psi_mujoco", "onset_t"), nan)
    table = blank | dict(table)
    for j in range(n):
        onset = float(table["onset_t"][j])
        first = f"{table['onset_signal'][j]} {onset:.3f} s" if np.isfinite(onset) else "—"
        row = [str(table["index"][j]), *(f"{table[f][j]}" for f in fields), str(table["mode"][j]),
               str(table["status"][j]), num(table["goal_psi_analytic"][j], 1e3),
               num(table["goal_psi_mujoco"][j], 1e3), first]  # fmt: skip
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines) + "\n"
