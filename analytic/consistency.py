"""Whether a hybrid mode is consistent at an instant, and the initial mode of paper §V-B.

Consistency of a mode at an instant (used by the resets and by the initial-mode
selection of §V-B): every normal force pushes (f_im > 0); a sticking contact's force
lies inside the friction cone (|f_il| ≤ μ f_im); a sliding contact slides the way
its σ says — its slip is of sign −σ_i, or, when the slip is zero, its slip
*acceleration* is.  The exception is the onset of sliding at the cone's edge (the
cone reset): there the sticking and the sliding forces coincide, so the slip
acceleration vanishes (its sign is rounding) and the direction is that of f_il.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from analytic import tolerances as tol
from analytic.contact import Mode
from analytic.errors import SingularConfigurationError, TwofingerError
from analytic.geometry import Hypothesis
from analytic.hybrid import MODE_PAIRS, Driver, HybridMode, Instant, evaluate, evaluate_batch
from analytic.system import System


class InitialModeError(TwofingerError):
    """No, or more than one, contact-mode hypothesis is consistent at the start."""

    def __init__(self, message: str, verdicts=()):
        super().__init__(message)
        self.verdicts = tuple(verdicts)


@dataclasses.dataclass(frozen=True)
class Verdict:
    """Whether a mode pair is consistent at an instant, and why not."""

    modes: tuple[Mode, Mode]
    ok: bool
    reasons: tuple[str, ...]
    f_local: np.ndarray | None = None
    slip_accel: np.ndarray | None = None

    def text(self) -> str:
        names = ",".join(m.value for m in self.modes)
        return f"<{names}>: " + ("consistent" if self.ok else "; ".join(self.reasons))


def check_consistency(
    system: System,
    driver: Driver,
    mode: HybridMode,
    t: float,
    y,
    slip_tol: float,
    onset: int | None = None,
    ins: Instant | None = None,
) -> Verdict:
    """Is ``mode`` consistent at (t, y)?  See the module docstring for the rules.

    ``slip_tol`` (m/s) is the slip speed below which a contact counts as not slipping,
    so that its sliding direction is read from the slip acceleration.  ``onset``: a
    contact that starts sliding at its friction cone's edge; its slip acceleration is
    zero up to rounding there, so its direction is not read from it.  ``ins``: the
    evaluation of ``mode`` at (t, y), if made already.
    """
    if ins is None:
        try:
            ins = evaluate(system, driver, mode, t, y)
        except SingularConfigurationError as err:
            return Verdict(mode.modes, False, (str(err),))
    reasons = []
    mu = system.mu
    acc = ins.slip_accel
    scale = tol.CONSISTENCY * (np.abs(ins.f_local).max() + system.obj.m * np.linalg.norm(system.g))
    for i, m in enumerate(mode.modes):
        fl, fm = ins.f_local[i]
        if not fm > scale:
            reasons.append(f"contact {i + 1} would pull (f_{i + 1}m = {fm:.4g} N)")
        if mode.hyp.edges[i] is not None:
            ends = ins.ends[i]
            for end, v in zip(ends, (mode.hyp.vertices[i], mode.hyp.edges[i]), strict=True):
                if not end >= -scale:
                    reasons.append(
                        f"contact {i + 1}'s edge would pull at vertex {v} ({end:.4g} N): "
                        f"its centre of pressure lies off the edge"
                    )
        if m == Mode.STICK:
            if abs(fl) > mu * fm + scale:
                reasons.append(
                    f"contact {i + 1} sticks outside the cone (|f_l| = {abs(fl):.4g} N > "
                    f"μ f_m = {mu * fm:.4g} N)"
                )
        else:
            direction = -m.sigma  # σ = +1: the object point moves against l̂
            if abs(ins.slip[i]) > slip_tol:
                if np.sign(ins.slip[i]) != direction:
                    reasons.append(f"contact {i + 1} slips the other way ({ins.slip[i]:.3g} m/s)")
            elif i != onset and not acc[i] * direction > 0.0:
                reasons.append(
                    f"contact {i + 1} would not start sliding that way (slip acceleration "
                    f"{acc[i]:.4g} m/s²)"
                )
    return Verdict(mode.modes, not reasons, tuple(reasons), ins.f_local, acc)


def select_initial_mode(
    system: System, driver: Driver, hyp: Hypothesis, t: float, y, slip_tol: float
) -> tuple[HybridMode, list[Verdict]]:
    """The unique consistent mode pair at (t, y) (paper §V-B: "hypothesize three
    possibilities"; with both sliding directions there are eight).

    Raises:
        InitialModeError: none or several are consistent; lists every verdict.
    """
    modes = [HybridMode(mp, hyp) for mp in MODE_PAIRS]
    instants = _evaluated(system, driver, modes, t, y)
    verdicts = [
        check_consistency(system, driver, m, t, y, slip_tol, ins=ins)
        for m, ins in zip(modes, instants, strict=True)
    ]
    good = [v for v in verdicts if v.ok]
    if len(good) != 1:
        listing = "\n  ".join(v.text() for v in verdicts)
        what = "no" if not good else f"{len(good)}"
        raise InitialModeError(
            f"{what} consistent initial contact modes at t = {t:g} s:\n  {listing}", verdicts
        )
    return HybridMode(good[0].modes, hyp), verdicts


def _evaluated(system: System, driver: Driver, modes: list, t: float, y) -> list:
    """Each mode's evaluation at (t, y) in one compiled pass (:func:`evaluate_batch`),
    or Nones where that pass cannot serve (a mode the batch refuses, or one whose
    evaluation fails: :func:`check_consistency` then evaluates each and says why)."""
    y = np.asarray(y, dtype=float)
    try:
        rows = evaluate_batch(
            system, driver, modes, np.full(len(modes), t), np.tile(y, (len(modes), 1))
        )
    except (TwofingerError, ValueError, IndexError):
        return [None] * len(modes)
    return [Instant(t, y, m, row) for m, row in zip(modes, rows, strict=True)]
