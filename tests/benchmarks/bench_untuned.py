"""Benchmark: the kinematic comparison on every built-in and every untuned case
(tests/data/untuned/), at the settings it now chooses for each task against the
settings it ran with before (issue 22: the MujocoSettings defaults — dt 2.5e-5 s,
t_c 5e-5 s, a 2.5 g pad on the link face, MuJoCo's multi-point collision — and the
built-ins' own [mujoco] tables), side by side in one run: each case's two runs one
after the other, so that the wall-time ratio is measured on the same machine state.

For each case and configuration: the early window's targets
(compare.analyse.early.EARLY_TARGETS) and MuJoCo's wall time; for the choice, the
chosen timestep and pad mass and the predicted |Δc|, |Δψ| beside the measured ones.
Not a test: nothing is asserted (tests/test_agreement/test_untuned.py asserts the
targets).  ``--docs`` rewrites the table between the markers in docs/mujoco-settings.md.

    python tests/benchmarks/bench_untuned.py [--docs] [--cases DIR]
"""

from __future__ import annotations

import argparse
import dataclasses
import platform
import sys
import time
from pathlib import Path

import mujoco
import numpy as np

from compare.analyse.early import early_agreement, meets_targets
from compare.run import scenario
from compare.run.analytic_run import event_records, run_analytic
from compare.run.mujoco_run import run_mujoco
from compare.run.options import RunOptions

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs" / "mujoco-settings.md"
BEGIN, END = "<!-- bench_untuned:begin -->", "<!-- bench_untuned:end -->"
#: The built-ins' [mujoco] tables before issue 22 (their files drop them now).
BEFORE_TABLES = {
    "pentagon": {
        "timestep": 1.25e-5,
        "solref_contact": (2.5e-5, 1.0),
        "solref_coupling": (2.5e-5, 1.0),
        "pad_mass": 0.00125,
    },
    "paper-hexagon": {"pad_mass": 0.00075},
}
#: What the drive did before: no depth compensation, MuJoCo's multi-point collision at
#: its default tolerance.
BEFORE_DRIVE = {"depth_compensation": "none", "multiccd": True, "ccd_tolerance": 1e-6}


UNTUNED = ROOT / "tests" / "data" / "untuned"


def cases(folder: Path = UNTUNED) -> list[str]:
    """The built-ins and every scenario file in ``folder``."""
    return [*scenario.builtin_names(), *map(str, sorted(Path(folder).glob("*.toml")))]


def _measure(ref, side, choose: bool) -> dict:
    t0 = time.perf_counter()
    mj, plant, _ = run_mujoco(ref, RunOptions(mode="kinematic", side=side), choose=choose)
    wall = time.perf_counter() - t0
    e = early_agreement(
        ref.columns, mj, event_records(ref.result), side.system.mu, plant.thresholds.stick_speed
    )
    c = [e["contact1"], e["contact2"]]
    return {
        "no_force": max(x["no_force"] for x in c),
        "raw": min(x["raw_mode_agreement"] for x in c),
        "peak": max(x["max_f_m_over_analytic_peak"] for x in c),
        "c": e["c_m_max"],
        "psi": e["psi_rad_max"],
        "meets": meets_targets(e),
        "wall": wall,
        "dt": plant.settings.timestep,
        "pad": plant.settings.pad_mass,
        "choice": plant.choice,
        "window": e["window_s"][1],
    }


def run(folder: Path = UNTUNED) -> list[dict]:
    rows = []
    for case in cases(folder):
        scn = scenario.load(case)
        ref = run_analytic(scn)
        before = dataclasses.replace(scn.mujoco, **BEFORE_DRIVE, **BEFORE_TABLES.get(scn.name, {}))
        old = _measure(ref, dataclasses.replace(scn, mujoco=before), choose=False)
        new = _measure(ref, scn.plant_side(), choose=True)
        peak = max(
            float(np.max(ref.columns[f"f{n}m"][np.asarray(ref.columns["t"]) < new["window"]]))
            for n in (1, 2)
        )
        rows.append({"name": scn.name, "peak_N": peak, "before": old, "now": new})
        print(
            f"{scn.name:14s} before {'meets' if old['meets'] else 'misses'} "
            f"{old['wall']:.2f} s, now {'meets' if new['meets'] else 'misses'} "
            f"{new['wall']:.2f} s (dt {new['dt']:g})",
            file=sys.stderr,
            flush=True,
        )
    return rows


def _cell(m: dict) -> str:
    return (
        f"{100 * m['no_force']:.1f} | {100 * m['raw']:.1f} | {m['peak']:.2f} | "
        f"{1e6 * m['c']:.2f} | {1e3 * m['psi']:.3f} | {'✓' if m['meets'] else '✗'}"
    )


def table(rows: list[dict]) -> str:
    n_before = sum(r["before"]["meets"] for r in rows)
    n_now = sum(r["now"]["meets"] for r in rows)
    wall_b = sum(r["before"]["wall"] for r in rows)
    wall_n = sum(r["now"]["wall"] for r in rows)
    lines = [
        f"Measured by `python tests/benchmarks/bench_untuned.py --docs` on {platform.machine()} "
        f"({platform.python_version()}, mujoco {mujoco.__version__}); each case's two runs "
        "back to back.  Early window: from 5 ms to the first analytic event.  Targets: no "
        "force ≤ 1 %, raw modes ≥ 95 %, force peak ≤ 1.25 × the analytic, |Δc| ≤ 20 µm, "
        "|Δψ| ≤ 5 mrad.  *Before*: dt 2.5e-5 s, t_c 5e-5 s, a 2.5 g pad on the link face, "
        "MuJoCo's multi-point collision (the built-ins with their former [mujoco] tables); "
        "*now*: the automatic choice.",
        "",
        f"Meeting every target: **{n_before} of {len(rows)} before, {n_now} of {len(rows)} "
        f"now**.  MuJoCo's wall time over all cases: {wall_b:.1f} s before, {wall_n:.1f} s "
        f"now ({wall_b / wall_n:.2f}× less).",
        "",
        "| case | peak f_m (N) | before: no force % \\| raw % \\| peak × \\| \\|Δc\\| µm \\| "
        "\\|Δψ\\| mrad \\| ok | wall (s) | now: dt (s), pad (g) | predicted \\|Δc\\| µm, "
        "\\|Δψ\\| mrad | now: no force % \\| raw % \\| peak × \\| \\|Δc\\| µm \\| \\|Δψ\\| "
        "mrad \\| ok | wall (s) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        b, n = r["before"], r["now"]
        pred = n["choice"]["predicted"]
        lines.append(
            f"| {r['name']} | {r['peak_N']:.3g} | {_cell(b).replace(' | ', ' / ')} | "
            f"{b['wall']:.2f} | {n['dt']:g}, {1e3 * n['pad']:.3g} | "
            f"{1e6 * pred['c_m']:.3g}, {1e3 * pred['psi_rad']:.3g} | "
            f"{_cell(n).replace(' | ', ' / ')} | {n['wall']:.2f} |"
        )
    return "\n".join(lines)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--docs", action="store_true", help="rewrite the table in the docs")
    p.add_argument(
        "--cases",
        type=Path,
        default=UNTUNED,
        help="a folder of scenario files (make_cases.py --out)",
    )
    args = p.parse_args(argv)
    text = table(run(args.cases))
    if args.docs:
        doc = DOCS.read_text()
        head, rest = doc.split(BEGIN)
        _, tail = rest.split(END)
        DOCS.write_text(f"{head}{BEGIN}\n{text}\n{END}{tail}")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
