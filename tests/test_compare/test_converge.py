"""The convergence study (compare/converge.py, `twofinger converge`)."""

from __future__ import annotations

import json

import pytest

from compare.analyse import converge
from compare.run import scenario


@pytest.mark.slow
def test_the_study_recommends_the_automatic_choice_and_finds_the_rates():
    """On paper-disk (both kinematic drives, ~20 s): the pad drive's study, around the
    settings the comparison chooses for the task, recommends exactly those (the
    cheapest point that meets the targets at the choice's aim with a contact stiff
    enough); its errors fall at least at first order in the contact time constant
    (|Δψ|: Euler's lag, order 0.94; |Δc|: the depth law's error, order 1.7 as the pad
    mass stays at its cap); the rigid drive's do not fall — its separation persists at
    every step (no force in most samples).  Orders are least-squares slopes over a
    factor 16 in t_c; 0.8 leaves room for the few-% scatter of single runs.  The rigid
    drive's errors scatter by ±30 % from step to step with no trend (orders −0.08 to
    0.11 measured, with reference runs that differ by 1e-13), so whether its *last*
    halving happens to lower them is a coin flip: its order is what is tested, below
    half of first order."""
    r = converge.study(scenario.load("paper-disk"), ("kinematic", "kinematic-rigid"), False)
    assert r["recommended"] is not None and r["recommended"]["settings"] == {}
    assert r["automatic"]["grid_steps_to_recommended"] == 0
    for key in ("c_m_max", "psi_rad_max"):
        assert r["rates"]["kinematic"][key]["order"] >= 0.8
        assert not r["rates"]["kinematic"][key]["stalled"]
        assert r["rates"]["kinematic-rigid"][key]["order"] < 0.5
    rigid = [p for p in r["points"] if p["mode"] == "kinematic-rigid" and p["family"] == "timestep"]
    assert rigid and all(p["early"]["contact1"]["no_force"] > 0.5 for p in rigid)


#: The choice aims at half the budget with Euler's lag bounded by the disks' κ = 4;
#: polygons measure κ ≈ 1.2, so there it may be up to two halvings finer than the
#: cheapest point that meets its criteria (pent-01: 1.25e-5 s against 5e-5 s).
CHOICE_MARGIN_STEPS = 2


@pytest.mark.slow
@pytest.mark.parametrize("case", ["disk-13", "quad-03", "pent-01"])
def test_the_study_of_any_scenario_file_agrees_with_the_automatic_choice(case):
    """A scenario file of one's own (three untuned cases: a disk, a stick/slide
    quadrilateral, a fast-turning pentagon): the choice meets the targets (the
    `default` point) and the study's recommendation is the choice or at most
    CHOICE_MARGIN_STEPS halvings coarser — never finer."""
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "data" / "untuned" / f"{case}.toml"
    r = converge.study(scenario.load(str(path)), ("kinematic",), False)
    default = next(p for p in r["points"] if p["family"] == "default")
    assert default["meets"], default["early"]
    assert 0 <= r["automatic"]["grid_steps_to_recommended"] <= CHOICE_MARGIN_STEPS


@pytest.mark.slow  # a convergence study, ~4 s
def test_converge_cli_writes_table_plot_and_json(tmp_path, monkeypatch):
    """A reduced study through the CLI (two timesteps, one variant per family, a
    two-evaluation fit) writes the three files, and the table has a row per point."""
    from compare import cli

    monkeypatch.setattr(converge, "TIMESTEPS", (1e-4, 5e-5))
    monkeypatch.setattr(converge, "SOLREF_FACTORS", (5.0,))
    monkeypatch.setattr(converge, "IMPRATIOS", (10.0,))
    monkeypatch.setattr(converge, "IMPEDANCES", ((0.9, 0.95),))
    monkeypatch.setattr(converge, "PAD_FACTORS", (2.0,))
    real_fit = converge.fit
    monkeypatch.setattr(
        converge, "fit", lambda ref, mode, base=None: real_fit(ref, mode, max_nfev=2, base=base)
    )
    code = cli.main(["converge", "paper-disk", "--mode", "kinematic", "--out", str(tmp_path)])
    assert code == 0
    doc = json.loads((tmp_path / "converge-paper-disk.json").read_text())
    # default, 2 timesteps, 1 solref, 1 impratio, 1 cone, 1 solimp, 1 pad
    assert len(doc["points"]) == 8 and doc["fit"]["nfev"] <= 3
    md = (tmp_path / "converge-paper-disk.md").read_text()
    assert md.count("\n| kinematic |") == 8 and "## Recommended settings" in md
    assert (tmp_path / "converge-paper-disk.png").stat().st_size > 10_000
