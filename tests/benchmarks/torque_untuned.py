"""The torque-driven comparisons on the built-ins and the untuned cases
(tests/data/untuned/): per case and mode the contact's chosen t_c beside the rattle
law's own, the early window's no-force shares, raw-mode agreement (up to the modes'
horizons), force peak, penetration, whether the contact holds, and MuJoCo's wall
time — the table docs/torque-driven.md quotes.

    python tests/benchmarks/torque_untuned.py [SCENARIO_OR_TOML ...]
"""

from __future__ import annotations

import sys
from pathlib import Path

from compare.analyse.comparison import compare
from compare.run.scenario import builtin_names, load

UNTUNED = Path(__file__).resolve().parents[1] / "data" / "untuned"


def row(name: str, mode: str) -> str:
    s = compare(load(name), mode, local_error=False).summary
    if "early" not in s or not s["early"].get("samples"):
        return f"| {Path(name).stem} | {mode} | {s['status']['mujoco']} | | | | | | | |"
    e, ch = s["early"], s["mujoco"]["manifest"]["choice"]
    c1, c2 = e["contact1"], e["contact2"]
    pk = max(c1["max_f_m_over_analytic_peak"], c2["max_f_m_over_analytic_peak"])
    return (
        f"| {Path(name).stem} | {mode} | {ch['fields']['solref_contact']['value'][0]:.3g} "
        f"| {ch['law_tc_s']:.3g} | {100 * c1['no_force']:.1f} / {100 * c2['no_force']:.1f} "
        f"| {100 * c1['raw_mode_agreement']:.1f} / {100 * c2['raw_mode_agreement']:.1f} "
        f"| {pk:.2f} | {1e6 * e['penetration_max_m']:.1f} | {e['samples']} "
        f"| {'yes' if ch['measured']['held'] else 'no'} | {s['timings']['mujoco_s']:.2f} |"
    )


def main() -> None:
    names = sys.argv[1:] or [*builtin_names(), *map(str, sorted(UNTUNED.glob("*.toml")))]
    print(
        "| case | mode | t_c (s) | law t_c (s) | no force 1 / 2 (%) | raw modes 1 / 2 (%) "
        "| peak / analytic | penetration (µm) | samples | held | MuJoCo (s) |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for name in names:
        for mode in ("replay", "closed-loop"):
            print(row(name, mode), flush=True)


if __name__ == "__main__":
    main()
