"""Drake's glide choice (compare.run.drake_run.choose) on cases it was not tuned for:
untuned cases of tests/data/untuned/ (random draws around the paper's hand, made for
MuJoCo's settings before the Drake engine existed), chosen by a rule fixed before any
was run — every fourth disk case (disk-01, -05, …, -21) and the first of each polygon
family.  Each runs in both torque-driven modes to its first analytic event (the early
window the choice aims at), at the settings the choice gives.

Per case and mode: the chosen k and δt, the task's least f_n / (μ|v_t|), the glide
margin μ|v_t|·δt·k / f_n the choice predicts (≤ GLIDE_SHARE), the early window's
no-force shares, raw-mode agreement, force peak, |Δψ| and |Δc|, whether the contacts
hold (compare.analyse.early.TORQUE_HELD) and Drake's wall time.  Not a test:
nothing is asserted; docs/engines.md quotes the table.

    python tests/benchmarks/drake_untuned.py [TOML ...]
"""

from __future__ import annotations

import dataclasses
import os
import platform
import sys
import time
from pathlib import Path

from compare.analyse.early import TORQUE_HELD, early_agreement, holds
from compare.run import scenario
from compare.run.analytic_run import event_records, run_analytic
from compare.run.drake_run import choose, drake_settings, run_drake

UNTUNED = Path(__file__).resolve().parents[1] / "data" / "untuned"
CASES = [
    *(f"disk-{k:02d}" for k in range(1, 25, 4)),
    "pent-01",
    "quad-01",
    "square-01",
]


def row(path: Path, mode: str) -> str:
    scn = scenario.load(str(path))
    full = run_analytic(scn)
    events = event_records(full.result)
    first = events[0]["t"] if events else float(full.result.t[-1])
    if full.result.status != "finished" and not events:
        return f"| {path.stem} | {mode} | analytic {full.result.status} | | | | | | | | |"
    short = dataclasses.replace(scn, task=dataclasses.replace(scn.task, duration=first))
    ref = run_analytic(short)
    settings, record = choose(ref, drake_settings(short))
    t0 = time.perf_counter()
    cols, _, _ = run_drake(ref, mode, settings=settings)
    wall = time.perf_counter() - t0
    e = early_agreement(ref.columns, cols, event_records(ref.result), scn.system.mu, 1e-3)
    if not e.get("samples"):
        return f"| {path.stem} | {mode} | no samples | | | | | | | | |"
    c1, c2 = e["contact1"], e["contact2"]
    margin = settings.timestep * settings.stiffness / record["min_f_over_mu_slip_Ns_per_m"]
    peak = max(c1["max_f_m_over_analytic_peak"], c2["max_f_m_over_analytic_peak"])
    return (
        f"| {path.stem} | {mode} | {settings.stiffness:.3g} | {settings.timestep:g} "
        f"| {record['min_f_over_mu_slip_Ns_per_m']:.3g} | {margin:.2f} "
        f"| {100 * c1['no_force']:.1f} / {100 * c2['no_force']:.1f} "
        f"| {100 * c1['raw_mode_agreement']:.1f} / {100 * c2['raw_mode_agreement']:.1f} "
        f"| {peak:.2f} | {1e3 * e['psi_rad_max']:.3g} / {1e6 * e['c_m_max']:.3g} "
        f"| {'yes' if holds(e, TORQUE_HELD) else 'no'} | {first:.3f} | {wall:.1f} |"
    )


def main() -> None:
    paths = [Path(p) for p in sys.argv[1:]] or [UNTUNED / f"{c}.toml" for c in CASES]
    print(f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}")
    print(
        "| case | mode | k (N/m) | δt (s) | min f/(μ|v_t|) (N s/m) | glide margin "
        "| no force 1 / 2 (%) | raw modes 1 / 2 (%) | peak / analytic | |Δψ| mrad / |Δc| µm "
        "| held | window (s) | Drake (s) |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for path in paths:
        for mode in ("replay", "closed-loop"):
            print(row(path, mode), flush=True)


if __name__ == "__main__":
    main()
