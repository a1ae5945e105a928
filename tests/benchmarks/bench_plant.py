"""Benchmark: steps per second of the MuJoCo plant stepping paper-disk while reading
both contacts every step (``Plant.run``: the contact sensors are recorded each step and
decoded, vectorized, at the end — included in the timing), against a raw ``mj_step``
loop on the same model, side by side in one run (median of repeats).  Budget: plant
≥ 0.8× the raw loop.  Not a test.

    python tests/benchmarks/bench_plant.py [--steps 5000] [--repeat 5]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

import mujoco

from analytic import ik
from compare.run import scenario
from mujoco_model.plant import Plant


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=5000)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)
    scn = scenario.load("paper-disk")
    plant = Plant(scn.system, scn.mujoco)
    sol = ik.solve(scn.system, scn.task.c0, scn.task.psi0)
    tau = [0.35, 0.37]

    def reset():
        plant.set_state(sol.theta, (0, 0), scn.task.c0, scn.task.psi0)
        plant.data.ctrl[:] = tau

    ctrl = [tau] * args.steps
    raw, full = [], []
    for _ in range(args.repeat):
        reset()
        m, d = plant.model, plant.data
        t0 = time.perf_counter()
        for _ in range(args.steps):
            mujoco.mj_step(m, d)
        raw.append(args.steps / (time.perf_counter() - t0))
        reset()
        t0 = time.perf_counter()
        plant.run(ctrl)  # records state + contact sensors every step, decodes them all
        full.append(args.steps / (time.perf_counter() - t0))
    r, f = statistics.median(raw), statistics.median(full)
    print(f"paper-disk squeeze, {args.steps} steps × {args.repeat} repeats (median)")
    print(f"raw mj_step loop              {r:10.0f} steps/s")
    print(f"plant.run (contacts decoded) {f:10.0f} steps/s   ratio {f / r:.2f} (budget ≥ 0.8)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
