"""`twofinger converge --engine drake`: Drake's study around its chosen settings — every
family run and measured, a recommendation that holds both contacts, a mode Drake does
not run refused by name.  Skipped where Drake is not installed."""

from __future__ import annotations

import json
import types

import pytest

from compare.run.engines import ENGINES

pytest.importorskip("pydrake", reason=ENGINES["drake"].missing())

from compare import cli
from compare.analyse import drake_converge
from compare.run import scenario
from compare.run.analytic_run import run_analytic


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
    ref = run_analytic(scenario.load(path))
    assert len(rows) == drake_converge.study_steps(ref, ("replay",))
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


@pytest.mark.parametrize("timestep", [1e-5, 7e-6])
def test_study_steps_count_the_points_when_the_choice_cuts_the_step(monkeypatch, timestep):
    """The choice's step is one of the study's TIMESTEPS (that point is not run twice)
    or was cut to keep the depth small (then every timestep point runs): the progress
    bar's total follows."""
    from drake_model.settings import DrakeSettings

    base = DrakeSettings(timestep=timestep)
    record = {"min_f_over_mu_slip_Ns_per_m": 100.0}
    monkeypatch.setattr(drake_converge, "choose", lambda ref, settings: (base, record))
    points = drake_converge.points_of(base, 100.0)
    in_family = sum(1 for dt in drake_converge.TIMESTEPS if abs(dt - timestep) < 1e-12)
    assert len(points) == 1 + len(drake_converge.TIMESTEPS) - in_family + len(
        drake_converge.LAGGED_TIMESTEPS
    ) + len(drake_converge.STIFFNESS_FACTORS)
    ref = types.SimpleNamespace(scenario=None)  # the choice is stubbed: no analytic run
    assert drake_converge.study_steps(ref, ("replay", "closed-loop")) == 2 * len(points)


def test_a_mode_drake_does_not_run_is_refused(tmp_path, capsys):
    argv = ["converge", "paper-disk", "--engine", "drake", "--mode", "kinematic",
            "--out", str(tmp_path)]  # fmt: skip
    assert cli.main(argv) == 2
    assert "drake engine runs the modes replay, closed-loop" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())
