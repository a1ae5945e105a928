"""The time series of each run — its signals, τ, physics residuals and contact-mode
codes and states — the analytic ensemble's envelope, and the events' text log."""

from __future__ import annotations

import numpy as np
import rerun as rr

from compare import schema
from compare.output import style
from compare.output import text as text_lines
from compare.output.recording.common import (
    _PLACE,
    RESIDUALS,
    SERIES,
    _preload_note,
    _signals,
    _symbol,
)
from compare.run.engines import ENGINES
from compare.schema import MODE_CODE, MODE_NAMES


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
    smoothed over 11 samples (:func:`mujoco_model.contacts.smooth_modes`; the raw codes
    are the scalars at ``/mujoco/modes``)."""
    from mujoco_model.contacts import smooth_modes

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
