"""Benchmark: ways of making MuJoCo's fingers follow the analytic θ(t) (the kinematic
comparison), side by side on one scenario at its committed settings.

Every drive starts pre-loaded (compare.run.mujoco_run.preload: the object moved so that
MuJoCo's first contact solve carries the analytic normal forces) and is measured
before the first analytic event (compare.analyse.early.early_agreement) and, where the
analytic contact sticks afterwards, by MuJoCo's slip there:

- ``pads`` — the ``kinematic`` mode: upper joints pinned, the link faces on
  normal-only pads put back on the faces before every step;
- ``rigid`` — the ``kinematic-rigid`` mode: the same pins, faces fixed to the links;
- ``write-through`` — light (true-inertia) fingers whose four joint positions and
  velocities are overwritten with θ_ref, εθ_ref and their rates before every step;
- ``write-through, armature 1`` — the same with 1 kg m² of armature (fingers that do
  not yield within a step);
- ``servo`` — torque-driven fingers under the analytic τ(t) plus a stiff PD on θ_ref
  (k_p 1000 N m/rad, critically damped for the finger's ~3e-4 kg m²).

Not a test: nothing is asserted.  ``--readme`` rewrites the table between the markers
in mujoco_model/README.md.

    python tests/benchmarks/bench_drives.py [SCENARIO] [--readme]
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

import mujoco
import numpy as np

from compare.analyse.early import early_agreement
from compare.run import scenario
from compare.run.analytic_run import event_records, first_change, run_analytic
from compare.run.mujoco_run import _columns, preload, run_mujoco
from mujoco_model.plant import Plant

README = Path(__file__).resolve().parents[2] / "mujoco_model" / "README.md"
BEGIN, END = "<!-- bench_drives:begin -->", "<!-- bench_drives:end -->"
SERVO_KP = 1000.0  # N m/rad
FINGER_INERTIA = 3e-4  # kg m², about the upper joint (order of magnitude, for damping)


def _start(ref, plant: Plant) -> None:
    y0 = ref.result.y[:, 0]
    cols = ref.columns
    plant.set_state(
        y0[:2], y0[2:4], (cols["cx"][0], cols["cy"][0]), y0[4],
        v=(cols["vx"][0], cols["vy"][0]), dpsi=y0[5],
    )  # fmt: skip


def _refs(ref, plant: Plant):
    res, dt = ref.result, plant.model.opt.timestep
    n = round((float(res.t[-1]) - float(res.t[0])) / dt)
    tk = float(res.t[0]) + dt * np.arange(n)
    y = res.sol(np.minimum(tk, float(res.t[-1]))).T
    ts = np.asarray(ref.columns["t"])
    tau = np.stack([np.interp(tk, ts, ref.columns[f"tau{m}"]) for m in (1, 2)], axis=1)
    return n, y, tau


def write_through(ref, armature: float = 0.0):
    """Fingers overwritten with the reference before every step."""
    scn = ref.scenario
    plant = Plant(scn.system, dataclasses.replace(scn.mujoco, armature=armature))
    _start(ref, plant)
    n, y, _ = _refs(ref, plant)
    d, ix, eps = plant.data, plant.ix, scn.system.hand.epsilon
    up = [ix.qpos["f1_upper"], ix.qpos["f2_upper"]]
    lo = [ix.qpos["f1_lower"], ix.qpos["f2_lower"]]
    vup = [ix.dof["f1_upper"], ix.dof["f2_upper"]]
    vlo = [ix.dof["f1_lower"], ix.dof["f2_lower"]]

    def write(k):
        d.qpos[up], d.qpos[lo] = y[k, :2], eps * y[k, :2]
        d.qvel[vup], d.qvel[vlo] = y[k, 2:4], eps * y[k, 2:4]

    preload(ref, plant, lambda: write(0))
    return plant, plant.record(n, write, 1, np.full((n, 2), np.nan))


def servo(ref, kp: float = SERVO_KP):
    """Analytic τ(t) feed-forward plus a PD on θ_ref."""
    scn = ref.scenario
    plant = Plant(scn.system, scn.mujoco)
    _start(ref, plant)
    n, y, tau = _refs(ref, plant)
    kv = 2.0 * np.sqrt(kp * FINGER_INERTIA)
    d, ix = plant.data, plant.ix
    up = [ix.qpos["f1_upper"], ix.qpos["f2_upper"]]
    vup = [ix.dof["f1_upper"], ix.dof["f2_upper"]]
    ctrl = np.empty((n, 2))

    def control(k):
        ctrl[k] = tau[k] + kp * (y[k, :2] - d.qpos[up]) + kv * (y[k, 2:4] - d.qvel[vup])
        d.ctrl[:] = ctrl[k]

    preload(ref, plant, lambda: control(0))
    return plant, plant.record(n, control, 1, ctrl)


def measure(ref, label: str, run) -> dict:
    t0 = time.perf_counter()
    if isinstance(run, str):  # every drive at the same settings: no choice of its own
        cols, plant, _ = run_mujoco(ref, run, choose=False)
    else:
        plant, out = run()
        cols = _columns(plant, out, np.asarray(ref.columns["t"]), ref.scenario.system.hand.epsilon)
    wall = time.perf_counter() - t0
    a = ref.columns
    e = early_agreement(
        a, cols, event_records(ref.result), ref.scenario.system.mu, plant.thresholds.stick_speed
    )
    stick = np.asarray(a["mode1"]) == "stick"
    creep = float(np.mean(np.abs(cols["slip1"][stick]))) if stick.any() else None
    track = float(max(np.max(np.abs(cols[f"theta{n}"] - a[f"theta{n}"])) for n in (1, 2)))
    return {"drive": label, "early": e, "creep": creep, "tracking": track, "wall": wall}


def table(rows: list[dict], scn, first_event: float) -> str:
    s = scn.mujoco
    head = (
        f"{scn.name}, every drive at the same settings (MujocoSettings' defaults: dt "
        f"{s.timestep:g} s, contact solref {s.solref_contact[0]:g} s, pad "
        f"{1e3 * s.pad_mass:g} g, the pads' depth compensated by the margins; the "
        "comparison's own choice for the task is in docs/mujoco-settings.md), measured over "
        f"0.005–{first_event:.3f} s (before the first analytic event); creep: MuJoCo's "
        "mean |slip| of contact 1 where the analytic contact sticks; wall: MuJoCo's part.\n\n"
        "| drive | tracking (rad) | no force 1 / 2 | raw modes agree 1 / 2 | max f_m / peak "
        "| max \\|Δc\\| (µm) | max \\|Δψ\\| (mrad) | creep (mm/s) | wall (s) |\n"
        "|---|---|---|---|---|---|---|---|---|\n"
    )
    body = []
    for r in rows:
        e = r["early"]
        c1, c2 = e["contact1"], e["contact2"]
        creep = "—" if r["creep"] is None else f"{1e3 * r['creep']:.3g}"
        body.append(
            f"| {r['drive']} | {r['tracking']:.2g} | {100 * c1['no_force']:.1f} / "
            f"{100 * c2['no_force']:.1f} % | {100 * c1['raw_mode_agreement']:.1f} / "
            f"{100 * c2['raw_mode_agreement']:.1f} % | "
            f"{max(c1['max_f_m_over_analytic_peak'], c2['max_f_m_over_analytic_peak']):.2f} | "
            f"{1e6 * e['c_m_max']:.1f} | {1e3 * e['psi_rad_max']:.2f} | {creep} | "
            f"{r['wall']:.2f} |"
        )
    return head + "\n".join(body) + f"\n\nmujoco {mujoco.__version__}.\n"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("scenario", nargs="?", default="paper-disk")
    p.add_argument("--readme", action="store_true", help="rewrite the table in the README")
    args = p.parse_args(argv)
    scn = scenario.load(args.scenario)
    ref = run_analytic(scn)
    rows = [
        measure(ref, "**pads (`kinematic`)**", "kinematic"),
        measure(ref, "rigid pins (`kinematic-rigid`)", "kinematic-rigid"),
        measure(ref, "write-through, light fingers", lambda: write_through(ref)),
        measure(ref, "write-through, armature 1 kg m²", lambda: write_through(ref, 1.0)),
        measure(ref, f"servo: analytic τ + PD (k_p {SERVO_KP:g})", lambda: servo(ref)),
    ]
    first = first_change(event_records(ref.result), ref.result.t[-1])
    text = table(rows, scn, first)
    print(text)
    if args.readme:
        doc = README.read_text()
        i, j = doc.index(BEGIN) + len(BEGIN), doc.index(END)
        README.write_text(doc[:i] + "\n" + text + doc[j:])
        print(f"table written to {README}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
