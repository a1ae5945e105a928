"""Benchmark: contact and coupling quality of the MuJoCo model across solver settings.

The paper-disk grasp is placed by inverse kinematics at (c0, ψ0) and held still for
``--hold`` seconds (0.5) with constant finger torques: the analytic static holding
torques τ_i = N_i(θ) + J_i·f_i of a rigid grasp in which the contact forces f_i
balance the disk's weight with zero net moment, squeezed along the chord p_1p_2
until the more loaded contact uses ``--friction-use`` (half) of its friction cone.
With these torques the rigid grasp is in equilibrium with both contacts sticking, so
anything MuJoCo shows beyond rest is the model's: over the last ``--window`` seconds
(0.4) each settings point reports

- penetration: max(−dist) per finger (``mujoco_model.contacts.finger_contacts``), µm;
- creep: mean |slip| per finger, the difference of the object's and the link's
  material-point velocities at the contact point (``mj_jac`` of each body) projected
  on the link tangent (−n_y, n_x), mm/s.  After ``mj_step`` the contacts and the
  Jacobians belong to the state before the step and ``qvel`` to the one after it,
  which is exactly the velocity the constraint solver produced for those contacts;
- coupling error: max |q_lower − ε q_upper| per finger, rad;
- whether the grasp held: object displacement |Δc| and rotation Δψ over the whole
  hold, the fraction of window steps with both fingers touching (dist < 0), and the
  largest difference |Δf| between MuJoCo's mean contact force per finger and the
  analytic one (a check that the torques really are the holding ones);
- speed: steps per second of ``mj_step`` alone (this machine is shared and noisy:
  compare ratios), and the number of MuJoCo warnings raised.

The settings points are ``dataclasses.replace`` of the scenario's ``[mujoco]`` table;
the coupling equality's time constant follows the timestep as 2·dt (MuJoCo's safe
limit, and the default).  Not a test: nothing is asserted.

    python tests/benchmarks/bench_settings.py [--out FILE.md] [--hold 0.5] [--window 0.4]
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

import mujoco
import numpy as np
from scipy.optimize import brentq

from analytic import dynamics, ik
from analytic.contact import finger_jacobian
from compare.run import scenario
from mujoco_model.build import build_model
from mujoco_model.contacts import finger_contacts
from mujoco_model.state import Indices, set_state

#: Targets the table is read against (issue text): penetration, creep, coupling error.
TARGET_PEN_M = 10e-6
TARGET_CREEP_MS = 0.1e-3
TARGET_COUPLING = 1e-6

#: (timestep s, contact solref time constant s, impratio, noslip_iterations).  The
#: first is the default; the others vary one or two of its settings at a time.
POINTS = (
    (2.5e-5, 5e-5, 100.0, 0),  # default (MujocoSettings(): from twofinger converge)
    (5e-5, 1e-4, 100.0, 0),
    (1e-4, 2e-4, 100.0, 0),  # the default before the convergence study
    (1e-4, 2e-4, 1.0, 3),
    (1e-4, 2e-4, 100.0, 3),
    (1e-4, 2e-4, 10.0, 0),
    (1e-4, 2e-4, 1.0, 0),
    (1e-4, 2e-4, 10.0, 3),  # the usual starting point (elliptic cone, impratio 10, noslip on)
    (1e-4, 5e-4, 10.0, 3),
    (1e-4, 2e-3, 10.0, 3),
    (1e-4, 2e-3, 100.0, 3),
    (1e-4, 2e-3, 1.0, 0),
    (2e-4, 4e-4, 10.0, 3),
    (2e-4, 4e-4, 100.0, 3),
    (2e-4, 1e-3, 10.0, 3),
    (2e-4, 2e-3, 10.0, 3),
    (5e-4, 1e-3, 10.0, 3),
    (5e-4, 1e-3, 100.0, 3),
    (5e-4, 1e-3, 10.0, 0),
    (5e-4, 2.5e-3, 10.0, 3),
)


@dataclasses.dataclass(frozen=True)
class Grasp:
    """The analytic holding grasp: IK start, torques, contact forces on the object."""

    theta: np.ndarray  # (2,) rad
    c: np.ndarray  # (2,) m
    psi: float  # rad
    tau: np.ndarray  # (2,) N m
    local: np.ndarray  # (2, 2) rows (f_il, f_im), N
    force: np.ndarray  # (2, 2) world-frame force on the object from finger i, N


def holding_grasp(system, c0, psi0, friction_use: float) -> Grasp:
    """Static holding torques at the IK start for a disk (both contacts sticking).

    Object equilibrium: f_1 + f_2 = −m g and, for a disk (p_i − c = −R m̂_i), zero
    moment means f_1l + f_2l = 0.  That leaves one free parameter, the internal
    squeeze λ along the chord u = (p_2 − p_1)/|p_2 − p_1| (f_1 += λu, f_2 −= λu).
    λ is set above the frictionless equilibrium (f_l = 0) so that the more loaded
    contact has |f_l| = friction_use·μ·f_m.  Finger statics: τ_i = N_i + J_i·f_i.
    """
    sol = ik.solve(system, c0, psi0)
    geom = sol.geometry
    lh, mh = geom.fr.lhat, geom.fr.mhat
    A = np.zeros((3, 4))
    A[:2] = np.column_stack([lh[0], mh[0], lh[1], mh[1]])
    A[2] = [1.0, 0.0, 1.0, 0.0]
    b = np.r_[-system.obj.m * system.g, 0.0]
    x0 = np.linalg.lstsq(A, b, rcond=None)[0]
    u = (geom.p[1] - geom.p[0]) / np.linalg.norm(geom.p[1] - geom.p[0])
    null = np.array([u @ lh[0], u @ mh[0], -u @ lh[1], -u @ mh[1]])

    def use(lam):
        x = x0 + lam * null
        return max(abs(x[0]) / x[1], abs(x[2]) / x[3]) / system.mu

    lam0 = brentq(lambda lam: (x0 + lam * null)[0], -1e3, 1e3)
    lam = brentq(lambda lam: use(lam) - friction_use, lam0, 1e3)
    x = (x0 + lam * null).reshape(2, 2)
    force = x[:, :1] * lh + x[:, 1:] * mh
    N = dynamics.gravity_torque(system.hand, sol.theta, system.g)
    tau = N + (finger_jacobian(geom) * force).sum(axis=1)
    return Grasp(np.asarray(sol.theta), np.asarray(geom.c), float(psi0), tau, x, force)


def _finger_forces(model, data, ix, f6) -> np.ndarray:
    """(2, 2) world-frame force on the object from each finger, summed over its
    MuJoCo contacts.  mj_contactForce acts on geom2 along the frame's normal row."""
    out = np.zeros((2, 2))
    for k in range(data.ncon):
        con = data.contact[k]
        g1, g2 = int(con.geom1), int(con.geom2)
        for i in (0, 1):
            links = set(ix.link_geoms[i])
            if g1 in links and g2 in ix.object_geoms:
                sign = 1.0
            elif g2 in links and g1 in ix.object_geoms:
                sign = -1.0
            else:
                continue
            mujoco.mj_contactForce(model, data, k, f6)
            out[i] += sign * (f6[:3] @ con.frame.reshape(3, 3))[:2]
    return out


def measure(system, settings, grasp: Grasp, hold: float, window: float) -> dict:
    """Hold the grasp for ``hold`` s and measure over its last ``window`` s."""
    model = build_model(system, settings)
    data = mujoco.MjData(model)
    ix = Indices.of(model)
    eps = system.hand.epsilon
    set_state(model, data, eps, grasp.theta, (0.0, 0.0), grasp.c, grasp.psi)
    mujoco.mj_forward(model, data)
    data.ctrl[:] = grasp.tau
    obj_body = model.body("object").id
    link_body = [[model.body(f"f{i + 1}_{part}").id for part in ("upper", "lower")] for i in (0, 1)]
    q_up = [ix.qpos[f"f{i + 1}_upper"] for i in (0, 1)]
    q_lo = [ix.qpos[f"f{i + 1}_lower"] for i in (0, 1)]
    q_c = [ix.qpos["object_x"], ix.qpos["object_y"]]
    c_start, psi_start = data.qpos[q_c].copy(), float(data.qpos[ix.qpos["object_rot"]])

    n_steps = round(hold / settings.timestep)
    n_window = round(window / settings.timestep)
    jp_obj, jp_link = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    f6 = np.zeros(6)
    pen, coupling = np.zeros(2), np.zeros(2)
    slip_sum, slip_n = np.zeros(2), np.zeros(2)
    force_sum = np.zeros((2, 2))
    touching = 0
    step_time = 0.0
    for k in range(n_steps):
        t0 = time.perf_counter()
        mujoco.mj_step(model, data)
        step_time += time.perf_counter() - t0
        if k < n_steps - n_window:
            continue
        both = True
        for i, fc in enumerate(finger_contacts(model, data)):
            if fc.link is None or not fc.dist < 0:
                both = False
            if fc.link is None:
                continue
            pen[i] = max(pen[i], -fc.dist)
            point = np.r_[fc.point, 0.0]
            mujoco.mj_jac(model, data, jp_obj, None, point, obj_body)
            mujoco.mj_jac(model, data, jp_link, None, point, link_body[i][fc.link])
            rel = (jp_obj[:2] - jp_link[:2]) @ data.qvel
            slip_sum[i] += abs(rel @ np.array([-fc.normal[1], fc.normal[0]]))
            slip_n[i] += 1
        touching += both
        force_sum += _finger_forces(model, data, ix, f6)
        for i in (0, 1):
            coupling[i] = max(coupling[i], abs(data.qpos[q_lo[i]] - eps * data.qpos[q_up[i]]))
    warnings = {
        mujoco.mjtWarning(w).name.removeprefix("mjWARN_"): int(data.warning[w].number)
        for w in range(len(data.warning))
        if data.warning[w].number
    }
    force_err = np.linalg.norm(force_sum / n_window - grasp.force, axis=1)
    return dict(
        pen=pen,
        creep=np.divide(slip_sum, slip_n, out=np.full(2, np.nan), where=slip_n > 0),
        coupling=coupling,
        disp=float(np.linalg.norm(data.qpos[q_c] - c_start)),
        dpsi=float(data.qpos[ix.qpos["object_rot"]] - psi_start),
        touching=touching / n_window,
        force_err=float(np.max(force_err)),
        steps_per_s=n_steps / step_time,
        warnings=warnings,
    )


def _pair(x, scale: float, fmt: str) -> str:
    return " / ".join(format(v * scale, fmt) for v in x)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, help="also write the markdown to this file")
    ap.add_argument("--hold", type=float, default=0.5, help="hold duration, s")
    ap.add_argument("--window", type=float, default=0.4, help="measured final part, s")
    ap.add_argument("--friction-use", type=float, default=0.5, help="|f_l|/(μ f_m), loaded side")
    ap.add_argument("--scenario", default="paper-disk")
    args = ap.parse_args(argv)
    scn = scenario.load(args.scenario)
    system, base = scn.system, scn.mujoco
    grasp = holding_grasp(system, scn.task.c0, scn.task.psi0, args.friction_use)

    lines = [
        f"# MuJoCo settings: static hold of the {scn.name} grasp",
        "",
        f"IK start θ = ({grasp.theta[0]:.5f}, {grasp.theta[1]:.5f}) rad at c0 = "
        f"({grasp.c[0]:g}, {grasp.c[1]:g}) m, ψ0 = {grasp.psi:g}; μ = {system.mu:g}, "
        f"m = {system.obj.m:.4f} kg.  Constant torques τ = ({grasp.tau[0]:.4f}, "
        f"{grasp.tau[1]:.4f}) N m: the analytic static holding torques with contact "
        f"forces (f_l, f_m) = ({grasp.local[0, 0]:.3f}, {grasp.local[0, 1]:.3f}) and "
        f"({grasp.local[1, 0]:.3f}, {grasp.local[1, 1]:.3f}) N "
        f"({args.friction_use:g} of the cone on the loaded side).  Hold {args.hold:g} s, "
        f"measured over the last {args.window:g} s.  Fixed: cone {base.cone}, integrator "
        f"{base.integrator}, solimp_contact {base.solimp_contact}, solimp_coupling "
        f"{base.solimp_coupling}, solref_coupling = (2·dt, 1), armature {base.armature:g}.  "
        "Per-finger values are f1 / f2.  Targets: penetration < 10 µm, creep < 0.1 mm/s, "
        "coupling < 1e-6 rad (✓ = all three met and the grasp held).",
        "",
        "| # | dt (s) | solref (s) | impratio | noslip | pen (µm) | creep (mm/s) "
        "| coupling (rad) | Δc (µm) | Δψ (µrad) | touch | Δf (N) | steps/s | warn | ok |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    print("\n".join(lines), flush=True)
    wall = time.perf_counter()
    for n, (dt, tc, impratio, noslip) in enumerate(POINTS):
        settings = dataclasses.replace(
            base,
            timestep=dt,
            solref_contact=(tc, base.solref_contact[1]),
            solref_coupling=(2 * dt, base.solref_coupling[1]),
            impratio=impratio,
            noslip_iterations=noslip,
        )
        r = measure(system, settings, grasp, args.hold, args.window)
        held = r["touching"] == 1.0 and r["disp"] < 1e-3
        ok = (
            held
            and r["pen"].max() < TARGET_PEN_M
            and r["creep"].max() < TARGET_CREEP_MS
            and r["coupling"].max() < TARGET_COUPLING
        )
        warn = ", ".join(f"{k} {v}" for k, v in r["warnings"].items()) or "0"
        row = (
            f"| {n}{' (default)' if n == 0 else ''} | {dt:g} | {tc:g} | {impratio:g} | "
            f"{noslip} | {_pair(r['pen'], 1e6, '.3g')} | {_pair(r['creep'], 1e3, '.2g')} | "
            f"{_pair(r['coupling'], 1.0, '.1e')} | {r['disp'] * 1e6:.3g} | "
            f"{r['dpsi'] * 1e6:.3g} | {r['touching']:.0%} | {r['force_err']:.2g} | "
            f"{r['steps_per_s']:,.0f} | {warn} | {'✓' if ok else ('held' if held else 'DROP')} |"
        )
        print(row, flush=True)
        lines.append(row)
    tail = f"\nWall time {time.perf_counter() - wall:.1f} s; mujoco {mujoco.__version__}."
    print(tail)
    lines.append(tail)
    if args.out:
        args.out.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
