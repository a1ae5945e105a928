"""The torque-driven comparisons' cost, side by side in one run: MuJoCo's side of
`replay` and `closed-loop` at the stiff default contact (t_c 5e-5 s, the prism at
1e-7 m: the settings before issue 23) and at the contact chosen for the task
(docs/torque-driven.md), and the analytic ensemble of the predictability horizon.
Medians of interleaved repeats after one warm-up; ratios are what count (these
machines are shared and noisy).

    python tests/benchmarks/bench_torque.py [--repeats N] [SCENARIO ...]
"""

from __future__ import annotations

import argparse
import statistics
import time

from compare.analyse.horizon import ensemble
from compare.run.analytic_run import run_analytic
from compare.run.mujoco_run import run_mujoco
from compare.run.scenario import builtin_names, load


def _timed(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("scenarios", nargs="*", default=builtin_names())
    p.add_argument("--repeats", type=int, default=3)
    args = p.parse_args()
    print(
        "| scenario | mode | MuJoCo, stiff default (s) | MuJoCo, chosen (s) | ratio "
        "| ensemble (s) |"
    )
    print("|---|---|---|---|---|---|")
    for name in args.scenarios:
        ref = run_analytic(load(name))
        for mode in ("replay", "closed-loop"):
            jobs = {
                "stiff": lambda: run_mujoco(ref, mode, choose=False),
                "chosen": lambda: run_mujoco(ref, mode),
                "ensemble": lambda: ensemble(ref, mode),
            }
            for job in jobs.values():  # warm-up: compilation, caches
                job()
            times = {k: [] for k in jobs}
            for _ in range(args.repeats):
                for k, job in jobs.items():
                    times[k].append(_timed(job))
            med = {k: statistics.median(v) for k, v in times.items()}
            print(
                f"| {name} | {mode} | {med['stiff']:.2f} | {med['chosen']:.2f} | "
                f"{med['chosen'] / med['stiff']:.2f}× | {med['ensemble']:.2f} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
