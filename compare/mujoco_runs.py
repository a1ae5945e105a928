"""MuJoCo runs of a scenario against its analytic run: the comparison modes.

- ``kinematic``: MuJoCo's fingers follow the analytic θ(t) (pinned upper joints,
  :meth:`mujoco_model.plant.Plant.prescribe`); the object answers to contact alone.
- ``replay``: the analytic τ(t) is applied open loop from the same initial state.

Both return the MuJoCo run as columns on the analytic run's sample times, named like
the analytic table (``analytic.simulate.trajectory``).
"""

from __future__ import annotations

import numpy as np

from analytic.simulate import recorded_torque, state_at
from compare.runs import AnalyticRun
from mujoco_model.plant import Plant

MODES = ("kinematic", "replay")


def _columns(plant: Plant, out: dict, t_grid: np.ndarray) -> dict:
    """Resample a plant record onto the analytic grid (nearest step at or before)."""
    ix = plant.ix
    dt = plant.model.opt.timestep
    # States at t_all[k]: the initial one, then the one after each step; readings k
    # describe the state at t_all[k] (MuJoCo computes them before integrating).
    t_all = np.r_[out["t0"], out["t"]]
    k_state = np.clip(np.searchsorted(t_all, t_grid - 0.5 * dt), 0, len(t_all) - 1)
    k_read = np.minimum(k_state, len(out["t"]) - 1)
    q = np.vstack([out["qpos0"], out["qpos"]])[k_state]
    v = np.vstack([out["qvel0"], out["qvel"]])[k_state]
    col = {"t": t_grid}
    for name, src, key in (
        ("theta1", q, "f1_upper"),
        ("theta2", q, "f2_upper"),
        ("dtheta1", v, "f1_upper"),
        ("dtheta2", v, "f2_upper"),
        ("cx", q, "object_x"),
        ("cy", q, "object_y"),
        ("psi", q, "object_rot"),
        ("vx", v, "object_x"),
        ("vy", v, "object_y"),
        ("dpsi", v, "object_rot"),
    ):
        col[name] = src[:, (ix.qpos if src is q else ix.dof)[key]]
    for i in (0, 1):
        n = i + 1
        col[f"mode{n}"] = out["mode"][k_read, i]
        col[f"link{n}"] = np.where(
            out["link"][k_read, i] == 1,
            "lower",
            np.where(out["link"][k_read, i] == 0, "upper", "none"),
        )
        col[f"f{n}l"], col[f"f{n}m"] = out["f_l"][k_read, i], out["f_m"][k_read, i]
        col[f"slip{n}"] = out["slip"][k_read, i]
        col[f"p{n}x"], col[f"p{n}y"] = out["point"][k_read, i, 0], out["point"][k_read, i, 1]
        col[f"penetration{n}"] = out["penetration"][k_read, i]
    eps = plant.system.hand.epsilon
    col["coupling1"] = q[:, ix.qpos["f1_lower"]] - eps * col["theta1"]
    col["coupling2"] = q[:, ix.qpos["f2_lower"]] - eps * col["theta2"]
    return col


def run_mujoco(ref: AnalyticRun, mode: str) -> tuple[dict, Plant]:
    """The MuJoCo side of a comparison in ``mode``, on the analytic run's time grid."""
    if mode not in MODES:
        raise ValueError(f"comparison mode must be one of {', '.join(MODES)}, got {mode!r}")
    scn, res = ref.scenario, ref.result
    plant = Plant(scn.system, scn.mujoco)
    y0 = res.y[0]
    plant.set_state(
        y0[:2],
        y0[2:4],
        (ref.columns["cx"][0], ref.columns["cy"][0]),
        y0[4],
        v=(ref.columns["vx"][0], ref.columns["vy"][0]),
        dpsi=y0[5],
    )
    dt = plant.model.opt.timestep
    t_end = float(res.t[-1])
    nstep = round((t_end - float(res.t[0])) / dt)
    if mode == "replay":
        tau = recorded_torque(scn.system, res)
        ctrl = np.array([tau(k * dt) for k in range(nstep)])
        out = plant.run(ctrl)
    else:
        driver = res.driver

        def reference(t):
            y, _ = state_at(res, min(t, t_end))
            return y[:2], y[2:4], driver.accelerations(t, y, None)

        out = plant.run_prescribed(reference, nstep)
    return _columns(plant, out, np.asarray(ref.columns["t"])), plant
