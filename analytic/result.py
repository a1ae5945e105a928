"""The result of a hybrid run: its events, its segments of flow and their dense
output (:class:`HybridSolution`, in the manner of scipy's ``OdeSolution``), and the
sampled run (:class:`SimResult`, in the manner of scipy's ``OdeResult``)."""

from __future__ import annotations

import bisect
import dataclasses

import numpy as np

from analytic.hybrid import Driver, HybridMode
from analytic.options import SimOptions
from analytic.state import STATE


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
    sol: object  # scipy OdeSolution over [t0, t1], of the augmented state (y, W, D)


class HybridSolution:
    """The dense output of a whole hybrid run, in the manner of scipy's ``OdeSolution``.

    ``sol(t)``: the state y (6,) at a scalar time t, or the states (6, n) at the times
    t (n,) (in any order).  ``sol.mode_at(t)``: the hybrid mode at a scalar time t.

    At an event time t_e the segment that starts at t_e wins: state and mode are those
    after the reset (of the last segment starting at t_e, if several do).  A time
    before the run or after its end is held at the run's first or last instant.
    """

    def __init__(self, segments: list[Segment]):
        self.segments = segments
        self._starts = [seg.t0 for seg in segments]

    def segment(self, t: float) -> Segment:
        """The segment whose dense output serves the scalar time t."""
        return self.segments[max(bisect.bisect_right(self._starts, t) - 1, 0)]

    def augmented(self, t: float) -> np.ndarray:
        """(8,) the augmented state (y, W, D) at a scalar time t (:mod:`analytic.state`)."""
        seg = self.segment(t)
        return seg.sol(min(max(t, seg.t0), seg.t1))

    def mode_at(self, t: float) -> HybridMode:
        """The hybrid mode at a scalar time t."""
        return self.segment(t).mode

    def __call__(self, t) -> np.ndarray:
        if np.ndim(t) == 0:
            return self.augmented(t)[STATE]
        return self.augmented_at(t)[:, STATE].T

    def augmented_at(self, t) -> np.ndarray:
        """(n, 8) the augmented states at the times t (n,), one dense-output call per
        segment (at a time where segments meet, the one starting there)."""
        t = np.asarray(t, dtype=float)
        k = np.searchsorted(np.array(self._starts), t, side="right") - 1
        k = np.clip(k, 0, len(self.segments) - 1)
        out = np.empty((t.size, 8))
        for j in np.unique(k):
            sel, seg = k == j, self.segments[j]
            out[sel] = np.asarray(seg.sol(np.clip(t[sel], seg.t0, seg.t1))).T
        return out

    def modes_at(self, t) -> list[HybridMode]:
        """The hybrid modes at the times t (n,)."""
        k = np.searchsorted(np.array(self._starts), np.asarray(t, dtype=float), side="right") - 1
        modes = [seg.mode for seg in self.segments]
        return [modes[j] for j in np.clip(k, 0, len(self.segments) - 1).tolist()]


@dataclasses.dataclass
class SimResult:
    """The run, in the spirit of scipy's ``OdeResult``.

    Attributes:
        t: (n,) sample times (fixed rate plus every event time), s.
        y: (6, n) states (θ_1, θ_2, θ̇_1, θ̇_2, ψ, ψ̇) at ``t``, one column per
            sample, as scipy's ``OdeResult.y`` and ``sol(t)`` have them.
        work, dissipation: (n,) actuator work ∫τ·θ̇ and friction dissipation, J.
        modes: (n,) the hybrid mode of each sample (after the reset at an event time).
        events: every guard crossing, in order.
        status: ``"finished"`` (reached the end time), ``"stopped"`` (a terminal
            event: contact loss, end of a contact surface, …), ``"zeno"``, or
            ``"failed"`` (numerical trouble); ``success`` is True only for finished.
        message: what ended the run, with the time.
        nfev: number of right-hand-side evaluations.
        sol: the dense output at any time, :class:`HybridSolution`: ``sol(t)`` is the
            state, :meth:`mode_at` the mode (after the reset at an event time).
        segments: the continuous pieces with their dense outputs (``sol.segments``).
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
    sol: HybridSolution
    options: SimOptions
    initial_verdicts: list
    driver: Driver

    @property
    def segments(self) -> list[Segment]:
        return self.sol.segments

    def mode_at(self, t: float) -> HybridMode:
        """The hybrid mode at time t (after the reset at an event time)."""
        return self.sol.mode_at(t)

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
