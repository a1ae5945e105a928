"""Benchmark: issue 15's sweep figures, side by side in one run.

1. Throughput and parallel efficiency: ``--members`` one-second kinematic comparisons
   of paper-disk over μ × start pose (ranges ``MU`` × ``POSES``) on the 2-process
   pool, and ``--serial`` members on a coarser grid of the same ranges in this
   process alone.  Efficiency from 1 to 2 workers = (members/s on the pool) /
   (2 × members/s in one process); the pool's time includes spawning its workers
   (each imports the project and loads numba's cache: ~2–3 s).
   Then, against the machine's drift: ``--rounds`` rounds, each ``--round-members``
   members alone, then the same members twice over on a warm pool.
2. The cluster path: ``--cluster-members`` members on a local Dask cluster of 2
   worker processes and on the 2-process pool, each from a fresh folder, the
   cluster's start-up timed apart; the overhead per member is the difference over
   the members.

Every run writes into a temporary folder (nothing reused: no member is skipped).
Not a test: nothing is asserted; ``met`` compares a figure with its target.

    python tests/benchmarks/bench_sweep.py [--members 1000] [--serial 40]
        [--cluster-members 40] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import tempfile
import time
from importlib.metadata import version
from pathlib import Path

import numpy as np

from compare.analyse import sweep as runs
from compare.run import sweep_spec as specs

#: The spec's axes: μ where paper-disk starts sliding (above ~0.45 no consistent
#: initial mode: compare/sweeps/agreement.toml's map), the start's height in metres.
MU = (0.05, 0.45)
POSES = (-0.14, -0.12)


def spec_of(members: int):
    """``members`` one-second kinematic comparisons (√members-ish μ × pose grid)."""
    n_mu = max(2, round(math.sqrt(members / 1.6)))
    n_pose = max(2, math.ceil(members / n_mu))
    data = {
        "base": "paper-disk",
        "modes": ["kinematic"],
        "axes": {
            "task.duration": {"list": [1.0]},
            "physics.mu": {"grid": [*MU, n_mu], "log": True},
            "task.c0[1]": {"grid": [*POSES, n_pose]},
        },
    }
    return specs.from_data(data, "<bench>")


def interleaved(spec, rounds: int, per_round: int) -> list[float]:
    """Efficiency per round, the phases interleaved so that the machine's drift hits
    both alike: ``per_round`` members in this process, then ``2 per_round`` other
    members on a warm 2-process pool (spawned and warmed once, outside the timings).
    A round's efficiency = (members/s on the pool) / (2 × members/s alone)."""
    import concurrent.futures
    import multiprocessing

    members = spec.members()
    stride = max(1, len(members) // (rounds * per_round))
    picks = iter(members[::stride])
    ctx = multiprocessing.get_context("spawn")
    out = []
    with concurrent.futures.ProcessPoolExecutor(2, mp_context=ctx) as pool:
        warm = [pool.submit(runs.run_member, spec, m) for m in members[-2:]]
        [f.result() for f in warm]
        for _ in range(rounds):
            alone = [next(picks) for _ in range(per_round)]
            both = alone + alone  # the same members twice: the same work as alone, ×2
            t_alone = timed(lambda a=alone: [runs.run_member(spec, m) for m in a])
            t_pool = timed(
                lambda b=both: [
                    f.result() for f in [pool.submit(runs.run_member, spec, m) for m in b]
                ]
            )
            out.append((2 * per_round / t_pool) / (2 * per_round / t_alone))
    return out


def timed(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--members", type=int, default=1000)
    ap.add_argument("--serial", type=int, default=40)
    ap.add_argument("--cluster-members", type=int, default=40)
    ap.add_argument("--json", help="write the figures here too")
    ap.add_argument("--rounds", type=int, default=4, help="interleaved efficiency rounds")
    ap.add_argument("--round-members", type=int, default=12)
    ap.add_argument("--interleaved-only", action="store_true", help="only the interleaved rounds")
    args = ap.parse_args()
    full = spec_of(args.members)
    members = full.members()
    out: dict = {
        "machine": f"{platform.machine()}, {len(os.sched_getaffinity(0))} cores, "
        f"Python {platform.python_version()}, mujoco {version('mujoco')}, "
        f"numba {version('numba')}, distributed {version('distributed')}",
        "members": len(members),
    }
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        # Warm-up: numba compiles (or loads) its kernels once, outside every timing;
        # the pool's workers load them from the cache this leaves.
        runs.sweep(spec_of(4), tmp / "warm", workers=1)
        effs = interleaved(full, args.rounds, args.round_members)
        print(
            f"interleaved: efficiency per round {', '.join(f'{e:.1%}' for e in effs)}; "
            f"median {np.median(effs):.1%}",
            flush=True,
        )
        out.update(interleaved_efficiency=effs, interleaved_median=float(np.median(effs)))
        if args.interleaved_only:
            print(json.dumps(out, indent=1))
            return
        # 1. one process (warm: the first member loads numba's cache, as a worker's does)
        # Every k-th member of the same spec: the same mix of feasible and infeasible
        # members (an infeasible one stops at its IK, ~0.05 s) as the pool's run.
        serial = members[:: max(1, len(members) // args.serial)][: args.serial]
        serial_rows: list = []
        t1 = timed(lambda: serial_rows.extend(runs._rows(full, serial, 1)))
        rate1 = len(serial) / t1
        ok1 = float(np.median([r["wall_s"] for r in serial_rows if r["status"] == "ok"]))
        print(f"1 process: {len(serial)} members in {t1:.1f} s ({rate1:.3f}/s)", flush=True)
        t2 = timed(lambda: runs.sweep(full, tmp / "pool", workers=2))
        rate2 = len(members) / t2
        table, _ = runs.io.read_parquet(tmp / "pool" / "sweep.parquet")
        status = {k: int(np.sum(table["status"] == k)) for k in sorted(set(table["status"]))}
        ok2 = float(np.median(table["wall_s"][table["status"] == "ok"]))
        eff = rate2 / (2 * rate1)
        print(
            f"2-process pool: {len(members)} members in {t2:.1f} s ({rate2:.3f}/s), "
            f"efficiency {eff:.1%}, statuses {status}; a finished member's wall time "
            f"(median) {ok1:.3f} s alone, {ok2:.3f} s beside another",
            flush=True,
        )
        out.update(
            serial_members=len(serial),
            serial_s=t1,
            pool_s=t2,
            pool_statuses=status,
            ok_member_wall_median_s={"alone": ok1, "pool": ok2},
            efficiency=eff,
            met_10_min=t2 <= 600,
            met_efficiency=eff >= 0.9,
        )
        # 2. the cluster path against the pool
        from distributed import Client, LocalCluster

        few = spec_of(args.cluster_members)
        n_few = len(few.members())
        tp = timed(lambda: runs.sweep(few, tmp / "pool-few", workers=2))
        t0 = time.perf_counter()
        with LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0"
        ) as cluster:
            with Client(cluster.scheduler_address) as client:
                client.run(lambda: None)  # every worker up
            up = time.perf_counter() - t0
            address = cluster.scheduler_address
            # first run: each worker imports the project and loads numba (as a pool's
            # spawned worker does); the second, into a fresh folder, on warm workers
            tc = timed(lambda: runs.sweep(few, tmp / "cluster", cluster=address))
            tw = timed(lambda: runs.sweep(few, tmp / "cluster-warm", cluster=address))
        print(
            f"cluster: start-up {up:.1f} s; {n_few} members {tc:.1f} s on cold workers, "
            f"{tw:.1f} s on warm ones; the pool {tp:.1f} s (spawning its workers included)",
            flush=True,
        )
        out.update(
            cluster_members=n_few,
            cluster_startup_s=up,
            cluster_cold_s=tc,
            cluster_warm_s=tw,
            pool_few_s=tp,
            cluster_warm_minus_pool_per_member_s=(tw - tp) / n_few,
        )
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1) + "\n")
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    sys.exit(main())
