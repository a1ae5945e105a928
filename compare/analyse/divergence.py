"""Where two runs part: the error series of every divergence signal, each signal's
onset, the event it follows and the mechanism that explains it, and the contact-mode
alignment (:func:`divergence`).  Pure computation on two tables on one time grid."""

from __future__ import annotations

import dataclasses
import functools

import numpy as np

from compare.analyse import explain, metrics
from compare.schema import SIGNAL, SIGNALS, STATISTICS

ONSET_HOLD = 0.005  # s: shorter excursions are not an onset (sub-step rattle)


def error_series(a: dict, b: dict, size: float) -> dict[str, np.ndarray]:
    """Error series b − a of the compared signals (:data:`compare.schema.SIGNALS`):
    ``tau1``, ``tau2`` only where MuJoCo's fingers are torque-driven (not in the
    kinematic modes, whose MuJoCo torque columns are NaN)."""
    torque_driven = all(
        np.all(np.isfinite(b[col]))
        for sig in SIGNALS
        if sig.torque_driven_only
        for col in sig.columns
    )
    return {
        sig.name: sig.error(a, b, size)
        for sig in SIGNALS
        if torque_driven or not sig.torque_driven_only
    }


def divergence(
    a: dict,
    b: dict,
    a_events: list,
    b_modes: dict,
    size: float,
    b_events=(),
    mu: float = 0.0,
    stick_speed: float = 1e-3,
    dpsi_dmu=None,
    horizon: dict | None = None,
    source: str = "mujoco",
) -> dict:
    """Per-signal summaries, onsets attributed to the nearest preceding event of either
    model (the analytic ``a_events``, MuJoCo's mode transitions and its ``b_events``,
    e.g. a failure) and explained by a physical mechanism with its number
    (:func:`compare.analyse.explain.explain`: ``mu``, MuJoCo's ``stick_speed`` and the analytic
    ``dpsi_dmu`` — an array, or a function computing it, called only if ψ has an onset
    — feed it), and the mode alignment per contact.

    ``horizon``: per signal, the analytic model's predictability horizon (s, None for
    none; :mod:`compare.analyse.horizon`), when an ensemble was run: each signal then
    gets its ``horizon``, its largest error before it (``max_predictable``) and a
    ``verdict`` (:func:`verdict`).  ``source``: the engine ``b`` is (its events'
    ``source``)."""
    t = np.asarray(a["t"])
    events = _events(t, a_events, b_modes, b_events, source)
    # Mechanisms come from the tables; of the events only the analytic run's and a
    # MuJoCo failure count (MuJoCo's own mode flicker is what they explain).
    mechanisms_of = [
        e for e in events if e["source"] == "analytic" or e["kind"].endswith("-failure")
    ]
    signals = {}
    for name, err in error_series(a, b, size).items():
        t_on = _onset_of(t, name, err)
        if name == "psi" and callable(dpsi_dmu) and t_on is not None:
            dpsi_dmu = dpsi_dmu()  # an extra analytic run: only when ψ has an onset
        sens = dpsi_dmu if name == "psi" and not callable(dpsi_dmu) else None
        explain_at = (  # MuJoCo's table carries what the mechanisms read
            functools.partial(
                explain.explain,
                name,
                a=a,
                b=b,
                events=mechanisms_of,
                mu=mu,
                stick_speed=stick_speed,
                dpsi_dmu=sens,
            )
            if "normal_speed1" in b
            else None
        )
        signals[name] = _signal_divergence(t, name, err, t_on, events, explain_at)
        if horizon is not None:
            h = horizon.get(name)
            signals[name] |= {
                "horizon": h,
                "max_predictable": _max_before(t, err, h),
                "verdict": verdict(t_on, h),
            }
    modes = {f"contact{n}": _mode_alignment(t, a, b, b_modes, n) for n in (1, 2)}
    return {"signals": signals, "modes": modes, "events": events}


#: A signal's verdict: no onset; an onset before the analytic model's predictability
#: horizon (or without one): the models disagree, and the onset has its mechanism; an
#: onset at or after it: unpredictable from the horizon on — no engine could be asked
#: to follow the model there (compare.analyse.horizon).
VERDICTS = ("agrees", "disagrees", "unpredictable")


def verdict(onset: float | None, horizon: float | None) -> str:
    """One of :data:`VERDICTS` for a signal's ``onset`` and its ``horizon`` (s)."""
    if onset is None:
        return "agrees"
    return "disagrees" if horizon is None or onset < horizon else "unpredictable"


def _max_before(t, err, h: float | None) -> float | None:
    """The largest |error| before ``h`` (over the whole run without one)."""
    w = np.isfinite(err) & (t < (np.inf if h is None else h))
    return float(np.max(np.abs(err[w]))) if w.any() else None


def _events(t, a_events, b_modes, b_events, source: str = "mujoco") -> list[dict]:
    """Both models' events, time-ordered, each with its ``source``: the analytic run's,
    the engine's (``source``) mode transitions (of the smoothed modes) and its
    ``b_events``.  An onset
    before any event has no event cause: its mechanism explains it (the start is not
    a cause)."""
    events = [dict(e, source="analytic") for e in a_events]
    for n in (1, 2):
        for tt, fr, to in metrics.transitions(t, b_modes[n]):
            events.append({"t": tt, "kind": f"{fr}→{to}", "contact": n, "source": source})
    events += [dict(e, source=source) for e in b_events]
    events.sort(key=lambda e: e["t"])
    return events


def _onset_of(t, name: str, err) -> float | None:
    """The onset of a signal's error (None: none, or fewer than two defined samples)."""
    ok = np.isfinite(err)  # a contact point exists only where MuJoCo's carries force
    if ok.sum() < 2:
        return None
    return metrics.onset(t[ok], err[ok], SIGNAL[name].tolerance, hold=ONSET_HOLD)


def _signal_divergence(t, name: str, err, t_on, events, explain_at) -> dict:
    """One signal's summary, its onset ``t_on`` (:func:`_onset_of`), its mechanism
    (``explain_at(t_on)``, or None when MuJoCo's table cannot say) and its cause: the
    nearest preceding event — of the contact the mechanism names, where it names one
    (an event of contact 2 is not the cause of contact 1's separation), else of
    either contact or the whole system."""
    tol, unit = SIGNAL[name].tolerance, SIGNAL[name].unit
    ok = np.isfinite(err)
    if ok.sum() < 2:
        out = {"unit": unit, "coverage": float(ok.mean()), "tolerance": tol, "onset": None}
        out.update(dict.fromkeys(STATISTICS))
        out["cause"] = None
        return out
    mechanism = None if explain_at is None else explain_at(t_on)
    n = (mechanism or {}).get("contact")
    pool = events if n is None else [e for e in events if e.get("contact") in (None, n)]
    cause = metrics.attribute(t_on, pool)
    return {
        "unit": unit,
        **dataclasses.asdict(metrics.summarize(t[ok], err[ok])),
        "coverage": float(ok.mean()),
        "tolerance": tol,
        "onset": t_on,
        "cause": None
        if cause is None
        else {k: cause[k] for k in ("t", "kind", "contact", "source")},
        "mechanism": mechanism,
    }


def _mode_alignment(t, a: dict, b: dict, b_modes: dict, n: int) -> dict:
    """Contact ``n``'s modes, analytic against MuJoCo's smoothed ones: agreement,
    confusion matrix, matched transitions, and MuJoCo's slip while the analytic sticks."""
    ta = metrics.transitions(t, a[f"mode{n}"])
    tb = metrics.transitions(t, b_modes[n])
    conf = metrics.confusion(a[f"mode{n}"], b_modes[n])
    agree = sum(conf[m][m] for m in metrics.CONTACT_MODES) / len(t)
    stick = np.asarray(a[f"mode{n}"]) == "stick"
    creep = float(np.mean(np.abs(b[f"slip{n}"][stick]))) if stick.any() else None
    return {
        "agreement": agree,
        "confusion": conf,
        "transitions": metrics.match_transitions(ta, tb, window=0.05),
        "mujoco_slip_while_analytic_sticks": creep,
    }
