"""Convergence study: does MuJoCo approach the analytic solution as its contact gets
stiffer and its step smaller, at what rate, where is its floor — per comparison mode.

Each point is one MuJoCo run of the scenario's analytic reference (run once) under
settings varied one family at a time around the scenario's own — for the pad drive,
around the settings the comparison chooses for the task (compare.run.choice), so that
the study checks the choice: the timestep with the stiffest safe contact (solref time
constant t_c = 2·dt, and — for the pad drive — the pad mass the choice's mobility law
gives at that t_c), t_c at the base step, impratio, the cone, solimp's impedance, and
the pad mass.  Every point runs its settings as they are.  For each: the errors
before the first analytic event (:func:`compare.analyse.early.early_agreement`) and the
MuJoCo wall time.  Then a least-squares fit of the contact's t_c and impedance (and the
pad mass) to the analytic run (scipy.optimize.least_squares on log-parameters).

The rate is the slope of log error against log t_c over the timestep family; a floor is
a last halving that gains less than STALL.  Pure computation: the CLI writes the table
and the plot (``twofinger converge``).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time

import numpy as np

from compare.analyse.early import EARLY_TARGETS, TORQUE_HELD, early_agreement, holds
from compare.analyse.horizon import ensemble
from compare.run.analytic_run import AnalyticRun, event_records, first_change, run_analytic
from compare.run.choice import task_load
from compare.run.modes import MODES, PAD_MODE, STUDY_MODES
from compare.run.mujoco_run import mode_settings, run_mujoco
from compare.run.options import RunOptions
from compare.run.scenario import Scenario
from mujoco_model.compliance import (
    BUDGET,
    BUDGET_SHARE,
    mobile_pad_mass,
    predicted_errors,
)
from mujoco_model.contacts import ModeThresholds
from mujoco_model.plant import PlantError

#: The timestep family (s), each with t_c = 2·dt.
TIMESTEPS = (2e-4, 1e-4, 5e-5, 2.5e-5, 1.25e-5)
#: Contact time constants at the scenario's timestep, in multiples of it.
SOLREF_FACTORS = (2.0, 5.0, 10.0, 20.0)
IMPRATIOS = (1.0, 10.0, 100.0)
CONES = ("pyramidal", "elliptic")
#: solimp (dmin, dmax) variants around the default (0.99, 0.999).
IMPEDANCES = ((0.9, 0.95), (0.99, 0.999), (0.999, 0.9999))
#: Pad masses in multiples of the scenario's.
PAD_FACTORS = (0.3, 1.0, 2.0, 3.0)
#: The torque-driven modes' families (around the torque drive's choice for the task,
#: mujoco_model.compliance.torque_contact): contact time constants in multiples of the
#: chosen one at the base step, timesteps (s) at the chosen contact, solref damping
#: ratios.
TORQUE_TC_FACTORS = (0.2, 0.4, 0.6, 0.8, 1.25, 1.6)
TORQUE_TIMESTEPS = (5e-5, 2.5e-5, 1.25e-5)
DAMPING_RATIOS = (0.7, 1.0, 2.0)
#: The targets of a held contact and of agreement (:data:`EARLY_TARGETS`).
HELD = {
    k: EARLY_TARGETS[k] for k in ("no_force", "raw_mode_agreement", "max_f_m_over_analytic_peak")
}
TARGET = {k: EARLY_TARGETS[k] for k in ("c_m_max", "psi_rad_max")}
#: A halving of t_c that improves an error by less than this is a stall (a floor).
STALL = 0.2


@dataclasses.dataclass(frozen=True)
class Point:
    """One run of the study.

    Attributes:
        mode: comparison mode; family: which setting is varied; settings: the varied
        values; early: the early-window agreement (or None when MuJoCo failed);
        status: "finished" or the failure; wall_s: MuJoCo's wall time, s.
    """

    mode: str
    family: str
    settings: dict
    early: dict | None
    status: str
    wall_s: float

    def held(self) -> bool:
        """MuJoCo keeps the analytic contact state before the first event (HELD in
        the kinematic drives, TORQUE_HELD under torque drive)."""
        targets = HELD if MODES[self.mode].kinematic else TORQUE_HELD
        return self.early is not None and holds(self.early, targets)

    def meets(self) -> bool:
        return self.held() and all(self.early[k] <= v for k, v in TARGET.items())

    def error(self, key: str) -> float:
        return float("nan") if self.early is None else float(self.early.get(key, np.nan))


def variants(scn: Scenario, mode: str, load=None) -> list[tuple[str, dict]]:
    """(family, settings to replace) of the study's points for ``mode``, around
    ``scn``'s settings (for the pad drive: the automatic choice's,
    :func:`compare.run.choice.choose_settings`, and ``load`` its task's
    :class:`mujoco_model.compliance.TaskLoad`: the timestep family then takes the pad
    mass the choice's mobility law gives at each time constant)."""
    s = scn.mujoco
    tc0 = s.solref_contact[0]
    if not MODES[mode].kinematic:
        return _torque_variants(s)
    out = []
    for dt in TIMESTEPS:
        kw = {"timestep": dt, "solref_contact": (2 * dt, 1.0), "solref_coupling": (2 * dt, 1.0)}
        if MODES[mode].pads:
            if load is None:
                kw["pad_mass"] = s.pad_mass * (2 * dt) / tc0
            else:
                kw["pad_mass"] = mobile_pad_mass(dataclasses.replace(s, **kw), load)
        out.append(("timestep", kw))
    for f in SOLREF_FACTORS:
        if not math.isclose(f * s.timestep, tc0):
            out.append(("solref", {"solref_contact": (f * s.timestep, 1.0)}))
    out += [("impratio", {"impratio": v}) for v in IMPRATIOS if v != s.impratio]
    out += [("cone", {"cone": v}) for v in CONES if v != s.cone]
    for d0, d1 in IMPEDANCES:
        if (d0, d1) != tuple(s.solimp_contact[:2]):
            out.append(("solimp", {"solimp_contact": (d0, d1, *s.solimp_contact[2:])}))
    if MODES[mode].pads:
        out += [("pad", {"pad_mass": f * s.pad_mass}) for f in PAD_FACTORS if f != 1.0]
    return out


def _torque_variants(s) -> list[tuple[str, dict]]:
    """The torque-driven modes' points around the settings ``s``: t_c, the timestep
    (the coupling at 2·dt), the damping ratio, solimp's impedance, impratio, the cone."""
    tc0, damp0 = s.solref_contact
    safe = 2.0 * s.timestep  # MuJoCo's safe limit
    out = [("solref", {"solref_contact": (max(f * tc0, safe), damp0)}) for f in TORQUE_TC_FACTORS]
    for dt in TORQUE_TIMESTEPS:
        if not math.isclose(dt, s.timestep):
            kw = {"timestep": dt, "solref_coupling": (2 * dt, 1.0)}
            out.append(("timestep", kw | {"solref_contact": (max(tc0, 2 * dt), damp0)}))
    out += [
        ("damping", {"solref_contact": (tc0, z)})
        for z in DAMPING_RATIOS
        if not math.isclose(z, damp0)
    ]
    for d0, d1 in IMPEDANCES:
        if (d0, d1) != tuple(s.solimp_contact[:2]):
            out.append(("solimp", {"solimp_contact": (d0, d1, *s.solimp_contact[2:])}))
    out += [("impratio", {"impratio": v}) for v in IMPRATIOS if v != s.impratio]
    out += [("cone", {"cone": v}) for v in CONES if v != s.cone]
    return out


def run_point(
    ref: AnalyticRun, mode: str, family: str, kw: dict, base=None, mode_horizon=None
) -> Point:
    """One MuJoCo run of the reference under ``base``'s settings (the scenario's by
    default) with ``kw``, as they are (no automatic choice); ``mode_horizon``: the raw
    modes' window per contact (:func:`compare.analyse.early.early_agreement`)."""
    scn = base or ref.scenario
    side = dataclasses.replace(scn, mujoco=dataclasses.replace(scn.mujoco, **kw))
    t0 = time.perf_counter()
    try:
        mj, plant, _ = run_mujoco(ref, RunOptions(mode=mode, side=side), choose=False)
    except PlantError as err:
        return Point(mode, family, kw, None, f"failed: {err}", time.perf_counter() - t0)
    wall = time.perf_counter() - t0
    early = early_agreement(
        ref.columns,
        mj,
        event_records(ref.result),
        scn.system.mu,
        plant.thresholds.stick_speed,
        mode_horizon,
    )
    return Point(mode, family, kw, early, "finished", wall)


def rate(points: list[Point], key: str) -> dict:
    """Observed order of ``key`` in t_c over the timestep family (least-squares slope
    of log error on log t_c) and whether its last halving stalled."""
    pts = [p for p in points if p.family == "timestep" and np.isfinite(p.error(key))]
    pts.sort(key=lambda p: -p.settings["timestep"])
    if len(pts) < 2:
        return {"order": None, "stalled": None, "errors": []}
    tc = np.array([p.settings["solref_contact"][0] for p in pts])
    err = np.array([max(p.error(key), 1e-300) for p in pts])
    order = float(np.polyfit(np.log(tc), np.log(err), 1)[0])
    stalled = bool(err[-1] > (1 - STALL) * err[-2])
    return {"order": order, "stalled": stalled, "errors": err.tolist(), "tc": tc.tolist()}


#: The fit's residual scales: the acceptance targets, so that a residual of 1 is "at
#: the target" in each quantity.
FIT_SCALES = {"c": TARGET["c_m_max"], "psi": TARGET["psi_rad_max"], "f": 0.1}


def fit(ref: AnalyticRun, mode: str, max_nfev: int = 24, base=None) -> dict:
    """Least-squares fit of the contact's t_c and impedance d (= dmin = dmax; and the
    pad mass in the pad drive) to the analytic run: residuals Δc, Δψ, Δf_m of both
    contacts sampled every 5 ms before the first analytic event, each over its scale
    (FIT_SCALES), and one per sample where a MuJoCo contact carries no force while the
    analytic one does; parameters in logs (t_c ≥ 2·dt, 1 − d > 0).  A point where
    MuJoCo fails costs as if every residual were 10.  The fitted point is run once more
    and reported like a grid point.  ``base``: the scenario whose settings it starts
    from (the reference's by default)."""
    from scipy.optimize import least_squares

    base = base or ref.scenario
    s = base.mujoco
    t = np.asarray(ref.columns["t"])
    t1 = first_change(event_records(ref.result), t[-1])
    pick = np.nonzero((t >= t[0] + 0.005) & (t < t1))[0][::5]
    pads = MODES[mode].pads
    d0 = s.solimp_contact[0]
    x0 = [math.log(s.solref_contact[0] / (2 * s.timestep) - 1 + 1e-3), math.log(1 - d0)]
    if pads:
        x0.append(math.log(s.pad_mass))
    residuals = functools.partial(_fit_residuals, ref, mode, pick, base)
    r0 = residuals(np.array(x0))
    sol = least_squares(residuals, x0, diff_step=0.05, max_nfev=max_nfev, x_scale=1.0)
    point = run_point(ref, mode, "fit", _fit_settings(s, sol.x, pads), base)
    return {
        "start": _fit_settings(s, x0, pads),
        "fitted": _fit_settings(s, sol.x, pads),
        "fitted_point": dataclasses.asdict(point) | {"held": point.held(), "meets": point.meets()},
        "cost_start": float(0.5 * r0 @ r0),
        "cost": float(sol.cost),
        "nfev": int(sol.nfev),
        "message": str(sol.message),
        "samples": len(pick),
    }


def _fit_settings(s, x, pads: bool) -> dict:
    """The MujocoSettings fields of the fit's log parameters ``x`` (settings ``s``)."""
    kw = {
        "solref_contact": (2 * s.timestep * (1 + math.exp(x[0])), 1.0),
        "solimp_contact": (1 - math.exp(x[1]), 1 - math.exp(x[1]) / 10, *s.solimp_contact[2:]),
    }
    if pads:
        kw["pad_mass"] = math.exp(x[2])
    return kw


def _fit_residuals(ref: AnalyticRun, mode: str, pick, scn, x) -> np.ndarray:
    """The fit's residuals at ``x`` on the samples ``pick`` (see :func:`fit`), around
    ``scn``'s settings."""
    cols = ref.columns
    s = scn.mujoco
    side = dataclasses.replace(
        scn, mujoco=dataclasses.replace(s, **_fit_settings(s, x, MODES[mode].pads))
    )
    try:
        mj, _, _ = run_mujoco(ref, RunOptions(mode=mode, side=side), choose=False)
    except PlantError:
        return np.full(6 * len(pick), 10.0)
    r = [
        np.hypot(mj["cx"] - cols["cx"], mj["cy"] - cols["cy"])[pick] / FIT_SCALES["c"],
        (mj["psi"] - cols["psi"])[pick] / FIT_SCALES["psi"],
        (mj["f1m"] - cols["f1m"])[pick] / FIT_SCALES["f"],
        (mj["f2m"] - cols["f2m"])[pick] / FIT_SCALES["f"],
    ]
    # A contact that carries no force where the analytic one does is the failure the
    # fit must not trade for a smaller Δc: each such sample counts as a residual of
    # one (the HELD share of 1 % then costs about one target error).
    lost = [
        ((mj[f"mode{n}"] == "none") & (cols[f"mode{n}"] != "none"))[pick].astype(float)
        for n in (1, 2)
    ]
    return np.concatenate(r + lost)


def _bases(ref: AnalyticRun, modes) -> dict:
    """Per mode, the scenario whose settings its points vary, the record of how they
    were set (None where they are the scenario's own), the task's load (pad drive) and
    the raw modes' window per contact (torque-driven: the ensemble's mode horizons,
    :mod:`compare.analyse.horizon`).  The pad drive's settings are those the comparison
    would choose for the task (:func:`compare.run.choice.choose_settings`), the torque
    modes' the torque drive's contact (:func:`compare.run.mujoco_run.mode_settings`)."""
    out = {}
    for mode in modes:
        spec = MODES[mode]
        side, record = mode_settings(ref, ref.scenario.plant_side(), spec)
        load = task_load(ref) if spec.pads else None
        window = None
        if not spec.kinematic:
            h = ensemble(ref, mode).horizon
            window = (h["mode1"], h["mode2"])
        out[mode] = (side, record, load, window)
    return out


def study_steps(scn: Scenario, modes=STUDY_MODES, with_fit: bool = True) -> int:
    """How many times :func:`study` calls its ``progress``: a point per setting of
    each mode (:func:`variants` and the default) and the fit."""
    fits = with_fit and PAD_MODE in modes

    return sum(1 + len(variants(scn, mode)) for mode in modes) + int(fits)


def study(scn: Scenario, modes=STUDY_MODES, with_fit: bool = True, progress=None) -> dict:
    """The whole study of ``scn``: points per mode, rates, the fit, the recommendation.
    The pad drive's points vary the settings the comparison chooses for the task (its
    ``default`` point is that choice), so that the recommendation — the cheapest point
    that meets the targets — checks the choice (``automatic``: the choice, and whether
    the recommended timestep is the chosen one or one grid step away).

    ``progress(text)`` is called before each point (the CLI prints it).
    """
    t_start = time.perf_counter()
    ref = run_analytic(scn)
    say = progress or (lambda text: None)
    bases = _bases(ref, modes)
    points: list[Point] = []
    for mode in modes:
        base, _, load, window = bases[mode]
        for family, kw in [("default", {}), *variants(base, mode, load)]:
            say(f"{mode}: {family} {kw}")
            points.append(run_point(ref, mode, family, kw, base, window))
    rates = {  # the timestep family's t_c = 2·dt: the kinematic drives'
        mode: {
            k: rate([p for p in points if p.mode == mode], k) for k in ("c_m_max", "psi_rad_max")
        }
        for mode in modes
        if MODES[mode].kinematic
    }
    fitted = None
    if with_fit and PAD_MODE in modes:
        say(f"{PAD_MODE}: least-squares fit of the contact settings")
        fitted = fit(ref, PAD_MODE, base=bases[PAD_MODE][0])
    kin = bases.get(PAD_MODE, (scn, None, None, None))
    usable = aimed(kin[0], kin[2]) if kin[2] is not None else None
    recommended = recommend(points, kin[0].mujoco.timestep, usable)
    torque = {
        mode: recommend_torque(points, mode, bases[mode][0].mujoco)
        for mode in modes
        if not MODES[mode].kinematic
    }
    return {
        "scenario": scn.name,
        "reference": {
            "first_event_s": first_change(event_records(ref.result), ref.result.t[-1]),
            "analytic_wall_s": ref.wall_time,
        },
        "defaults": dataclasses.asdict(kin[0].mujoco),
        "automatic": _agreement(kin[1], kin[0].mujoco.timestep, recommended),
        "points": [dataclasses.asdict(p) | {"held": p.held(), "meets": p.meets()} for p in points],
        "rates": rates,
        "fit": fitted,
        "recommended": recommended,
        "torque": {
            mode: {
                "base": dataclasses.asdict(bases[mode][0].mujoco),
                "choice": bases[mode][1],
                "raw_mode_window_end_s": bases[mode][3],
                "recommended": rec,
            }
            for mode, rec in torque.items()
        },
        "thresholds": {
            "held": HELD,
            "torque_held": TORQUE_HELD,
            "target": TARGET,
            "stick_speed": ModeThresholds().stick_speed,
        },
        "wall_s": time.perf_counter() - t_start,
    }


def _agreement(record, dt: float, recommended) -> dict | None:
    """The automatic choice beside the study's recommendation: its record, and how
    many grid steps (halvings of the timestep) the recommended timestep lies from the
    chosen one (+: the recommendation is cheaper)."""
    if record is None:
        return None
    rec_dt = dt if recommended is None else recommended["settings"].get("timestep", dt)
    return {"choice": record, "grid_steps_to_recommended": round(math.log2(rec_dt / dt))}


def recommend(points: list[Point], dt0: float, usable=None) -> dict | None:
    """The pad drive's cheapest point (fewest steps per simulated second; among equals
    the default, else the smallest |Δc|) that holds the contact and meets both
    targets — and ``usable(point)`` (the choice's own criteria, :func:`aimed`) where
    given; else, of those that hold it at most twice the default's steps, the one with
    the smallest |Δc|.  Its settings (the base's with these replaced; ``{}``: the
    base's own) are what the study recommends.  ``dt0``: the base's timestep, s."""
    kin = [p for p in points if p.mode == PAD_MODE and p.early is not None]
    if not kin:
        return None
    default = next((p for p in kin if p.family == "default"), kin[0])

    def steps(p):  # steps per simulated second, by the point's timestep
        return 1.0 / p.settings.get("timestep", dt0)

    good = [p for p in kin if p.meets() and (usable is None or usable(p))]
    if good:
        cheapest = min(steps(p) for p in good)
        tied = [p for p in good if steps(p) == cheapest]
        # The default when it is among them (a 1 % difference in |Δc| between equally
        # cheap points is no reason to move); else the most accurate.
        best = default if default in tied else min(tied, key=lambda p: p.error("c_m_max"))
        why = "meets the targets" + ("" if usable is None else " at the choice's aim, stiff enough")
        return {"settings": best.settings, "family": best.family, "reason": why}
    held = [p for p in kin if p.held() and steps(p) <= 2.0 * steps(default)]
    if not held:
        return None
    best = min(held, key=lambda p: p.error("c_m_max"))
    return {
        "settings": best.settings,
        "family": best.family,
        "reason": "holds the contact at the smallest |Δc| within twice the default's steps",
    }


def recommend_torque(points: list[Point], mode: str, base) -> dict | None:
    """A torque-driven mode's recommendation: of its points that hold the contact
    (:data:`TORQUE_HELD`), the cheapest (fewest steps per simulated second), and among
    those the stiffest contact (the smallest t_c: the least depth), the default first
    among equals; None when no point holds it.  ``base``: the mode's settings."""
    pts = [p for p in points if p.mode == mode and p.held()]
    if not pts:
        return None

    def key(p):
        s = dataclasses.replace(base, **p.settings)
        return (s.timestep**-1, s.solref_contact[0], p.family != "default")

    best = min(pts, key=key)
    return {
        "settings": best.settings,
        "family": best.family,
        "reason": "the cheapest, then stiffest, point that holds the contact under torque drive",
    }


def aimed(base: Scenario, load):
    """The automatic choice's criteria on a measured point of the pad drive: its |Δc|
    and |Δψ| within BUDGET_SHARE of the targets, and a contact stiff enough that a
    force error of FORCE_ERROR_SHARE of the peak moves c by at most that share
    (:func:`mujoco_model.compliance.predicted_errors`)."""

    def usable(p: Point) -> bool:
        s = dataclasses.replace(base.mujoco, **p.settings)
        stiff = predicted_errors(s, load)["c_per_force_error_m"] <= BUDGET_SHARE * BUDGET["c_m"]
        return stiff and all(p.error(k) <= BUDGET_SHARE * v for k, v in TARGET.items())

    return usable
