"""The analytic model alone: a local TOML scenario, planned and simulated without MuJoCo.

Shows: loading a scenario from a TOML file of your own; the task of paper §VI with
``analytic.planning`` (inverse kinematics for θ_0 and θ_d, then the θ-driven hybrid run);
the run's status, events and dense output; its table (``analytic.tabulate.trajectory``,
units from ``compare.schema``) and the goal error; the gain search of §VI that makes ψ
reach ψ_d (``analytic.planning.gain_search``); the forward-dynamics check with
``analytic.simulate.simulate`` and an ``analytic.control.TorqueDriver``; and the errors
raised on bad input (``ParameterError``) and on an infeasible start
(``InverseKinematicsError``), all ``TwofingerError``.  Writes the scenario file and the
run's table (.parquet).

Run (about 8 s):

    .venv/bin/python examples/analytic_only.py [OUT_DIR]

OUT_DIR defaults to a new temporary folder; the script never writes anywhere else.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import tempfile
from pathlib import Path

from analytic.control import TorqueDriver
from analytic.errors import ParameterError, TwofingerError
from analytic.planning import gain_search, run_task
from analytic.simulate import simulate
from analytic.state import PSI, THETA
from analytic.tabulate import recorded_torque, trajectory
from compare import io
from compare.run import scenario
from compare.schema import unit

#: A scenario of our own: the paper's disk with μ = 0.3 and a shorter, stiffer task.
SCENARIO = """\
name = "my-disk"
description = "paper-disk with mu = 0.3 and stiffer gains"

[hand]
contact_length_l = 0.13    # m: lower links' contact surfaces extended (as paper-disk)

[object]
shape = "disk"
radius = 0.03              # m
density = 40.0             # kg/m^2

[physics]
mu = 0.3                   # -

[task]
c0 = [-0.02, -0.13]        # m
psi0 = 0.0                 # rad
cd = [0.025, -0.1]         # m
psid = -0.151              # rad
kp = 64.0                  # 1/s^2
kv = 16.0                  # 1/s
duration = 0.8             # s
"""


def output_dir() -> Path:
    """The folder named on the command line, or a new temporary one."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", nargs="?", help="output folder (default: a new temporary one)")
    args = parser.parse_args()
    out = Path(args.out) if args.out else Path(tempfile.mkdtemp(prefix="twofinger-"))
    out.mkdir(parents=True, exist_ok=True)
    return out


def main() -> None:
    out = output_dir()
    path = out / "my-disk.toml"
    path.write_text(SCENARIO, encoding="utf-8")
    scn = scenario.load(str(path))  # a path: any name with a suffix is read as a file
    system, task = scn.system, scn.task
    print(
        f"{scn.name}: μ = {system.mu:g}, disk radius {system.obj.radius:g} m, "
        f"mass {system.obj.m:.4g} kg, kp = {task.kp:g} 1/s^2, kv = {task.kv:g} 1/s"
    )

    # Plan (IK at the start and the goal) and run the θ-driven hybrid system (§VII).
    plan, result = run_task(system, task)
    print(f"θ_0 = {plan.start.theta.round(4)} rad, θ_d = {plan.goal.theta.round(4)} rad")
    print(f"run {result.status}: {result.message} ({result.nfev} evaluations)")
    print(f"initial modes {result.modes[0].label}")
    for e in result.events:
        print(f"  t = {e.t:.4f} s  {e.kind}: {e.before} -> {e.after}")
    y = result.sol(0.5)  # the dense output: the state (θ1, θ2, θ̇1, θ̇2, ψ, ψ̇) at any time
    print(f"ψ(0.5 s) = {y[PSI]:+.4f} rad, mode {result.mode_at(0.5).label}")

    cols = trajectory(system, result)  # the table: compare.schema.COLUMNS, 1 kHz + events
    c_error = math.hypot(cols["cx"][-1] - task.cd[0], cols["cy"][-1] - task.cd[1])
    psi_error = cols["psi"][-1] - task.psid
    print(f"goal error: |c − c_d| = {1e3 * c_error:.3f} mm, ψ − ψ_d = {psi_error:+.4f} rad")
    for name in ("f1m", "f2m", "tau1", "energy_residual"):
        peak = max(abs(float(v)) for v in cols[name])
        print(f"  max |{name}| = {peak:.4g} {unit(name)}")

    # The gains above are not tuned for ψ_d: the gain search of §VI finds ones that are.
    found = gain_search(system, task, tol=1e-3)  # tol in rad
    print(
        f"gain search {found.status}: kp = {found.kp:.4g} 1/s^2, kv = {found.kv:.4g} 1/s, "
        f"ψ(T) − ψ_d = {found.deviation:+.2e} rad after {len(found.history)} runs"
    )
    tuned = dataclasses.replace(task, kp=found.kp, kv=found.kv)
    _, tuned_result = run_task(system, tuned)
    print(f"with them: ψ(T) − ψ_d = {tuned_result.y[PSI, -1] - task.psid:+.2e} rad")

    # simulate() directly: the run's own torques τ(t) through the forward dynamics (48).
    forward = simulate(
        system,
        TorqueDriver(recorded_torque(system, result)),
        plan.y0,
        (0.0, task.duration),
        hyp=plan.start.hyp,
    )
    gap = abs(forward.y[THETA, -1] - result.y[THETA, -1]).max()
    print(f"forward dynamics from τ(t): {forward.status}, max |Δθ(T)| = {gap:.2e} rad")

    table = io.write_parquet(out / "my-disk-analytic.parquet", cols, {"scenario": scn.name})
    print(f"table of {len(cols['t'])} rows written to {table}")

    # Errors: every one is a TwofingerError, raised before anything runs.
    try:
        dataclasses.replace(system, mu=-0.1)
    except ParameterError as err:
        print(f"ParameterError: {err}")
    try:
        scenario.loads(SCENARIO.replace("duration", "duraton"))
    except ParameterError as err:
        print(f"ParameterError: {err}")
    try:
        run_task(system, dataclasses.replace(task, c0=(0.0, -0.01)))  # out of the fingers' reach
    except TwofingerError as err:  # the base of them all; here an InverseKinematicsError
        print(f"{type(err).__name__}: {err}")


if __name__ == "__main__":
    main()
