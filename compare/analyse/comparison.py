"""A comparison run: one scenario through the analytic model and MuJoCo, and where and
why they part (issue 5).  ``compare(scenario, mode)`` returns the two tables and a
JSON-ready summary; I/O is left to the CLI.
"""

from __future__ import annotations

import dataclasses
import functools
import time

import numpy as np

from analytic.errors import ParameterError, TwofingerError
from compare import io, schema
from compare.analyse import explain, horizon, metrics
from compare.run import engines, modes
from compare.run.analytic_run import (
    AnalyticRun,
    event_records,
    first_change,
    resolved_parameters,
    run_analytic,
)
from compare.run.modes import CONTROL_RATE, MODES
from compare.run.mujoco_run import (
    MujocoRunError,
    check_control_rate,
    local_errors,
    loop_perturbation,
    run_mujoco,
)
from compare.run.scenario import Scenario
from compare.schema import POSE, SIGNAL, SIGNALS, STATISTICS
from mujoco_model.plant import smooth_modes

ONSET_HOLD = 0.005  # s: shorter excursions are not an onset (sub-step rattle)
#: Local one-step error: MuJoCo re-seeded from the analytic state every interval and
#: driven by the analytic τ for one interval (model mismatch without accumulated drift).
LOCAL_INTERVAL = 0.01  # s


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
    agree = sum(conf[m][m] for m in metrics.MODES) / len(t)
    stick = np.asarray(a[f"mode{n}"]) == "stick"
    creep = float(np.mean(np.abs(b[f"slip{n}"][stick]))) if stick.any() else None
    return {
        "agreement": agree,
        "confusion": conf,
        "transitions": metrics.match_transitions(ta, tb, window=0.05),
        "mujoco_slip_while_analytic_sticks": creep,
    }


#: The early window of :func:`early_agreement`: from START_SKIP after the start to the
#: first analytic event (a mode or link change, an impact), where both models should
#: be in the same contact state throughout.
START_SKIP = 0.005  # s


#: What agreeing before the first analytic event means (issue 22's acceptance numbers):
#: per contact at most ``no_force`` of the samples without force, at least
#: ``raw_mode_agreement`` of them in the analytic mode, a normal force at most
#: ``max_f_m_over_analytic_peak`` × the analytic peak; |Δc| and |Δψ| at most
#: ``c_m_max`` (m) and ``psi_rad_max`` (rad).
EARLY_TARGETS = {
    "no_force": 0.01,
    "raw_mode_agreement": 0.95,
    "max_f_m_over_analytic_peak": 1.25,
    "c_m_max": 20e-6,
    "psi_rad_max": 5e-3,
}


#: What holding the contact means under torque drive (issue 23's acceptance numbers):
#: per contact at most 2 % of the early samples without force, the raw modes in the
#: analytic mode in 95 % of them up to the mode's predictability horizon, a force
#: peak at most 1.25× the analytic.  (The drive follows MuJoCo's own dynamics, so the
#: state errors have no target: they are what the comparison measures.)
TORQUE_HELD = {"no_force": 0.02, "raw_mode_agreement": 0.95, "max_f_m_over_analytic_peak": 1.25}


def holds(early: dict, targets: dict) -> bool:
    """Each contact of the early window meets the contact ``targets`` (a dict with the
    keys of :data:`TORQUE_HELD`); False for a window without samples."""
    if not early or not early.get("samples"):
        return False
    return all(
        c["no_force"] <= targets["no_force"]
        and c["raw_mode_agreement"] >= targets["raw_mode_agreement"]
        and c["max_f_m_over_analytic_peak"] <= targets["max_f_m_over_analytic_peak"]
        for c in (early["contact1"], early["contact2"])
    )


def target_ratios(early: dict) -> dict[str, float]:
    """Each target of :data:`EARLY_TARGETS` as measured over allowed (≤ 1 meets it; the
    raw-mode agreement as its shortfall from 1 over the allowed shortfall; per contact
    the worse of the two); all NaN for a window without samples."""
    keys = EARLY_TARGETS
    if not early or not early.get("samples"):
        return dict.fromkeys(keys, float("nan"))
    cs = [early["contact1"], early["contact2"]]
    out = {
        "no_force": max(c["no_force"] for c in cs) / keys["no_force"],
        "raw_mode_agreement": max(1.0 - c["raw_mode_agreement"] for c in cs)
        / (1.0 - keys["raw_mode_agreement"]),
        "max_f_m_over_analytic_peak": max(c["max_f_m_over_analytic_peak"] for c in cs)
        / keys["max_f_m_over_analytic_peak"],
    }
    out |= {k: early[k] / keys[k] for k in ("c_m_max", "psi_rad_max")}
    return out


def meets_targets(early: dict) -> bool:
    """The early window meets every target of :data:`EARLY_TARGETS`."""
    return all(r <= 1.0 for r in target_ratios(early).values())


def early_agreement(
    a: dict, b: dict, a_events: list, mu: float, stick_speed: float, mode_horizon=None
) -> dict:
    """How closely MuJoCo holds the analytic contact state before the first analytic
    event (skipping the first START_SKIP): per contact the share of 1 kHz samples in
    which MuJoCo's contact carries no force, the share whose raw (unsmoothed) mode
    equals the analytic one, the largest normal force against the analytic peak; the
    largest |Δc| (m), |Δψ| (rad), |Δθ| (rad) and |Δf_m| (N); MuJoCo's largest penetration; the
    drive's pad excursion per step (kinematic); and the separation of sliding contacts:
    MuJoCo's normal relative velocity v_n (+ apart) against μ |v_t| at the samples
    where its contact is within reach and slides (a convex soft contact separates a
    sliding contact at up to μ |v_t|: MuJoCo's manual, "Soft contact model").
    """
    t = np.asarray(a["t"])
    t1 = first_change(a_events, t[-1])
    w = (t >= t[0] + START_SKIP) & (t < t1)
    if not w.any():
        return {"window_s": [float(t[0] + START_SKIP), t1], "samples": 0}
    peak = max(float(np.max(a["f1m"])), float(np.max(a["f2m"])))
    out = {"window_s": [float(t[0] + START_SKIP), t1], "samples": int(w.sum())}
    for n in (1, 2):
        mb = np.asarray(b[f"mode{n}"])[w]
        ma = np.asarray(a[f"mode{n}"])[w]
        h = None if mode_horizon is None else mode_horizon[n - 1]
        wm = t[w] < (np.inf if h is None else h)
        slip = np.abs(np.asarray(b[f"slip{n}"])[w])
        vn = np.asarray(b[f"normal_speed{n}"])[w]
        sliding = (np.asarray(b[f"link{n}"])[w] != "none") & (slip > stick_speed) & (mu > 0)
        ratio = vn[sliding] / (mu * slip[sliding])
        out[f"contact{n}"] = {
            "no_force": float(np.mean(mb == "none")),
            # the same over every MuJoCo step of the window (the samples' intervals)
            "no_force_steps": float(np.mean(np.asarray(b[f"no_force_steps{n}"])[w]))
            if f"no_force_steps{n}" in b
            else None,
            "raw_mode_agreement": float(np.mean(mb[wm] == ma[wm])) if wm.any() else float("nan"),
            "raw_mode_window_s": [out["window_s"][0], min(t1, np.inf if h is None else h)],
            "max_f_m_over_analytic_peak": float(np.max(np.asarray(b[f"f{n}m"])[w]) / peak),
            "separating_share": float(np.mean(ratio > 0)) if ratio.size else None,
            "normal_speed_over_mu_slip_median": float(np.median(ratio)) if ratio.size else None,
        }
    err = {
        "c_m": np.hypot(b["cx"] - a["cx"], b["cy"] - a["cy"]),
        "psi_rad": b["psi"] - a["psi"],
        "theta_rad": np.maximum(
            np.abs(b["theta1"] - a["theta1"]), np.abs(b["theta2"] - a["theta2"])
        ),
    }
    err["f_m_error_N"] = np.maximum(np.abs(b["f1m"] - a["f1m"]), np.abs(b["f2m"] - a["f2m"]))
    for k, e in err.items():
        out[f"{k}_max"] = float(np.max(np.abs(e[w])))
    out["penetration_max_m"] = float(
        max(np.max(b["penetration1"][w]), np.max(b["penetration2"][w]))
    )
    if "pad1" in b:
        out["pad_excursion_max_m"] = float(
            max(np.max(np.abs(b["pad1"][w])), np.max(np.abs(b["pad2"][w])))
        )
    return out


def _settling(tw, t0, ok) -> tuple[float | None, np.ndarray]:
    """(the time from ``t0`` after which every sample agrees, or None; that mask)."""
    bad = np.flatnonzero(~ok)
    settled = np.ones_like(ok) if not bad.size else np.arange(len(ok)) > bad[-1]
    return (float(tw[np.argmax(settled)] - t0) if settled.any() else None), settled


def _ring_hz(tw, err) -> float | None:
    """The dominant frequency of a hold's force error (Hz), None for a hold of fewer
    than 8 samples."""
    if len(tw) < 8:
        return None
    x = err - np.mean(err)
    f = np.fft.rfftfreq(len(x), float(np.mean(np.diff(tw))))
    return float(f[1 + np.argmax(np.abs(np.fft.rfft(x * np.hanning(len(x))))[1:])])


def landing_agreement(a: dict, b: dict, a_events: list, b_modes: dict, size: float) -> list:
    """How MuJoCo holds each analytic flush edge: per analytic ``landing`` event, over
    its hold (to the next analytic event, or the end), when MuJoCo's contact settles
    to the analytic (smoothed) mode, its centre of pressure to within the ``p``
    tolerance and its total normal force to within the ``f_m`` tolerance
    (:data:`compare.schema.KINDS`), each and all together.

    A settling time (s after the landing) is when every later sample of the hold
    agrees, None when its last one does not.  MuJoCo's landing is a soft impact with
    friction where the analytic one is plastic and frictionless: its transient is
    what they measure (docs/edge-contact.md).  The maxima are over the whole hold and
    over the samples where all three have settled.  ``f_m_error_N_mean`` is the
    signed mean force error once mode and centre of pressure have settled, and
    ``ring_hz`` the force error's dominant frequency over the hold: a hard landing
    rings the kinematic drive's grasp at its pads' contact stiffness, lightly damped
    (docs/edge-contact.md, "The drive's ring").
    """
    t = np.asarray(a["t"])
    times = sorted(float(e["t"]) for e in a_events)
    out = []
    for e in a_events:
        if e.get("kind") != "landing":
            continue
        n, t0 = int(e["contact"]), float(e["t"])
        t1 = next((x for x in times if x > t0), float(t[-1]) + 1.0)
        w = (t >= t0) & (t < t1)
        if not w.any():
            continue
        tw = t[w]
        cop = SIGNAL[f"p{n}"].error(a, b, size)[w]
        df = SIGNAL[f"f{n}m"].error(a, b, size)[w]
        ok = {
            "mode": np.asarray(b_modes[n])[w] == np.asarray(a[f"mode{n}"])[w],
            "cop": np.nan_to_num(cop, nan=np.inf) <= SIGNAL[f"p{n}"].tolerance,
            "f_m": np.abs(df) <= SIGNAL[f"f{n}m"].tolerance,
        }
        ok["all"] = ok["mode"] & ok["cop"] & ok["f_m"]
        settle, masks = {}, {}
        for k, v in ok.items():
            settle[k], masks[k] = _settling(tw, t0, v)
        held = masks["mode"] & masks["cop"]
        rec = {
            "t": t0,
            "contact": n,
            "until_s": float(min(t1, t[-1])),
            "samples": int(w.sum()),
            "settle_s": settle,
            "mode_agreement": float(np.mean(ok["mode"])),
            "cop_max": float(np.nanmax(cop)) if np.isfinite(cop).any() else None,
            "f_m_error_N_max": float(np.max(np.abs(df))),
            "f_m_error_N_mean": float(np.mean(df[held])) if held.any() else None,
            "ring_hz": _ring_hz(tw, df),
        }
        if masks["all"].any():
            rec["settled"] = {
                "cop_max": float(np.max(cop[masks["all"]])),
                "f_m_error_N_max": float(np.max(np.abs(df[masks["all"]]))),
                "share": float(np.mean(masks["all"])),
            }
        out.append(rec)
    return out


#: Relative step of the ∂ψ/∂μ difference: ψ's response is smooth in μ while the modes
#: stay; 1e-4 keeps the truncation (∝ step) below 1e-4 relative and the rounding (DOP853
#: at rtol 1e-10, ∝ 1/step) below 1e-6 relative.
DMU_REL = 1e-4


def psi_sensitivity(ref: AnalyticRun) -> np.ndarray:
    """∂ψ/∂μ (rad) of the analytic run on its grid, by a second run at μ(1 + DMU_REL);
    NaN from the first event of either run on (the difference is only the derivative
    while both runs are in the same modes)."""
    scn = ref.scenario
    if scn.system.mu == 0:
        return np.full(len(ref.columns["t"]), np.nan)
    dmu = DMU_REL * scn.system.mu
    other = dataclasses.replace(scn, system=dataclasses.replace(scn.system, mu=scn.system.mu + dmu))
    t = np.asarray(ref.columns["t"])
    try:
        run = run_analytic(other)
    except TwofingerError:
        return np.full(len(t), np.nan)
    t1 = min(
        first_change(event_records(ref.result), t[-1]),
        first_change(event_records(run.result), run.columns["t"][-1]),
    )
    d = explain.psi_sensitivity(
        ref.columns["psi"], np.interp(t, run.columns["t"], run.columns["psi"]), dmu
    )
    return np.where(t < t1, d, np.nan)


def residuals(a: dict, b: dict, name: str = "mujoco") -> dict:
    """Physics-law residuals of both sides over the run (their maxima), under
    ``"analytic"`` and the engine's ``name``.

    The engine: penetration, friction-cone violation, normal force carried at positive
    distance, coupling residual q_lower − ε q_upper.  Analytic: the energy balance
    (work − ΔE − dissipation − impact losses) and the least normal force (a pulling
    contact would be negative — the simulator stops before).
    """

    def mx(name):
        return float(np.nanmax(np.abs(np.asarray(b[name], dtype=float))))

    return {
        name: {
            "penetration_m": max(mx("penetration1"), mx("penetration2")),
            "cone_violation_N": max(mx("cone_violation1"), mx("cone_violation2")),
            "force_at_distance_N": max(mx("force_at_distance1"), mx("force_at_distance2")),
            "coupling_rad": max(mx("coupling1"), mx("coupling2")),
        },
        "analytic": {
            "energy_residual_J": float(np.max(np.abs(a["energy_residual"]))),
            "work_J": float(np.max(np.abs(a["work"]))),
            "min_normal_force_N": float(min(np.min(a["f1m"]), np.min(a["f2m"]))),
        },
    }


def compare(
    scn: Scenario,
    mode: str,
    control_rate: float = CONTROL_RATE,
    mode_source: str = "analytic",
    mujoco_side: Scenario | None = None,
    local_error: bool = True,
    engine: str = "mujoco",
) -> dict:
    """Run ``scn`` through the analytic model and the engine(s) in comparison ``mode``;
    return tables and summary (:class:`compare.schema.Summary`).

    ``engine``: ``"mujoco"``, ``"drake"`` or ``"both"`` (:mod:`compare.run.engines`).
    The summary's comparison parts (``divergence``, ``early``, ``goal``,
    ``residuals``) are the first engine's against the analytic run, its engine block
    under the engine's name; with ``both``, ``drake`` holds Drake's block and its own
    comparison parts, and ``engines`` MuJoCo against Drake.

    ``local_error``: run the local one-step error pass (MuJoCo only: as many MuJoCo
    steps again as the run; the summary's ``local_error`` is None without it).

    ``mujoco_side``: build the engines' models from this scenario's system, settings
    and perturbations instead of ``scn``'s (a model-mismatch study: the summary then
    records its parameters under ``mujoco.parameters``); by default ``scn`` with the
    plant's μ of its ``[perturb]`` table (``Scenario.plant_side``).

    Raises:
        InverseKinematicsError, InitialModeError: an infeasible start (nothing ran).
    """
    # Every option checked before any run (ParameterError naming it).
    spec = modes.get(mode)
    modes.check_source(mode_source)
    names = engines.resolve(engine, mode)
    plant = mujoco_side or scn.plant_side()
    mujoco_side = None if plant is scn else plant  # recorded when it is not scn
    check_control_rate(control_rate, plant.mujoco.timestep)
    plant.perturb.check_mode(spec, plant.mujoco)
    timings = {}
    t0 = time.perf_counter()
    ref: AnalyticRun = run_analytic(scn)
    timings["analytic_s"] = time.perf_counter() - t0
    sides = {}
    for name in names:
        t0 = time.perf_counter()
        sides[name] = _run_engine(name, ref, mode, control_rate, mode_source, mujoco_side)
        timings[f"{name}_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    status = {"analytic": ref.result.status, "analytic_message": ref.result.message}
    for name, side in sides.items():
        status |= {name: side.status, f"{name}_message": side.message}
        status[f"{name}_failed_at"] = side.failed_at
    summary = {
        "scenario": scn.name,
        "mode": mode,
        "engine": engine,
        "options": {"control_rate": control_rate, "mode_source": mode_source},
        "run_id": _run_id(scn, mode, control_rate, mode_source, mujoco_side, engine),
        "status": status,
        "parameters": resolved_parameters(scn),
        "analytic": {
            "events": event_records(ref.result),
            "final": {k: float(ref.columns[k][-1]) for k in POSE},
        },
    }
    ens = None
    events = summary["analytic"]["events"]
    first, *others = names
    if sides[first].columns is not None:
        parts, ens = _engine_summary(
            first, ref, mode, sides[first], events, mujoco_side, control_rate, local_error
        )
        summary.update(parts)
    for name in others:
        if sides[name].columns is not None:
            parts, _ = _engine_summary(
                name, ref, mode, sides[name], events, mujoco_side, control_rate, False, ens
            )
            summary[name] = parts.pop(name) | {k: v for k, v in parts.items() if k != "local_error"}
    if len(names) == 2 and all(sides[n].columns is not None for n in names):
        summary["engines"] = _between(ref, sides, names)
        _label_onsets(summary, ref, sides, names)
    timings["metrics_s"] = time.perf_counter() - t0
    summary["timings"] = timings
    summary["versions"] = io.versions()
    summary["units"] = dict(schema.SUMMARY_UNITS)
    out = {"analytic": ref.columns, "mujoco": None, "summary": summary, "ensemble": ens}
    return out | {name: side.columns for name, side in sides.items()}


def _label_onsets(summary: dict, ref, sides: dict, names) -> None:
    """Each onset of the first engine, labelled by the second: ``"engine-specific"``
    where the other engine still agrees with the analytic model there — its error at
    the onset within the signal's tolerance and its own onset (if any) more than
    :data:`ONSET_HOLD` later — else ``"shared"`` (both engines leave the model: the
    model's, or the task's).  Adds ``engines`` to each signal with an onset:
    the label, the other engine's onset and its error at the first one's onset."""
    first, other = names
    cols = sides[other].columns
    n = len(cols["t"])
    a = {k: v[:n] for k, v in ref.columns.items()}
    errors = error_series(a, cols, ref.scenario.system.obj.size)
    theirs = summary[other]["divergence"]["signals"]
    t = np.asarray(cols["t"])
    for name, sig in summary["divergence"]["signals"].items():
        t_on = sig.get("onset")
        if t_on is None or name not in errors:
            continue
        err = np.abs(errors[name])
        k = min(int(np.searchsorted(t, t_on)), n - 1)
        at = float(err[k]) if np.isfinite(err[k]) else None
        their_onset = theirs.get(name, {}).get("onset")
        agrees = at is not None and at <= SIGNAL[name].tolerance
        later = their_onset is None or their_onset > t_on + ONSET_HOLD
        sig["engines"] = {
            "label": "engine-specific" if agrees and later else "shared",
            "engine": first,
            "other": other,
            "other_onset": their_onset,
            "other_error_at_onset": at,
            "tolerance": SIGNAL[name].tolerance,
        }


def _between(ref, sides: dict, names) -> dict:
    """One engine against the other (the second's error from the first): where the two
    engines part, each onset explained as in the analytic comparison."""
    a_name, b_name = names
    a, b = sides[a_name].columns, sides[b_name].columns
    n = min(len(a["t"]), len(b["t"]))
    a, b = ({k: v[:n] for k, v in cols.items()} for cols in (a, b))
    scn = ref.scenario
    b_modes = {k: smooth_modes(b[f"mode{k}"]) for k in (1, 2)}
    return {
        "reference": a_name,
        "other": b_name,
        "divergence": divergence(
            a,
            b,
            [],
            b_modes,
            scn.system.obj.size,
            mu=scn.system.mu,
            stick_speed=sides[b_name].plant.thresholds.stick_speed,
            source=b_name,
        ),
    }


def _run_id(scn, mode, control_rate, mode_source, mujoco_side, engine="mujoco") -> str:
    """The comparison's content id (:func:`compare.io.content_id`); a MuJoCo-only
    comparison's is what it was before there were engines to choose."""
    side = mujoco_side or scn
    versions = {k: v for k, v in io.versions().items() if k not in io.HOST_KEYS}
    inputs = {
        "parameters": resolved_parameters(scn),
        "mujoco": dataclasses.asdict(side.mujoco),
        "mujoco_parameters": resolved_parameters(side),
        "mode": mode,
        "options": [control_rate, mode_source],
        "versions": versions,
    }
    if engine != "mujoco":
        from compare.run.drake_run import drake_settings

        inputs["engine"] = engine
        inputs["drake"] = dataclasses.asdict(drake_settings(side))
    return io.content_id(inputs)


@dataclasses.dataclass
class _MujocoSide:
    """MuJoCo's run: its table (None if it never ran), the plant, its pre-loaded start,
    and its status, message and failure time (s)."""

    columns: dict | None
    plant: object
    start: dict | None
    status: str = "finished"
    message: str = ""
    failed_at: float | None = None


def _run_engine(name, ref, mode, control_rate, mode_source, mujoco_side) -> _MujocoSide:
    """An engine's side; a diverging or infeasible engine run is a finding, recorded."""
    try:
        if name == "drake":
            from compare.run.drake_run import run_drake

            cols, plant, start = run_drake(ref, mode, rate=control_rate, side=mujoco_side)
        else:
            cols, plant, start = run_mujoco(
                ref, mode, rate=control_rate, mode_source=mode_source, side=mujoco_side
            )
    except MujocoRunError as err:
        return _MujocoSide(err.columns, err.plant, None, "failed", str(err), err.t)
    except ParameterError:
        raise  # bad input (a setting, a table the engine cannot apply): not a finding
    except TwofingerError as err:
        return _MujocoSide(None, None, None, "failed", str(err))
    return _MujocoSide(cols, plant, start)


def _engine_summary(
    name, ref, mode, side: _MujocoSide, a_events, mujoco_side, rate, local_error: bool, ens=None
) -> dict:
    """The summary's parts that compare engine ``name``'s run with the analytic one,
    and the analytic ensemble (:mod:`compare.analyse.horizon`; None in the kinematic
    modes, whose fingers follow the analytic θ(t); ``ens``: one already run)."""
    scn, mj, plant = ref.scenario, side.columns, side.plant
    n = len(mj["t"])  # a failed engine run is compared up to its failure
    a = {k: v[:n] for k, v in ref.columns.items()}
    b_events = []
    if side.failed_at is not None:
        b_events.append({"t": side.failed_at, "kind": f"{name}-failure", "contact": None})
    b_modes = {k: smooth_modes(mj[f"mode{k}"]) for k in (1, 2)}
    block = {
        "final": {k: float(mj[k][-1]) for k in POSE},
        "manifest": plant.manifest(),
        "drive": MODES[mode].drive,
        "start": side.start,
    }
    dt = plant.timestep  # the loop's delays, in the engine's whole steps
    block["loop"] = loop_perturbation((mujoco_side or scn).perturb, dt, 0, rate).record(dt)
    out = {name: block}
    if mujoco_side is not None:
        block["parameters"] = resolved_parameters(mujoco_side)
    stick_speed = plant.thresholds.stick_speed
    if ens is None and not MODES[mode].kinematic:  # free fingers: how far is the model robust?
        ens = horizon.ensemble(ref, mode, offset=(side.start or {}).get("offset_m"))
    if ens is not None:
        out["ensemble"] = ens.record()
    out["divergence"] = divergence(
        a,
        mj,
        a_events,
        b_modes,
        scn.system.obj.size,
        b_events,
        mu=scn.system.mu,
        stick_speed=stick_speed,
        dpsi_dmu=lambda: psi_sensitivity(ref)[:n],
        horizon=None if ens is None else ens.horizon,
        source=name,
    )
    out["early"] = early_agreement(
        a,
        mj,
        a_events,
        scn.system.mu,
        stick_speed,
        None if ens is None else (ens.horizon["mode1"], ens.horizon["mode2"]),
    )
    out["landings"] = landing_agreement(a, mj, a_events, b_modes, scn.system.obj.size)
    choice = block["manifest"].get("choice")
    if choice is not None:  # the measured beside the predicted
        block["manifest"]["choice"] = choice | {"measured": _measured(out["early"], choice)}
    out["goal"] = {
        "analytic": _goal_error(ref.columns, scn.task),
        name: _goal_error(mj, scn.task) if side.failed_at is None else None,
    }
    out["residuals"] = residuals(ref.columns, mj, name)  # the analytic side in full
    out["local_error"] = (
        _local_error(ref, mujoco_side) if local_error and name == "mujoco" else None
    )
    return out, ens


def _measured(e: dict, choice: dict) -> dict:
    """What the run measured of its settings' aims: the kinematic choice's |Δc|, |Δψ|
    and targets (:data:`EARLY_TARGETS`); the torque drive's contact held
    (:data:`TORQUE_HELD`) and its depth."""
    if not e.get("samples"):
        return {"samples": 0}
    if choice.get("drive") == "torque":
        cs = (e["contact1"], e["contact2"])
        return {
            "no_force": max(c["no_force"] for c in cs),
            "raw_mode_agreement": min(c["raw_mode_agreement"] for c in cs),
            "max_f_m_over_analytic_peak": max(c["max_f_m_over_analytic_peak"] for c in cs),
            "penetration_max_m": e["penetration_max_m"],
            "held": holds(e, TORQUE_HELD),
        }
    return {"c_m": e["c_m_max"], "psi_rad": e["psi_rad_max"], "targets_met": meets_targets(e)}


def _goal_error(cols: dict, task) -> dict:
    """A run's final distance from the goal: |c − c_d| (m) and ψ − ψ_d (rad)."""
    return {
        "c_error": float(np.hypot(cols["cx"][-1] - task.cd[0], cols["cy"][-1] - task.cd[1])),
        "psi_error": float(cols["psi"][-1] - task.psid),
    }


def _local_error(ref, mujoco_side) -> dict:
    """The local one-step error's summary (:func:`compare.run.mujoco_run.local_errors`)."""
    le = local_errors(ref, LOCAL_INTERVAL, side=mujoco_side)
    ok = np.isfinite(le["psi"])
    note = None
    if not le["t"].size:
        span = float(ref.columns["t"][-1] - ref.columns["t"][0])
        note = (
            f"no seed: the run ({span:g} s) is not longer than one interval ({LOCAL_INTERVAL:g} s)"
        )
    return {
        "interval_s": LOCAL_INTERVAL,
        "note": note,
        "seeds": int(le["t"].size),
        "diverged": int((~ok).sum()),
        "theta_max": float(np.max(le["theta"][ok])) if ok.any() else None,
        "psi_max": float(np.max(np.abs(le["psi"][ok]))) if ok.any() else None,
        "c_max": float(np.max(le["c"][ok])) if ok.any() else None,
    }
