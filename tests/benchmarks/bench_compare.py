"""Benchmark: `twofinger compare paper-disk --mode kinematic` end to end, with a
breakdown (imports, analytic, MuJoCo, metrics, recording) and the .rrd size; and the
MuJoCo part against a raw mj_step loop over the same number of steps, in the same run.
The raw loop steps the torque-driven model; the kinematic modes step a padded one, so
for them bench_speed.py (the raw loop on the mode's own plant) is the fair ratio.
Budget: ≤ 5 s wall, the MuJoCo part ≤ 1.25× the raw loop.  Not a test.

    python tests/benchmarks/bench_compare.py [--mode kinematic] [--scenario paper-disk]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mode", default="kinematic")
    ap.add_argument("--scenario", default="paper-disk")
    ap.add_argument("--repeats", type=int, default=7)
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    import mujoco

    from compare.analyse.comparison import compare
    from compare.output.recording.comparison import write_recording
    from compare.run import scenario
    from mujoco_model.plant import Plant

    t_imports = time.perf_counter() - t0
    scn = scenario.load(args.scenario)
    out = compare(scn, args.mode)
    tm = out.summary["timings"]
    with tempfile.TemporaryDirectory() as tmp:
        t1 = time.perf_counter()
        path = write_recording(
            Path(tmp) / "x.rrd", scn, args.mode, out.analytic, out.mujoco, out.summary
        )
        t_rrd = time.perf_counter() - t1
        size = path.stat().st_size
    total = time.perf_counter() - t0
    # The MuJoCo part against a raw mj_step loop over the same number of steps,
    # alternated REPEATS times in this run (the machines are shared and noisy): medians.
    from compare.run.analytic_run import run_analytic
    from compare.run.mujoco_run import run_mujoco

    ref = run_analytic(scn)
    n = round(scn.task.duration / scn.mujoco.timestep)
    t_mj, t_raws = [], []
    for _ in range(args.repeats):
        t1 = time.perf_counter()
        run_mujoco(ref, args.mode)
        t_mj.append(time.perf_counter() - t1)
        plant = Plant(scn.system, scn.mujoco)
        plant.place(scn.task.c0, scn.task.psi0)
        plant.data.ctrl[:] = (0.35, 0.37)  # a squeeze: both contacts active, as in the run
        t1 = time.perf_counter()
        for _ in range(n):
            mujoco.mj_step(plant.model, plant.data)
        t_raws.append(time.perf_counter() - t1)
    t_part, t_raw = float(np.median(t_mj)), float(np.median(t_raws))
    print(f"{args.scenario} --mode {args.mode}: total {total:.2f} s (budget 5 s)")
    print(
        f"  imports {t_imports:.2f} s, analytic {tm['analytic_s']:.2f} s, MuJoCo "
        f"{tm['mujoco_s']:.2f} s, metrics {tm['metrics_s']:.3f} s, recording {t_rrd:.2f} s"
    )
    print(f"  .rrd {size / 1e6:.2f} MB")
    print(
        f"  MuJoCo part {t_part:.3f} s vs raw mj_step loop over {n} steps {t_raw:.3f} s "
        f"(medians of {args.repeats}, alternated): {t_part / t_raw:.2f}× (budget 1.25×)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
