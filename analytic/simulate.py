"""The analytic hybrid simulation, paper §V-B and §VII: contact modes over time.

Two drivers move the fingers:

- :class:`PDDriver` (of :mod:`analytic.control`) — the θ-driven run of §VII: θ follows
  the error dynamics (51)/(52), ``θ̈ = −K_v θ̇ − K_p (θ − θ_d)``; the torques are the PD
  law (50), ``τ = 𝓜 θ̈ + 𝒞 + 𝒩`` of the current mode;
- :class:`TorqueDriver` (of :mod:`analytic.control` too) — the forward-dynamics run:
  given τ(t), ``θ̈ = 𝓜⁻¹(τ − 𝒞 − 𝒩)`` (48) — the check that the computed torques
  reproduce θ(t).

In both the object's ψ̈ comes from the contact forces of the mode
(:func:`analytic.contact.force_map`; while one contact sticks it is the rolling
kinematics (31), which keeps that contact's slip at zero), and c from eq. (7).

The state is ``y = (θ_1, θ_2, θ̇_1, θ̇_2, ψ, ψ̇)`` (:mod:`analytic.state`), integrated by
DOP853 — compiled (:mod:`analytic.rk`) where the right-hand side compiles, else by
:func:`scipy.integrate.solve_ivp`, the same algorithm — with the mode's guards
(:mod:`analytic.guards`) as terminal events; each crossing is resolved by its reset map
(:mod:`analytic.resets`) and the integration restarts.  Two more integrals ride along
for the energy balance: the actuator work ``W = ∫ τ·θ̇ dt`` and the friction dissipation
``D = ∫ −Σ f_il slip_i dt``.  The dense output of the whole run is ``SimResult.sol``
(:class:`analytic.result.HybridSolution`).

Chattering and Zeno behaviour: guards are direction-aware, so a sliding contact
restarted at zero slip (after a reversal) does not re-trigger; a sticking contact
starts strictly inside the cone.  At the start of a segment a guard counts as on
the side it crosses from, so one that the reset leaves at zero and that crosses at
once (the old vertex, when an impact reverses the object's rotation on the link)
fires at once rather than being missed.  A slip that crosses zero and turns back
within one integrator step is invisible to the step-end sign test; so every
extremum of a sliding contact's slip (its slip acceleration crossing zero as the
slip turns away from zero) is a non-terminal event, and a slip found past zero
there by more than ``SimOptions.slip_tol`` is located on the dense output and
resolved like the slip guard (``Event.info["grazing"]``).  A slip that only
touches zero (within ``slip_tol``) is no crossing: the contact keeps sliding.  The
force guards (normal, cone) are tested at step ends only.  A contact counts as not
slipping below ``SimOptions.slip_tol`` (m/s), and then its sliding direction is
taken from the slip acceleration.  If ``SimOptions.zeno_events`` events fall
within ``SimOptions.zeno_window`` seconds, the run stops with status ``"zeno"``
rather than grinding on.
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import numpy as np

from analytic import geometry as gm
from analytic import jit, rk
from analytic.consistency import select_initial_mode
from analytic.errors import ContactValidityError, ParameterError, TwofingerError
from analytic.geometry import Hypothesis, check_validity
from analytic.guards import Guard, at_start, guards, slip_accel_witness
from analytic.hybrid import INSTANT, Driver, HybridMode, Instant, evaluate
from analytic.options import SimOptions as SimOptions  # re-exported: the run's options
from analytic.resets import Reset, resolve
from analytic.result import Event, HybridSolution, Segment, SimResult
from analytic.roots import brentq
from analytic.state import (
    DISSIPATION,
    INTEGRALS,
    STATE,
    WORK,
)
from analytic.system import System

_DDT, _DDPSI = INSTANT.offset["ddtheta"], INSTANT.offset["ddpsi"]
_POW, _FRIC = INSTANT.offset["power"], INSTANT.offset["friction"]

#: The most rows a run's sample table may have (one full evaluation and ~40 columns
#: each): 1 kHz for 1000 s.
MAX_SAMPLES = 1_000_000


def simulate(
    system: System,
    driver: Driver,
    y0,
    t_span: tuple[float, float],
    hyp: Hypothesis | None = None,
    mode: HybridMode | None = None,
    options: SimOptions | None = None,
) -> SimResult:
    """Integrate the hybrid system from ``y0`` over ``t_span``.

    Args:
        y0: (6,) initial (θ_1, θ_2, θ̇_1, θ̇_2, ψ, ψ̇).
        hyp: the contact hypothesis at the start (from inverse kinematics); the
            contact modes are then selected by :func:`select_initial_mode`.
        mode: alternatively, the full initial hybrid mode.

    Raises:
        InitialModeError: no or several consistent initial modes (before any flow).
        ContactValidityError: the initial contacts are invalid.
    """
    options = options or SimOptions()
    y0, t0, t_end = _checked_start(y0, t_span, options)
    mode, verdicts = _initial_mode(system, driver, hyp, mode, t0, y0, options)
    run = _Run(system, driver, options, t0, t_end)
    run.flow(t0, np.concatenate([y0, [0.0, 0.0]]), mode)
    if not run.segments:  # failed at once: the table holds the initial state only
        run.segments.append(Segment(t0, t0, mode, _Hold(np.concatenate([y0, [0.0, 0.0]]))))
    return _sample(run, verdicts)


def _checked_start(y0, t_span, options) -> tuple[np.ndarray, float, float]:
    """y0 as (6,) floats and the span (t0, t_end), checked; a sample table of more
    than MAX_SAMPLES rows is refused before anything is allocated."""
    y0 = np.asarray(y0, dtype=float)
    if y0.shape != (6,) or not np.all(np.isfinite(y0)):
        raise ParameterError(f"y0 must be 6 finite numbers (θ, θ̇, ψ, ψ̇), got {y0.tolist()}")
    t0, t_end = map(float, t_span)
    if not t_end > t0:
        raise ParameterError(f"t_span must be increasing, got {t_span}")
    samples = (t_end - t0) * options.sample_rate
    if samples > MAX_SAMPLES:
        raise ParameterError(
            f"SimOptions.sample_rate = {options.sample_rate:g} Hz over {t_end - t0:g} s is "
            f"{samples:.3g} samples: at most {MAX_SAMPLES:,} (each is a full evaluation)"
        )
    return y0, t0, t_end


def _initial_mode(system, driver, hyp, mode, t0, y0, options) -> tuple[HybridMode, list]:
    """The given mode, or the one consistent mode of ``hyp`` (§V-B) with every verdict;
    its contacts must be valid."""
    verdicts = []
    if mode is None:
        if hyp is None:
            raise ParameterError("simulate needs the initial hypothesis (hyp) or mode")
        mode, verdicts = select_initial_mode(system, driver, hyp, t0, y0, options.slip_tol)
    first = evaluate(system, driver, mode, t0, y0)
    validity = check_validity(system, first.geom)
    if not validity.ok:
        raise ContactValidityError("invalid initial contact: " + "; ".join(validity.problems))
    return mode, verdicts


class _Crossing(NamedTuple):
    """The guard crossing that ends a segment."""

    t: float
    guard: Guard
    y: np.ndarray  # (8,) the augmented state there
    grazing: bool  # found at a slip extremum (the step-end sign test missed it)


class _Run:
    """One hybrid run under way: integrator work, segments, events and how it ended.

    Each segment flows in one mode until its first guard crossing, whose reset map
    gives the next mode and state; the run ends at the end time, at a reset without
    a next mode, at too many events (Zeno) or on a failure.
    """

    def __init__(self, system: System, driver: Driver, options: SimOptions, t0, t_end):
        self.system, self.driver, self.options, self.t_end = system, driver, options, t_end
        self.cache: dict = {}
        self.nfev = 0
        self.last_t = t0  # the latest time the right-hand side was evaluated at
        self.salvaging = False  # the partial flow after a failure may exceed the work limit
        self.segments: list[Segment] = []
        self.events: list[Event] = []
        self.status, self.message = "finished", f"reached t = {t_end:g} s"

    def instant(self, m: HybridMode, t: float, y: np.ndarray) -> Instant:
        """:func:`evaluate` at (t, y[:6]), memoised over the last few instants (the
        right-hand side and every event function of a step ask for the same one)."""
        key = (t, y[STATE].tobytes(), m.codes.tobytes())
        hit = self.cache.get(key)
        if hit is None:
            hit = evaluate(self.system, self.driver, m, t, y[STATE])
            b = hit.buf
            if not all(math.isfinite(b[k]) for k in (_DDT, _DDT + 1, _DDPSI)):
                raise _nonfinite(t)
            self._keep(key, hit)
        return hit

    def _keep(self, key: tuple, ins: Instant) -> None:
        if len(self.cache) > 4:
            self.cache.clear()
        self.cache[key] = ins

    def compiled(self, mode: HybridMode):
        """The compiled right-hand side ``(P, codes, law)`` of ``mode`` for
        :func:`analytic.rk.solve`, or None where scipy's solve_ivp integrates: a shape
        whose support is Python's, a driver whose law changes with (t, y) or is
        Python's, or another ``SimOptions.method`` than DOP853."""
        law = self.driver.law()
        P = self.system.packed
        if law is None or self.options.method != "DOP853" or int(P[jit.P_KIND]) == jit.GENERIC:
            return None
        gm.check_vertices(self.system, mode.hyp)  # what every evaluate() checks first
        return P, mode.codes, law

    def integrate(self, mode, t0, t1, y, events=None):
        """One segment of flow in ``mode`` from (t0, y) to t1 with its events: compiled
        (:func:`analytic.rk.solve`) where the right-hand side compiles, else by scipy's
        solve_ivp; the same algorithm and settings either way."""
        model = self.compiled(mode)
        if model is None:
            return _integrate(functools.partial(self.rhs, mode), t0, t1, y, self.options, events)
        opts = self.options
        budget = None if self.salvaging else opts.max_nfev - self.nfev
        rows = [e.row() for e in events or ()]
        try:
            sol, self.last_t = rk.solve(
                model, t0, t1, y, opts.rtol, opts.atol, opts.max_step or math.inf,
                rows or None, budget,
            )  # fmt: skip
        except rk.EvaluationError as fail:
            self.nfev += fail.nfev
            self.last_t = fail.t_ok
            raise self._trouble(fail) from None
        self.nfev += sol.nfev
        return sol

    def _trouble(self, fail: rk.EvaluationError) -> Exception:
        """The error the Python right-hand side raises for a failed evaluation."""
        if fail.status == rk.NONFINITE:
            return _nonfinite(fail.t_bad)
        if fail.status == rk.WORK_LIMIT:
            self.nfev += 1  # the evaluation that would have gone over
            return _work_limit(self.options)
        try:
            gm.raise_status(fail.status, fail.buf, INSTANT.offset["err"])
        except TwofingerError as err:
            return err
        return RuntimeError(f"unknown evaluation status {fail.status}")  # pragma: no cover

    def rhs(self, m: HybridMode, t: float, y: np.ndarray) -> np.ndarray:
        """d/dt of the augmented state (y, W, D) in mode m."""
        self.nfev += 1
        if self.nfev > self.options.max_nfev and not self.salvaging:
            raise _work_limit(self.options)
        b = self.instant(m, t, y).buf
        self.last_t = t
        return np.array([y[2], y[3], b[_DDT], b[_DDT + 1], y[5], b[_DDPSI], b[_POW], b[_FRIC]])

    def flow(self, t: float, y: np.ndarray, mode: HybridMode) -> None:
        """Segment after segment from (t, y) in ``mode`` until the run ends."""
        while True:
            crossing = self._segment(t, y, mode)
            if crossing is None:
                return
            reset = self._reset(mode, crossing)
            if self._stops(crossing.t, reset):
                return
            t, mode = crossing.t, reset.mode
            y = np.concatenate([reset.y, crossing.y[INTEGRALS]])
            if t >= self.t_end:
                return

    def _segment(self, t: float, y: np.ndarray, mode: HybridMode) -> _Crossing | None:
        """Flow in ``mode`` from (t, y) up to the first guard crossing and keep the
        segment; None if the run ends in it (at the end time, or by a failure)."""
        gs = guards(self.system, mode)
        turns = [i for i, mk in enumerate(mode.modes) if mk.sliding]
        sol = self._solve(t, y, mode, gs, turns)
        if sol is None:
            return None
        crossing, t_stop = self._first_crossing(mode, gs, turns, sol, t)
        self.segments.append(Segment(t, t_stop, mode, sol.sol))
        return crossing

    def _solve(self, t, y, mode, gs, turns):
        """The flow over [t, t_end] (:meth:`integrate`) with the guards as terminal and
        the slip extrema as non-terminal events.  On a failure: the status, the flow so
        far kept, None."""
        events = [_GuardEvent(self, mode, g, t) for g in gs]
        events += [_TurnEvent(self, mode, i) for i in turns]
        try:
            sol = self.integrate(mode, t, self.t_end, y, events)
        except _TROUBLE as err:
            self.status = "failed"
            self.message = f"numerical trouble near t = {self.last_t:.6g} s: {err}"
            self.salvaging = True  # the partial flow may exceed the work limit once
            partial = self._partial_segment(t, y, self.last_t, mode)
            if partial is not None:
                self.segments.append(partial)
            return None
        if sol.status == -1:
            self.status = "failed"
            self.message = f"integrator failed near t = {sol.t[-1]:.6g} s: " + (sol.message)
            if sol.t[-1] > t:
                self.segments.append(Segment(t, float(sol.t[-1]), mode, sol.sol))
            return None
        return sol

    def _first_crossing(self, mode, gs, turns, sol, t0) -> tuple[_Crossing | None, float]:
        """The earliest crossing of the segment ``sol`` from t0 (None if it reached the
        end time) and the segment's end: a terminal guard event, or a grazing slip
        crossing (:func:`_grazing_crossing`) before it."""
        hits = [
            (float(te[0]), k, sol.y_events[k][0])
            for k, te in enumerate(sol.t_events[: len(gs)])
            if len(te)
        ]
        t_stop = min(h[0] for h in hits) if hits else float(sol.t[-1])
        graze = _grazing_crossing(
            self.system, self.driver, mode, gs, turns, sol, t0, t_stop, self.options
        )
        if graze is not None:
            hits, t_stop = [graze], graze[0]
        if not hits:
            return None, t_stop
        t_e, k, y_e = min(hits, key=lambda h: (h[0], h[1]))
        return _Crossing(t_e, gs[k], y_e, graze is not None), t_stop

    def _reset(self, mode: HybridMode, c: _Crossing) -> Reset:
        """The crossing's reset map (:func:`analytic.resets.resolve`), recorded as an Event."""
        g = c.guard
        opts = self.options
        reset = resolve(
            self.system, self.driver, mode, g, c.t, c.y[STATE], opts.slip_tol, opts.zeno_window
        )
        if c.grazing:
            reset = reset._replace(info={**reset.info, "grazing": True})
        after = reset.mode.label if reset.mode else None
        self.events.append(
            Event(c.t, reset.event, g.contact, g.name, mode.label, after, reset.message, reset.info)
        )
        return reset

    def _stops(self, t_e: float, reset: Reset) -> bool:
        """Whether the run ends at this event (no next mode, or Zeno); sets the status."""
        opts = self.options
        if reset.mode is None:
            self.status, self.message = "stopped", f"t = {t_e:.6g} s: {reset.message}"
            return True
        if len(self.events) >= opts.max_events:
            self.status, self.message = "zeno", f"{opts.max_events} events by t = {t_e:.6g} s"
            return True
        recent = [e for e in self.events if e.t > t_e - opts.zeno_window]
        if len(recent) >= opts.zeno_events:
            self.status = "zeno"
            self.message = (
                f"{len(recent)} events within {opts.zeno_window:g} s before t = "
                f"{t_e:.6g} s (chattering); last: {reset.message}"
            )
            return True
        return False

    def _partial_segment(self, t, y, t_fail, mode) -> Segment | None:
        """The flow up to shortly before a failure at t_fail, so the run keeps its
        partial trajectory (no events: the failure itself is what ends it)."""
        t_stop = t + 0.99 * (t_fail - t)
        if not t_stop > t:
            return None
        try:
            sol = self.integrate(mode, t, t_stop, y)
        except _TROUBLE:
            return None
        return Segment(t, float(sol.t[-1]), mode, sol.sol) if sol.status >= 0 else None


class _GuardEvent:
    """A guard of the segment's mode as a terminal scipy event.

    A reset leaves the state on the zeros of some guards of the new mode (the old
    vertex after an impact, the joint after a link transition), with signs that are
    rounding.  scipy only sees a crossing that starts on the closed side of zero, so
    at the segment's start a guard counts as on the side it crosses from: one that is
    crossed at once fires at once, not never.
    """

    terminal = True

    def __init__(self, run: _Run, mode: HybridMode, guard: Guard, t_start: float):
        self.run, self.mode, self.guard, self.t_start = run, mode, guard, t_start
        self.direction = guard.direction

    def __call__(self, t, y):
        return self.of(self.run.instant(self.mode, t, y), t)

    def row(self) -> list[float]:
        """The event for the compiled loop; it starts at the integration's start."""
        return self.guard.fn.event(self.direction, guard=True)

    def of(self, ins: Instant, t: float) -> float:
        """The guard's value at the instant ``ins`` at time t."""
        value = self.guard.fn(ins)
        return at_start(value, self.direction) if t == self.t_start else value


class _TurnEvent:
    """An extremum of sliding contact i's slip (its slip acceleration crossing zero as
    the slip turns away from zero), a non-terminal scipy event: σ = +1, the slip is
    negative and it turns back from zero where its rate falls."""

    terminal = False

    def __init__(self, run: _Run, mode: HybridMode, i: int):
        self.run, self.mode, self.witness = run, mode, slip_accel_witness(i)
        self.direction = -mode.modes[i].sigma

    def __call__(self, t, y):
        return self.witness(self.run.instant(self.mode, t, y))

    def row(self) -> list[float]:
        """The event for the compiled loop."""
        return self.witness.event(self.direction, guard=False)


class WorkLimitError(TwofingerError):
    """The run used more right-hand-side evaluations than ``SimOptions.max_nfev``."""


def _work_limit(options: SimOptions) -> WorkLimitError:
    return WorkLimitError(
        f"{options.max_nfev} right-hand-side evaluations reached (SimOptions.max_nfev)"
    )


def _nonfinite(t: float) -> FloatingPointError:
    return FloatingPointError(f"non-finite accelerations at t = {t:.6g} s")


_TROUBLE = (TwofingerError, FloatingPointError, np.linalg.LinAlgError)
_EPS = np.finfo(float).eps


def _grazing_crossing(system, driver, mode, gs, turns, sol, t0, t_stop, options):
    """The first slip zero crossing that the step-end sign test missed, as a hit
    (t, index of the slip guard, state (8,)), or None.

    At every extremum of a sliding contact's slip (the turn events of ``turns``) the
    slip is checked; past zero by more than ``slip_tol``, the crossing lies between
    the last step point on the sliding side and the extremum.
    """
    best = None
    for n, i in enumerate(turns):
        sigma = mode.modes[i].sigma
        k = next(k for k, g in enumerate(gs) if g.kind == "slip" and g.contact == i)

        def slip(tt, i=i):
            return float(evaluate(system, driver, mode, tt, sol.sol(tt)[STATE]).slip[i])

        for tx in sol.t_events[len(gs) + n]:
            if not (t0 < tx <= t_stop and sigma * slip(tx) > options.slip_tol):
                continue
            lo = next(
                (tt for tt in reversed(sol.sol.ts) if t0 <= tt < tx and sigma * slip(tt) < 0.0),
                None,
            )
            tc = t0 if lo is None else brentq(slip, lo, tx, xtol=1e-15, rtol=4 * _EPS)
            if best is None or tc < best[0]:
                best = (float(tc), k, sol.sol(tc))
            break
    return best


def _integrate(rhs, t0, t1, y, options, events=None):
    """One segment of continuous flow by scipy's solve_ivp with the run's integrator
    settings (dense output for :class:`HybridSolution`), where the right-hand side is
    Python's (:meth:`_Run.integrate`).  scipy.integrate is imported only then: it costs
    ~0.5 s and ~50 MB."""
    from scipy.integrate import solve_ivp

    return solve_ivp(
        rhs,
        (t0, t1),
        y,
        method=options.method,
        rtol=options.rtol,
        atol=options.atol,
        max_step=options.max_step or math.inf,
        events=events,
        dense_output=True,
    )


class _Hold:
    """A constant 'dense output' for a run that failed before its first step."""

    def __init__(self, y):
        self.y = np.asarray(y, dtype=float)

    def __call__(self, t):
        return self.y if np.ndim(t) == 0 else np.repeat(self.y[:, None], np.size(t), axis=1)


def _sample(run: _Run, verdicts: list) -> SimResult:
    """Fixed-rate samples plus every event time (the post-event state there)."""
    sol = HybridSolution(run.segments)
    t0, t1 = run.segments[0].t0, run.segments[-1].t1
    grid = np.arange(t0, t1, 1.0 / run.options.sample_rate)
    ts = np.unique(np.concatenate([grid, [t1], [e.t for e in run.events if e.t <= t1]]))
    ys = sol.augmented_at(ts)  # W and D ride along
    modes = sol.modes_at(ts)
    return SimResult(
        ts,
        ys[:, STATE].T,
        ys[:, WORK],
        ys[:, DISSIPATION],
        modes,
        run.events,
        run.status,
        run.message,
        run.nfev,
        sol,
        run.options,
        verdicts,
        run.driver,
    )
