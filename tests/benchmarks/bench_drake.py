"""Benchmark: Drake's cost per step on paper-disk's replay, bare (the simulator
advancing alone) against the comparison's run (:meth:`drake_model.plant.DrakePlant.run`,
with its per-step Python monitor), side by side in one process: the same plant, the
same pre-loaded start, ``--reps`` times each, alternating.  Not a test: nothing is
asserted; docs/engines.md quotes it.

    python tests/benchmarks/bench_drake.py [--seconds 0.1] [--reps 2]
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

from compare.run import drake_run
from compare.run.analytic_run import run_analytic
from compare.run.scenario import load
from drake_model.plant import DrakePlant


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=0.1, help="simulated time per run, s")
    ap.add_argument("--reps", type=int, default=2)
    args = ap.parse_args()
    ref = run_analytic(load("paper-disk"))
    settings, _ = drake_run.choose(ref, drake_run.drake_settings(ref.scenario))
    cols = ref.columns
    t_all = np.asarray(cols["t"], dtype=float)
    grid = t_all[t_all <= t_all[0] + args.seconds + 1e-12]
    tau = np.stack([cols["tau1"], cols["tau2"]], axis=1)
    plant = DrakePlant(ref.scenario.system, settings, torque=(t_all, tau))
    y0, start = ref.result.y[:, 0], drake_run.preload(ref, settings)
    c0 = np.array([cols["cx"][0], cols["cy"][0]]) + start["offset_m"]

    def reset() -> None:
        v = (cols["vx"][0], cols["vy"][0])
        plant.set_state(y0[:2], y0[2:4], c0, y0[4], v=v, dpsi=y0[5], t=grid[0])

    steps = (grid[-1] - grid[0]) / settings.timestep
    print(
        f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}; "
        f"paper-disk replay, {steps:.0f} steps of {settings.timestep:g} s, k = "
        f"{settings.stiffness:.3g} N/m"
    )
    for rep in range(args.reps):
        reset()
        plant.simulator.clear_monitor()
        plant.simulator.Initialize()
        t0 = time.perf_counter()
        plant.simulator.AdvanceTo(float(grid[-1]))
        bare = time.perf_counter() - t0
        reset()
        t0 = time.perf_counter()
        plant.run(grid)
        full = time.perf_counter() - t0
        print(
            f"  rep {rep + 1}: bare {1e3 * bare / steps:.3f} ms/step, with the readout "
            f"{1e3 * full / steps:.3f} ms/step (×{full / bare:.2f})"
        )


if __name__ == "__main__":
    main()
