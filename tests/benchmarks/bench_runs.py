"""Benchmark: wall time of the analytic θ-driven scenario runs and their RHS counts.

Median of repeated runs of ``analytic.planning.run_task`` (inverse kinematics done
once, outside the timing), side by side in one process.  Not a test.

    python tests/benchmarks/bench_runs.py [--repeat 7] [SCENARIO ...]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

from analytic.errors import TwofingerError
from analytic.planning import plan, run_task
from compare.run import scenario

BUDGET_S = {"paper-disk": 0.2}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("scenarios", nargs="*", default=["paper-disk", "paper-hexagon"])
    args = ap.parse_args(argv)
    names = [n for n in args.scenarios if n in scenario.builtin_names()]
    print(f"median wall time of the θ-driven run ({args.repeat} runs; IK excluded)")
    print(f"{'scenario':16s} {'wall (s)':>9s} {'nfev':>6s} {'events':>6s} {'status':>9s} budget")
    for name in names:
        scn = scenario.load(name)
        try:
            p = plan(scn.system, scn.task)
            run_task(scn.system, scn.task, the_plan=p)
        except TwofingerError as err:
            print(f"{name:16s} infeasible start: {type(err).__name__}: {str(err).splitlines()[0]}")
            continue
        times = []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            _, res = run_task(scn.system, scn.task, the_plan=p)
            times.append(time.perf_counter() - t0)
        budget = BUDGET_S.get(name)
        print(
            f"{name:16s} {statistics.median(times):9.3f} {res.nfev:6d} {len(res.events):6d} "
            f"{res.status:>9s} {budget if budget else '-'}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
