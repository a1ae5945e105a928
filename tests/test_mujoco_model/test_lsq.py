"""mujoco_model.lsq.least_squares against scipy.optimize.least_squares, the TRF path it
ports: the same points evaluated in the same order, the same solution, cost, residuals,
Jacobian, gradient, status and counts, bit for bit — on test problems with bounds
(active or not at the solution, a start on a bound, a zero coordinate, a limit on the
evaluations) and on the pre-load of every built-in scenario in the modes that use it
(whose common depth is found by analytic.roots.brentq, checked the same way)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq as scipy_brentq
from scipy.optimize import least_squares as scipy_least_squares

import analytic.roots
import mujoco_model.lsq
from compare.run import scenario
from compare.run.analytic_run import run_analytic
from compare.run.modes import MODES
from compare.run.mujoco_run import run_mujoco
from mujoco_model.lsq import least_squares
from mujoco_model.plant import Plant


def _rosenbrock(x):
    return np.array([10.0 * (x[1] - x[0] ** 2), 1.0 - x[0]])


def _exp_fit(x):  # 6 residuals, 2 unknowns: m > n
    t = np.linspace(0.0, 2.0, 6)
    return x[0] * np.exp(-x[1] * t) - (2.0 * np.exp(-1.3 * t) + 0.01 * np.sin(7 * t))


def _stiff(x):  # scales 1e3 apart, like the pre-load's fixed faces against its pads
    return np.array([1e3 * (x[0] - 0.3) + x[1] ** 2, 1e-3 * (x[1] - 2.0) ** 3 + x[0]])


def _forces(x):  # a contact law's shape: no force short of the gap, then superlinear
    pen = np.maximum(x - np.array([0.2, 0.1]), 0.0)
    return np.array([4.0 * pen[0] ** 1.5 + 0.3 * pen[1], 5.0 * pen[1] ** 1.5]) - np.array(
        [1.0, 2.0]
    )


PROBLEMS = [
    # (name, fun, x0, lb, ub)
    ("rosenbrock", _rosenbrock, [-1.2, 1.0], [-2.0, -np.inf], np.inf),
    ("rosenbrock-bound-active", _rosenbrock, [-1.2, 2.0], [-np.inf, 1.5], np.inf),
    ("rosenbrock-upper", _rosenbrock, [0.2, 0.1], -np.inf, [0.5, 0.2]),
    ("exp-fit", _exp_fit, [1.0, 1.0], [0.0, 0.0], [10.0, 10.0]),
    ("exp-fit-on-bound", _exp_fit, [0.0, 1.0], [0.0, 0.5], np.inf),
    ("stiff", _stiff, [1.0, 1.0], [0.0, 0.0], np.inf),
    ("forces-from-gaps", _forces, [0.2, 0.1], [0.2, 0.1], np.inf),
    ("forces-zero-start", _forces, [0.0, 0.5], [0.0, 0.0], np.inf),
]
SETTINGS = [
    {"diff_step": 1e-3, "xtol": 1e-12, "ftol": 1e-12, "gtol": 1e-12, "max_nfev": 60},  # preload's
    {"diff_step": 1e-3},  # scipy's tolerances
    {"diff_step": 1e-6, "xtol": 1e-10, "ftol": 1e-10, "gtol": 1e-10},
    {"diff_step": 1e-3, "xtol": 1e-12, "ftol": 1e-12, "gtol": 1e-12, "max_nfev": 4},  # cut short
]


def _traced(f):
    """f, recording every point it is evaluated at (the iteration itself)."""
    seen = []

    def g(x):
        seen.append(np.array(x, copy=True))
        return f(x)

    return g, seen


def _assert_same(ours, theirs, seen_ours, seen_theirs) -> None:
    assert len(seen_ours) == len(seen_theirs)
    for a, b in zip(seen_ours, seen_theirs, strict=True):
        np.testing.assert_array_equal(a, b)  # every point evaluated, in order, bit for bit
    for key in ("x", "fun", "jac", "grad"):
        np.testing.assert_array_equal(getattr(ours, key), getattr(theirs, key), err_msg=key)
    assert ours.cost == theirs.cost
    assert ours.optimality == theirs.optimality
    assert (ours.status, ours.nfev, ours.njev) == (theirs.status, theirs.nfev, theirs.njev)


@pytest.mark.parametrize(
    "kw", SETTINGS, ids=lambda kw: ",".join(f"{k}={v:g}" for k, v in kw.items())
)
@pytest.mark.parametrize("name,fun,x0,lb,ub", PROBLEMS, ids=[p[0] for p in PROBLEMS])
def test_same_iterates_and_solution(name, fun, x0, lb, ub, kw):
    g, seen = _traced(fun)
    theirs = scipy_least_squares(g, x0, bounds=(lb, ub), **kw)
    h, mine = _traced(fun)
    ours = least_squares(h, x0, lb, ub, **kw)
    _assert_same(ours, theirs, mine, seen)
    if kw.get("max_nfev") == 4:
        assert ours.status == 0  # the evaluation limit, not a tolerance, ended it
    else:
        assert ours.status > 0


@pytest.mark.parametrize(
    "args, message",
    [
        (([[1.0, 2.0]], [0.0, 0.0], np.inf), "at most 1 dimension"),
        (([1.0, 2.0], [0.0], np.inf), "Inconsistent shapes"),
        (([1.0, 2.0], [1.0, 3.0], [2.0, 3.0]), "strictly less"),
        (([1.0, 2.0], [1.5, 0.0], np.inf), "outside of provided bounds"),
        (([1.0, 2.0], -np.inf, np.inf), "no finite bound"),
    ],
)
def test_bad_input_is_an_error_as_in_scipy(args, message):
    with pytest.raises(ValueError, match=message):
        least_squares(_rosenbrock, *args, diff_step=1e-3)


def test_residuals_not_finite_at_the_start_are_an_error():
    with pytest.raises(ValueError, match="not finite in the initial point"):
        least_squares(lambda x: np.array([np.nan, x[1]]), [1.0, 1.0], 0.0, diff_step=1e-3)


@pytest.fixture(scope="module")
def refs():
    return {name: run_analytic(scenario.load(name)) for name in scenario.builtin_names()}


#: The modes whose start is a force-matched pre-load (the torque-driven modes settle at
#: the static depth instead: mujoco_model.preload.settle, no solve).
PRELOADED = [name for name, m in MODES.items() if m.kinematic]


class _StopError(Exception):
    """Ends a MuJoCo run once its start is set: the steps are not under test."""


@pytest.mark.parametrize("mode", PRELOADED)
def test_every_builtin_preload_solves_as_scipy_does(refs, mode, monkeypatch):
    """The pre-load's two solves on every built-in scenario (its common depth by Brent's
    method, both depths by the bounded least-squares solve), each run beside scipy's on
    the same function: the same points evaluated and the same answer, bit for bit."""
    ours_lsq, ours_brentq = mujoco_model.lsq.least_squares, analytic.roots.brentq
    solves = []

    def lsq_both(fun, x0, lb, ub, **kw):
        g, seen = _traced(fun)
        theirs = scipy_least_squares(g, x0, bounds=(lb, ub), **kw)
        h, mine = _traced(fun)
        ours = ours_lsq(h, x0, lb, ub, **kw)
        _assert_same(ours, theirs, mine, seen)
        solves.append("least_squares")
        return ours

    def brentq_both(f, a, b, **kw):
        seen_theirs, seen_ours = [], []
        theirs = scipy_brentq(lambda s: seen_theirs.append(s) or f(s), a, b, **kw)
        ours = ours_brentq(lambda s: seen_ours.append(s) or f(s), a, b, **kw)
        assert seen_ours == seen_theirs and ours == theirs
        assert math.copysign(1.0, ours) == math.copysign(1.0, theirs)
        solves.append("brentq")
        return ours

    def stop(*args, **kwargs):
        raise _StopError

    monkeypatch.setattr(mujoco_model.lsq, "least_squares", lsq_both)
    monkeypatch.setattr(analytic.roots, "brentq", brentq_both)
    monkeypatch.setattr(Plant, "run_prescribed", stop)
    for name, ref in refs.items():
        before = len(solves)
        with pytest.raises(_StopError):
            run_mujoco(ref, mode)
        assert "least_squares" in solves[before:], name  # the pre-load ran its solve
    assert "brentq" in solves  # and the common depth's, where touching was not enough
