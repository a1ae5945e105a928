"""Drake runs of a scenario against its analytic run (the second engine,
:mod:`drake_model`): the torque-driven comparison modes.

- ``replay``: the analytic τ(t), linearly interpolated between its samples (as the
  MuJoCo replay), open loop from the same initial state;
- ``closed-loop``: the paper's PD law (50) on Drake's state at the control rate, τ
  held in between, with the analytic 𝓜, 𝒞, 𝒩 of the mode the analytic run predicts.

Both apply the scenario's ``[perturb]`` table as MuJoCo's runs do
(:func:`compare.run.mujoco_run.loop_perturbation`, on Drake's steps): the plant's μ,
the torque and measurement delays in whole steps, and the same actuator and
measurement noise draws (the same seeded streams, one draw per control interval).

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
from compare.run.mujoco_run import LoopPerturbation, loop_perturbation
from compare.run.options import RunOptions
from drake_model.compliance import DEPTH_MAX, GLIDE_SHARE, glide_stiffness
from drake_model.settings import DrakeSettings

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
    ref: AnalyticRun, options: RunOptions | str, settings: DrakeSettings | None = None
) -> tuple[dict, object, dict]:
    """The Drake side of a comparison as ``options`` say (a
    :class:`compare.run.options.RunOptions`, or a mode's name with the default options):
    (columns on the analytic grid, the plant, its pre-loaded start).  ``options.side``:
    the scenario Drake's model is built from (a model-mismatch study), by default the
    analytic run's with the plant's μ of its ``[perturb]`` table
    (``Scenario.plant_side``), whose loop perturbations apply.

    Raises:
        ParameterError: a mode Drake does not run, a perturbation the mode cannot
            apply, or MuJoCo's joint friction (not in Drake's model).
    """
    from drake_model.plant import DrakePlant

    options = RunOptions.of(options)
    if options.mode not in DRAKE_MODES:
        raise ParameterError(
            f"the Drake engine runs the modes {', '.join(DRAKE_MODES)}, not {options.mode!r} "
            "(docs/engines.md: why not the kinematic ones)"
        )
    side = options.side or ref.scenario.plant_side()
    spec, rate = options.entry, options.control_rate
    side.perturb.check_mode(spec, side.mujoco)
    for name in ("joint_frictionloss", "joint_damping"):
        if getattr(side.mujoco, name):
            raise ParameterError(
                f"[mujoco].{name} is MuJoCo's joint friction, which the Drake model does "
                "not have: run this scenario with --engine mujoco"
            )
    record = None
    if settings is None:
        settings, record = choose(ref, drake_settings(side))
    cols, res = ref.columns, ref.result
    t_grid = np.asarray(cols["t"], dtype=float)
    tau = np.stack([cols["tau1"], cols["tau2"]], axis=1)
    dt = settings.timestep
    nstep = round((float(t_grid[-1]) - float(t_grid[0])) / dt)
    lp = loop_perturbation(side.perturb, dt, nstep, rate)
    torque = noise = None
    if spec.open_loop:
        torque, noise = _open_loop(t_grid, tau, lp, dt)
    plant = DrakePlant(side.system, settings, torque=torque, choice=record, noise=noise)
    y0 = res.y[:, 0]
    start = preload(ref, settings)
    c0 = np.array([cols["cx"][0], cols["cy"][0]]) + start["offset_m"]
    plant.set_state(
        y0[:2], y0[2:4], c0, y0[4], v=(cols["vx"][0], cols["vy"][0]), dpsi=y0[5], t=t_grid[0]
    )
    control, stops = None, ()
    if spec.feedback:
        plant.set_torque(tau[0])
        control, stops = _closed_loop(_pd_law(ref, lp), lp, t_grid, dt, rate)
    rec = plant.run(t_grid, control=control, stops=stops)
    return columns(ref, rec), plant, start


def _open_loop(t_grid, tau, lp: LoopPerturbation, dt: float):
    """The replay's τ table and actuator noise for :func:`drake_model.build.build`: the
    table delayed by the loop's whole steps (τ(0) held before), the noise's draws on
    the control intervals they are held over."""
    t, table = t_grid, tau
    if lp.torque_delay:
        t = np.r_[t_grid[0], t_grid + lp.torque_delay * dt]
        table = np.vstack([tau[:1], tau])
    noise = None
    if lp.ctrl_noise is not None:
        draws = lp.ctrl_noise[:: lp.per]
        noise = (t_grid[0] + lp.per * dt * np.arange(len(draws) + 1), draws)
    return (t, table), noise


def _closed_loop(law, lp: LoopPerturbation, t_grid, dt: float, rate: float):
    """The closed loop as stops of the plant's run (:meth:`DrakePlant.run`): the
    command k computed at t_k = t_0 + k/rate (the controller's clock, on Drake's steps)
    from the state measured ``measure_delay`` steps before (the start's before the
    start), applied ``torque_delay`` steps after (the first command before that) plus
    the actuator noise draw of the control interval; each held until the next change.
    Returns (control, stops)."""
    t0, end = float(t_grid[0]), float(t_grid[-1])
    per = lp.per  # Drake steps per control interval
    commands = list(t0 + dt * per * np.arange(int(np.ceil((end - t0) / (per * dt) - 1e-9))))
    dm, da = lp.measure_delay * dt, lp.torque_delay * dt
    # (time, order, what, k): measure before command before apply at a shared time
    events = [(max(tk - dm, t0), 0, "measure", k) for k, tk in enumerate(commands)]
    events += [(tk, 1, "command", k) for k, tk in enumerate(commands)]
    events += [(tk + da, 2, "apply", k) for k, tk in enumerate(commands) if da]
    events.sort()
    stops = [e[0] for e in events]
    queue = iter(events)
    measured, sent, now = {}, {}, {"cmd": None}
    noise = lp.ctrl_noise[:: lp.per] if lp.ctrl_noise is not None else None

    def control(plant) -> None:
        when, _, what, k = next(queue)
        if what == "measure":
            measured[k] = plant.state()
            return
        if what == "command":
            sent[k] = law(measured.pop(k), commands[k])
            if not da or now["cmd"] is None:  # undelayed, or the first command until then
                now["cmd"] = sent[k]
        else:
            now["cmd"] = sent.pop(k)
        if noise is not None:  # the draw of the control interval ``when`` falls in
            j = int(np.searchsorted(commands, when + 0.5 * dt)) - 1
            plant.set_torque(now["cmd"] + noise[min(max(j, 0), len(noise) - 1)])
        else:
            plant.set_torque(now["cmd"])

    return control, stops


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


def _pd_law(ref: AnalyticRun, lp: LoopPerturbation):
    """The PD law (50) on a measured state ``law(st, t=st.t)`` (with the loop's
    measurement noise) at the controller's clock ``t``, in the analytic run's mode at
    that time; where the analytic dynamics have no answer the last τ is held."""
    system, res = ref.scenario.system, ref.result
    last = {"tau": np.array([ref.columns["tau1"][0], ref.columns["tau2"][0]])}

    def law(st, t: float | None = None) -> np.ndarray:
        t = st.t if t is None else t
        mode = res.mode_at(min(t, float(res.t[-1])))
        y = pack(st.theta, st.dtheta, st.psi, st.dpsi) + lp.measurement_noise()
        try:
            last["tau"] = pd_instant_torque(system, res.driver, mode, t, y)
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
