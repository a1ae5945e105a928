"""The progress bars of the long commands (report, baseline, converge): an ETA on a
terminal, plain lines in a log, and step counts that match the work; the first run's
note that the model's equations compile."""

from __future__ import annotations

import io
import re

from compare.analyse import converge
from compare.cli.progress import CompileNote, Progress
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


def test_a_compile_is_noted_once_with_its_time_and_a_cached_run_says_nothing(
    capsys, monkeypatch, tmp_path
):
    """CompileNote, as the command line wraps each command: nothing when no kernel
    compiles; when some do (analytic.jit.on_compile, here called as numba's compile
    events call it), one line at the first with the cache folder, and at the end how
    long the command's compiles took (jit.compile_seconds: 12 s added here); the hook
    is put back after."""
    from analytic import jit

    previous = jit.on_compile
    with CompileNote() as note:
        note.done()
    assert capsys.readouterr().err == ""
    with CompileNote() as note:
        assert jit.on_compile is not previous
        for _ in range(3):  # three outermost compiles
            jit.on_compile(tmp_path / "numba-x")
        monkeypatch.setitem(jit._COMPILES, "seconds", jit.compile_seconds() + 12.0)
        note.done()
    assert jit.on_compile is previous
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 2, lines
    assert lines[0].startswith("twofinger: compiling the model's equations, first run only")
    assert str(tmp_path / "numba-x") in lines[0]
    assert lines[1].startswith("twofinger: compiled in 12.0 s"), lines[1]


def test_what_compiles_ahead_starts_at_the_first_compile_and_ends_with_the_command(
    capsys, tmp_path
):
    """compile_ahead: started once, at the command's first compile (not before, not
    again), named in the note; still running when the command ends, it is stopped."""
    import subprocess
    import sys

    from analytic import jit
    from compare.cli.progress import compile_ahead

    started = []

    def start():  # a process that runs until it is stopped (it waits on its stdin)
        waits = [sys.executable, "-c", "import sys; sys.stdin.read()"]
        started.append(subprocess.Popen(waits, stdin=subprocess.PIPE))
        return started[-1]

    compile_ahead(start)  # outside a command: nothing
    with CompileNote() as note:
        compile_ahead(start)
        assert not started
        jit.on_compile(tmp_path / "numba-x")
        jit.on_compile(tmp_path / "numba-x")
        assert len(started) == 1 and started[0].poll() is None
        note.done()
    assert started[0].poll() is not None  # stopped with the command
    assert "the MuJoCo side's in a second process" in capsys.readouterr().err


def test_the_kernels_compiled_ahead_are_the_ones_a_comparison_calls():
    """compare.run.ahead compiles each kernel with the types a comparison calls it with:
    the signatures a process running the MuJoCo side's kinematic run ends up with are
    those the ahead process made, on another scenario (each process fresh, so each
    lists only what it called)."""
    import json
    import subprocess
    import sys

    ahead = (
        "import json; from compare.run import ahead; "
        "print(json.dumps(ahead.compile_mujoco_side('square')))"
    )
    real = (
        "import json; from compare.run import ahead, scenario; "
        "from compare.run.analytic_run import run_analytic; "
        "from compare.run.mujoco_run import run_mujoco; "
        "run_mujoco(run_analytic(scenario.load('paper-disk')), 'kinematic'); "
        "print(json.dumps(ahead.signatures()))"
    )
    got = [
        json.loads(
            subprocess.run(
                [sys.executable, "-c", code], capture_output=True, text=True, check=True
            ).stdout.splitlines()[-1]
        )
        for code in (ahead, real)
    ]
    assert set(got[0]) == set(got[1])
    for name, sigs in got[1].items():
        assert sigs and sigs == got[0][name], name
