"""Failure paths of the analytic simulation: numerical trouble mid-run ends with a
status, the time, and the partial trajectory — never a NaN-filled table."""

from __future__ import annotations

import numpy as np

from analytic.planning import plan
from analytic.simulate import PDDriver, simulate, trajectory
from compare.run import scenario


class _FailingDriver(PDDriver):
    """The PD driver until t_fail, then NaN accelerations (a diverging model)."""

    def __init__(self, *args, t_fail: float):
        super().__init__(*args)
        self.t_fail = t_fail

    def accelerations(self, t, y, dyn):
        acc = super().accelerations(t, y, dyn)
        return acc * np.nan if t > self.t_fail else acc


def test_nan_mid_run_stops_with_partial_trajectory():
    scn = scenario.load("paper-disk")
    p = plan(scn.system, scn.task)
    driver = _FailingDriver(p.goal.theta, scn.task.kp, scn.task.kv, t_fail=0.2)
    res = simulate(scn.system, driver, p.y0, (0.0, scn.task.duration), hyp=p.start.hyp)
    assert res.status == "failed" and not res.success
    assert "non-finite accelerations" in res.message and "t = 0.2" in res.message
    assert 0.15 < res.t[-1] <= 0.2
    cols = trajectory(scn.system, res)
    for name, values in cols.items():
        if values.dtype.kind == "f":
            assert np.all(np.isfinite(values)), name


def test_failure_before_the_first_step_keeps_the_initial_state():
    scn = scenario.load("paper-disk")
    p = plan(scn.system, scn.task)
    driver = _FailingDriver(p.goal.theta, scn.task.kp, scn.task.kv, t_fail=0.0)
    res = simulate(scn.system, driver, p.y0, (0.0, 0.5), hyp=p.start.hyp)
    assert res.status == "failed"
    assert len(res.t) >= 1 and np.allclose(res.y[0], p.y0)


def test_work_limit_stops_a_run_with_its_partial_trajectory():
    from analytic.simulate import SimOptions

    scn = scenario.load("paper-disk")
    p = plan(scn.system, scn.task)
    driver = PDDriver(p.goal.theta, scn.task.kp, scn.task.kv)
    res = simulate(scn.system, driver, p.y0, (0.0, scn.task.duration), hyp=p.start.hyp,
                   options=SimOptions(max_nfev=100))  # fmt: skip
    assert res.status == "failed" and "SimOptions.max_nfev" in res.message
    assert 0.0 < res.t[-1] < scn.task.duration


def test_states_at_matches_state_at_across_events():
    """The vectorized dense-output lookup (used to drive MuJoCo's pinned fingers) is
    :func:`state_at` at every time, including event times and a time past the end
    (clamped); and the PD driver's θ̈ on columns is its θ̈ on single states."""
    from analytic.planning import run_task
    from analytic.simulate import state_at, states_at

    scn = scenario.load("paper-disk")
    _, res = run_task(scn.system, scn.task)
    events = [e.t for e in res.events]
    t = np.sort(np.r_[np.linspace(0.0, float(res.t[-1]), 97), events, float(res.t[-1]) + 1.0])
    many = states_at(res, t)
    one = np.array([state_at(res, x)[0] for x in t])
    np.testing.assert_array_equal(many, one)  # the same dense outputs: bitwise
    dd_many = res.driver.accelerations(t, many.T, None).T
    dd_one = np.array([res.driver.accelerations(x, y, None) for x, y in zip(t, one, strict=True)])
    # Same formula; a 2×2 matmul on columns may round differently (θ̈ ~ 10 rad/s²).
    np.testing.assert_allclose(dd_many, dd_one, rtol=0, atol=1e-12)
    assert events, "paper-disk has a stick event"
