"""Agreement before the first analytic event and after each landing: the early
window's errors, contact shares and force peaks against their targets
(:func:`early_agreement`, :data:`EARLY_TARGETS`, :data:`TORQUE_HELD`), and how soon
after a polygon's landing the engine's mode, centre of pressure and force settle
(:func:`landing_agreement`).  Pure computation on two tables on one time grid."""

from __future__ import annotations

import numpy as np

from compare.run.analytic_run import first_change
from compare.schema import SIGNAL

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
    (:data:`compare.schema.TOLERANCES`), each and all together.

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
