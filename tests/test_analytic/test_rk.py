"""The compiled DOP853 integrator (analytic.rk) against scipy's solve_ivp.

The coefficients are checked against scipy's table and against the method's own
order conditions (independent of any table); whole hybrid runs — every built-in
scenario and untuned variations of each — against the same runs integrated by scipy
(the fallback path, forced by a driver whose law is not declared constant).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from analytic import rk
from analytic.control import PDDriver
from analytic.planning import plan
from analytic.simulate import SimOptions, simulate
from compare.run import scenario

#: Whole-run agreement with scipy, relative to each signal's largest magnitude.  Both
#: take the same steps (the evaluation counts are equal, checked); the stage sums are
#: loops here and BLAS calls in scipy, so they round differently in the last bits and
#: the trajectories drift apart by ~1e-11 at most over a run (measured: 8.6e-12).
RUN_AGREEMENT = 1e-9
#: Event times agree to rounding of the located roots (Brent to 4 ulp on dense outputs
#: that differ by the drift above): 1e-12 s is ~1e-11 of the runs' lengths.
EVENT_AGREEMENT = 1e-12
#: The step sizes themselves agree less well: the error estimate is a sum that cancels
#: to ~1e-10 of its terms, so its rounding — loops against BLAS — moves each step by up
#: to ~1e-5 of itself (measured on paper-disk: 9e-6 at most, 6e-8 the median; the
#: trajectories do not notice, both being within the error control's tolerance).  A
#: time set by where the steps fell (a failure's last evaluation) gets this bound.
STEP_AGREEMENT = 1e-4


class _ViaScipy(PDDriver):
    """The PD driver with its law not declared constant: the run falls back to scipy's
    solve_ivp (each evaluation still compiled, so the right-hand side is the same)."""

    def law(self):
        return None


def test_coefficients_are_scipys_dop853():
    sc = pytest.importorskip("scipy.integrate._ivp.dop853_coefficients")
    np.testing.assert_array_equal(rk.A, sc.A)
    np.testing.assert_array_equal(rk.B, sc.B)
    np.testing.assert_array_equal(rk.C, sc.C)
    np.testing.assert_array_equal(rk.E3, sc.E3)
    np.testing.assert_array_equal(rk.E5, sc.E5)
    np.testing.assert_array_equal(rk.D, sc.D)


def test_coefficients_satisfy_the_order_conditions():
    """Row sums Σ_j a_sj = c_s (every stage, the dense output's too); the quadrature
    conditions Σ b_i c_i^(k−1) = 1/k for k = 1…8 (order 8); the error weights E5, E3
    are differences of two methods, so they sum to zero.  Rounding of the decimal
    coefficients: ~1e-15."""
    np.testing.assert_allclose(rk.A.sum(axis=1), rk.C, rtol=0, atol=1e-14)
    c = rk.C[: rk.N_STAGES]
    for k in range(1, 9):
        assert math.isclose(float(rk.B @ c ** (k - 1)), 1.0 / k, rel_tol=1e-13), k
    for E in (rk.E5, rk.E3):
        assert abs(float(E.sum())) < 1e-14


def _runs():
    """Every built-in scenario, and two variations of each with the friction
    coefficient scaled by a factor drawn from [0.6, 1.5] (seeded, not tuned)."""
    for name in scenario.builtin_names():
        yield name, None
        yield name, 0
        yield name, 1


def _system(name, k):
    """The scenario's system and task, μ scaled by the k-th draw that has a consistent
    initial mode (a draw without one cannot run at all)."""
    from analytic.consistency import InitialModeError, select_initial_mode

    scn = scenario.load(name)
    if k is None:
        return scn.system, scn.task
    rng = np.random.default_rng([2912, scenario.builtin_names().index(name)])
    found = []
    while len(found) <= k:
        system = dataclasses.replace(scn.system, mu=scn.system.mu * rng.uniform(0.6, 1.5))
        p = plan(system, scn.task)
        try:
            d = PDDriver(p.goal.theta, scn.task.kp, scn.task.kv)
            select_initial_mode(system, d, p.start.hyp, 0.0, p.y0, SimOptions().slip_tol)
        except InitialModeError:
            continue
        found.append(system)
    return found[k], scn.task


def _both(system, task, options=None):
    p = plan(system, task)
    out = []
    for cls in (PDDriver, _ViaScipy):
        d = cls(p.goal.theta, task.kp, task.kv)
        out.append(
            simulate(system, d, p.y0, (0.0, task.duration), hyp=p.start.hyp, options=options)
        )
    return out


@pytest.mark.parametrize("name, k", list(_runs()))
def test_whole_runs_agree_with_scipy(name, k):
    ours, theirs = _both(*_system(name, k))
    assert ours.status == theirs.status and ours.message == theirs.message
    assert ours.nfev == theirs.nfev  # the same steps, rejections and dense outputs
    assert [(e.kind, e.guard, e.before, e.after) for e in ours.events] == [
        (e.kind, e.guard, e.before, e.after) for e in theirs.events
    ]
    for a, b in zip(ours.events, theirs.events, strict=True):
        assert abs(a.t - b.t) <= EVENT_AGREEMENT
    assert ours.t.shape == theirs.t.shape
    for x, y in (
        (ours.y, theirs.y),
        (ours.work, theirs.work),
        (ours.dissipation, theirs.dissipation),
    ):
        scale = np.abs(y).max(axis=-1, keepdims=True) if y.ndim > 1 else np.abs(y).max()
        assert np.all(np.abs(x - y) <= RUN_AGREEMENT * np.maximum(scale, 1e-300))
    ts = np.linspace(ours.t[0], ours.t[-1], 301)  # dense output between the samples
    np.testing.assert_allclose(
        ours.sol(ts), theirs.sol(ts), rtol=0, atol=RUN_AGREEMENT * np.abs(theirs.y).max()
    )


def test_the_compiled_path_is_taken():
    """The run with a PD driver does not integrate with scipy: its segments' dense
    outputs are this module's."""
    scn = scenario.load("paper-disk")
    ours, theirs = _both(scn.system, scn.task)
    assert all(isinstance(s.sol, rk.Dense) for s in ours.segments)
    assert not any(isinstance(s.sol, rk.Dense) for s in theirs.segments)


def test_work_limit_is_the_same_on_both_paths():
    scn = scenario.load("paper-disk")
    ours, theirs = _both(scn.system, scn.task, SimOptions(max_nfev=100))
    assert ours.status == theirs.status == "failed"
    assert ours.message == theirs.message and "SimOptions.max_nfev" in ours.message
    assert ours.nfev == theirs.nfev
    np.testing.assert_allclose(ours.t[-1], theirs.t[-1], rtol=STEP_AGREEMENT)


def test_solve_reports_a_failed_evaluation_with_its_time():
    """rk.solve raises EvaluationError with the status and the time of the failing evaluation
    (here the first: a NaN goal gives NaN accelerations), and refuses an empty span."""
    from analytic.consistency import select_initial_mode
    from analytic.hybrid import DRIVER_SIZE

    scn = scenario.load("paper-disk")
    p = plan(scn.system, scn.task)
    good = PDDriver(p.goal.theta, scn.task.kp, scn.task.kv)
    mode, _ = select_initial_mode(scn.system, good, p.start.hyp, 0.0, p.y0, 1e-9)
    nan = PDDriver([np.nan, np.nan], scn.task.kp, scn.task.kv).law()
    assert nan.size == DRIVER_SIZE
    y0 = np.concatenate([p.y0, [0.0, 0.0]])
    with pytest.raises(rk.EvaluationError) as err:
        rk.solve((scn.system.packed, mode.codes, nan), 0.25, 0.5, y0, 1e-10, 1e-12, math.inf)
    assert err.value.status == rk.NONFINITE and err.value.t_bad == 0.25
    with pytest.raises(ValueError, match="t_bound"):
        rk.solve((scn.system.packed, mode.codes, good.law()), 0.5, 0.5, y0, 1e-10, 1e-12, math.inf)
