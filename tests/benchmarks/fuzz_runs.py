"""Mutated scenarios through the runs (issue 12): ``python tests/benchmarks/fuzz_runs.py [N]``.

Seeded: N (default 300) built-in scenarios, each with one or two numeric fields rescaled
(×0.5 … ×2, sign flips, ×10⁻⁹ … ×10⁹) and the duration held to at most 0.3 s; half go
through the analytic run (``twofinger simulate``'s path), half through a kinematic
comparison (``twofinger compare``'s).  Each ends as a result (finished or not), as a
refusal (a TwofingerError, which the CLI reports in one line with exit 2), or as a
crash — any other exception, which the CLI would report as an internal error (exit 3).
Prints the counts; exits 1 if anything crashed.  Not a test: it takes minutes.
"""

from __future__ import annotations

import collections
import copy
import dataclasses
import sys
import time
import tomllib
import traceback

import numpy as np

from analytic.errors import TwofingerError
from compare.analyse.comparison import compare
from compare.run import scenario
from compare.run.analytic_run import run_analytic

FACTORS = (-1.0, 1e-9, 1e-3, 0.5, 0.9, 1.1, 2.0, 10.0, 1e3, 1e9)


def mutated(rng, bases):
    name = sorted(bases)[rng.integers(len(bases))]
    data = copy.deepcopy(bases[name])
    done = []
    for _ in range(rng.integers(1, 3)):
        table = ("hand", "object", "physics", "task", "mujoco")[rng.integers(5)]
        numeric = [k for k, v in data.get(table, {}).items()
                   if isinstance(v, int | float) and not isinstance(v, bool)]  # fmt: skip
        if not numeric:
            continue
        key = numeric[rng.integers(len(numeric))]
        data[table][key] = data[table][key] * FACTORS[rng.integers(len(FACTORS))]
        done.append(f"{table}.{key}")
    data["task"]["duration"] = min(float(data["task"].get("duration", 0.93)), 0.3)
    return name, data, done


def main(n: int = 300, seed: int = 12) -> int:
    bases = {k: tomllib.loads((scenario.SCENARIO_DIR / f"{k}.toml").read_text())
             for k in scenario.builtin_names()}  # fmt: skip
    rng = np.random.default_rng(seed)
    counts, crashes, t0 = collections.Counter(), [], time.perf_counter()
    for k in range(n):
        name, data, done = mutated(rng, bases)
        path = "simulate" if k % 2 == 0 else "compare"
        try:
            scn = scenario.from_data(data, f"<fuzz {k}>", name)
            if path == "simulate":
                run = run_analytic(scn)
                outcome = "finished" if run.result.success else "did not finish"
            else:
                s = compare(dataclasses.replace(scn), "kinematic").summary["status"]
                ok = s["analytic"] == "finished" and s["mujoco"] == "finished"
                outcome = "finished" if ok else "did not finish"
        except TwofingerError as err:
            outcome = "refused: " + type(err).__name__
        except Exception as err:  # a crash: what exit code 3 would report
            outcome = "CRASH"
            crashes.append((k, path, name, done, f"{type(err).__name__}: {err}",
                            traceback.format_exc(limit=3)))  # fmt: skip
        counts[(path, outcome)] += 1
    wall = time.perf_counter() - t0
    print(f"{n} mutated scenarios (seed {seed}) in {wall:.0f} s")
    for (path, outcome), c in sorted(counts.items()):
        print(f"  {path:9s} {outcome:45s} {c:4d}")
    for crash in crashes:
        print("CRASH", *crash[:5], sep="\n  ")
        print(crash[5])
    print(f"crashes (tracebacks): {len(crashes)}")
    return 1 if crashes else 0


if __name__ == "__main__":
    sys.exit(main(*(int(a) for a in sys.argv[1:2])))
