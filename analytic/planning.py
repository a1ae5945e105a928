"""Planning, paper §VI: inverse kinematics for θ_0 and θ_d, the task run, and the
gain search that makes the object reach ψ_d as θ reaches θ_d.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from analytic import ik
from analytic.control import PDDriver
from analytic.result import SimResult
from analytic.simulate import SimOptions, simulate
from analytic.state import PSI, pack
from analytic.system import System, Task


@dataclasses.dataclass(frozen=True)
class Plan:
    """IK at the start and at the goal, and the initial state."""

    start: ik.IKSolution
    goal: ik.IKSolution
    y0: np.ndarray  # (6,) at rest: (θ_0, 0, ψ_0, 0)


def plan(system: System, task: Task) -> Plan:
    """θ_0 from (c_0, ψ_0) and θ_d from (c_d, ψ_d) (§VI); the object starts at rest.

    Raises:
        InverseKinematicsError: no unique valid contact at the start or the goal.
    """
    start = ik.solve(system, task.c0, task.psi0)
    goal = ik.solve(system, task.cd, task.psid)
    y0 = pack(start.theta, (0.0, 0.0), task.psi0, 0.0)
    return Plan(start, goal, y0)


def run_task(
    system: System,
    task: Task,
    options: SimOptions | None = None,
    kp=None,
    kv=None,
    the_plan: Plan | None = None,
) -> tuple[Plan, SimResult]:
    """The θ-driven run of §VII: PD error dynamics (51)/(52) towards θ_d."""
    p = the_plan or plan(system, task)
    driver = PDDriver(p.goal.theta, task.kp if kp is None else kp, task.kv if kv is None else kv)
    result = simulate(system, driver, p.y0, (0.0, task.duration), hyp=p.start.hyp, options=options)
    return p, result


@dataclasses.dataclass(frozen=True)
class GainSearchResult:
    """Outcome of the §VI gain search.

    Attributes:
        kp, kv: the gains found (or the best tried), 1/s² and 1/s.
        lam: the bisection parameter λ of λ(K⁻) + (1 − λ)(K⁺) (None without a bracket).
        deviation: ψ(T) − ψ_d achieved, rad.
        iterations: bisection steps taken.
        status: "converged", "no-bracket", "max-iterations" or "failed".
        message: explanation.
        history: every (kp, kv, deviation or None, run status) tried, in order.
    """

    kp: float
    kv: float
    lam: float | None
    deviation: float
    iterations: int
    status: str
    message: str
    history: tuple


def default_gain_candidates(task: Task, n: int = 12, seed: int = 0) -> list[tuple[float, float]]:
    """Seeded "random values" of (K_p, K_v) (§VI): the task's gains first, then pairs
    with natural frequency in [0.5, 2]× the task's and damping ratio in [0.7, 1.5]."""
    rng = np.random.default_rng(seed)
    w0 = np.sqrt(task.kp)
    out = [(task.kp, task.kv)]
    for _ in range(n - 1):
        w = w0 * rng.uniform(0.5, 2.0)
        zeta = rng.uniform(0.7, 1.5)
        out.append((float(w * w), float(2.0 * zeta * w)))
    return out


def gain_search(
    system: System,
    task: Task,
    candidates=None,
    tol: float = 1e-4,
    max_iter: int = 40,
    options: SimOptions | None = None,
) -> GainSearchResult:
    """Bisection on λ between two gain pairs that bracket ψ(T) − ψ_d (paper §VI).

    The deviation is read at the end of the run, T = ``task.duration``, when θ has
    (nearly) reached θ_d.  A candidate whose run does not finish (contact loss, …)
    gives no deviation.  ``tol`` is in rad.
    """
    trials = _GainTrials(system, task, options, plan(system, task))
    found = _bracket(trials, candidates or default_gain_candidates(task), tol)
    if isinstance(found, GainSearchResult):
        return found
    neg, pos = found
    return _bisect(trials, neg, pos, tol, max_iter)


class _GainTrials:
    """The task runs of one gain search, with the history of every trial."""

    def __init__(self, system: System, task: Task, options: SimOptions | None, the_plan: Plan):
        self.system, self.task, self.options, self.plan = system, task, options, the_plan
        self.history: list[tuple] = []

    def deviation(self, kp, kv) -> float | None:
        """ψ(T) − ψ_d of the run with gains (kp, kv), rad; None if it did not finish."""
        task = self.task
        _, res = run_task(self.system, task, self.options, kp=kp, kv=kv, the_plan=self.plan)
        dev = float(res.y[PSI, -1] - task.psid) if res.success else None
        self.history.append((float(kp), float(kv), dev, res.status))
        return dev

    def result(self, kp, kv, lam, dev, iterations, status, message) -> GainSearchResult:
        return GainSearchResult(kp, kv, lam, dev, iterations, status, message, tuple(self.history))


def _bracket(trials: _GainTrials, candidates, tol: float):
    """The first candidates (kp, kv, deviation) with a negative and with a positive
    deviation, as (neg, pos); or the search's result: a candidate within ``tol``, or
    no bracket."""
    neg = pos = None
    for kp, kv in candidates:
        dev = trials.deviation(kp, kv)
        if dev is None:
            continue
        if abs(dev) <= tol:
            return trials.result(
                kp, kv, None, dev, 0, "converged", "a candidate already meets the tolerance"
            )
        if dev < 0 and neg is None:
            neg = (kp, kv, dev)
        if dev > 0 and pos is None:
            pos = (kp, kv, dev)
        if neg and pos:
            return neg, pos
    history, task = trials.history, trials.task
    tried = [h for h in history if h[2] is not None]
    best = min(tried, key=lambda h: abs(h[2])) if tried else (task.kp, task.kv, np.nan, "")
    sign = (
        "no candidate finished"
        if not tried
        else ("all deviations " + ("negative" if neg else "positive"))
    )
    message = f"no bracket: {sign} over {len(history)} candidates"
    return trials.result(best[0], best[1], None, best[2], 0, "no-bracket", message)


def _bisect(trials: _GainTrials, neg, pos, tol: float, max_iter: int) -> GainSearchResult:
    """Bisection on λ of λ(K⁻) + (1 − λ)(K⁺) until |ψ(T) − ψ_d| ≤ tol."""
    lo, hi = 0.0, 1.0  # λ = 0: K⁺, λ = 1: K⁻ ; deviation(λ) goes from + to −
    best = None
    for it in range(1, max_iter + 1):
        lam = 0.5 * (lo + hi)
        kp = lam * neg[0] + (1 - lam) * pos[0]
        kv = lam * neg[1] + (1 - lam) * pos[1]
        dev = trials.deviation(kp, kv)
        if dev is None:
            message = f"the run at λ = {lam:.6g} did not finish ({trials.history[-1][3]})"
            return trials.result(kp, kv, lam, np.nan, it, "failed", message)
        best = (kp, kv, lam, dev)
        if abs(dev) <= tol:
            message = f"|ψ(T) − ψ_d| = {abs(dev):.3g} rad ≤ {tol:g} rad"
            return trials.result(kp, kv, lam, dev, it, "converged", message)
        if dev > 0:
            lo = lam
        else:
            hi = lam
    kp, kv, lam, dev = best
    message = (
        f"{max_iter} bisections left |ψ(T) − ψ_d| = {abs(dev):.3g} rad "
        "(the deviation may be discontinuous in λ: a mode sequence change)"
    )
    return trials.result(kp, kv, lam, dev, max_iter, "max-iterations", message)
