"""The MuJoCo model alone: the scenario's MJCF, and the plant stepped from the IK start.

Shows: ``mujoco_model.build.to_xml`` (standalone MJCF, written to a file) and
``build_model`` (a compiled ``mujoco.MjModel`` with the public joint and actuator names);
``mujoco_model.plant.Plant``: the object put at the task's start with the fingers
touching it (analytic inverse kinematics), the fingers held there (pinned upper joints)
for 0.1 s while gravity settles the disk into the grasp, the paper's state read back and
the contact forces in the paper's link frames; then torque-driven stepping, and the
``PlantError`` (with its time) that numerical trouble raises, MuJoCo's own warning text
sent to a handler (``mujoco.set_mju_user_warning``).

Run (about 2 s):

    .venv/bin/python examples/mujoco_alone.py [OUT_DIR]

OUT_DIR defaults to a new temporary folder; the script never writes anywhere else.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import mujoco
import numpy as np

from compare.run import scenario
from mujoco_model.build import ACTUATORS, JOINTS, build_model, to_xml
from mujoco_model.plant import Plant, PlantError


def output_dir() -> Path:
    """The folder named on the command line, or a new temporary one."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", nargs="?", help="output folder (default: a new temporary one)")
    args = parser.parse_args()
    out = Path(args.out) if args.out else Path(tempfile.mkdtemp(prefix="twofinger-"))
    out.mkdir(parents=True, exist_ok=True)
    return out


def print_contacts(plant: Plant) -> None:
    """Both fingers' contacts as MuJoCo solved them (force on the object, link frame)."""
    for i, c in enumerate(plant.contacts(), start=1):
        link = {None: "none", 0: "upper", 1: "lower"}[c.link]
        print(
            f"  contact {i} ({link} link, {c.mode}): f_m = {c.f_m:.3f} N, f_l = {c.f_l:+.3f} N, "
            f"slip {c.slip:+.2e} m/s, penetration {1e9 * c.penetration:.2f} nm"
        )


def main() -> None:
    out = output_dir()
    # MuJoCo's warnings to this function, instead of stderr and a MUJOCO_LOG.TXT that
    # MuJoCo would otherwise write into the current folder.
    mujoco.set_mju_user_warning(lambda text: print(f"MuJoCo warning: {text}"))
    scn = scenario.load("paper-disk")
    system, settings, task = scn.system, scn.mujoco, scn.task

    xml = out / "paper-disk.xml"
    xml.write_text(to_xml(system, settings), encoding="utf-8")
    print(f"MJCF written to {xml} (python -m mujoco.viewer --mjcf={xml})")
    model = build_model(system, settings)  # a mujoco.MjModel
    print(
        f"model: nq = {model.nq}, nu = {model.nu}, timestep {model.opt.timestep:g} s; "
        f"joints {', '.join(JOINTS)}; actuators {', '.join(ACTUATORS)}"
    )

    plant = Plant(system, settings)  # builds its own model and data
    ik = plant.place(task.c0, task.psi0)  # object at rest at (c_0, ψ_0), fingers touching
    print(f"IK start: θ = {ik.theta.round(4)} rad, c = {list(task.c0)} m, ψ = {task.psi0:g} rad")

    # Hold the fingers at θ_0 for 0.1 s: one row of θ (rad), θ̇ (rad/s), θ̈ (rad/s^2) a step.
    nstep = round(0.1 / settings.timestep)
    theta = np.tile(ik.theta, (nstep, 1))
    record = plant.run_prescribed(theta, np.zeros((nstep, 2)), np.zeros((nstep, 2)))
    state = plant.state()
    moved = np.hypot(*(state.c - task.c0))
    print(
        f"after {nstep} steps (t = {state.t:.3f} s): the disk moved {1e9 * moved:.2f} nm, "
        f"ψ = {state.psi:+.2e} rad, coupling residual {abs(state.coupling).max():.1e} rad"
    )
    print(
        f"  peak normal forces over the hold: {record['f_m'].max(axis=0).round(3)} N "
        f"(the disk's weight is {system.obj.m * np.linalg.norm(system.g):.3f} N)"
    )
    print_contacts(plant)

    # Torque-driven stepping: τ (N m) on the upper joints, the pins switched off.  At about
    # the analytic τ(0) the light fingers rattle against the stiff default contact
    # (mujoco_model/README.md, "Kinematic drives"): the readings show it.
    plant.release()
    tau = (0.75, 0.79)
    plant.step(tau, n=200)
    print(f"after 5 ms at τ = {tau} N m: θ = {plant.state().theta.round(4)} rad")
    print_contacts(plant)
    try:
        plant.step((1e8, 1e8), n=10)  # absurd torques: MuJoCo's accelerations blow up
    except PlantError as err:
        print(f"PlantError (t = {err.t:.4f} s): {err}")


if __name__ == "__main__":
    main()
