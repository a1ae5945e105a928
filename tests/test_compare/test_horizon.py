"""The analytic ensemble and its predictability horizon (compare/analyse/horizon.py,
docs/torque-driven.md): the members' responses against an independent derivative,
the departure measure, the horizon's bounds, the verdicts, and the outputs that
carry them."""

from __future__ import annotations

import numpy as np
import pytest

from compare.analyse import horizon
from compare.analyse.comparison import compare, psi_sensitivity
from compare.analyse.divergence import verdict
from compare.output.recording.comparison import write_recording
from compare.run.analytic_run import event_records, first_change, run_analytic
from compare.run.scenario import load
from compare.schema import SIGNAL


@pytest.fixture(scope="module")
def ref():
    return run_analytic(load("paper-disk"))


def test_verdicts():
    assert verdict(None, 0.2) == "agrees" and verdict(None, None) == "agrees"
    assert verdict(0.1, 0.2) == "disagrees"
    assert verdict(0.1, None) == "disagrees"  # predictable throughout: a disagreement
    assert verdict(0.2, 0.2) == verdict(0.3, 0.2) == "unpredictable"


#: Linearity of ψ in μ over the member's step (1e-3 relative) against the
#: derivative's step (1e-4, comparison.DMU_REL): the second-order term, measured
#: ~1e-3 relative on paper-disk's sliding window; 1e-2 leaves room for it.
LINEAR_REL = 1e-2


def test_a_mu_member_moves_psi_as_the_models_own_derivative_says(ref):
    """The μ+ member of the closed loop (the θ-driven law) moves ψ by ∂ψ/∂μ · Δμ,
    ∂ψ/∂μ taken by comparison.psi_sensitivity's own second run at a ten times smaller
    step: a member's response is the model's, not the ensemble's bookkeeping."""
    t = np.asarray(ref.columns["t"])
    scn = ref.scenario
    name, _what, system, task = horizon._member_runs(ref, "closed-loop", np.zeros(2))[0]
    assert name == "mu+" and system.mu == pytest.approx(scn.system.mu * (1 + horizon.MU_REL))
    got = horizon._on_grid(horizon._run_member(ref, "closed-loop", name, system, task)["cols"], t)
    dpsi = psi_sensitivity(ref)  # NaN from the first event on
    w = np.isfinite(dpsi) & (t > 0.05) & (t < first_change(event_records(ref.result), t[-1]))
    expected = dpsi[w] * scn.system.mu * horizon.MU_REL
    np.testing.assert_allclose(got["psi"][w] - ref.columns["psi"][w], expected, rtol=LINEAR_REL)


def test_a_member_started_elsewhere_departs_from_zero(ref):
    """start-c starts with the object moved by the offset (its c differs by |δ| at
    t = 0), and its spread counts only the departure beyond that."""
    t = np.asarray(ref.columns["t"])
    delta = np.array([0.0, -5e-5])
    runs = {n: r for n, *r in horizon._member_runs(ref, "replay", delta)}
    _what, system, task = runs["start-c"]
    tab = horizon._on_grid(horizon._run_member(ref, "replay", "start-c", system, task)["cols"], t)
    size = ref.scenario.system.obj.size
    assert SIGNAL["c"].error(ref.columns, tab, size)[0] == pytest.approx(5e-5 / size, rel=1e-6)
    dep = horizon._departure(SIGNAL["c"], ref.columns, tab, size)
    assert dep[0] == 0.0 and np.nanmax(dep) > 0.0


def test_replay_has_horizons_the_closed_loop_does_not(ref):
    """Open loop the model is ill-conditioned: every state signal has a horizon
    before the run's end, at most the first member's end; the closed loop's feedback
    keeps its members within ψ's and c's tolerances throughout (measured spread
    3.5e-4 rad and 1e-6 object sizes)."""
    replay = horizon.ensemble(ref, "replay")
    ends = [m["t_end"] for m in replay.members.values()]
    for sig in ("theta1", "psi", "c", "mode1", "mode2"):
        h = replay.horizon[sig]
        assert h is not None and h <= min(ends) + 1e-12, (sig, h)
    closed = horizon.ensemble(ref, "closed-loop")
    assert closed.horizon["psi"] is None and closed.horizon["c"] is None
    assert closed.record()["spread_max_before_horizon"]["psi"] < SIGNAL["psi"].tolerance


def test_a_larger_perturbation_shortens_the_horizon(ref, monkeypatch):
    """The horizon answers to the perturbation's size: μ ± 1e-2 instead of ± 1e-3
    brings ψ's replay horizon forward (a check that can fail)."""
    nominal = horizon.ensemble(ref, "replay").horizon["psi"]
    monkeypatch.setattr(horizon, "MU_REL", 1e-2)
    larger = horizon.ensemble(ref, "replay").horizon["psi"]
    assert larger < nominal


@pytest.fixture(scope="module")
def replay_out():
    return compare(load("paper-disk"), "replay", local_error=False)


def test_a_torque_driven_summary_carries_the_ensemble(replay_out):
    """Each signal has its horizon, verdict and the largest error before the
    horizon; an onset before a horizon keeps its mechanism; the early window's raw
    modes stop at the modes' horizons."""
    s = replay_out.summary
    assert set(s["ensemble"]["horizon_s"]) >= {"psi", "c", "mode1", "mode2"}
    for name, v in s["divergence"]["signals"].items():
        assert v["verdict"] == verdict(v["onset"], v["horizon"]), name
        if v["verdict"] == "disagrees":
            assert v["mechanism"] is not None, name
        if v["max_predictable"] is not None:
            assert v["max_predictable"] <= v["max"] + 1e-15
    for n in (1, 2):
        end = s["early"][f"contact{n}"]["raw_mode_window_s"][1]
        h = s["ensemble"]["horizon_s"][f"mode{n}"]
        assert end == pytest.approx(min(s["early"]["window_s"][1], h))
    assert s["mujoco"]["manifest"]["choice"]["drive"] == "torque"


def test_the_kinematic_summary_has_no_ensemble():
    s = compare(load("paper-disk"), "kinematic", local_error=False).summary
    assert "ensemble" not in s
    assert all("verdict" not in v for v in s["divergence"]["signals"].values())


def test_the_recording_draws_the_envelope_and_the_horizons(replay_out, tmp_path):
    from rerun.chunk import RrdReader

    scn = load("paper-disk")
    out = replay_out
    path = write_recording(
        tmp_path / "r.rrd", scn, "replay", out.analytic, out.mujoco, out.summary,
        out.ensemble,
    )  # fmt: skip
    entities = {str(ch.entity_path) for ch in RrdReader(str(path)).stream()}
    assert {"/ensemble/series/psi/lo", "/ensemble/series/psi/hi"} <= entities
    lo, hi = out.ensemble.envelope["psi"]
    psi = np.asarray(out.analytic["psi"])
    assert np.all(lo <= psi + 1e-15) and np.all(psi <= hi + 1e-15)
