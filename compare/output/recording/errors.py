"""The errors (the first engine − analytic, :func:`compare.analyse.divergence.error_series`):
grouped by kind, the unit and colours of each kind's view, whether its ± tolerance
is drawn, and their logging — ``/diff/*``, ``/tolerance/{kind}/hi|lo`` and the
onsets' red dots."""

from __future__ import annotations

import numpy as np
import rerun as rr

from compare import schema
from compare.analyse.divergence import error_series
from compare.output import style
from compare.output.recording.common import _PLACE, _contact_of, _preload_note, _signals, _symbol
from compare.output.recording.series import _scalars, _times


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
    return _largest(errors, names) >= TOLERANCE_SHOWN * schema.TOLERANCES[kind].value


def error_axes(errors: dict, size: float) -> dict[str, tuple[float, str]]:
    """Per kind of error signal, (factor from the summary's unit, printed unit) of its
    view's axis: the prefix its largest |error| (and its tolerance, where drawn) reads
    in (:func:`compare.output.style.axis_unit`; a length in µm or mm, not object
    sizes)."""
    out = {}
    for kind, names in _error_groups(errors).items():
        unit = schema.TOLERANCES[kind].unit
        to_si = size if unit == "object sizes" else 1.0
        largest = _largest(errors, names)
        if tolerance_drawn(errors, kind):
            largest = max(largest, schema.TOLERANCES[kind].value)
        factor, printed = style.axis_unit(_SI.get(unit, unit), largest * to_si)
        out[kind] = (factor * to_si, printed)
    return out


def error_notes(errors: dict, size: float, summary: dict, engine: str | None) -> dict:
    """Each error view's extra title: the tolerance's share where its lines are not
    drawn, and for c the deliberate pre-load offset at the start."""
    notes = {}
    for kind, names in _error_groups(errors).items():
        if not tolerance_drawn(errors, kind):
            tol = schema.TOLERANCES[kind].value
            share = _largest(errors, names) / tol
            notes[kind] = (
                f"; at most {100 * share:.2g} % of its tolerance "
                f"{style.quantity(tol, schema.TOLERANCES[kind].unit, size)} (not drawn)"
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
        tol = factor * schema.TOLERANCES[kind].value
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
