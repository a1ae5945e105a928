"""The analytic hybrid simulation, paper §V-B and §VII: contact modes over time.

Two drivers move the fingers:

- :class:`PDDriver` — the θ-driven run of §VII: θ follows the error dynamics (51)/(52),
  ``θ̈ = −K_v θ̇ − K_p (θ − θ_d)``; the torques are the PD law (50),
  ``τ = 𝓜 θ̈ + 𝒞 + 𝒩`` of the current mode;
- :class:`TorqueDriver` — the forward-dynamics run: given τ(t), ``θ̈ = 𝓜⁻¹(τ − 𝒞 − 𝒩)``
  (48) — the check that the computed torques reproduce θ(t).

In both the object's ψ̈ comes from the contact forces of the mode
(:func:`analytic.contact.force_map`; while one contact sticks it is the rolling
kinematics (31), which keeps that contact's slip at zero), and c from eq. (7).

The state is ``y = (θ_1, θ_2, θ̇_1, θ̇_2, ψ, ψ̇)``, integrated by
:func:`scipy.integrate.solve_ivp` with the mode's guards (:mod:`analytic.hybrid`) as
terminal events; each crossing is resolved by its reset map and the integration
restarts.  Two more integrals ride along for the energy balance: the actuator work
``W = ∫ τ·θ̇ dt`` and the friction dissipation ``D = ∫ −Σ f_il slip_i dt``.

Chattering and Zeno behaviour: guards are direction-aware, so a sliding contact
restarted at zero slip (after a reversal) does not re-trigger; a sticking contact
starts strictly inside the cone.  At the start of a segment a guard counts as on
the side it crosses from, so one that the reset leaves at zero and that crosses at
once (the old vertex, when an impact reverses the object's rotation on the link)
fires at once rather than being missed.  A slip that crosses zero and turns back
within one integrator step is invisible to scipy's step-end sign test; so every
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

import dataclasses
import math
from collections.abc import Callable

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from analytic.contact import slip_acceleration
from analytic.dynamics import HandDynamics, kinetic, potential
from analytic.errors import ParameterError, TwofingerError
from analytic.geometry import Hypothesis, check_validity
from analytic.hybrid import (
    Driver,
    HybridMode,
    Instant,
    evaluate,
    guards,
    object_energy,
    resolve,
    select_initial_mode,
)
from analytic.params import spec, validate_fields
from analytic.system import System


@dataclasses.dataclass(frozen=True)
class SimOptions:
    """Integrator and hybrid-system settings (all recorded with every run)."""

    method: str = "DOP853"
    rtol: float = spec(1e-10, unit="-", lo=1e-14, hi=1e-3, source="default")
    atol: float = spec(1e-12, unit="state units", lo=1e-16, hi=1e-3, source="default")
    max_step: float | None = spec(
        None, unit="s", lo=0.0, lo_open=True, source="default: None, no limit"
    )
    slip_tol: float = spec(
        1e-9,
        unit="m/s",
        lo=0.0,
        source="below this slip speed a contact is not slipping; its direction then comes "
        "from the slip acceleration (event location leaves |slip| ~ 1e-12 m/s)",
    )
    zeno_window: float = spec(1e-6, unit="s", lo=0.0, lo_open=True, source="default")
    zeno_events: int = spec(8, unit="events", lo=2, source="default")
    max_events: int = spec(500, unit="events", lo=1, source="default")
    sample_rate: float = spec(1000.0, unit="Hz", lo=0.0, lo_open=True, source="default")
    max_nfev: int = spec(
        200_000,
        unit="evaluations",
        lo=1,
        source="default: a cap on integrator work (a jamming run's forces can grow without "
        "bound while its steps shrink); paper-disk needs ~400",
    )

    def __post_init__(self):
        validate_fields(self)
        for name in ("zeno_events", "max_events", "max_nfev"):
            object.__setattr__(self, name, int(getattr(self, name)))


class PDDriver(Driver):
    """θ̈ from the error dynamics (51)/(52); τ by the PD law (50) of the current mode."""

    def __init__(self, theta_d, kp, kv):
        self.theta_d = np.asarray(theta_d, dtype=float)
        self.Kp = np.asarray(kp, dtype=float) * (np.eye(2) if np.ndim(kp) == 0 else 1.0)
        self.Kv = np.asarray(kv, dtype=float) * (np.eye(2) if np.ndim(kv) == 0 else 1.0)

    def accelerations(self, t, y, dyn):
        """θ̈ of (51)/(52); ``y`` is one state (6,) or states as columns (6, n)."""
        y = np.asarray(y)
        theta_d = self.theta_d.reshape((2,) + (1,) * (y.ndim - 1))
        return -self.Kv @ y[2:4] - self.Kp @ (y[:2] - theta_d)


class TorqueDriver(Driver):
    """Given joint torques τ(t) (N m): the forward dynamics of (48)."""

    def __init__(self, tau: Callable[[float], np.ndarray]):
        self.tau = tau

    def accelerations(self, t, y, dyn: HandDynamics):
        return dyn.acceleration(self.tau(t))

    def torques(self, t, y, dyn, ddtheta):
        return np.asarray(self.tau(t), dtype=float)


@dataclasses.dataclass(frozen=True)
class Event:
    """One guard crossing: when, what, which contact, modes before and after."""

    t: float
    kind: str  # stick, reverse, slip, impact, link-transition, contact-loss, ...
    contact: int | None  # 0 or 1, None for the configuration
    guard: str
    before: str
    after: str | None
    message: str
    info: dict


@dataclasses.dataclass
class Segment:
    """One interval of continuous flow in one hybrid mode."""

    t0: float
    t1: float
    mode: HybridMode
    sol: object  # scipy OdeSolution over [t0, t1]


@dataclasses.dataclass
class SimResult:
    """The run, in the spirit of scipy's ``OdeResult``.

    Attributes:
        t: (n,) sample times (fixed rate plus every event time), s.
        y: (n, 6) states (θ_1, θ_2, θ̇_1, θ̇_2, ψ, ψ̇) at ``t``.
        work, dissipation: (n,) actuator work ∫τ·θ̇ and friction dissipation, J.
        modes: (n,) the hybrid mode of each sample (after the reset at an event time).
        events: every guard crossing, in order.
        status: ``"finished"`` (reached the end time), ``"stopped"`` (a terminal
            event: contact loss, end of a contact surface, …), ``"zeno"``, or
            ``"failed"`` (numerical trouble); ``success`` is True only for finished.
        message: what ended the run, with the time.
        nfev: number of right-hand-side evaluations.
        segments: the continuous pieces with their dense outputs.
        options: the settings used.
    """

    t: np.ndarray
    y: np.ndarray
    work: np.ndarray
    dissipation: np.ndarray
    modes: list
    events: list
    status: str
    message: str
    nfev: int
    segments: list
    options: SimOptions
    initial_verdicts: list
    driver: Driver

    @property
    def success(self) -> bool:
        return self.status == "finished"

    @property
    def t_events(self) -> np.ndarray:
        return np.array([e.t for e in self.events])

    @property
    def impact_loss(self) -> np.ndarray:
        """(n,) kinetic energy lost in impacts up to each sample, J."""
        out = np.zeros(len(self.t))
        for e in self.events:
            if "energy_lost" in e.info:
                out[self.t >= e.t] += e.info["energy_lost"]
        return out


def _state_energy(system: System, ins: Instant) -> float:
    y = ins.y
    fingers = kinetic(system.hand, y[:2], y[2:4]) + potential(system.hand, y[:2], system.g)
    return float(np.sum(fingers)) + object_energy(system, ins.geom, y[[2, 3, 5]])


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
    y0 = np.asarray(y0, dtype=float)
    if y0.shape != (6,) or not np.all(np.isfinite(y0)):
        raise ParameterError(f"y0 must be 6 finite numbers (θ, θ̇, ψ, ψ̇), got {y0.tolist()}")
    t0, t_end = map(float, t_span)
    if not t_end > t0:
        raise ParameterError(f"t_span must be increasing, got {t_span}")
    verdicts = []
    if mode is None:
        if hyp is None:
            raise ParameterError("simulate needs the initial hypothesis (hyp) or mode")
        mode, verdicts = select_initial_mode(system, driver, hyp, t0, y0, options.slip_tol)
    first = evaluate(system, driver, mode, t0, y0)
    validity = check_validity(system, first.geom)
    if not validity.ok:
        from analytic.errors import ContactValidityError

        raise ContactValidityError("invalid initial contact: " + "; ".join(validity.problems))

    cache: dict = {}
    nfev = 0

    def instant(m: HybridMode, t: float, y: np.ndarray) -> Instant:
        key = (t, y[:6].tobytes(), m)
        hit = cache.get(key)
        if hit is None:
            hit = evaluate(system, driver, m, t, y[:6])
            if not (np.all(np.isfinite(hit.ddtheta)) and math.isfinite(hit.ddpsi)):
                raise FloatingPointError(f"non-finite accelerations at t = {t:.6g} s")
            if len(cache) > 4:
                cache.clear()
            cache[key] = hit
        return hit

    segments, events = [], []
    status, message = "finished", f"reached t = {t_end:g} s"
    t, y, mode_now = t0, np.concatenate([y0, [0.0, 0.0]]), mode
    last_t = [t0]
    salvaging = [False]
    while True:
        gs = guards(system, mode_now)
        turns = [i for i, mk in enumerate(mode_now.modes) if mk.sliding]

        def rhs(tt, yy, m=mode_now):
            nonlocal nfev
            nfev += 1
            if nfev > options.max_nfev and not salvaging[0]:
                raise WorkLimitError(
                    f"{options.max_nfev} right-hand-side evaluations reached (SimOptions.max_nfev)"
                )
            ins = instant(m, tt, yy)
            last_t[0] = tt
            dth = yy[2:4]
            return np.array(
                [
                    dth[0],
                    dth[1],
                    ins.ddtheta[0],
                    ins.ddtheta[1],
                    yy[5],
                    ins.ddpsi,
                    float(ins.tau @ dth),
                    -float(ins.f_local[:, 0] @ ins.slip),
                ]
            )

        def make_event(g, m=mode_now, t_start=t):
            # A reset leaves the state on the zeros of some guards of the new mode (the
            # old vertex after an impact, the joint after a link transition), with signs
            # that are rounding.  scipy only sees a crossing that starts on the closed
            # side of zero, so at the segment's start a guard counts as on the side it
            # crosses from: one that is crossed at once fires at once, not never.
            def fn(tt, yy):
                value = g.fn(instant(m, tt, yy))
                if tt == t_start and g.direction:
                    value = min(value, 0.0) if g.direction > 0 else max(value, 0.0)
                return value

            fn.terminal, fn.direction = True, g.direction
            return fn

        def make_turn(i, m=mode_now):
            # σ = +1: the slip is negative; it turns back from zero where its rate falls.
            def fn(tt, yy):
                ins = instant(m, tt, yy)
                return slip_acceleration(ins.geom, yy[[2, 3, 5]], ins.ddtheta, ins.ddpsi)[i]

            fn.terminal, fn.direction = False, -m.modes[i].sigma
            return fn

        try:
            sol = _integrate(
                rhs,
                t,
                t_end,
                y,
                options,
                [make_event(g) for g in gs] + [make_turn(i) for i in turns],
            )
        except _TROUBLE as err:
            status = "failed"
            message = f"numerical trouble near t = {last_t[0]:.6g} s: {err}"
            salvaging[0] = True  # the partial flow may exceed the work limit once
            partial = _partial_segment(rhs, t, y, last_t[0], mode_now, options)
            if partial is not None:
                segments.append(partial)
            break
        if sol.status == -1:
            status, message = (
                "failed",
                f"integrator failed near t = {sol.t[-1]:.6g} s: " + (sol.message),
            )
            if sol.t[-1] > t:
                segments.append(Segment(t, float(sol.t[-1]), mode_now, sol.sol))
            break
        hits = [
            (float(te[0]), k, sol.y_events[k][0])
            for k, te in enumerate(sol.t_events[: len(gs)])
            if len(te)
        ]
        t_stop = min(h[0] for h in hits) if hits else float(sol.t[-1])
        graze = _grazing_crossing(system, driver, mode_now, gs, turns, sol, t, t_stop, options)
        if graze is not None:
            hits, t_stop = [graze], graze[0]
        segments.append(Segment(t, t_stop, mode_now, sol.sol))
        if not hits:
            break
        t_e, k, y_e = min(hits, key=lambda h: (h[0], h[1]))
        g = gs[k]
        reset = resolve(system, driver, mode_now, g, t_e, y_e[:6], options.slip_tol)
        if graze is not None:
            reset = reset._replace(info={**reset.info, "grazing": True})
        events.append(
            Event(
                t_e,
                reset.event,
                g.contact,
                g.name,
                mode_now.label,
                reset.mode.label if reset.mode else None,
                reset.message,
                reset.info,
            )
        )
        if reset.mode is None:
            status, message = "stopped", f"t = {t_e:.6g} s: {reset.message}"
            break
        if len(events) >= options.max_events:
            status, message = "zeno", f"{options.max_events} events by t = {t_e:.6g} s"
            break
        recent = [e for e in events if e.t > t_e - options.zeno_window]
        if len(recent) >= options.zeno_events:
            status = "zeno"
            message = (
                f"{len(recent)} events within {options.zeno_window:g} s before t = "
                f"{t_e:.6g} s (chattering); last: {reset.message}"
            )
            break
        t, mode_now = t_e, reset.mode
        y = np.concatenate([reset.y, y_e[6:]])
        if t >= t_end:
            break

    if not segments:  # failed at once: the table holds the initial state only
        segments.append(Segment(t0, t0, mode, _Hold(np.concatenate([y0, [0.0, 0.0]]))))
    return _sample(segments, events, status, message, nfev, options, verdicts, driver)


class WorkLimitError(TwofingerError):
    """The run used more right-hand-side evaluations than ``SimOptions.max_nfev``."""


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
            return float(evaluate(system, driver, mode, tt, sol.sol(tt)[:6]).slip[i])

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
    """One segment of continuous flow with the run's integrator settings (dense output
    for :func:`state_at`)."""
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


def _partial_segment(rhs, t, y, t_fail, mode, options) -> Segment | None:
    """The flow up to shortly before a failure at t_fail, so the run keeps its partial
    trajectory (no events: the failure itself is what ends it)."""
    t_stop = t + 0.99 * (t_fail - t)
    if not t_stop > t:
        return None
    try:
        sol = _integrate(rhs, t, t_stop, y, options)
    except _TROUBLE:
        return None
    return Segment(t, float(sol.t[-1]), mode, sol.sol) if sol.success else None


class _Hold:
    """A constant 'dense output' for a run that failed before its first step."""

    def __init__(self, y):
        self.y = np.asarray(y, dtype=float)

    def __call__(self, t):
        return self.y


def _sample(segments, events, status, message, nfev, options, verdicts, driver):
    """Fixed-rate samples plus every event time (the post-event state there)."""
    t0, t1 = segments[0].t0, segments[-1].t1
    grid = np.arange(t0, t1, 1.0 / options.sample_rate)
    ts = np.unique(np.concatenate([grid, [t1], [e.t for e in events if e.t <= t1]]))
    ys, modes = [], []
    k = 0
    for tt in ts:
        while k + 1 < len(segments) and tt >= segments[k + 1].t0:
            k += 1
        seg = segments[k]
        ys.append(seg.sol(min(max(tt, seg.t0), seg.t1)))  # W and D ride along
        modes.append(seg.mode)
    ys = np.array(ys)
    # At an event time the dense output of the new segment starts from the reset state.
    return SimResult(
        ts,
        ys[:, :6],
        ys[:, 6],
        ys[:, 7],
        modes,
        events,
        status,
        message,
        nfev,
        segments,
        options,
        verdicts,
        driver,
    )


def state_at(result: SimResult, t: float) -> tuple[np.ndarray, HybridMode]:
    """The state (6,) and hybrid mode at time t, from the dense outputs (after a reset
    at an event time)."""
    segs = result.segments
    k = 0
    while k + 1 < len(segs) and t >= segs[k + 1].t0:
        k += 1
    seg = segs[k]
    return seg.sol(min(max(t, seg.t0), seg.t1))[:6], seg.mode


def states_at(result: SimResult, t) -> np.ndarray:
    """The states (n, 6) at the sorted times ``t`` (n,): :func:`state_at` evaluated one
    dense output per segment at once."""
    t = np.asarray(t, dtype=float)
    segs = result.segments
    starts = np.array([seg.t0 for seg in segs])
    k = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(segs) - 1)
    out = np.empty((t.size, 6))
    for j in np.unique(k):
        sel, seg = k == j, segs[j]
        out[sel] = seg.sol(np.clip(t[sel], seg.t0, seg.t1))[:6].T
    return out


def recorded_torque(system: System, result: SimResult) -> Callable[[float], np.ndarray]:
    """τ(t) of a run as a function of time (N m), evaluated from its dense output in
    the mode of the time — to drive a :class:`TorqueDriver` with a θ-driven run's
    torques (the forward-dynamics consistency check)."""

    def tau(t: float) -> np.ndarray:
        y, mode = state_at(result, t)
        return evaluate(system, result.driver, mode, t, y).tau

    return tau


def trajectory(system: System, result: SimResult) -> dict[str, np.ndarray]:
    """The run as named columns (one row per sample), evaluated in each sample's mode.

    Columns: ``t, theta1, theta2, dtheta1, dtheta2, psi, dpsi, cx, cy, vx, vy`` (SI
    units), ``mode1, mode2`` (stick / slide+ / slide-), ``link1, link2`` (upper /
    lower), ``vertex1, vertex2`` (polygon vertex, −1 for smooth shapes), ``p1x … p2y``
    (contact points), ``d1, d2``, ``f1l, f1m, f2l, f2m`` (contact forces on the object
    in the link frames), ``slip1, slip2``, ``tau1, tau2``, ``ddtheta1, ddtheta2,
    ddpsi``, and the energy balance ``energy, work, dissipation, impact_loss,
    energy_residual`` (J).
    """
    rows = [
        evaluate(system, result.driver, m, t, y)
        for t, y, m in zip(result.t, result.y, result.modes, strict=True)
    ]
    E = np.array([_state_energy(system, r) for r in rows])
    loss = result.impact_loss
    y = result.y
    col = {"t": result.t}
    for k, name in enumerate(("theta1", "theta2", "dtheta1", "dtheta2", "psi", "dpsi")):
        col[name] = y[:, k]
    stack = {
        "c": np.array([r.geom.c for r in rows]),
        "v": np.array([r.v for r in rows]),
        "p": np.array([r.geom.p for r in rows]),
        "f": np.array([r.f_local for r in rows]),
    }
    col["cx"], col["cy"] = stack["c"].T
    col["vx"], col["vy"] = stack["v"].T
    for i in (0, 1):
        n = i + 1
        col[f"mode{n}"] = np.array([r.mode.modes[i].value for r in rows])
        col[f"link{n}"] = np.array([r.mode.hyp.links[i].label for r in rows])
        col[f"vertex{n}"] = np.array(
            [-1 if r.mode.hyp.vertices[i] is None else r.mode.hyp.vertices[i] for r in rows]
        )
        col[f"p{n}x"], col[f"p{n}y"] = stack["p"][:, i].T
        col[f"d{n}"] = np.array([r.geom.d[i] for r in rows])
        col[f"f{n}l"], col[f"f{n}m"] = stack["f"][:, i].T
        col[f"slip{n}"] = np.array([r.slip[i] for r in rows])
        col[f"tau{n}"] = np.array([r.tau[i] for r in rows])
        col[f"ddtheta{n}"] = np.array([r.ddtheta[i] for r in rows])
    col["ddpsi"] = np.array([r.ddpsi for r in rows])
    col["energy"] = E
    col["work"] = result.work
    col["dissipation"] = result.dissipation
    col["impact_loss"] = loss
    col["energy_residual"] = result.work - (E - E[0]) - result.dissipation - loss
    return col
