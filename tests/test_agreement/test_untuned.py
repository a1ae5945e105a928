"""Agreement on scenarios nobody tuned (issue 22): every built-in and every case of
tests/data/untuned/ (drawn by its make_cases.py: 24 disks with μ 0.1–0.4, gains
(16, 8)…(64, 16) and peak normal forces 0.38–52 N, 10 squares, quadrilaterals and
pentagons starting slide/slide or stick/slide) meets the early window's targets in the
kinematic comparison at the settings the comparison chooses for it — no [mujoco]
table anywhere.  The targets are EARLY_TARGETS, fixed before the cases were drawn."""

from __future__ import annotations

from pathlib import Path

import pytest

from compare.analyse.early import early_agreement, meets_targets, target_ratios
from compare.run import scenario
from compare.run.analytic_run import event_records, run_analytic
from compare.run.mujoco_run import run_mujoco

UNTUNED = sorted((Path(__file__).resolve().parents[1] / "data" / "untuned").glob("*.toml"))
CASES = [*scenario.builtin_names(), *map(str, UNTUNED)]


def test_the_untuned_set_is_there():
    """The set the issue asks for: ≥ 20 disks, ≥ 6 polygons, no [mujoco] table."""
    names = [p.stem for p in UNTUNED]
    assert sum(n.startswith("disk") for n in names) >= 20
    assert sum(not n.startswith("disk") for n in names) >= 6
    assert not any(scenario.load(str(p)).pinned for p in UNTUNED)


@pytest.mark.agreement
@pytest.mark.parametrize("case", CASES, ids=lambda c: Path(c).stem)
def test_the_kinematic_comparison_meets_the_early_targets(case):
    scn = scenario.load(case)
    ref = run_analytic(scn)
    mj, plant, _ = run_mujoco(ref, "kinematic")
    early = early_agreement(
        ref.columns, mj, event_records(ref.result), scn.system.mu, plant.thresholds.stick_speed
    )
    assert plant.choice is not None and plant.choice["applied"] in ("automatic", "mixed")
    ratios = {k: round(v, 3) for k, v in target_ratios(early).items()}
    assert meets_targets(early), f"{scn.name}: measured / allowed {ratios}"
