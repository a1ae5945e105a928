"""`twofinger report` on a reduced set (one scenario, one mode) — the full run is the
same code over every built-in scenario and mode."""

from __future__ import annotations

from compare.output import report
from compare.run import scenario


def test_report_writes_pages_plots_and_index(tmp_path, monkeypatch):
    monkeypatch.setattr(scenario, "builtin_names", lambda: ["paper-disk"])
    monkeypatch.setattr(report, "MODES", ("kinematic",))
    steps = []
    index = report.write_reports(tmp_path, progress=steps.append)
    assert len(steps) == report.report_steps() == 2  # the comparison, the reproduction
    text = (tmp_path / "paper-disk.md").read_text()
    assert "### kinematic" in text and "| psi |" in text and "| mechanism |" in text
    assert "Drive: " in text and "Start: pre-loaded" in text and "Before the first" in text
    assert (tmp_path / "paper-disk-kinematic_series.png").stat().st_size > 10_000
    assert (tmp_path / "paper-disk-kinematic_modes.png").stat().st_size > 10_000
    overview = index.read_text()
    assert "[paper-disk](paper-disk.md)" in overview
    (row,) = [x for x in overview.splitlines() if x.startswith("| [paper-disk]")]
    assert row.count("|") == 7 and "| kinematic | finished |" in row  # one table row
    assert (tmp_path / "reproduction.md").exists()
