"""The progress bars of the long commands (report, baseline, converge): an ETA on a
terminal, plain lines in a log, and step counts that match the work."""

from __future__ import annotations

import io
import re

from compare.analyse import converge
from compare.cli.progress import Progress
from compare.run import scenario


def test_bar_shows_steps_and_an_eta_on_a_terminal():
    out = io.StringIO()
    with Progress(3, "report", file=out) as bar:
        for text in ("a / kinematic", "a / replay", "figures"):
            bar(text)
    text = out.getvalue()
    assert "report" in text and "3/3" in text
    # tqdm's "[elapsed<remaining" is the ETA
    assert re.search(r"\[\d\d:\d\d<\d\d:\d\d", text), text


def test_bar_off_in_a_log_prints_each_step(capsys):
    with Progress(2, "converge") as bar:  # stderr is not a terminal under pytest
        bar("kinematic: default {}")
        bar.write("a result line")
    captured = capsys.readouterr()
    assert "  kinematic: default {}" in captured.out and "a result line" in captured.out
    assert captured.err == ""  # no bar characters in a log


def test_study_steps_match_the_points_it_runs(monkeypatch):
    """study() calls progress once per point and once for the fit: as many as
    study_steps says (run_point and fit are replaced by stubs)."""
    scn = scenario.load("paper-disk")

    def fake_point(ref, mode, family, kw, base=None, mode_horizon=None):
        return converge.Point(mode, family, kw, None, "finished", 0.0)

    monkeypatch.setattr(converge, "run_point", fake_point)
    monkeypatch.setattr(converge, "fit", lambda ref, mode, base=None: None)
    monkeypatch.setattr(converge, "recommend", lambda points, dt0, usable=None: None)
    monkeypatch.setattr(converge, "rate", lambda points, key: {})
    for with_fit in (True, False):
        calls = []
        converge.study(scn, with_fit=with_fit, progress=calls.append)
        assert len(calls) == converge.study_steps(scn, with_fit=with_fit) > 10
