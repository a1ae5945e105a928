"""A scenario's ``[perturb]`` table on the Drake side (compare/run/drake_run.py), checked
against what the perturbation means rather than against its code: the applied torque
is the analytic table shifted by the delay, plus the same noise draws MuJoCo's loop
gets; the closed loop's torque is the PD law of the state it measured, a delay before.
Skipped where Drake is not installed (an optional extra)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from compare.run.engines import ENGINES

pytest.importorskip("pydrake", reason=ENGINES["drake"].missing())

from analytic.control import pd_instant_torque
from analytic.errors import ParameterError
from analytic.state import pack
from compare.run import drake_run, scenario
from compare.run.analytic_run import run_analytic
from compare.run.mujoco_run import loop_perturbation
from mujoco_model.settings import Perturbation

#: Drake's recorded τ is its input port evaluated at the sample: the table's
#: first-order hold at a shifted time, summed with a held draw — a few roundings.
SAME_TORQUE = 1e-12  # N m
DURATION = 0.02  # s: 2000 Drake steps, before paper-disk's first analytic event


def _ref(**perturb):
    scn = scenario.load("paper-disk")
    task = dataclasses.replace(scn.task, duration=DURATION)
    return run_analytic(dataclasses.replace(scn, task=task, perturb=Perturbation(**perturb)))


def test_replay_applies_the_delayed_table_and_mujocos_noise_draws():
    ref = _ref(torque_delay=0.0021, actuator_noise=0.05, seed=3)
    cols, plant, _ = drake_run.run_drake(ref, "replay")
    dt = plant.timestep
    d = round(0.0021 / dt) * dt  # whole Drake steps
    t = np.asarray(ref.columns["t"])
    lp = loop_perturbation(ref.scenario.perturb, 2.5e-5, round(DURATION / 2.5e-5), 1000.0)
    draws = lp.ctrl_noise[:: lp.per]  # MuJoCo's loop at its own step: one draw a ms
    assert len(draws) == round(DURATION * 1000.0)
    for n in (1, 2):
        table = np.interp(t - d, t, ref.columns[f"tau{n}"])  # τ(0) held before
        j = np.minimum(np.floor((t - t[0]) * 1000.0 + 1e-9).astype(int), len(draws) - 1)
        want = table + draws[j, n - 1]
        assert np.max(np.abs(cols[f"tau{n}"] - want)) <= SAME_TORQUE
    assert np.ptp(cols["tau1"] - np.interp(t - d, t, ref.columns["tau1"])) > 0.05  # it is on


@pytest.mark.parametrize("periods", [0, 1])
def test_the_closed_loop_applies_the_law_of_the_state_a_delay_before(periods):
    """torque_delay = 0 or one control period: the τ applied from sample k + periods on
    is the PD law of the state recorded at sample k, at the clock t_k — the loop reads
    the state of the step at its clock, not one a rounding away."""
    ref = _ref(torque_delay=periods * 1e-3)
    cols, _, _ = drake_run.run_drake(ref, "closed-loop")
    system, res = ref.scenario.system, ref.result
    t = np.asarray(cols["t"])
    for k in range(1, len(t) - 1 - periods):
        y = pack(
            np.array([cols["theta1"][k], cols["theta2"][k]]),
            np.array([cols["dtheta1"][k], cols["dtheta2"][k]]),
            cols["psi"][k],
            cols["dpsi"][k],
        )
        tau = pd_instant_torque(system, res.driver, res.mode_at(t[k]), t[k], y)
        got = np.array([cols["tau1"][k + periods], cols["tau2"][k + periods]])
        assert np.max(np.abs(got - tau)) <= SAME_TORQUE, t[k]


def test_the_measured_state_is_a_delay_old_and_noisy_as_asked():
    """measure_delay and measurement noise move the loop (the law sees another state),
    and the same seed gives the same run."""
    plain = drake_run.run_drake(_ref(), "closed-loop")[0]
    late = drake_run.run_drake(_ref(measure_delay=2e-3), "closed-loop")[0]
    noisy = [drake_run.run_drake(_ref(noise_angle=1e-3, seed=5), "closed-loop")[0] for _ in (0, 1)]
    assert np.max(np.abs(late["tau1"] - plain["tau1"])) > 1e-4
    assert np.max(np.abs(noisy[0]["tau1"] - plain["tau1"])) > 1e-4
    np.testing.assert_array_equal(noisy[0]["tau1"], noisy[1]["tau1"])


def test_mujocos_joint_friction_is_refused_by_name():
    scn = scenario.load("paper-disk")
    mj = dataclasses.replace(scn.mujoco, joint_frictionloss=0.01)
    task = dataclasses.replace(scn.task, duration=DURATION)
    ref = run_analytic(dataclasses.replace(scn, task=task, mujoco=mj))
    with pytest.raises(ParameterError, match=r"\[mujoco\]\.joint_frictionloss"):
        drake_run.run_drake(ref, "replay")
