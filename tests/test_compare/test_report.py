"""`twofinger report` on a reduced set (one scenario, one mode) — the full run is the
same code over every built-in scenario and mode."""

from __future__ import annotations

from compare.output.report import comparisons, sweeps
from compare.run import scenario


def test_report_writes_pages_plots_and_index(tmp_path, monkeypatch):
    from compare.run import sweep_spec

    monkeypatch.setattr(scenario, "builtin_names", lambda: ["paper-disk"])
    monkeypatch.setattr(comparisons, "MODES", ("kinematic",))
    monkeypatch.setattr(sweep_spec, "builtin_names", list)  # test_report_draws_the_sweeps' maps
    steps = []
    index = comparisons.write_reports(tmp_path, progress=steps.append)
    assert len(steps) == comparisons.report_steps() == 2  # the comparison, the reproduction
    assert "[Sweeps: maps over parameters and perturbations](sweeps.md)" in index.read_text()
    text = (tmp_path / "paper-disk.md").read_text()
    assert "### kinematic" in text and "| psi |" in text and "| mechanism |" in text
    assert "Drive: " in text and "Start: pre-loaded" in text and "Before the first" in text
    assert (tmp_path / "paper-disk-kinematic_series.png").stat().st_size > 10_000
    assert (tmp_path / "paper-disk-kinematic_modes.png").stat().st_size > 10_000
    overview = index.read_text()
    assert "[paper-disk](paper-disk.md)" in overview
    (row,) = [x for x in overview.splitlines() if x.startswith("| [paper-disk]")]
    assert row.count("|") == 10 and "| kinematic | MuJoCo | finished | **pass** |" in row
    assert (tmp_path / "reproduction.md").exists()


def test_the_overview_has_a_row_per_engine_with_drakes_labels():
    """A three-way comparison's summary gives a MuJoCo row (its onsets counted by
    Drake's labels) and a Drake row (its own onsets and goal)."""

    def sig(onset, label=None):
        out = {"onset": onset, "mechanism": None}
        return out | ({"engines": {"label": label}} if label else {})

    goal = {"c_error": 1e-3, "psi_error": -0.03}
    s = {
        "status": {"mujoco": "finished", "drake": "failed", "drake_failed_at": 0.5},
        "divergence": {
            "signals": {
                "theta1": sig(0.1, "engine-specific"),
                "psi": sig(0.2, "shared"),
                "c": sig(0.3, "engine-specific"),
            }
        },
        "goal": {"analytic": goal, "mujoco": goal},
        "drake": {
            "divergence": {"signals": {"theta1": sig(None), "psi": sig(0.4), "c": sig(None)}},
            "goal": {"analytic": goal, "drake": None},
        },
    }
    mj, dr = comparisons._overview_rows("paper-disk", "replay", s)
    assert "| replay | MuJoCo | finished | **fail**: 3 of 3 (first theta1 at 0.100 s) |" in mj
    assert "| 0.100 s / 0.200 s / 0.300 s |" in mj
    assert mj.endswith("| 2 engine-specific, 1 shared |")
    assert "| replay | Drake | failed at 0.500 s | **fail**: 1 of 3 (first psi at 0.400 s) |" in dr
    assert "| — / 0.400 s / — |" in dr
    assert dr.endswith("| 1.00 mm, -0.030 rad | — | — |")
    assert mj.count("|") == dr.count("|") == comparisons._OVERVIEW_HEAD[-1].count("|")


def test_report_draws_the_built_in_sweeps_maps(tmp_path, monkeypatch):
    """Each built-in sweep spec becomes a section of sweeps.md with its map, its table
    and its recording beside it; the members run afresh (one progress step each)."""
    from compare.io import read_parquet
    from compare.run import sweep_spec

    specs = tmp_path / "specs"
    specs.mkdir()
    (specs / "tiny.toml").write_text(
        'base = "paper-disk"\nmodes = ["kinematic"]\n'
        '[map]\nkind = "agreement"\nx = "physics.mu"\ny = "task.c0[1]"\n'
        '[axes]\n"task.duration" = { list = [0.05] }\n'
        '"physics.mu" = { list = [0.1, 0.2] }\n"task.c0[1]" = { list = [-0.13, -0.128] }\n'
    )
    monkeypatch.setattr(sweep_spec, "SWEEP_DIR", specs)
    steps = []
    page = sweeps.write_sweeps(tmp_path, steps.append, workers=1).read_text()
    assert len(steps) == 4 and all(s.startswith("sweep tiny: member") for s in steps)
    assert "## Agreement map: `tiny`" in page and "![tiny](sweep-tiny.png)" in page
    assert "4 members over physics.mu from 0.1 to 0.2 (2 values)" in page
    for suffix in (".png", ".rrd", ".parquet"):
        assert (tmp_path / f"sweep-tiny{suffix}").stat().st_size > 1000, suffix
    table, meta = read_parquet(tmp_path / "sweep-tiny.parquet")
    assert list(table["status"]) == ["ok"] * 4 and meta["twofinger.sweep"]["base"] == "paper-disk"
