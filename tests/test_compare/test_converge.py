"""The convergence study (compare/converge.py, `twofinger converge`)."""

from __future__ import annotations

import json

import pytest

from compare.analyse import converge
from compare.run import scenario


@pytest.mark.slow
def test_the_study_recommends_the_committed_defaults_and_finds_the_rates():
    """On paper-disk (both kinematic drives, ~40 s): the pad drive's errors fall at first
    order in the contact time constant and its recommended settings are the committed
    ones (the cheapest that hold the contact and meet |Δc| ≤ 20 µm, |Δψ| ≤ 5 mrad); the
    rigid drive's do not fall — its separation persists at every step (no force in
    most samples).  Orders are least-squares slopes over a factor 8 in t_c: 0.8–1.2
    brackets first order against the few-% scatter of single runs (measured 1.01).
    The rigid drive's errors scatter by ±30 % from step to step with no trend (orders
    −0.08 to 0.11 measured, with reference runs that differ by 1e-13), so whether its
    *last* halving happens to lower them is a coin flip: its order is what is tested,
    below half of first order."""
    r = converge.study(scenario.load("paper-disk"), ("kinematic", "kinematic-rigid"), False)
    assert r["recommended"] is not None and r["recommended"]["settings"] == {}
    for key in ("c_m_max", "psi_rad_max"):
        assert 0.8 <= r["rates"]["kinematic"][key]["order"] <= 1.2
        assert not r["rates"]["kinematic"][key]["stalled"]
        assert r["rates"]["kinematic-rigid"][key]["order"] < 0.5
    rigid = [p for p in r["points"] if p["mode"] == "kinematic-rigid" and p["family"] == "timestep"]
    assert rigid and all(p["early"]["contact1"]["no_force"] > 0.5 for p in rigid)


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
    monkeypatch.setattr(converge, "fit", lambda ref, mode: real_fit(ref, mode, max_nfev=2))
    code = cli.main(["converge", "paper-disk", "--mode", "kinematic", "--out", str(tmp_path)])
    assert code == 0
    doc = json.loads((tmp_path / "converge-paper-disk.json").read_text())
    # default, 2 timesteps, 1 solref, 1 impratio, 1 cone, 1 solimp, 1 pad
    assert len(doc["points"]) == 8 and doc["fit"]["nfev"] <= 3
    md = (tmp_path / "converge-paper-disk.md").read_text()
    assert md.count("\n| kinematic |") == 8 and "## Recommended settings" in md
    assert (tmp_path / "converge-paper-disk.png").stat().st_size > 10_000
