"""Drake runs of a scenario against its analytic run (the second engine,
:mod:`drake_model`): the torque-driven comparison modes.

- ``replay``: the analytic τ(t), linearly interpolated between its samples (as the
  MuJoCo replay), open loop from the same initial state;
- ``closed-loop``: the paper's PD law (50) on Drake's state at the control rate, τ
  held in between, with the analytic 𝓜, 𝒞, 𝒩 of the mode the analytic run predicts.

The kinematic modes need a finger whose angle *is* the analytic θ(t) while its
contacts push it; Drake offers that only through a stiff PD on the upper joints, whose
tracking error is a new artefact the comparison would have to measure first — not
offered yet (docs/engines.md).

Both start pre-loaded: each contact at the static depth f/k its analytic normal force
needs (point contact at rest carries f = k δ), reached by moving the object's centre
along the dual basis of the link normals.  The columns are named like MuJoCo's
(:data:`compare.schema.COLUMNS`), on the analytic run's sample times.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from analytic.control import pd_instant_torque
from analytic.errors import ParameterError, TwofingerError
from analytic.kinematics import link_frames
from analytic.state import pack
from compare.run.analytic_run import AnalyticRun
from compare.run.engines import ENGINES
from compare.run.modes import CONTROL_RATE
from drake_model.compliance import DEPTH_MAX, GLIDE_SHARE, glide_stiffness
from drake_model.settings import DrakeSettings
from mujoco_model.settings import Perturbation

#: The comparison modes the Drake engine runs (its registry entry's).
DRAKE_MODES = ENGINES["drake"].modes


def drake_settings(scn) -> DrakeSettings:
    """The Drake settings a scenario starts from (the defaults: no scenario sets its
    own yet); :func:`choose` adapts them to the task."""
    del scn
    return DrakeSettings()


def choose(ref: AnalyticRun, base: DrakeSettings) -> tuple[DrakeSettings, dict]:
    """The contact stiffness (and, if need be, the timestep) that keeps the task's
    sliding contacts closed (:func:`drake_model.compliance.glide_stiffness`), from
    the analytic run: the smallest f_n / (μ|v_t|) over its sliding samples and its
    largest normal force.  Returns the settings and their record."""
    cols, mu = ref.columns, ref.scenario.system.mu
    ratios, f_max = [np.inf], 0.0
    for n in (1, 2):
        f, slip = np.asarray(cols[f"f{n}m"]), np.abs(np.asarray(cols[f"slip{n}"]))
        sliding = np.char.startswith(np.asarray(cols[f"mode{n}"]).astype(str), "slide")
        moving = sliding & (slip > 0) & (f > 0)
        if moving.any():
            ratios.append(float(np.min(f[moving] / (mu * slip[moving]))))
        f_max = max(f_max, float(np.max(f)))
    ratio = min(ratios)
    k, dt = glide_stiffness(ratio, f_max, base.timestep, base.stiffness)
    chosen = dataclasses.replace(base, stiffness=k, timestep=dt)
    return chosen, {
        "drive": "torque",
        "law": "μ|v_t|·δt < f_n/k (SAP's glide), kept to a share "
        f"{GLIDE_SHARE:g}; depth f/k ≤ {DEPTH_MAX:g} m",
        "min_f_over_mu_slip_Ns_per_m": ratio,
        "f_max_N": f_max,
        "fields": {
            "stiffness": {"value": k, "source": "chosen"},
            "timestep": {"value": dt, "source": "chosen" if dt != base.timestep else "default"},
        },
        "depth_at_f_max_m": f_max / k,
    }


def run_drake(
    ref: AnalyticRun,
    mode: str,
    rate: float = CONTROL_RATE,
    settings: DrakeSettings | None = None,
    side=None,
) -> tuple[dict, object, dict]:
    """The Drake side of a comparison in ``mode``: (columns on the analytic grid, the
    plant, its pre-loaded start).  ``side``: the scenario Drake's model is built from
    (a model-mismatch study), by default the analytic run's.

    Raises:
        ParameterError: a mode Drake does not run, or perturbations (applied to
            MuJoCo's side only, not yet to Drake's).
    """
    from drake_model.plant import DrakePlant

    if mode not in DRAKE_MODES:
        raise ParameterError(
            f"the Drake engine runs the modes {', '.join(DRAKE_MODES)}, not {mode!r} "
            "(docs/engines.md: why not the kinematic ones)"
        )
    side = side or ref.scenario
    if side.perturb != Perturbation():
        raise ParameterError(
            "the Drake engine does not apply a scenario's [perturb] table yet: "
            "run it on a scenario without one"
        )
    record = None
    if settings is None:
        settings, record = choose(ref, drake_settings(side))
    cols, res = ref.columns, ref.result
    t_grid = np.asarray(cols["t"], dtype=float)
    tau = np.stack([cols["tau1"], cols["tau2"]], axis=1)
    torque = (t_grid, tau) if mode == "replay" else None
    plant = DrakePlant(side.system, settings, torque=torque, choice=record)
    y0 = res.y[0]
    start = preload(ref, settings)
    c0 = np.array([cols["cx"][0], cols["cy"][0]]) + start["offset_m"]
    plant.set_state(
        y0[:2], y0[2:4], c0, y0[4], v=(cols["vx"][0], cols["vy"][0]), dpsi=y0[5], t=t_grid[0]
    )
    control = None
    if mode == "closed-loop":
        control = _pd_law(ref)
        plant.set_torque(tau[0])
    rec = plant.run(t_grid, control=control, rate=rate)
    return columns(ref, rec), plant, start


def preload(ref: AnalyticRun, settings: DrakeSettings) -> dict:
    """Each contact at its static depth δ_i = f_i / k under the analytic start's normal
    forces f_i: the object's centre moved by δc with m̂_i · δc = −δ_i (m̂_i the link
    normal towards the object; a disk's or a vertex's contact moves with c)."""
    cols = ref.columns
    links = [1 if cols[f"link{n}"][0] == "lower" else 0 for n in (1, 2)]
    theta = np.array([cols["theta1"][0], cols["theta2"][0]], dtype=float)
    _, mhat = link_frames(ref.scenario.system.hand, theta)
    normals = np.array([mhat[0, links[0]], mhat[1, links[1]]])
    f = np.array([cols["f1m"][0], cols["f2m"][0]], dtype=float)
    depth = f / settings.stiffness
    return {
        "offset_m": -np.linalg.solve(normals, depth),
        "depth_m": depth.tolist(),
        "target_f_m_N": f.tolist(),
        "how": "static depth f/k",
    }


def _pd_law(ref: AnalyticRun):
    """The PD law (50) on the plant's state, in the analytic run's mode at the time;
    where the analytic dynamics have no answer the last τ is held."""
    system, res = ref.scenario.system, ref.result
    last = {"tau": np.array([ref.columns["tau1"][0], ref.columns["tau2"][0]])}

    def law(plant) -> np.ndarray:
        st = plant.state()
        mode = res.mode_at(min(st.t, float(res.t[-1])))
        y = pack(st.theta, st.dtheta, st.psi, st.dpsi)
        try:
            last["tau"] = pd_instant_torque(system, res.driver, mode, st.t, y)
        except TwofingerError:
            pass
        return last["tau"]

    return law


def columns(ref: AnalyticRun, rec: dict) -> dict:
    """The Drake record as the comparison's columns (MuJoCo's names)."""
    st = rec["state"]
    col = {"t": np.asarray(rec["t"], dtype=float)}
    col["theta1"], col["theta2"] = np.array([s.theta for s in st]).T
    col["dtheta1"], col["dtheta2"] = np.array([s.dtheta for s in st]).T
    col["cx"], col["cy"] = np.array([s.c for s in st]).T
    col["vx"], col["vy"] = np.array([s.v for s in st]).T
    col["psi"] = np.array([s.psi for s in st])
    col["dpsi"] = np.array([s.dpsi for s in st])
    con = rec["contacts"]
    for i in (0, 1):
        k = i + 1
        link = np.array([c["link"][i] for c in con])
        col[f"mode{k}"] = np.array([c["mode"][i] for c in con])
        col[f"link{k}"] = np.where(link == 1, "lower", np.where(link == 0, "upper", "none"))
        for key, name in (("f_l", "f{k}l"), ("f_m", "f{k}m"), ("slip", "slip{k}")):
            col[name.format(k=k)] = np.array([c[key][i] for c in con])
        col[f"normal_speed{k}"] = np.array([c["normal_speed"][i] for c in con])
        col[f"p{k}x"] = np.array([c["point"][i, 0] for c in con])
        col[f"p{k}y"] = np.array([c["point"][i, 1] for c in con])
        col[f"penetration{k}"] = np.array([c["penetration"][i] for c in con])
        f_l, f_m = col[f"f{k}l"], col[f"f{k}m"]
        col[f"cone_violation{k}"] = np.maximum(0.0, np.abs(f_l) - ref.scenario.system.mu * f_m)
        col[f"force_at_distance{k}"] = np.zeros(len(st))  # point contact: only in overlap
        col[f"tau{k}"] = np.array([tq[i] for tq in rec["tau"]])  # applied from then on
        col[f"no_force_steps{k}"] = np.array([s[i] for s in rec["no_force_steps"]])
        col[f"coupling{k}"] = np.array([s.coupling[i] for s in st])
    return col
