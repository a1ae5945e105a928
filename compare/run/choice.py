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

from analytic.contact import finger_jacobian
from analytic.dynamics import mass
from analytic.hybrid import evaluate
from analytic.kinematics import link_frames
from analytic.shapes import Disk
from analytic.state import pack
from compare.run.analytic_run import AnalyticRun, event_records, first_change
from compare.run.scenario import MAX_STEPS, Scenario
from mujoco_model.compliance import TaskLoad, choose, torque_contact


def task_load(ref: AnalyticRun) -> TaskLoad:
    """The analytic run's contact load and motion (:class:`TaskLoad`)."""
    cols, scn = ref.columns, ref.scenario
    t = np.asarray(cols["t"])
    t1 = first_change(event_records(ref.result), t[-1])
    early = t < t1
    modes = np.stack([np.asarray(cols[f"mode{n}"]).astype(str) for n in (1, 2)], axis=1)
    links = [1 if cols[f"link{n}"][0] == "lower" else 0 for n in (1, 2)]
    _, mhat = link_frames(scn.system.hand, ref.result.y[:2, 0])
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


#: Every how many analytic samples of the early window the contacts' mobility is
#: evaluated (it changes with the configuration, slowly: 5 ms apart at 1 kHz).
MOBILITY_STRIDE = 5


def contact_mobility(ref: AnalyticRun, k) -> np.ndarray:
    """How fast each contact closes per newton of its own force, A_c (1/kg), at the
    analytic samples ``k``, (len(k), 2): the normal relative acceleration of contact i
    per unit of its force f_i = f_il l̂_i + f_im m̂_i (scaled to f_im = 1) in the
    rigid-coupled system (θ_1, θ_2, c_x, c_y, ψ) with mass diag(M(θ_1), M(θ_2), m, m,
    ρ) — eq. (45)'s finger inertia, the object's mass and inertia — and the other
    contact's normal held rigid (the object stays squeezed against the other finger).
    A row w·(v + ψ̇ J(p_i − c) − J_i θ̇_i) (J_i: eq. (44)'s finger Jacobian row) is the
    velocity along w; the closing mobility is n_i·P·f_i with P = M⁻¹ − M⁻¹ n_jᵀ n_j M⁻¹
    / (n_j M⁻¹ n_jᵀ).  Checked against MuJoCo's own mass matrix and constraint Jacobian
    (tests/test_mujoco_model/test_compliance.py)."""
    scn, res = ref.scenario, ref.result
    system = scn.system
    cols = ref.columns
    out = np.empty((len(k), 2))
    for row, j in enumerate(k):
        t = float(cols["t"][j])
        y = pack(
            (cols["theta1"][j], cols["theta2"][j]),
            (cols["dtheta1"][j], cols["dtheta2"][j]),
            cols["psi"][j],
            cols["dpsi"][j],
        )
        geom = evaluate(system, res.driver, res.mode_at(t), t, y).geom
        links = [1 if cols[f"link{n}"][j] == "lower" else 0 for n in (1, 2)]
        ratio = [float(cols[f"f{n}l"][j]) / max(float(cols[f"f{n}m"][j]), 1e-12) for n in (1, 2)]
        out[row] = _closing_mobility(system, geom, y[:2], links, ratio)
    return out


def _closing_mobility(system, geom, theta, links, ratio) -> np.ndarray:
    """:func:`contact_mobility` at one configuration: ``links`` the contacts' links
    (0 upper, 1 lower), ``ratio`` their f_l/f_m."""
    jac = finger_jacobian(geom)
    lhat, mhat = link_frames(system.hand, theta)
    inv_mass = 1.0 / np.r_[mass(system.hand, theta), system.obj.m, system.obj.m, system.obj.rho]

    def velocity_row(i, w):  # the relative velocity of contact i along w
        r = geom.p[i] - geom.c
        row = np.zeros(5)
        row[i] = -(w @ jac[i])
        row[2:4] = w
        row[4] = w @ np.array([-r[1], r[0]])
        return row * np.sqrt(inv_mass)  # a(u, v) = u·v in the mass-scaled space

    normal = [velocity_row(i, mhat[i, links[i]]) for i in (0, 1)]
    out = np.empty(2)
    for i in (0, 1):
        force = velocity_row(i, mhat[i, links[i]] + ratio[i] * lhat[i, links[i]])
        n, o = normal[i], normal[1 - i]
        out[i] = n @ force - (n @ o) * (o @ force) / (o @ o)
    return out


def torque_load(ref: AnalyticRun) -> TaskLoad:
    """:func:`task_load` with the contacts' mobility (:func:`contact_mobility`) at every
    MOBILITY_STRIDE-th early sample, held in between."""
    load = task_load(ref)
    early = np.nonzero(load.early)[0]
    if not early.size:
        early = np.array([0])
    k = early[::MOBILITY_STRIDE]
    a = contact_mobility(ref, k)
    full = np.repeat(a, MOBILITY_STRIDE, axis=0)[: early.size]
    mob = np.full((load.f_n.shape[0], 2), np.nan)
    mob[early] = full
    return dataclasses.replace(load, mobility=mob)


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


def torque_settings(
    ref: AnalyticRun, side: Scenario, feedback: bool = False
) -> tuple[Scenario, dict]:
    """``side`` with the torque-driven modes' settings chosen for ``ref``'s task
    (:func:`mujoco_model.compliance.torque_contact`, at the plant's μ; ``feedback``: a
    closed loop's), and the record of the choice."""
    load = dataclasses.replace(torque_load(ref), mu=side.system.mu)
    settings, record = torque_contact(side.mujoco, load, side.pinned, feedback)
    return dataclasses.replace(side, mujoco=settings), record
