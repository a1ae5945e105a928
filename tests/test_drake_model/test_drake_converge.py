"""`twofinger converge --engine drake`: Drake's study around its chosen settings — every
family run and measured, a recommendation that holds both contacts, a mode Drake does
not run refused by name.  Skipped where Drake is not installed."""

from __future__ import annotations

import json

import pytest

from compare.run.engines import ENGINES

pytest.importorskip("pydrake", reason=ENGINES["drake"].missing())

from compare import cli
from compare.analyse import drake_converge
from compare.run import scenario


@pytest.mark.slow
def test_the_drake_study_runs_every_family_and_recommends_a_held_point(tmp_path):
    src = scenario.resolve("paper-disk").read_text()
    path = tmp_path / "short.toml"  # 20 ms: no analytic event, the window is the run
    path.write_text(src.replace("duration = 0.93", "duration = 0.02"))
    argv = ["converge", str(path), "--engine", "drake", "--mode", "replay", "--out", str(tmp_path)]
    assert cli.main(argv) == 0
    result = json.loads((tmp_path / "converge-paper-disk-drake.json").read_text())
    rows = result["modes"]["replay"]["points"]
    families = {r["family"] for r in rows}
    assert families == {"chosen", "timestep", "solver", "stiffness"}
    assert len(rows) == drake_converge.study_steps(("replay",))
    rec = result["modes"]["replay"]["recommended"]
    held = [r for r in rows if r["held"]]
    assert rec is not None and held
    assert rec["settings"] in [r["settings"] for r in held]
    keys = ("psi_rad_max", "c_m_max")
    best = {k: min(r["early"][k] for r in held) for k in keys}
    ratio = {id(r): max(r["early"][k] / best[k] for k in keys) for r in held}
    pick = next(r for r in held if r["settings"] == rec["settings"])
    near = [r for r in held if ratio[id(r)] <= drake_converge.NEAR_BEST]
    assert pick in near or (not near and ratio[id(pick)] == min(ratio.values()))
    assert (
        (tmp_path / "converge-paper-disk-drake.md")
        .read_text()
        .startswith("# Drake's convergence study: paper-disk")
    )


def test_a_mode_drake_does_not_run_is_refused(tmp_path, capsys):
    argv = ["converge", "paper-disk", "--engine", "drake", "--mode", "kinematic",
            "--out", str(tmp_path)]  # fmt: skip
    assert cli.main(argv) == 2
    assert "drake engine runs the modes replay, closed-loop" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())
