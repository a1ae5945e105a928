"""Failure paths of the analytic simulation: numerical trouble mid-run ends with a
status, the time, and the partial trajectory — never a NaN-filled table."""

from __future__ import annotations

import numpy as np

from analytic.control import PDDriver
from analytic.planning import plan
from analytic.simulate import simulate
from analytic.tabulate import trajectory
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
    assert len(res.t) >= 1 and np.allclose(res.y[:, 0], p.y0)


def test_work_limit_stops_a_run_with_its_partial_trajectory():
    from analytic.simulate import SimOptions

    scn = scenario.load("paper-disk")
    p = plan(scn.system, scn.task)
    driver = PDDriver(p.goal.theta, scn.task.kp, scn.task.kv)
    res = simulate(scn.system, driver, p.y0, (0.0, scn.task.duration), hyp=p.start.hyp,
                   options=SimOptions(max_nfev=100))  # fmt: skip
    assert res.status == "failed" and "SimOptions.max_nfev" in res.message
    assert 0.0 < res.t[-1] < scn.task.duration


def test_dense_output_on_arrays_is_the_scalar_one_across_events():
    """``result.sol`` on an array of times (used to drive MuJoCo's pinned fingers) is
    ``result.sol`` at every single time, including event times and a time past the end
    (clamped); and the PD driver's θ̈ on columns is its θ̈ on single states."""
    from analytic.planning import run_task

    scn = scenario.load("paper-disk")
    _, res = run_task(scn.system, scn.task)
    events = [e.t for e in res.events]
    t = np.sort(np.r_[np.linspace(0.0, float(res.t[-1]), 97), events, float(res.t[-1]) + 1.0])
    many = res.sol(t)
    assert many.shape == (6, t.size)
    one = np.array([res.sol(x) for x in t])
    np.testing.assert_array_equal(many.T, one)  # the same dense outputs: bitwise
    np.testing.assert_array_equal(res.sol(t[::-1]), many[:, ::-1])  # any order
    dd_many = res.driver.accelerations(t, many, None).T
    dd_one = np.array([res.driver.accelerations(x, y, None) for x, y in zip(t, one, strict=True)])
    # Same formula; a 2×2 matmul on columns may round differently (θ̈ ~ 10 rad/s²).
    np.testing.assert_allclose(dd_many, dd_one, rtol=0, atol=1e-12)
    assert events, "paper-disk has a stick event"


def test_dense_output_at_an_event_is_after_the_reset():
    """At an event time the segment that starts there wins (state and mode after the
    reset), as in the samples; before the start and past the end the ends are held."""
    from analytic.planning import run_task

    scn = scenario.load("paper-disk")
    _, res = run_task(scn.system, scn.task)
    (ev,) = res.events
    before, after = res.segments
    assert before.t1 == ev.t == after.t0
    assert res.mode_at(ev.t) == after.mode and res.mode_at(np.nextafter(ev.t, 0)) == before.mode
    np.testing.assert_array_equal(res.sol(ev.t), after.sol(ev.t)[:6])
    k = int(np.flatnonzero(res.t == ev.t)[0])
    assert res.modes[k] == after.mode
    np.testing.assert_array_equal(res.y[:, k], res.sol(ev.t))
    np.testing.assert_array_equal(res.sol(-1.0), res.y[:, 0])
    np.testing.assert_array_equal(res.sol(res.t[-1] + 1.0), res.y[:, -1])


def test_pd_instant_torque_is_the_pd_law_in_the_mode():
    """τ of :func:`pd_instant_torque` (the compiled law) is :func:`pd_torque` (numpy's)
    with the mode's 𝓜, 𝒞, 𝒩, to rounding: the same products and sums, but numpy's
    2×2 matmul may fuse a multiply-add where the kernel rounds twice, so each element
    may differ by an ulp of its terms (4 ulp allowed)."""
    from analytic.control import pd_instant_torque, pd_torque
    from analytic.hybrid import evaluate
    from analytic.planning import run_task

    scn = scenario.load("paper-disk")
    p, res = run_task(scn.system, scn.task)
    for k in range(0, len(res.t), 25):
        t, y, m = res.t[k], res.y[:, k], res.modes[k]
        tau = pd_instant_torque(scn.system, res.driver, m, t, y)
        dyn = evaluate(scn.system, res.driver, m, t, y).dyn
        theta_d, task = p.goal.theta, scn.task
        ref = pd_torque(dyn, y[:2], y[2:4], theta_d, task.kp, task.kv)
        ddtheta = np.linalg.solve(dyn.Mc, ref - dyn.Cc - dyn.Nc)
        terms = np.abs(dyn.Mc) @ np.abs(ddtheta) + np.abs(dyn.Cc) + np.abs(dyn.Nc)
        assert np.all(np.abs(tau - ref) <= 4 * np.finfo(float).eps * terms)
