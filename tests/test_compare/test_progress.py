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


def _reporter(*lines: str) -> list[str]:
    """A process that prints each of ``lines`` after reading one line of its stdin,
    then waits for its stdin to close: the test says when it reports."""
    import sys

    code = (
        "import sys\n"
        f"for line in {list(lines)!r}:\n"
        "    sys.stdin.readline(); print(line, flush=True)\n"
        "sys.stdin.read()\n"
    )
    return [sys.executable, "-c", code]


def _ahead(*lines: str):
    import subprocess

    from compare.run import ahead

    proc = subprocess.Popen(
        _reporter(*lines), stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True
    )
    return ahead.Ahead(proc)


def test_what_compiles_ahead_starts_at_the_first_compile_and_ends_with_the_command(
    capsys, tmp_path
):
    """compile_ahead: started once, at the command's first compile (not before, not
    again), named in the note; still running when the command ends, it is stopped,
    and the wait on it is taken down."""
    from analytic import jit
    from compare.cli.progress import compile_ahead

    started = []

    def start():
        started.append(_ahead())
        return started[-1]

    compile_ahead(start)  # outside a command: nothing
    with CompileNote() as note:
        compile_ahead(start)
        assert not started and jit.before_compile is None
        jit.on_compile(tmp_path / "numba-x")
        jit.on_compile(tmp_path / "numba-x")
        assert len(started) == 1 and started[0].proc.poll() is None
        assert jit.before_compile is not None
        note.done()
    assert started[0].proc.poll() is not None  # stopped with the command
    assert jit.before_compile is None
    assert "part of it in a second process" in capsys.readouterr().err


def test_the_run_waits_for_what_the_other_process_reports():
    """A kernel the other process compiles is waited for until it is reported (ready
    or failed), read as the process says it; one it does not compile, or once it has
    ended, is not waited for."""
    from compare.run import ahead

    first, second = list(ahead.KERNELS)[:2]
    other = _ahead(f"failed {first}: TypingError: why", f"ready {second}")
    try:
        other.wait_for("analytic.somewhere.else")  # not its: returns at once
        other.proc.stdin.write("go\n")
        other.proc.stdin.flush()
        other.wait_for(first)  # returns on the report: it was written after "go"
        assert first not in other.pending and second in other.pending
        other.proc.stdin.write("go\n")
        other.proc.stdin.flush()
        other.wait_for(second)
        assert second not in other.pending
    finally:
        other.stop()
    ended = _ahead()
    ended.proc.stdin.close()  # it ends without a report: nothing is left to wait for
    ended.wait_for(first)
    assert not ended.pending
    ended.stop()


def test_the_wait_is_asked_for_before_a_kernel_compiles_from_python_and_from_a_kernel(
    tmp_path,
):
    """analytic.jit.before_compile is called with the kernel's name before a Python
    call compiles it and before a kernel being compiled types a call to another (a
    fresh process on an empty cache: both compile there)."""
    import json
    import os
    import subprocess
    import sys

    code = (
        "import json; from analytic import jit; seen = []; "
        "jit.before_compile = seen.append; "
        "from compare.run import scenario; from analytic import geometry as gm; "
        "from analytic.planning import plan; scn = scenario.load('paper-disk'); "
        "p = plan(scn.system, scn.task); gm.contact_geometry(scn.system, "
        "p.y0[[0, 1, 4]], p.start.hyp); print(json.dumps(sorted(set(seen))))"
    )
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    )
    seen = json.loads(out.stdout.splitlines()[-1])
    assert "analytic.geometry.geometry_kernel" in seen  # called from Python
    assert "analytic.geometry.partials_stage" in seen  # typed in geometry_kernel


def test_the_kernels_compiled_ahead_are_the_ones_a_comparison_calls():
    """compare.run.ahead compiles each kernel with the types a comparison calls it with:
    the signatures a process running paper-disk's kinematic comparison ends up with
    are those the other process and the run's work while it waits made, on another
    scenario (each process fresh, so each lists only what it called; each on its own
    empty cache, so each compiles)."""
    import json
    import os
    import subprocess
    import sys
    import tempfile

    ahead = (
        "import json; from compare.run import ahead; "
        "ahead.compile_ahead(report=lambda line: None); "
        "ahead.compile_meanwhile('square'); "
        "print(json.dumps(ahead.signatures()))"
    )
    real = (
        "import json; from compare.run import ahead, scenario; "
        "from compare.run.analytic_run import run_analytic; "
        "from compare.run.mujoco_run import run_mujoco; "
        "run_mujoco(run_analytic(scenario.load('paper-disk')), 'kinematic'); "
        "print(json.dumps(ahead.signatures()))"
    )
    got = []
    for code in (ahead, real):
        with tempfile.TemporaryDirectory() as cache:
            env = {**os.environ, "NUMBA_CACHE_DIR": cache}
            out = subprocess.run(
                [sys.executable, "-c", code], env=env, capture_output=True, text=True,
                check=True,
            )  # fmt: skip
            got.append(json.loads(out.stdout.splitlines()[-1]))
    assert set(got[0]) == set(got[1])
    for name, sigs in got[1].items():
        assert sigs and sigs == got[0][name], name


def test_the_run_does_its_own_share_while_it_waits_for_the_integrator():
    """Ahead.wait_for runs ``meanwhile`` once, on the first wait for MEANWHILE_AT while
    the other process has not reported it (not for another kernel, not again, not once
    it is reported); a failing share does not stop the wait (the run compiles it
    later itself).  Synchronised on the reporter's stdin, not on a sleep."""
    from compare.run import ahead

    first = next(k for k in ahead.KERNELS if k != ahead.MEANWHILE_AT)
    done = []

    def share():
        done.append(len(done))
        other.proc.stdin.write("go\n")  # the report comes after the share, as in a run
        other.proc.stdin.flush()
        raise RuntimeError("a share that fails")

    other = _ahead(f"ready {ahead.MEANWHILE_AT}", f"ready {first}")
    other.meanwhile = share
    try:
        other.wait_for("analytic.somewhere.else")
        assert done == []
        other.wait_for(ahead.MEANWHILE_AT)
        assert done == [0] and ahead.MEANWHILE_AT not in other.pending
        other.wait_for(ahead.MEANWHILE_AT)  # reported: nothing more
        other.proc.stdin.write("go\n")
        other.proc.stdin.flush()
        other.wait_for(first)
        assert done == [0]
    finally:
        other.stop()
    reported = _ahead(f"ready {ahead.MEANWHILE_AT}", f"ready {first}")
    reported.meanwhile = lambda: done.append("late")
    try:
        reported.proc.stdin.write("go\ngo\n")
        reported.proc.stdin.flush()
        reported.wait_for(first)  # reads both reports
        reported.wait_for(ahead.MEANWHILE_AT)  # reported already: no share
        assert done == [0]
    finally:
        reported.stop()


def test_a_command_on_an_empty_cache_starts_the_other_process_at_once(tmp_path, capsys):
    """compile_ahead(now=True) starts the other process at once (a first run: before
    its first compile), and the first compile does not start it again."""
    from analytic import jit
    from compare.cli.progress import compile_ahead

    started = []

    def start():
        started.append(_ahead())
        return started[-1]

    with CompileNote() as note:
        compile_ahead(start, now=True)
        assert len(started) == 1 and jit.before_compile is not None
        jit.on_compile(tmp_path / "numba-x")
        assert len(started) == 1
        note.done()
    assert started[0].proc.poll() is not None
    assert "part of it in a second process" in capsys.readouterr().err


def test_an_empty_kernel_cache_is_told_apart(tmp_path, monkeypatch):
    """analytic.jit.cache_empty: true for a new cache folder, false once it holds a
    file."""
    from analytic import jit

    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    assert jit.cache_empty()
    (jit.cache_dir() / "kernel.nbi").write_bytes(b"")
    assert not jit.cache_empty()


def test_the_batch_and_the_integrator_compile_without_the_evaluation(tmp_path):
    """analytic.hybrid.evaluate_many and analytic.rk.advance, compiled for their types
    (the evaluation's address an int), compile neither the
    evaluation nor anything under it (a fresh process on an empty cache); once given
    it, the batch's rows are the evaluation's."""
    import json
    import os
    import subprocess
    import sys

    code = (
        "import json; import numpy as np; from compare.run import ahead, scenario; "
        "from analytic import hybrid, geometry\n"
        "hybrid.evaluate_many.compile(ahead.argument_types(('int64', "
        "'float64[::1]', 'float64[:, ::1]', 'int64[:, ::1]', 'float64[:, ::1]', "
        "'float64[:, ::1]')))\n"
        "k = 'analytic.rk.advance'\n"
        "ahead._kernel(k).compile(ahead.argument_types(ahead.KERNELS[k]))\n"
        "before = [len(hybrid.evaluate_kernel.signatures), "
        "len(geometry.geometry_kernel.signatures)]\n"
        "from analytic.planning import plan; from analytic.control import PDDriver\n"
        "scn = scenario.load('paper-disk'); p = plan(scn.system, scn.task)\n"
        "mode = hybrid.HybridMode((hybrid.Mode.STICK, hybrid.Mode.SLIDE_POS), p.start.hyp)\n"
        "drv = PDDriver(p.goal.theta, 36.0, 12.0).law()\n"
        "Y = np.array([p.y0[:6], p.y0[:6] + 0.01]); out = np.full((2, hybrid.INSTANT.size), 7.0)\n"
        "hybrid.evaluate_many(hybrid.evaluation_address(), scn.system.packed, Y, "
        "np.array([mode.codes] * 2), np.array([drv] * 2), out)\n"
        "one = np.full(hybrid.INSTANT.size, 7.0)\n"  # what neither writes stays 7
        "hybrid.evaluate_kernel(scn.system.packed, Y[1].copy(), mode.codes, drv, one)\n"
        "print(json.dumps(before + [np.array_equal(one, out[1], equal_nan=True)]))"
    )
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    )
    assert json.loads(out.stdout.splitlines()[-1]) == [0, 0, True]
