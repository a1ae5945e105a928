"""The predictability horizon: how long the analytic model itself is robust to the
perturbations no harness can avoid (issue 23).

A torque-driven comparison hands MuJoCo the analytic run with three unavoidable
differences: μ is only known to its last digits, MuJoCo starts from the pre-loaded
state (the object moved by the pre-load's offset, µm), and in ``replay`` it is driven
by the analytic τ(t) tabulated at 1 kHz and interpolated, not by the exact τ(t).  A
small ensemble of *analytic* runs, each with one of these perturbations, measures how
far the analytic model moves under them: per signal, the ensemble's spread
s(t) = max over members of how far the member departs from the reference beyond the
difference it starts with (:func:`_departure`, in the signal's own error measure,
:data:`compare.schema.SIGNALS`).  The **horizon** of a signal is the onset of its
spread (:func:`compare.analyse.metrics.onset` at the signal's tolerance, held for
HOLD): before it, a MuJoCo run that leaves the tolerance disagrees with the
model; after it, no engine could be expected to follow, and the signal is
*unpredictable from then on*, not failed.

The members (each 20–60 ms; the linearly interpolated ``tau`` 0.5–2 s, its τ kinked at
every sample):

- ``mu+``, ``mu-``: μ × (1 ± MU_REL);
- ``start-c``: the object's start c_0 moved by the pre-load's offset δ (m; MuJoCo's
  measured one when given, else START_OFFSET towards the palm), the fingers placed on
  it by the inverse kinematics: the analytic model started where MuJoCo's object
  starts.  Its fingers then start off the reference's θ_0 by δ/r (MuJoCo's do not:
  its object sits δ deep in soft contacts instead), so each member's spread is how
  far it *departs* from the reference beyond the difference it starts with.
- ``replay`` only: the members are driven open loop by the table's τ(t) (a cubic
  spline through it, per segment between events), and ``tau`` by the table linearly
  interpolated, as MuJoCo is: the sampling's own effect.  In ``closed-loop`` the
  members run the θ-driven law (51)/(52) as the reference does.

Modes have horizons too (``mode1``, ``mode2``): the first time a member's contact
mode differs from the reference's for HOLD — the end of the window in which MuJoCo's
raw modes can be asked to agree.

A member that fails ends its spread: the horizon is at most its end (the run may be
at a guard a perturbation crosses).  Pure computation (no I/O).
"""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np

from analytic.control import TorqueDriver
from analytic.errors import TwofingerError
from analytic.planning import plan, run_task
from analytic.simulate import simulate
from analytic.tabulate import trajectory
from compare.analyse import metrics
from compare.run.analytic_run import AnalyticRun
from compare.run.modes import MODES
from compare.schema import SIGNAL, SIGNALS

#: Relative perturbation of μ (the issue's "μ ± 1e-3 relative"): μ is a measured
#: coefficient, known to a few digits at best.
MU_REL = 1e-3
#: The start's offset (m) when MuJoCo's pre-load has not measured one: the µm scale of
#: the contact depth at the torque drive's contact (docs/mujoco-settings.md).
START_OFFSET = 1e-5
#: An onset shorter than this is not one (as the comparison's ONSET_HOLD).
HOLD = 0.005  # s
#: The columns whose ensemble envelope the report and the recording draw.
ENVELOPE = ("theta1", "theta2", "psi", "cx", "cy", "f1m", "f2m")
MODE_COLUMNS = ("mode1", "mode2")


@dataclasses.dataclass
class Ensemble:
    """The ensemble of one analytic run.

    Attributes:
        t: the reference's sample times, s (the grid of ``spread``).
        mode: the comparison mode it was run for.
        members: per member, its perturbation, status and end time (s).
        spread: per signal, the spread on the reference's grid (NaN after a member's
            end).
        horizon: per signal, the spread's onset (s), or None: predictable throughout.
        envelope: per ENVELOPE column, (lo, hi) over the reference and the members.
        settings: what the members perturbed, with units.
        goal: the members' final goal errors (``c_error`` m, ``psi_error`` rad): the
            reference's, and the least and largest over the members that finished.
    """

    t: np.ndarray
    mode: str
    members: dict
    spread: dict
    horizon: dict
    envelope: dict
    settings: dict
    goal: dict

    def record(self) -> dict:
        """JSON-ready: members, horizons, settings, and each signal's largest spread
        before its horizon (the part of the run the model predicts)."""
        t = self.t
        out = {}
        for name, s in self.spread.items():
            h = self.horizon[name]
            w = np.isfinite(s) & (t < (np.inf if h is None else h))
            out[name] = float(np.max(s[w])) if w.any() else None
        return {
            "settings": self.settings,
            "members": self.members,
            "horizon_s": dict(self.horizon),
            "goal": self.goal,
            "spread_max_before_horizon": out,
        }


def _start_offset(offset) -> np.ndarray:
    """MuJoCo's pre-load offset (2,) m, or (0, −START_OFFSET) without one (towards the
    palm, as the pre-load's offsets are: paper-disk's (0, −54) µm)."""
    if offset is None:
        return np.array([0.0, -START_OFFSET])
    return np.asarray(offset, dtype=float).reshape(2)


def _table_torque(ref: AnalyticRun, linear: bool):
    """τ(t) of the reference's table: linearly interpolated (``linear``: what MuJoCo is
    given), or a cubic spline through it (an O(h⁴) copy of the exact τ(t) that does
    not make the integrator step at every sample's kink).  A jump at an event time is
    kept: the table holds both sides of it, and the spline is fitted per segment."""
    ts = np.asarray(ref.columns["t"], dtype=float)
    tau = np.stack([np.asarray(ref.columns[f"tau{n}"], dtype=float) for n in (1, 2)])
    if linear:
        return lambda t: np.array([np.interp(t, ts, tau[0]), np.interp(t, ts, tau[1])])
    # here, not at the top: only a replay ensemble fits a spline, and scipy.interpolate
    # as the first scipy package (it loads scipy's special, linalg, sparse, optimize)
    # cost every comparison ~0.3 s and ~45 MB to import
    from scipy.interpolate import CubicSpline

    cuts = np.r_[0, np.nonzero(np.diff(ts) <= 0)[0] + 1, ts.size]  # repeated event times
    pieces = []
    for a, b in itertools.pairwise(cuts):
        if b - a >= 2:
            pieces.append((ts[a], CubicSpline(ts[a:b], tau[:, a:b], axis=1)))
    starts = np.array([p[0] for p in pieces])

    def at(t):
        k = max(int(np.searchsorted(starts, t, side="right")) - 1, 0)
        return pieces[k][1](t)

    return at


def _member_runs(ref: AnalyticRun, mode: str, delta: np.ndarray):
    """(name, perturbation, system, task) of each member."""
    scn = ref.scenario
    sysm, task = scn.system, scn.task
    out = []
    for sign, name in ((1.0, "mu+"), (-1.0, "mu-")):
        s = dataclasses.replace(sysm, mu=sysm.mu * (1.0 + sign * MU_REL))
        out.append((name, {"mu_scale": 1.0 + sign * MU_REL}, s, task))
    c0 = tuple(float(x) for x in np.asarray(task.c0, dtype=float) + delta)
    moved = dataclasses.replace(task, c0=c0)
    out.append(("start-c", {"c0_offset_m": delta.tolist()}, sysm, moved))
    if MODES[mode].open_loop:
        out.append(("tau", {"tau": "the 1 kHz table, linearly interpolated"}, sysm, task))
    return out


def _run_member(ref: AnalyticRun, mode: str, name: str, system, task, t_end=None) -> dict:
    """One member's table, up to ``t_end`` (s; the reference's end by default); raises
    TwofingerError when it cannot start (its inverse kinematics or its first mode)."""
    res = ref.result
    t_span = (float(res.t[0]), float(res.t[-1]) if t_end is None else float(t_end))
    p = plan(system, task)
    if MODES[mode].open_loop:
        r = simulate(
            system,
            TorqueDriver(_table_torque(ref, linear=name == "tau")),
            p.y0,
            t_span,
            hyp=p.start.hyp,
            options=res.options,
        )
    else:
        short = dataclasses.replace(task, duration=t_span[1])
        _, r = run_task(system, short, res.options, the_plan=p)
    return {"cols": trajectory(system, r), "status": r.status, "t_end": float(r.t[-1])}


def _excluded(mode: str, member: str, signal: str) -> bool:
    """Whether a member's ``signal`` is left out of the spread: in the θ-driven law
    ((51)/(52): every mode but the open-loop one) θ(t) follows from θ_0 alone, so the start
    member's θ only shows its inverse kinematics' offset decaying — MuJoCo's fingers
    start on the reference's θ_0."""
    return not MODES[mode].open_loop and member == "start-c" and signal in ("theta1", "theta2")


def _departure(sig, ref: dict, tab: dict, size: float) -> np.ndarray:
    """|how far a member's ``sig`` departs from the reference's| — its difference less
    the difference it starts with (a member started elsewhere, as MuJoCo's object is,
    is not a divergence at t = 0; its growth is)."""
    if len(sig.columns) == 1:
        (x,) = sig.columns
        d = np.asarray(tab[x], float) - np.asarray(ref[x], float)
        return np.abs(d - d[0])
    x, y = sig.columns
    dx = np.asarray(tab[x], float) - np.asarray(ref[x], float)
    dy = np.asarray(tab[y], float) - np.asarray(ref[y], float)
    return np.hypot(dx - dx[0], dy - dy[0]) / size


def ensemble(ref: AnalyticRun, mode: str, offset=None) -> Ensemble:
    """The ensemble of ``ref`` for comparison ``mode`` (``replay`` drives the members
    by the table's τ(t); any other mode by the reference's own law).  ``offset``: the
    pre-load's offset of MuJoCo's start (m), whose size moves the start."""
    t = np.asarray(ref.columns["t"], dtype=float)
    size = ref.scenario.system.obj.size
    delta = _start_offset(offset)
    members, tables = {}, {}
    end = float(t[-1])
    for name, what, system, task in _member_runs(ref, mode, delta):
        # The members in order, each only as far as every earlier one reached: no
        # horizon lies beyond the first member's end (the table-τ member, whose τ has a
        # kink every sample, is the costly one and comes last).
        try:
            got = _run_member(ref, mode, name, system, task, end if end > t[0] else None)
        except TwofingerError as err:
            members[name] = {"perturbation": what, "status": f"failed: {err}", "t_end": None}
            continue
        members[name] = {"perturbation": what, "status": got["status"], "t_end": got["t_end"]}
        tables[name] = _on_grid(got["cols"], t)
        end = min(end, got["t_end"])
    sigs = [s for s in SIGNALS if all(c in ref.columns for c in s.columns)]
    spread, horizon = {}, {}
    failed_at = min(
        [float(t[0]) for m in members.values() if m["t_end"] is None]
        + [m["t_end"] for m in members.values() if m["t_end"] is not None]
        + [float(t[-1])]
    )
    for sig in sigs:
        if not tables:
            s = np.full(t.size, np.nan)
        else:
            errs = np.stack(
                [
                    _departure(sig, ref.columns, tab, size)
                    for name, tab in tables.items()
                    if not _excluded(mode, name, sig.name)
                ]
            )
            s = np.where(np.all(np.isfinite(errs), axis=0), np.max(errs, axis=0), np.nan)
        spread[sig.name] = s
        horizon[sig.name] = _horizon(t, s, SIGNAL[sig.name].tolerance, failed_at)
    for col in MODE_COLUMNS:  # 1 where a member's mode is not the reference's
        ref_mode = np.asarray(ref.columns[col]).astype(str)
        differs = [(tab[col] != ref_mode) & (tab[col] != "") for tab in tables.values()]
        s = np.max(np.stack(differs), axis=0).astype(float) if differs else np.zeros(t.size)
        horizon[col] = _horizon(t, s, 0.5, failed_at)
    env = {}
    for col in ENVELOPE:
        stack = np.stack(
            [np.asarray(ref.columns[col], float)] + [tab[col] for tab in tables.values()]
        )
        env[col] = (np.nanmin(stack, axis=0), np.nanmax(stack, axis=0))
    goal = _goal_spread(ref, tables)
    settings = {
        "mu_rel": MU_REL,
        "start_offset_m": delta.tolist(),
        "start_offset_source": "MuJoCo's pre-load" if offset is not None else "START_OFFSET",
        "drive": "table τ(t), interpolated"
        if MODES[mode].open_loop
        else "the θ-driven law (51)/(52)",
        "hold_s": HOLD,
    }
    return Ensemble(t, mode, members, spread, horizon, env, settings, goal)


def _goal_spread(ref: AnalyticRun, tables: dict) -> dict:
    """The goal errors |c − c_d| (m) and ψ − ψ_d (rad) at the end: the reference's and
    the range over the members that reached the end."""
    task = ref.scenario.task
    out = {}
    ends = [tab for tab in tables.values() if np.isfinite(tab["psi"][-1])]
    for key in ("c_error", "psi_error"):

        def err(cols, key=key):
            if key == "psi_error":
                return float(cols["psi"][-1] - task.psid)
            return float(np.hypot(cols["cx"][-1] - task.cd[0], cols["cy"][-1] - task.cd[1]))

        vals = [err(tab) for tab in ends]
        out[key] = {
            "analytic": err(ref.columns),
            "members_min": min(vals, default=None),
            "members_max": max(vals, default=None),
        }
    return out


def _horizon(t, spread, tol: float, failed_at: float) -> float | None:
    """The spread's onset at ``tol``; at most ``failed_at`` (a member's end before the
    run's) — None when neither happens."""
    ok = np.isfinite(spread) & (t <= failed_at)
    h = metrics.onset(t[ok], spread[ok], tol, hold=HOLD) if ok.sum() >= 2 else None
    if failed_at < float(t[-1]):
        h = failed_at if h is None else min(h, failed_at)
    return h


def _on_grid(cols: dict, t: np.ndarray) -> dict:
    """A member's numeric columns on the reference's grid (linear in between samples,
    NaN after its end)."""
    tm = np.asarray(cols["t"], dtype=float)
    inside = t <= tm[-1] + 1e-12
    prev = np.clip(np.searchsorted(tm, t, side="right") - 1, 0, tm.size - 1)
    out = {}
    for k, v in cols.items():
        v = np.asarray(v)
        if v.dtype.kind in "fi":
            out[k] = np.where(inside, np.interp(t, tm, v.astype(float)), np.nan)
        elif k in MODE_COLUMNS:  # the mode in force at each time (the last sample's)
            out[k] = np.where(inside, v[prev].astype(str), "")
    return out
