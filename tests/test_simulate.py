"""Failure paths of the analytic simulation: numerical trouble mid-run ends with a
status, the time, and the partial trajectory — never a NaN-filled table."""

from __future__ import annotations

import numpy as np

from analytic.planning import plan
from analytic.simulate import PDDriver, simulate, trajectory
from compare import scenario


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
