"""Divergence metrics on inputs with known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from compare.analyse import metrics


def test_summarize_known_answers():
    t = np.linspace(0.0, 2.0, 20001)
    s = metrics.summarize(t, np.sin(np.pi * t))
    assert s.max == pytest.approx(1.0, abs=1e-8) and s.t_max == pytest.approx(0.5, abs=1e-4)
    assert s.rms == pytest.approx(1 / math.sqrt(2), rel=1e-8)  # sin² averages ½
    assert s.integral == pytest.approx(4 / np.pi, rel=1e-7)  # ∫|sin πt| over 2 s
    assert s.final == pytest.approx(0.0, abs=1e-12)
    c = metrics.summarize(t, np.full_like(t, -3.0))
    assert (c.max, c.rms, c.final) == (3.0, pytest.approx(3.0), -3.0)
    assert c.integral == pytest.approx(6.0)


def test_summarize_rejects_bad_series():
    with pytest.raises(ValueError, match="NaN"):
        metrics.summarize([0, 1], [0.0, np.nan])
    with pytest.raises(ValueError, match="equal"):
        metrics.summarize([0, 1, 2], [0.0, 1.0])


def test_onset_with_hold_rejects_spikes():
    t = np.arange(0.0, 1.0, 0.01)
    e = np.where(t > 0.5, 1.0, 0.0)
    e[20] = 5.0  # a one-sample spike at 0.2 s
    assert metrics.onset(t, e, tol=0.5) == pytest.approx(0.2)
    assert metrics.onset(t, e, tol=0.5, hold=0.05) == pytest.approx(0.51)
    assert metrics.onset(t, e, tol=10.0) is None


def test_attribute_takes_the_latest_preceding_event():
    ev = [{"t": 0.1, "kind": "stick"}, {"t": 0.3, "kind": "slip"}, {"t": 0.6, "kind": "x"}]
    assert metrics.attribute(0.35, ev)["kind"] == "slip"
    assert metrics.attribute(0.3, ev)["kind"] == "slip"
    assert metrics.attribute(0.05, ev) is None
    assert metrics.attribute(0.35, ev, window=0.01) is None
    assert metrics.attribute(None, ev) is None


def test_confusion_and_transitions():
    a = ["slide+"] * 3 + ["stick"] * 2
    b = ["slide+"] * 2 + ["stick"] * 3
    c = metrics.confusion(a, b)
    assert c["slide+"]["slide+"] == 2 and c["slide+"]["stick"] == 1 and c["stick"]["stick"] == 2
    assert sum(sum(r.values()) for r in c.values()) == 5
    t = np.arange(5) * 0.1
    assert metrics.transitions(t, a) == [(pytest.approx(0.3), "slide+", "stick")]
    m = metrics.match_transitions(metrics.transitions(t, a), metrics.transitions(t, b), 0.15)
    assert m[0]["matched"] and m[0]["offset"] == pytest.approx(-0.1)
    none = metrics.match_transitions(metrics.transitions(t, a), [], 0.15)
    assert none[0]["matched"] is False


def test_divergence_of_a_run_with_itself_is_nil_and_a_known_shift_is_found():
    from compare.analyse.divergence import divergence

    t = np.linspace(0.0, 1.0, 1001)
    a = {"t": t, "theta1": t, "theta2": -t, "psi": 0.1 * t, "cx": 0 * t, "cy": 0 * t}
    for n in (1, 2):
        a.update(
            {
                f"f{n}m": 1 + 0 * t,
                f"f{n}l": 0 * t,
                f"slip{n}": 0 * t,
                f"mode{n}": np.where(t < 0.5, "slide+", "stick"),
                f"p{n}x": 0.01 * t,
                f"p{n}y": 0 * t,
                f"tau{n}": 0.5 + 0 * t,
            }
        )
    ev = [{"t": 0.5, "kind": "stick", "contact": 1}]
    same = divergence(a, a, ev, {1: a["mode1"], 2: a["mode2"]}, size=0.03)
    assert all(v["onset"] is None and v["max"] == 0 for v in same["signals"].values())
    assert same["modes"]["contact1"]["agreement"] == 1.0
    b = dict(a, psi=a["psi"] + np.where(t > 0.6, 0.05, 0.0))
    d = divergence(a, b, ev, {1: a["mode1"], 2: a["mode2"]}, size=0.03)
    assert d["signals"]["psi"]["onset"] == pytest.approx(0.601)
    assert d["signals"]["psi"]["cause"]["kind"] == "stick"
    assert d["signals"]["theta1"]["onset"] is None
    # A contact point missing in MuJoCo half of the time is compared where it exists:
    # shifted by 0.6 mm (2 % of the 0.03 m size) after t = 0.8, absent before 0.25.
    p = np.where(t < 0.25, np.nan, a["p1x"] + np.where(t > 0.8, 6e-4, 0.0))
    d = divergence(a, dict(a, p1x=p), ev, {1: a["mode1"], 2: a["mode2"]}, size=0.03)
    assert d["signals"]["p1"]["coverage"] == pytest.approx(751 / 1001)
    assert d["signals"]["p1"]["max"] == pytest.approx(0.02)
    assert d["signals"]["p1"]["onset"] == pytest.approx(0.801)
    # A MuJoCo side with no motor torque (NaN: the kinematic mode) has no τ signal.
    nan = np.full_like(t, np.nan)
    d = divergence(a, dict(a, tau1=nan, tau2=nan), ev, {1: a["mode1"], 2: a["mode2"]}, 0.03)
    assert "tau1" not in d["signals"] and "tau1" in same["signals"]


def test_residuals_report_the_maxima_of_each_side():
    from compare.analyse.comparison import residuals

    t = np.linspace(0, 1, 11)
    b = {
        f"{k}{n}": np.zeros_like(t)
        for k in ("penetration", "cone_violation", "force_at_distance", "coupling")
        for n in (1, 2)
    }
    b["penetration2"][3] = 2e-6
    b["coupling1"][5] = -3e-6  # the magnitude counts
    a = {"energy_residual": np.full_like(t, 1e-12), "work": t, "f1m": t + 1, "f2m": t + 0.5}
    r = residuals(a, b)
    assert r["mujoco"]["penetration_m"] == 2e-6 and r["mujoco"]["coupling_rad"] == 3e-6
    assert r["mujoco"]["cone_violation_N"] == 0.0
    assert r["analytic"]["min_normal_force_N"] == 0.5 and r["analytic"]["work_J"] == 1.0
