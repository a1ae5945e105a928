"""A comparison run: one scenario through the analytic model and MuJoCo, and where and
why they part (issue 5).  ``compare(scenario, options)`` returns the two tables and a
JSON-ready summary; I/O is left to the CLI.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from analytic.errors import ParameterError, TwofingerError
from compare import io, schema
from compare.analyse import explain, horizon
from compare.analyse.divergence import ONSET_HOLD, divergence, error_series
from compare.analyse.early import (
    TORQUE_HELD,
    early_agreement,
    holds,
    landing_agreement,
    meets_targets,
)
from compare.run import engines
from compare.run.analytic_run import (
    AnalyticRun,
    event_records,
    first_change,
    resolved_parameters,
    run_analytic,
)
from compare.run.mujoco_run import MujocoRunError, local_errors, loop_perturbation, run_mujoco
from compare.run.options import RunOptions
from compare.run.scenario import Scenario
from compare.schema import POSE, SIGNAL
from mujoco_model.contacts import smooth_modes

#: Local one-step error: MuJoCo re-seeded from the analytic state every interval and
#: driven by the analytic τ for one interval (model mismatch without accumulated drift).
LOCAL_INTERVAL = 0.01  # s


#: Relative step of the ∂ψ/∂μ difference: ψ's response is smooth in μ while the modes
#: stay; 1e-4 keeps the truncation (∝ step) below 1e-4 relative and the rounding (DOP853
#: at rtol 1e-10, ∝ 1/step) below 1e-6 relative.
DMU_REL = 1e-4


def psi_sensitivity(ref: AnalyticRun) -> np.ndarray:
    """∂ψ/∂μ (rad) of the analytic run on its grid, by a second run at μ(1 + DMU_REL);
    NaN from the first event of either run on (the difference is only the derivative
    while both runs are in the same modes)."""
    scn = ref.scenario
    if scn.system.mu == 0:
        return np.full(len(ref.columns["t"]), np.nan)
    dmu = DMU_REL * scn.system.mu
    other = dataclasses.replace(scn, system=dataclasses.replace(scn.system, mu=scn.system.mu + dmu))
    t = np.asarray(ref.columns["t"])
    try:
        run = run_analytic(other)
    except TwofingerError:
        return np.full(len(t), np.nan)
    t1 = min(
        first_change(event_records(ref.result), t[-1]),
        first_change(event_records(run.result), run.columns["t"][-1]),
    )
    d = explain.psi_sensitivity(
        ref.columns["psi"], np.interp(t, run.columns["t"], run.columns["psi"]), dmu
    )
    return np.where(t < t1, d, np.nan)


def residuals(a: dict, b: dict, name: str = "mujoco") -> dict:
    """Physics-law residuals of both sides over the run (their maxima), under
    ``"analytic"`` and the engine's ``name``.

    The engine: penetration, friction-cone violation, normal force carried at positive
    distance, coupling residual q_lower − ε q_upper.  Analytic: the energy balance
    (work − ΔE − dissipation − impact losses) and the least normal force (a pulling
    contact would be negative — the simulator stops before).
    """

    def mx(name):
        return float(np.nanmax(np.abs(np.asarray(b[name], dtype=float))))

    return {
        name: {
            "penetration_m": max(mx("penetration1"), mx("penetration2")),
            "cone_violation_N": max(mx("cone_violation1"), mx("cone_violation2")),
            "force_at_distance_N": max(mx("force_at_distance1"), mx("force_at_distance2")),
            "coupling_rad": max(mx("coupling1"), mx("coupling2")),
        },
        "analytic": {
            "energy_residual_J": float(np.max(np.abs(a["energy_residual"]))),
            "work_J": float(np.max(np.abs(a["work"]))),
            "min_normal_force_N": float(min(np.min(a["f1m"]), np.min(a["f2m"]))),
        },
    }


@dataclasses.dataclass(frozen=True)
class Comparison:
    """What :func:`compare` returns.

    Attributes:
        analytic: the analytic run's table (:data:`compare.schema.COLUMNS`).
        summary: the JSON-ready summary (:class:`compare.schema.Summary`).
        ensemble: the analytic ensemble of a torque-driven mode
            (:class:`compare.analyse.horizon.Ensemble`), or None.
        engines: each engine's table on the analytic grid by engine name
            (:data:`compare.run.engines.ENGINES`), None where it did not run or failed
            before its first sample.
    """

    analytic: dict
    summary: dict
    ensemble: horizon.Ensemble | None
    engines: dict[str, dict | None]

    def table(self, name: str) -> dict | None:
        """The table of ``name``: ``"analytic"`` or an engine's (None where it did not
        run)."""
        return self.analytic if name == "analytic" else self.engines.get(name)

    @property
    def mujoco(self) -> dict | None:
        """MuJoCo's table (None where it did not run)."""
        return self.engines.get("mujoco")

    @property
    def drake(self) -> dict | None:
        """Drake's table (None where it did not run)."""
        return self.engines.get("drake")


def compare(
    scn: Scenario,
    options: RunOptions | str,
    *,
    local_error: bool = True,
    engine: str = "mujoco",
) -> Comparison:
    """Run ``scn`` through the analytic model and the engine(s) as ``options`` say (a
    :class:`compare.run.options.RunOptions`, or a comparison mode's name with the
    default options); return the tables and the summary (:class:`Comparison`).

    ``engine``: ``"mujoco"``, ``"drake"`` or ``"both"`` (:mod:`compare.run.engines`).
    The summary's comparison parts (``divergence``, ``early``, ``goal``,
    ``residuals``) are the first engine's against the analytic run, its engine block
    under the engine's name; with ``both``, ``drake`` holds Drake's block and its own
    comparison parts, and ``engines`` MuJoCo against Drake.

    ``local_error``: run the local one-step error pass (MuJoCo only: as many MuJoCo
    steps again as the run; the summary's ``local_error`` is None without it).

    ``options.side``: the engines' models are built from this scenario's system,
    settings and perturbations instead of ``scn``'s (a model-mismatch study: the
    summary then records its parameters under ``mujoco.parameters``); by default
    ``scn`` with the plant's μ of its ``[perturb]`` table (``Scenario.plant_side``).

    Raises:
        InverseKinematicsError, InitialModeError: an infeasible start (nothing ran).
    """
    # Every option checked before any run (ParameterError naming it).
    options = RunOptions.of(options)
    names = engines.resolve(engine, options.mode)
    plant = options.plant_side(scn)
    # The side the engines run, recorded when it is not scn itself.
    run = dataclasses.replace(options, side=None if plant is scn else plant)
    timings = {}
    t0 = time.perf_counter()
    ref: AnalyticRun = run_analytic(scn)
    timings["analytic_s"] = time.perf_counter() - t0
    sides = {}
    for name in names:
        t0 = time.perf_counter()
        sides[name] = _run_engine(name, ref, run)
        timings[f"{name}_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    status = {"analytic": ref.result.status, "analytic_message": ref.result.message}
    for name, side in sides.items():
        status |= {name: side.status, f"{name}_message": side.message}
        status[f"{name}_failed_at"] = side.failed_at
    summary = {
        "scenario": scn.name,
        "mode": run.mode,
        "engine": engine,
        "options": {"control_rate": run.control_rate, "mode_source": run.mode_source},
        "run_id": _run_id(scn, run, engine),
        "status": status,
        "parameters": resolved_parameters(scn),
        "analytic": {
            "events": event_records(ref.result),
            "final": {k: float(ref.columns[k][-1]) for k in POSE},
        },
    }
    ens = None
    events = summary["analytic"]["events"]
    first, *others = names
    if sides[first].columns is not None:
        parts, ens = _engine_summary(first, ref, run, sides[first], events, local_error)
        summary.update(parts)
    for name in others:
        if sides[name].columns is not None:
            parts, _ = _engine_summary(name, ref, run, sides[name], events, False, ens)
            summary[name] = parts.pop(name) | {k: v for k, v in parts.items() if k != "local_error"}
    if len(names) == 2 and all(sides[n].columns is not None for n in names):
        summary["engines"] = _between(ref, sides, names)
        _label_onsets(summary, ref, sides, names)
    timings["metrics_s"] = time.perf_counter() - t0
    summary["timings"] = timings
    summary["versions"] = io.versions()
    summary["units"] = dict(schema.SUMMARY_UNITS)
    tables = {"mujoco": None} | {name: side.columns for name, side in sides.items()}
    return Comparison(ref.columns, summary, ens, tables)


def _label_onsets(summary: dict, ref, sides: dict, names) -> None:
    """Each onset of the first engine, labelled by the second: ``"engine-specific"``
    where the other engine still agrees with the analytic model there — its error at
    the onset within the signal's tolerance and its own onset (if any) more than
    :data:`ONSET_HOLD` later — else ``"shared"`` (both engines leave the model: the
    model's, or the task's).  Adds ``engines`` to each signal with an onset:
    the label, the other engine's onset and its error at the first one's onset."""
    first, other = names
    cols = sides[other].columns
    n = len(cols["t"])
    a = {k: v[:n] for k, v in ref.columns.items()}
    errors = error_series(a, cols, ref.scenario.system.obj.size)
    theirs = summary[other]["divergence"]["signals"]
    t = np.asarray(cols["t"])
    for name, sig in summary["divergence"]["signals"].items():
        t_on = sig.get("onset")
        if t_on is None or name not in errors:
            continue
        err = np.abs(errors[name])
        k = min(int(np.searchsorted(t, t_on)), n - 1)
        at = float(err[k]) if np.isfinite(err[k]) else None
        their_onset = theirs.get(name, {}).get("onset")
        agrees = at is not None and at <= SIGNAL[name].tolerance
        later = their_onset is None or their_onset > t_on + ONSET_HOLD
        sig["engines"] = {
            "label": "engine-specific" if agrees and later else "shared",
            "engine": first,
            "other": other,
            "other_onset": their_onset,
            "other_error_at_onset": at,
            "tolerance": SIGNAL[name].tolerance,
        }


def _between(ref, sides: dict, names) -> dict:
    """One engine against the other (the second's error from the first): where the two
    engines part, each onset explained as in the analytic comparison."""
    a_name, b_name = names
    a, b = sides[a_name].columns, sides[b_name].columns
    n = min(len(a["t"]), len(b["t"]))
    a, b = ({k: v[:n] for k, v in cols.items()} for cols in (a, b))
    scn = ref.scenario
    b_modes = {k: smooth_modes(b[f"mode{k}"]) for k in (1, 2)}
    return {
        "reference": a_name,
        "other": b_name,
        "divergence": divergence(
            a,
            b,
            [],
            b_modes,
            scn.system.obj.size,
            mu=scn.system.mu,
            stick_speed=sides[b_name].plant.thresholds.stick_speed,
            source=b_name,
        ),
    }


def _run_id(scn: Scenario, run: RunOptions, engine: str = "mujoco") -> str:
    """The comparison's content id (:func:`compare.io.content_id`); a MuJoCo-only
    comparison's is what it was before there were engines to choose."""
    side = run.side or scn
    versions = {k: v for k, v in io.versions().items() if k not in io.HOST_KEYS}
    inputs = {
        "parameters": resolved_parameters(scn),
        "mujoco": dataclasses.asdict(side.mujoco),
        "mujoco_parameters": resolved_parameters(side),
        "mode": run.mode,
        "options": [run.control_rate, run.mode_source],
        "versions": versions,
    }
    if engine != "mujoco":
        from compare.run.drake_run import drake_settings

        inputs["engine"] = engine
        inputs["drake"] = dataclasses.asdict(drake_settings(side))
    return io.content_id(inputs)


@dataclasses.dataclass
class _MujocoSide:
    """MuJoCo's run: its table (None if it never ran), the plant, its pre-loaded start,
    and its status, message and failure time (s)."""

    columns: dict | None
    plant: object
    start: dict | None
    status: str = "finished"
    message: str = ""
    failed_at: float | None = None


def _run_engine(name: str, ref: AnalyticRun, run: RunOptions) -> _MujocoSide:
    """An engine's side; a diverging or infeasible engine run is a finding, recorded."""
    try:
        if name == "drake":
            from compare.run.drake_run import run_drake

            cols, plant, start = run_drake(ref, run)
        else:
            cols, plant, start = run_mujoco(ref, run)
    except MujocoRunError as err:
        return _MujocoSide(err.columns, err.plant, None, "failed", str(err), err.t)
    except ParameterError:
        raise  # bad input (a setting, a table the engine cannot apply): not a finding
    except TwofingerError as err:
        return _MujocoSide(None, None, None, "failed", str(err))
    return _MujocoSide(cols, plant, start)


def _engine_summary(
    name, ref, run: RunOptions, side: _MujocoSide, a_events, local_error: bool, ens=None
) -> dict:
    """The summary's parts that compare engine ``name``'s run with the analytic one,
    and the analytic ensemble (:mod:`compare.analyse.horizon`; None in the kinematic
    modes, whose fingers follow the analytic θ(t); ``ens``: one already run)."""
    scn, mj, plant = ref.scenario, side.columns, side.plant
    n = len(mj["t"])  # a failed engine run is compared up to its failure
    a = {k: v[:n] for k, v in ref.columns.items()}
    b_events = []
    if side.failed_at is not None:
        b_events.append({"t": side.failed_at, "kind": f"{name}-failure", "contact": None})
    b_modes = {k: smooth_modes(mj[f"mode{k}"]) for k in (1, 2)}
    block = {
        "final": {k: float(mj[k][-1]) for k in POSE},
        "manifest": plant.manifest(),
        "drive": run.entry.drive,
        "start": side.start,
    }
    dt = plant.timestep  # the loop's delays, in the engine's whole steps
    perturb = (run.side or scn).perturb
    block["loop"] = loop_perturbation(perturb, dt, 0, run.control_rate).record(dt)
    out = {name: block}
    if run.side is not None:
        block["parameters"] = resolved_parameters(run.side)
    stick_speed = plant.thresholds.stick_speed
    if ens is None and not run.entry.kinematic:  # free fingers: how far is the model robust?
        ens = horizon.ensemble(ref, run.mode, offset=(side.start or {}).get("offset_m"))
    if ens is not None:
        out["ensemble"] = ens.record()
    out["divergence"] = divergence(
        a,
        mj,
        a_events,
        b_modes,
        scn.system.obj.size,
        b_events,
        mu=scn.system.mu,
        stick_speed=stick_speed,
        dpsi_dmu=lambda: psi_sensitivity(ref)[:n],
        horizon=None if ens is None else ens.horizon,
        source=name,
    )
    out["early"] = early_agreement(
        a,
        mj,
        a_events,
        scn.system.mu,
        stick_speed,
        None if ens is None else (ens.horizon["mode1"], ens.horizon["mode2"]),
    )
    out["landings"] = landing_agreement(a, mj, a_events, b_modes, scn.system.obj.size)
    choice = block["manifest"].get("choice")
    if choice is not None:  # the measured beside the predicted
        block["manifest"]["choice"] = choice | {"measured": _measured(out["early"], choice)}
    out["goal"] = {
        "analytic": _goal_error(ref.columns, scn.task),
        name: _goal_error(mj, scn.task) if side.failed_at is None else None,
    }
    out["residuals"] = residuals(ref.columns, mj, name)  # the analytic side in full
    out["local_error"] = _local_error(ref, run.side) if local_error and name == "mujoco" else None
    return out, ens


def _measured(e: dict, choice: dict) -> dict:
    """What the run measured of its settings' aims: the kinematic choice's |Δc|, |Δψ|
    and targets (:data:`EARLY_TARGETS`); the torque drive's contact held
    (:data:`TORQUE_HELD`) and its depth."""
    if not e.get("samples"):
        return {"samples": 0}
    if choice.get("drive") == "torque":
        cs = (e["contact1"], e["contact2"])
        return {
            "no_force": max(c["no_force"] for c in cs),
            "raw_mode_agreement": min(c["raw_mode_agreement"] for c in cs),
            "max_f_m_over_analytic_peak": max(c["max_f_m_over_analytic_peak"] for c in cs),
            "penetration_max_m": e["penetration_max_m"],
            "held": holds(e, TORQUE_HELD),
        }
    return {"c_m": e["c_m_max"], "psi_rad": e["psi_rad_max"], "targets_met": meets_targets(e)}


def _goal_error(cols: dict, task) -> dict:
    """A run's final distance from the goal: |c − c_d| (m) and ψ − ψ_d (rad)."""
    return {
        "c_error": float(np.hypot(cols["cx"][-1] - task.cd[0], cols["cy"][-1] - task.cd[1])),
        "psi_error": float(cols["psi"][-1] - task.psid),
    }


def _local_error(ref, mujoco_side) -> dict:
    """The local one-step error's summary (:func:`compare.run.mujoco_run.local_errors`)."""
    le = local_errors(ref, LOCAL_INTERVAL, side=mujoco_side)
    ok = np.isfinite(le["psi"])
    note = None
    if not le["t"].size:
        span = float(ref.columns["t"][-1] - ref.columns["t"][0])
        note = (
            f"no seed: the run ({span:g} s) is not longer than one interval ({LOCAL_INTERVAL:g} s)"
        )
    return {
        "interval_s": LOCAL_INTERVAL,
        "note": note,
        "seeds": int(le["t"].size),
        "diverged": int((~ok).sum()),
        "theta_max": float(np.max(le["theta"][ok])) if ok.any() else None,
        "psi_max": float(np.max(np.abs(le["psi"][ok]))) if ok.any() else None,
        "c_max": float(np.max(le["c"][ok])) if ok.any() else None,
    }
