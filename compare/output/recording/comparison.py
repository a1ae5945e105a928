"""A comparison's ``.rrd``: the layout, then the info documents, the runs' series,
the errors and onsets, the events, the scenes, MuJoCo's own render and the analytic
ensemble, written atomically (:func:`write_recording`)."""

from __future__ import annotations

from pathlib import Path

import rerun as rr

from compare.output.recording.common import MODELS, _signals
from compare.output.recording.errors import _errors, _errors_of, _onsets, error_axes, error_notes
from compare.output.recording.info import _info
from compare.output.recording.layout import blueprint, residual_units
from compare.output.recording.scene import _scene, exaggeration
from compare.output.recording.series import _ensemble, _events, _modes, _series
from compare.output.recording.stream import _stream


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
