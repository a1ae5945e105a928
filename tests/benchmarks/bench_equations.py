"""Benchmark: one full evaluation of the analytic equations per shape, in µs per call,
through the stage-by-stage Python API (three calls, each a compiled kernel and its
named views; bench_speed.py times the one-call kernel, the evaluate API and a batch).

One evaluation = contact geometry with all first and second partials of c
(eqs. (4)–(12)) + contact forces (sliding (18)–(26), or rolling (27)–(41)) + 𝓜, 𝒞, 𝒩
(eqs. (46)–(49)).  Reports the median over repeated runs of the per-call time, for
each shape side by side in one run (these machines are shared and noisy: compare
ratios, not absolute numbers across runs).  Not a test: nothing is asserted.

    python tests/benchmarks/bench_equations.py [--repeat 15] [--number 2000]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import timeit
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # tests/ for conftest

from analytic.contact import Mode, force_map
from analytic.dynamics import hand_dynamics
from analytic.geometry import contact_geometry
from conftest import SYSTEMS, sample_states

#: Issue 14's targets for one evaluation (µs): met by the one-call kernel (bench_speed);
#: the three calls here add their Python views on top.
BUDGET_US = {"disk": 5.0, "ellipse": 10.0, "pentagon": 10.0, "concave_hexagon": 10.0}


def full_evaluation(system, zeta, hyp, dzeta, modes):
    geom = contact_geometry(system, zeta, hyp)
    fmap = force_map(system, geom, dzeta, modes)
    return hand_dynamics(system.hand, system.g, geom, fmap, dzeta[:2])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=15)
    ap.add_argument("--number", type=int, default=2000)
    args = ap.parse_args(argv)
    print(f"median µs per full evaluation ({args.repeat} runs × {args.number} calls)")
    print(f"{'shape':16s} {'sliding':>9s} {'rolling':>9s} {'budget':>8s}")
    base = None
    for name, system in SYSTEMS.items():
        geom, dzeta = sample_states(system, 1, seed=99)[0]
        row = []
        for modes in ((Mode.SLIDE_POS, Mode.SLIDE_NEG), (Mode.STICK, Mode.SLIDE_POS)):
            timer = timeit.Timer(
                lambda modes=modes: full_evaluation(system, geom.zeta, geom.hyp, dzeta, modes)
            )
            runs = timer.repeat(repeat=args.repeat, number=args.number)
            row.append(statistics.median(runs) / args.number * 1e6)
        base = base or row[0]
        budget = BUDGET_US[name]
        print(
            f"{name:16s} {row[0]:9.1f} {row[1]:9.1f} {budget or float('nan'):8.0f}"
            f"   (sliding {row[0] / base:.2f}× the disk)"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
