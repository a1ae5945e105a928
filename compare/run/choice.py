"""The kinematic drive's MuJoCo settings chosen from the task: the analytic run is
known before MuJoCo starts — its contact forces, slips, the object's mass, speeds and
the contacts' geometry — and :func:`mujoco_model.compliance.choose` turns them into the
timestep, the contact's time constant and the pad mass that meet the error budget at
the least cost.  A scenario's own ``[mujoco]`` fields (``Scenario.pinned``) stay as
they are; the record says which applied.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from analytic.kinematics import link_frames
from analytic.shapes import Disk
from compare.run.analytic_run import AnalyticRun, event_records, first_change
from compare.run.scenario import MAX_STEPS, Scenario
from mujoco_model.compliance import TaskLoad, choose


def task_load(ref: AnalyticRun) -> TaskLoad:
    """The analytic run's contact load and motion (:class:`TaskLoad`)."""
    cols, scn = ref.columns, ref.scenario
    t = np.asarray(cols["t"])
    t1 = first_change(event_records(ref.result), t[-1])
    early = t < t1
    modes = np.stack([np.asarray(cols[f"mode{n}"]).astype(str) for n in (1, 2)], axis=1)
    links = [1 if cols[f"link{n}"][0] == "lower" else 0 for n in (1, 2)]
    _, mhat = link_frames(scn.system.hand, ref.result.y[0][:2])
    normals = np.array([mhat[0, links[0]], mhat[1, links[1]]])
    spin = np.asarray(cols["dpsi"])
    return TaskLoad(
        f_n=np.stack([np.maximum(np.asarray(cols[f"f{n}m"]), 0.0) for n in (1, 2)], axis=1),
        slip=np.stack([np.asarray(cols[f"slip{n}"]) for n in (1, 2)], axis=1),
        sliding=np.char.startswith(modes, "slide"),
        early=early,
        mu=scn.system.mu,
        mass=scn.system.obj.m,
        wedge=float(np.linalg.norm(np.linalg.inv(normals), 2)),
        lever=0.0 if isinstance(scn.system.obj, Disk) else scn.system.obj.size,
        dspin=float(np.max(np.abs(spin - spin[0])[early])),
    )


def choose_settings(ref: AnalyticRun, side: Scenario) -> tuple[Scenario, dict]:
    """``side`` (the scenario MuJoCo's model is built from) with the kinematic drive's
    settings chosen for ``ref``'s task, and the record of the choice
    (:func:`mujoco_model.compliance.choose`).  The contact laws take the plant's μ (a
    model-mismatch study's, or ``[perturb].mu_scale``'s), as the drive's margins do."""
    load = dataclasses.replace(task_load(ref), mu=side.system.mu)
    settings, record = choose(
        side.mujoco, load, side.pinned, min_timestep=side.task.duration / MAX_STEPS
    )
    return dataclasses.replace(side, mujoco=settings), record
