"""The divergence mechanisms (compare/analyse/explain.py) on constructed tables whose answer is
known by construction: each rule fires on the table built to show it, and not on the
others."""

from __future__ import annotations

import numpy as np
import pytest

from compare.analyse import explain

MU, STICK = 0.2, 1e-3
T = np.round(np.arange(0.0, 0.1, 0.001), 6)


def tables(**mujoco):
    """Two agreeing tables (both contacts sliding, loaded, no penetration); keyword
    arguments replace MuJoCo columns."""
    n = len(T)
    a = {"t": T, "psi": np.zeros(n)}
    for k in (1, 2):
        a |= {
            f"mode{k}": np.array(["slide+"] * n),
            f"slip{k}": np.full(n, 0.05),
            f"f{k}m": np.full(n, 4.0),
        }
    b = {key: val.copy() for key, val in a.items()}
    for k in (1, 2):
        b |= {
            f"link{k}": np.array(["lower"] * n),
            f"normal_speed{k}": np.zeros(n),
            f"penetration{k}": np.full(n, 1e-8),
            f"coupling{k}": np.full(n, 1e-8),
        }
    b.update(mujoco)
    return a, b


def why(signal, a, b, events=(), dpsi_dmu=None, t_on=0.05):
    return explain.explain(signal, t_on, a, b, list(events), MU, STICK, dpsi_dmu)


def test_no_onset_no_mechanism():
    a, b = tables()
    assert explain.explain("psi", None, a, b, [], MU, STICK) is None


def test_a_lost_sliding_contact_that_moves_apart_is_slip_induced_separation():
    mode = np.array(["slide+"] * len(T))
    mode[40:] = "none"
    vn = np.where(np.arange(len(T)) >= 40, 0.5 * MU * 0.05, 0.0)  # v_n = 0.5 μ|v_t|
    a, b = tables(mode1=mode, normal_speed1=vn)
    f = why("f1m", a, b)
    assert f["mechanism"] == "slip-induced separation" and f["contact"] == 1
    assert f["value"] == pytest.approx(1.0)  # every sample of the lookback without force
    assert "0.50 μ|v_t|" in f["text"]


def test_a_lost_contact_without_separation_is_contact_lost():
    mode = np.array(["slide+"] * len(T))
    mode[45:] = "none"
    a, b = tables(mode2=mode)
    f = why("slip2", a, b)
    assert f["mechanism"] == "contact lost" and f["contact"] == 2
    assert f["value"] == pytest.approx(6 / 11)  # samples 45…50 of 40…50


def test_a_sticking_mujoco_contact_where_the_analytic_slides_is_a_mode_mismatch():
    a, b = tables(mode1=np.array(["stick"] * len(T)), slip1=np.full(len(T), 1e-5))
    f = why("theta1", a, b)
    assert f["mechanism"] == "mode mismatch" and f["contact"] == 1
    assert f["value"] == pytest.approx(1e-5) and "stick" in f["text"]


def test_an_analytic_event_in_the_lookback_is_a_mode_change():
    a, b = tables()
    ev = [{"t": 0.045, "kind": "stick", "contact": 1, "source": "analytic"}]
    f = why("psi", a, b, ev)
    assert f["mechanism"] == "mode change" and f["value"] == 0.045
    late = [{"t": 0.02, "kind": "stick", "contact": 1, "source": "analytic"}]  # too early
    assert why("psi", a, b, late)["mechanism"] != "mode change"


def test_a_failure_comes_first():
    mode = np.array(["none"] * len(T))
    a, b = tables(mode1=mode)
    ev = [{"t": 0.055, "kind": "mujoco-failure", "contact": None, "source": "mujoco"}]
    assert why("psi", a, b, ev)["mechanism"] == "mujoco-failure"


def test_penetration_and_coupling_are_named_with_their_size():
    a, b = tables(penetration2=np.full(len(T), 3e-5))
    f = why("c", a, b)
    assert f["mechanism"] == "penetration" and f["value"] == 3e-5 and f["contact"] == 2
    a, b = tables(coupling1=np.full(len(T), 2e-5))
    f = why("theta1", a, b)
    assert f["mechanism"] == "coupling compliance" and f["value"] == 2e-5


def test_psi_while_both_slide_is_a_friction_force_error_of_the_size_the_sensitivity_says():
    """Δψ = 1 mrad with ∂ψ/∂μ = 0.5 rad: μ·(Δμ/μ)·0.5 = 1e-3 → Δμ/μ = 1 %."""
    a, b = tables(psi=np.full(len(T), 1e-3))
    f = why("psi", a, b, dpsi_dmu=np.full(len(T), 0.5))
    assert f["mechanism"] == "friction-force error"
    assert f["value"] == pytest.approx(1e-3 / (MU * 0.5))
    # Without a sensitivity (or for another signal) it is the force error that remains.
    assert why("psi", a, b)["mechanism"] == "force error"


def test_the_remaining_cause_is_the_normal_force_error_of_the_signals_contact():
    a, b = tables(f2m=np.full(len(T), 4.3))
    f = why("f2m", a, b)
    assert f["mechanism"] == "force error" and f["contact"] == 2
    assert f["value"] == pytest.approx(0.3)


def test_sensitivity_is_a_forward_difference():
    d = explain.psi_sensitivity([0.0, 1.0], [0.0, 1.002], 0.01)
    np.testing.assert_allclose(d, [0.0, 0.2])


def test_a_contact_without_force_at_the_onset_is_lost_even_when_the_lookback_was_fine():
    mode = np.array(["slide+"] * len(T))
    mode[50] = "none"  # only the onset's own sample
    a, b = tables(mode1=mode)
    f = why("f1l", a, b)
    assert f["mechanism"] == "contact lost" and f["value"] == pytest.approx(1 / 11)


def test_the_window_is_named_as_long_as_it_is():
    """An onset 1 ms into the run reads "the 1 ms since the start", not "the 10 ms
    before" (the lookback is cut at the run's start)."""
    mode = np.array(["slide+"] * len(T))
    mode[:] = "none"
    a, b = tables(mode1=mode)
    early = why("f1m", a, b, t_on=0.001)
    assert "of the 1 ms since the start" in early["text"]
    late = why("f1m", a, b, t_on=0.05)
    assert "of the 10 ms before" in late["text"]


def test_the_cause_and_the_mechanism_name_the_same_contact():
    """The cause is the latest event of the contact the mechanism names: a later
    contact-2 event is not the cause of contact 1's separation (seen in paper-disk's
    replay JSON for ψ); a whole-system event (contact None) may be."""
    from compare.analyse.divergence import _signal_divergence

    t = T
    err = np.where(t >= 0.05, 1.0, 0.0)
    events = [
        {"t": 0.02, "kind": "slide+→stick", "contact": 1, "source": "mujoco"},
        {"t": 0.04, "kind": "slide-→stick", "contact": 2, "source": "mujoco"},
    ]

    def mechanism(contact):
        return lambda t_on: {"mechanism": "contact lost", "contact": contact, "text": ""}

    one = _signal_divergence(t, "psi", err, 0.05, events, mechanism(1))
    assert one["cause"]["contact"] == one["mechanism"]["contact"] == 1
    two = _signal_divergence(t, "psi", err, 0.05, events, mechanism(2))
    assert two["cause"]["contact"] == 2
    either = _signal_divergence(t, "psi", err, 0.05, events, mechanism(None))
    assert either["cause"]["t"] == 0.04  # no contact named: the latest event
    system = [*events, {"t": 0.045, "kind": "mujoco-failure", "contact": None, "source": "mujoco"}]
    assert _signal_divergence(t, "psi", err, 0.05, system, mechanism(1))["cause"]["t"] == 0.045
