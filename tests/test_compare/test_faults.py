"""Faults found by hostile inputs (issue 24), each at its mechanism: a regression test
that failed before the fix."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np

from compare.run import scenario
from mujoco_model.plant import Plant


def test_an_empty_batch_runs_nothing_instead_of_crashing():
    """mujoco.rollout dies with SIGSEGV on a batch of 0 (the local-error pass of a run
    no longer than its interval called it so); the plant returns no rows instead, and
    runs of no step end where they start."""
    scn = scenario.load("paper-disk")
    plant = Plant(scn.system, scn.mujoco)
    import mujoco

    size = mujoco.mj_stateSize(plant.model, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    assert plant.run_batch(np.empty((0, size)), np.empty((0, 5, 2))).shape == (0, size)
    x0 = np.ones((2, size))
    np.testing.assert_array_equal(plant.run_batch(x0, np.empty((2, 0, 2))), x0)


def test_a_comparison_shorter_than_the_local_error_interval_runs(tmp_path):
    """paper-disk with duration = 0.01 s (400 MuJoCo steps: allowed) exited 139 with
    no message; now it runs, and the summary says why the local-error pass has no
    seed.  In a fresh process: a regression would crash the interpreter."""
    src = scenario.resolve("paper-disk").read_text()
    lines = [
        "duration = 0.01" if line.strip().startswith("duration") else line
        for line in src.splitlines()
    ]
    path = tmp_path / "short.toml"
    path.write_text("\n".join(lines) + "\n")
    out = tmp_path / "s.json"
    run = "import sys; from compare.entry import main; sys.exit(main())"
    cmd = [sys.executable, "-c", run, "compare", str(path), "--summary", str(out)]
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=tmp_path, check=False)
    assert proc.returncode == 0, (proc.returncode, proc.stderr[-500:])
    le = json.loads(out.read_text())["local_error"]
    assert le["seeds"] == 0 and le["psi_max"] is None
    assert "not longer than one interval" in le["note"]


def _corruptions(good: str) -> dict:
    """A committed baseline's text, broken in the ways a file gets broken."""
    doc = json.loads(good)
    bad_metric = dict(doc, metrics={"x": {"value": "nan?", "band": 1.0, "tier": "mujoco"}})
    return {
        "truncated": good[: len(good) // 2],
        "empty": "",
        "a JSON list": "[1, 2, 3]",
        "another format": json.dumps(dict(doc, format="twofinger-baseline/0")),
        "no metrics": json.dumps({k: v for k, v in doc.items() if k != "metrics"}),
        "a malformed metric": json.dumps(bad_metric),
        "binary": "\udcff\udcfe\x00\x01",
    }


def test_a_corrupt_baseline_is_bad_input_naming_its_path(tmp_path, capsys):
    """`baseline check --dir` on a truncated, empty, list, wrong-format, malformed or
    binary baseline, or a folder in its place, exits 2 with one line naming the path
    (it exited 3, an internal error; the folder said "cannot write" for a read)."""
    from compare import cli
    from compare.analyse import baseline

    good = baseline.path_for(baseline.default_dir(), "paper-disk", "kinematic").read_text()
    cases = _corruptions(good)
    for label, text in [*cases.items(), ("a folder", None)]:
        d = tmp_path / label.replace(" ", "-")
        d.mkdir()
        target = baseline.path_for(d, "paper-disk", "kinematic")
        if text is None:
            target.mkdir()
        else:
            target.write_bytes(text.encode("utf-8", "surrogateescape"))
        argv = ["baseline", "check", "paper-disk", "--mode", "kinematic", "--dir", str(d)]
        code = cli.main(argv)
        err = capsys.readouterr().err.strip().splitlines()
        assert code == 2, (label, code, err)
        assert len(err) == 1 and str(target) in err[0] and "write" not in err[0], (label, err)


def test_every_mujoco_number_is_bounded_both_ways():
    """Every number of a [mujoco] table has a finite range (link_thickness, half_height,
    armature and impratio had none above: 1e300 reached MuJoCo's compiler as "vertex
    coordinate 0 is not finite", or ran), and 1e300 and -1e300 are refused naming the
    field."""
    import dataclasses
    import math

    from analytic.errors import ParameterError
    from mujoco_model.settings import MujocoSettings

    for f in dataclasses.fields(MujocoSettings):
        if f.type not in ("float", "int") or "lo" not in f.metadata:
            continue
        assert math.isfinite(f.metadata.get("hi", math.inf)), f.name
        for value in (1e300, -1e300):
            try:
                MujocoSettings(**{f.name: value})
            except ParameterError as err:
                assert f.name in str(err)
            else:
                raise AssertionError(f"{f.name} = {value} accepted")


def _refused_specs(tmp_path, cases: dict) -> dict:
    """Each sweep spec text of ``cases`` written to a file and loaded: {label: (path,
    the ParameterError's text)}; AssertionError for one that loads."""
    from analytic.errors import ParameterError
    from compare.run import sweep as specs

    out = {}
    for label, text in cases.items():
        path = tmp_path / f"{label.replace(' ', '-')}.toml"
        path.write_text(text)
        try:
            specs.load(path)
        except ParameterError as err:
            out[label] = (path, str(err))
        else:
            raise AssertionError(f"{label}: accepted")
    return out


def _spec(axes: str) -> str:
    return f'base = "paper-disk"\nmodes = ["kinematic"]\n[axes]\n{axes}\n'


def test_sweep_specs_refuse_huge_counts_and_bounds_before_allocating(tmp_path):
    """A grid count of 1e10 (MemoryError, 74.5 GiB), a 400-digit count ("Maximum
    allowed size exceeded"), a 400-digit bound (OverflowError) and a spec nested 50,000
    deep (RecursionError) exited 3; each is now a ParameterError naming the axis or the
    file, checked before any grid is built.  A grid at the limit itself (1e6 points)
    loads: its values are checked at its ends and between, not one scenario each."""
    from compare.run import sweep as specs

    big = "9" * 400
    cases = {
        "count 1e10": _spec('"physics.mu" = { grid = [0.1, 1.0, 10000000000] }'),
        "count 400 digits": _spec(f'"physics.mu" = {{ grid = [0.1, 1.0, {big}] }}'),
        "bound 400 digits": _spec(f'"physics.mu" = {{ grid = [0.1, {big}, 3] }}'),
        "nested": "x = " + "[" * 50_000 + "]" * 50_000 + "\n",
    }
    for label, (path, err) in _refused_specs(tmp_path, cases).items():
        assert str(path) in err or "physics.mu" in err, (label, err)
    limit = tmp_path / "limit.toml"
    limit.write_text(_spec(f'"physics.mu" = {{ grid = [0.1, 1.0, {specs.MAX_MEMBERS}] }}'))
    assert len(specs.load(limit).axes[0].values) == specs.MAX_MEMBERS


def test_one_spelling_per_swept_field_and_no_mode_twice(tmp_path):
    """ "task.c0" with "task.c0[0]", or "task.c0[0]" with "task.c0[00]", were both
    accepted (the row recorded both values, only the later applied); a mode listed
    twice gave two rows with one id.  Each is refused naming what repeats."""
    from compare.run import sweep as specs

    cases = {
        "vector and component": _spec(
            '"task.c0" = { list = [[-0.02, -0.13]] }\n"task.c0[0]" = { list = [-0.01] }'
        ),
        "two spellings": _spec(
            '"task.c0[0]" = { list = [-0.02] }\n"task.c0[00]" = { list = [-0.01] }'
        ),
        "a mode twice": 'base = "paper-disk"\nmodes = ["kinematic", "kinematic"]\n'
        '[axes]\n"physics.mu" = { list = [0.2] }\n',
    }
    needles = {"vector and component": "same field", "two spellings": "task.c0[00]",
               "a mode twice": "more than once"}  # fmt: skip
    for label, (_, err) in _refused_specs(tmp_path, cases).items():
        assert needles[label] in err, (label, err)
    ok = tmp_path / "ok.toml"
    ok.write_text(_spec('"task.c0[0]" = { list = [-0.02] }\n"task.c0[1]" = { list = [-0.13] }'))
    assert len(specs.load(ok).axes) == 2  # two components are two fields


def test_workers_are_bounded_by_the_cores(capsys):
    """--workers 0, -3 and more than the cores were accepted silently."""
    import os

    from compare import cli

    cores = getattr(os, "sched_getaffinity", None)
    top = len(cores(0)) if cores else os.cpu_count() or 1
    for n in (0, -3, top + 1):
        assert cli.main(["sweep", "robustness", "--workers", str(n)]) == 2
        err = capsys.readouterr().err
        assert "--workers must be in [1," in err, (n, err)


def test_an_unreadable_scenario_name_is_a_read_error(capsys):
    """A scenario path too long for the filesystem said "cannot write …" (the OSError
    of a read reached the output handler); it is a read, refused naming the path."""
    from compare import cli

    name = "x" * 5000 + ".toml"
    assert cli.main(["compare", name]) == 2
    err = capsys.readouterr().err
    assert "cannot read scenario" in err and "write" not in err, err


def test_bare_cr_line_endings_are_refused(tmp_path):
    """TOML's newlines are LF or CRLF; tomllib accepted a file with bare CRs."""
    from analytic.errors import ParameterError

    text = scenario.resolve("paper-disk").read_text().replace("\n", "\r")
    try:
        scenario.loads(text, "cr.toml")
    except ParameterError as err:
        assert "bare CR" in str(err)
    else:
        raise AssertionError("a bare-CR file was accepted")
    crlf = scenario.resolve("paper-disk").read_text().replace("\n", "\r\n")
    assert scenario.loads(crlf, "crlf.toml").name  # CRLF is TOML


def test_view_refuses_a_truncated_recording(tmp_path, capsys):
    """`view` streamed a truncated .rrd into whatever viewer held the port and exited
    0; it now has `rerun rrd verify` read the file first and refuses it, exit 2 in one
    line naming the file, before any viewer starts."""
    from compare import cli
    from compare.output.recording import write_recording

    scn = scenario.load("paper-disk")
    from compare.analyse.comparison import compare

    out = compare(scn, "kinematic", local_error=False)
    good = write_recording(
        tmp_path / "good.rrd", scn, "kinematic", out["analytic"], out["mujoco"], out["summary"]
    )
    data = good.read_bytes()
    bad = tmp_path / "truncated.rrd"
    bad.write_bytes(data[: len(data) // 2])
    assert cli._unreadable_recording(_rerun(), str(good)) is None
    assert cli.main(["view", str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(bad) in err[0] and "not a readable recording" in err[0], err


def _rerun() -> str:
    import shutil
    from pathlib import Path

    return shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))
