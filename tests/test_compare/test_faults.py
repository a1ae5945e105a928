"""Faults found by hostile inputs (issue 24), each at its mechanism: a regression test
that failed before the fix."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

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
        "nested too deep": "[" * 100_000 + "]" * 100_000,
        "a negative band": json.dumps(
            dict(doc, metrics={"x": {"value": 1.0, "band": -1.0, "tier": "mujoco"}})
        ),
        "another scenario": json.dumps(dict(doc, scenario="x")),
        "another mode": json.dumps(dict(doc, mode="x")),
    }


def test_a_corrupt_baseline_is_bad_input_naming_its_path(tmp_path, capsys):
    """`baseline check --dir` on a truncated, empty, list, wrong-format, malformed,
    binary or deeply nested baseline, one with a negative band or of another
    comparison, or a folder or /dev/zero in its place, exits 2 with one line naming
    the path (it exited 3, an internal error; the folder said "cannot write" for a
    read; /dev/zero hung; the others were accepted)."""
    from compare import cli
    from compare.analyse import baseline_files

    committed = baseline_files.path_for(baseline_files.default_dir(), "paper-disk", "kinematic")
    good = committed.read_text()
    cases = _corruptions(good)
    special = [("a folder", None)] + ([("/dev/zero", None)] if Path("/dev/zero").exists() else [])
    for label, text in [*cases.items(), *special]:
        d = tmp_path / label.replace(" ", "-").replace("/", "")
        d.mkdir()
        target = baseline_files.path_for(d, "paper-disk", "kinematic")
        if label == "a folder":
            target.mkdir()
        elif label == "/dev/zero":  # was read for ever
            target.symlink_to("/dev/zero")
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
    from compare.run import sweep_spec as specs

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
    from compare.run import sweep_spec as specs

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
    from compare.run import sweep_spec as specs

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
    """TOML's newlines are LF or CRLF; tomllib accepted a file with bare CRs — and the
    check on the text never fired on a file, because read_text() turned every CR
    into a newline first.  Scenario and sweep files are read as bytes now."""
    from analytic.errors import ParameterError
    from compare.run import sweep_spec as specs

    text = scenario.resolve("paper-disk").read_text()
    cases = {
        "scenario": (text, scenario.load),
        "sweep spec": (_spec('"physics.mu" = { list = [0.2, 0.3] }'), specs.load),
    }
    for label, (body, load) in cases.items():
        cr, crlf = tmp_path / f"cr-{label[0]}.toml", tmp_path / f"crlf-{label[0]}.toml"
        cr.write_bytes(body.replace("\n", "\r").encode())
        crlf.write_bytes(body.replace("\n", "\r\n").encode())
        try:
            load(str(cr))
        except ParameterError as err:
            assert "bare CR" in str(err) and str(cr) in str(err), (label, err)
        else:
            raise AssertionError(f"a bare-CR {label} file was accepted")
        assert load(str(crlf))  # CRLF is TOML


def test_mujoco_values_in_their_ranges_that_crashed_are_refused():
    """Values the field ranges let through and MuJoCo then failed on (exit 3): a pad
    of 1e-300 kg (below MuJoCo's 1e-15 kg), a zero time constant (ZeroDivisionError),
    dmin 1e-300 (non-finite residuals), a damping ratio of 1e-300 (the automatic
    choice then misreported another field)."""
    import pytest

    from analytic.errors import ParameterError
    from mujoco_model.settings import MujocoSettings

    cases = {
        "pad_mass": {"pad_mass": 1e-300},
        "solref_coupling[0] (time constant)": {"solref_coupling": (0.0, 1.0)},
        "solref_contact[0] (time constant)": {"solref_contact": (0.0, 1.0)},
        "solimp_contact: dmin and dmax": {"solimp_contact": (1e-300, 0.999, 0.001, 0.5, 2.0)},
        "solimp_coupling: dmin and dmax": {"solimp_coupling": (1e-300, 0.999, 0.001, 0.5, 2.0)},
        "solref_contact[1] (damping ratio)": {"solref_contact": (5e-5, 1e-300)},
        "solimp_contact: width": {"solimp_contact": (0.9, 0.95, 0.0, 0.5, 2.0)},
    }
    for field, kwargs in cases.items():
        with pytest.raises(ParameterError) as info:
            MujocoSettings(**kwargs)
        assert field.split(" ")[0].split(":")[0] in str(info.value), (field, info.value)


def test_a_run_shorter_than_ten_steps_is_bad_input(tmp_path, capsys):
    """8 MuJoCo steps was a MuJoCo failure (exit 1, a summary written) although the
    README lists the 10-step minimum among the bad inputs."""
    from compare import cli

    path = tmp_path / "tiny.toml"
    path.write_text(_short_scenario(0.0004))
    assert cli.main(["compare", str(path), "--summary", str(tmp_path / "s.json")]) == 2
    assert "at least 10 are needed" in capsys.readouterr().err
    assert not (tmp_path / "s.json").exists()


def test_usage_errors_are_one_line(capsys):
    """argparse printed its usage block before the error: four lines for `--workers
    1.5`."""
    from compare import cli

    for argv in (["sweep", "robustness", "--workers", "1.5"], ["compare"], ["nonsense"]):
        try:
            cli.main(argv)
        except SystemExit as err:
            assert err.code == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "error:" in err[0] and "--help" in err[0], (argv, err)


def test_an_interrupted_recording_leaves_no_rerun_warning(tmp_path, capfd):
    """SIGTERM while the recording was being written added Rerun's "Dropping data in
    BinaryStreamStorage" line to the one-line message."""
    import pytest
    import rerun as rr

    from compare.output.recording.stream import _stream

    with pytest.raises(KeyboardInterrupt), _stream(tmp_path / "r.rrd", "x", "x") as rec:
        for i in range(20000):
            rec.set_time("t", duration=i * 1e-3)
            rec.log("/a", rr.Scalars(float(i)))
        raise KeyboardInterrupt
    assert "Dropping data" not in capfd.readouterr().err
    assert not (tmp_path / "r.rrd").exists()


def test_view_refuses_a_truncated_recording(tmp_path, capsys):
    """`view` streamed a truncated .rrd into whatever viewer held the port and exited
    0; it now has `rerun rrd verify` read the file first and refuses it, exit 2 in one
    line naming the file, before any viewer starts."""
    from compare import cli
    from compare.cli import commands_view
    from compare.output.recording.comparison import write_recording

    scn = scenario.load("paper-disk")
    from compare.analyse.comparison import compare

    out = compare(scn, "kinematic", local_error=False)
    good = write_recording(
        tmp_path / "good.rrd", scn, "kinematic", out.analytic, out.mujoco, out.summary
    )
    data = good.read_bytes()
    bad = tmp_path / "truncated.rrd"
    bad.write_bytes(data[: len(data) // 2])
    assert commands_view._unreadable_recording(_rerun(), str(good)) is None
    empty = tmp_path / "empty.rrd"
    empty.write_bytes(b"")  # rerun rrd verify passes it
    for path in (bad, empty):
        assert cli.main(["view", str(path)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and str(path) in err[0] and "not a readable recording" in err[0]


def _rerun() -> str:
    import shutil
    from pathlib import Path

    return shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))


def test_view_starts_a_viewer_of_its_own(tmp_path, monkeypatch, capsys):
    """With a display, `rerun FILE` handed the file to whatever viewer held
    127.0.0.1:9876 (another user's) and exited 0; `view` asks for a new viewer, with a
    flag this Rerun documents as doing that."""
    import subprocess as sp

    from compare import cli

    help_text = sp.run([_rerun(), "--help"], capture_output=True, text=True, check=True).stdout
    assert "--new" in help_text and "Always start a new viewer" in help_text
    good = tmp_path / "r.rrd"
    _tiny_recording(good)
    from compare.output import viewer

    seen = []
    monkeypatch.setenv("DISPLAY", ":99")
    monkeypatch.setattr(viewer, "run", lambda *a, **k: seen.append(a) or 0)
    assert cli.main(["view", str(good)]) == 0
    assert seen and seen[0][1:3] == (str(good), False), seen
    assert viewer.command(_rerun(), str(good), False, 0, 0)[1:] == [str(good), "--new"]


def _tiny_recording(path) -> None:
    from compare.output.recording.stream import _stream

    with _stream(path, "tiny", "tiny") as rec:
        import rerun as rr

        rec.log("/x", rr.TextDocument("x"), static=True)


def _dead_pid() -> int:
    proc = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)  # fmt: skip
    return int(proc.stdout)


def test_a_commit_killed_across_two_folders_is_finished_everywhere(tmp_path):
    """A set in two folders (the summary here, the trajectories in a subfolder), its
    commit killed after the first rename: the next run in either folder finishes it,
    and no folder keeps the journal (a stale one was left in the other folder; replayed
    later, it would remove what a newer run wrote where this one dropped a file)."""
    from compare import io

    sub = tmp_path / "traj"
    sub.mkdir()
    targets = [tmp_path / "s.json", sub / "analytic.parquet", sub / "mujoco.parquet"]
    for t in targets:
        t.write_text("old")
    outputs = io.OutputSet(io.new_run_id())
    staged = [outputs.stage(t) for t in targets[:2]]
    for path in staged:
        path.write_text("new")
    outputs.drop(targets[2])
    # What commit() leaves when killed after its first rename: both journals written,
    # one target replaced (by a process that is gone).
    pid = _dead_pid()
    journals = [f / f".tf-{pid}-{outputs.run_id}.commit" for f in (tmp_path, sub)]
    entries = [[str(a), str(b)] for a, b in zip(staged, targets[:2], strict=True)]
    doc = {"entries": [*entries, [None, str(targets[2])]], "journals": [str(j) for j in journals]}
    for j in journals:
        j.write_text(json.dumps(doc))
    staged[0].replace(targets[0])
    io.recover(sub)  # the next run writing to the trajectories' folder
    assert [t.read_text() for t in targets[:2]] == ["new", "new"] and not targets[2].exists()
    assert not list(tmp_path.rglob(".tf-*")), list(tmp_path.rglob(".tf-*"))
    targets[2].write_text("a later run's")
    io.recover(tmp_path)  # nothing left to replay
    assert targets[2].read_text() == "a later run's"


def test_a_signal_after_the_commit_does_not_report_the_old_set(tmp_path, monkeypatch, capsys):
    """SIGTERM held during the commit was delivered right after it: exit 143, "the
    previous outputs untouched", with the new set in place.  Now the command finishes
    with its own code and says the outputs are complete."""
    import os
    import signal

    from compare import cli, io
    from compare.cli import process

    real = io._finish

    def finish_then_signal(doc):
        real(doc)
        os.kill(os.getpid(), signal.SIGTERM)  # held: delivered when the commit ends

    monkeypatch.setattr(io, "_finish", finish_then_signal)
    out = tmp_path / "s.json"
    scn = tmp_path / "short.toml"
    scn.write_text(_short_scenario(0.05))
    assert cli.main(["compare", str(scn), "--summary", str(out)]) == 0
    assert json.loads(out.read_text())["run_id"]
    err = capsys.readouterr().err
    assert "SIGTERM after the outputs were written: they are complete" in err, err
    assert signal.getsignal(signal.SIGTERM) is not process._after_commit  # main restored it


def _short_scenario(duration: float) -> str:
    src = scenario.resolve("paper-disk").read_text()
    return (
        "\n".join(
            f"duration = {duration}" if line.strip().startswith("duration") else line
            for line in src.splitlines()
        )
        + "\n"
    )


# ----------------------------------------------------------------- full disks


def _mount_tmpfs(folder, size: str) -> None:
    """A tmpfs of ``size`` at ``folder``, or the test skipped saying why (mounting
    needs root or a mount namespace; CI machines may not allow it)."""
    import shutil

    import pytest

    if not sys.platform.startswith("linux") or shutil.which("mount") is None:
        pytest.skip("a small tmpfs needs Linux and mount(8)")
    folder.mkdir(exist_ok=True)
    proc = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(folder)],
                          capture_output=True, text=True, check=False)  # fmt: skip
    if proc.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {proc.stderr.strip() or proc.returncode}")


def _fill(folder, leave: int) -> None:
    """Fill the filesystem of ``folder`` up to ``leave`` free bytes."""
    import os

    st = os.statvfs(folder)
    free = st.f_bavail * st.f_frsize
    assert free > leave, (free, leave)
    with open(folder / "filler", "wb") as fh:
        fh.write(b"\0" * (free - leave))


OUTPUTS = ("s.json", "r.rrd", "traj/analytic.parquet", "traj/mujoco.parquet")


def _compare_into(folder, timeout: float = 600.0) -> subprocess.CompletedProcess:
    """`twofinger compare paper-disk` writing every output kind into ``folder``; the
    timeout only catches a hang (the run takes seconds)."""
    run = "import sys; from compare.entry import main; sys.exit(main())"
    args = ["compare", "paper-disk", "--summary", "s.json", "--rrd", "r.rrd",
            "--trajectories", "traj"]  # fmt: skip
    return subprocess.run([sys.executable, "-c", run, *args], cwd=folder, capture_output=True,
                          text=True, timeout=timeout, check=False)  # fmt: skip


@pytest.mark.slow  # a comparison per output kind, ~13 s
def test_a_full_disk_fails_each_output_kind_cleanly(tmp_path):
    """On a small tmpfs holding an old set, Rerun's file sink blocked for good in its
    flush (deaf to SIGINT and SIGTERM), and without an old set it exited 3 with four
    lines of Rerun's.  Now the recording is encoded in memory and written like every
    other output: for a disk that fills while each kind is written in turn (summary,
    recording, each table), exit 2 with one line naming that output, the old set
    byte for byte, and nothing staged left."""
    ref = tmp_path / "ref"
    ref.mkdir()
    assert _compare_into(ref).returncode == 0
    size = {name: (ref / name).stat().st_size for name in OUTPUTS}
    disk = tmp_path / "disk"
    _mount_tmpfs(disk, "8m")
    try:
        old = {}
        for name in OUTPUTS:  # the old set: another run's files in every place
            (disk / name).parent.mkdir(exist_ok=True)
            (disk / name).write_bytes(b"old " + name.encode())
            old[name] = (disk / name).read_bytes()
        before = 0
        for name in OUTPUTS:
            _fill(disk, before + size[name] // 2)  # room for those before, half of this
            proc = _compare_into(disk)
            err = proc.stderr.strip().splitlines()
            assert proc.returncode == 2, (name, proc.returncode, proc.stderr[-800:])
            assert len(err) == 1 and name.split("/")[-1] in err[0], (name, err)
            assert "No space left on device" in err[0], err
            assert {n: (disk / n).read_bytes() for n in OUTPUTS} == old, name
            assert not list(disk.rglob(".tf-*")), list(disk.rglob(".tf-*"))
            (disk / "filler").unlink()
            before += size[name]
    finally:
        subprocess.run(["umount", "-l", str(disk)], check=False)


def test_a_recording_larger_than_the_file_size_limit_is_bad_input(tmp_path):
    """Where no tmpfs can be mounted: a file-size limit (RLIMIT_FSIZE, with SIGXFSZ
    ignored) makes the recording's write fail as a full disk would; exit 2 in one line
    naming the recording, nothing half-written, no hang."""
    import resource  # noqa: F401  (POSIX: the limit is set in the child)

    code = (
        "import resource, signal, sys; signal.signal(signal.SIGXFSZ, signal.SIG_IGN); "
        "resource.setrlimit(resource.RLIMIT_FSIZE, (100_000, 100_000)); "
        "from compare.entry import main; sys.exit(main())"
    )
    proc = subprocess.run([sys.executable, "-c", code, "compare", "paper-disk", "--rrd", "r.rrd"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=600,
                          check=False)  # fmt: skip
    err = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(err) == 1 and "r.rrd" in err[0], proc.stderr[-800:]
    assert not (tmp_path / "r.rrd").exists() and not list(tmp_path.glob(".tf-*"))


# ---------------------------------------------------------- a corrupt numba cache

_KERNELS = """
from analytic.jit import kernel

@kernel
def inner(x):
    return x + 1.0

@kernel
def outer(x):
    return 2.0 * inner(x)

print(outer(1.5))
"""


@pytest.mark.slow  # recompiles the kernels, ~13 s
def test_a_corrupt_compiled_code_cache_is_discarded_and_rebuilt(tmp_path):
    """Cut short, emptied or overwritten cache files (a killed compile, a full disk)
    gave UnpicklingError / EOFError from numba's caching on every later run; now the
    broken entry is discarded with one note and compiled again, and the run after
    that loads the fresh entry with no note.  Two small kernels, one calling the
    other, both broken: compiling the caller loads the callee's broken entry, which
    is found in the traceback and discarded too.  In a cache of their own."""
    import os

    module = tmp_path / "kernels.py"
    module.write_text(_KERNELS)
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(tmp_path), env.get("PYTHONPATH")]))

    def run():
        code = "import warnings; warnings.simplefilter('always'); import kernels"
        return subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                              text=True, check=False)  # fmt: skip

    first = run()
    assert first.returncode == 0 and first.stdout.strip() == "5.0", first.stderr
    entries = sorted((tmp_path / "cache").rglob("*.nb[ci]"))
    assert {p.name.split("-")[0] for p in entries} == {"kernels.inner", "kernels.outer"}
    faults = {
        "cut short": lambda b: b[: len(b) // 2],
        "emptied": lambda b: b"",
        "garbage": lambda b: bytes(range(256)) * 4,
    }
    for label, fault in faults.items():
        for which in ("nbc", "nbi"):
            for path in sorted((tmp_path / "cache").rglob(f"kernels.*.{which}")):
                path.write_bytes(fault(path.read_bytes()))
            broken = run()
            what = (label, which, broken.stderr)
            assert broken.returncode == 0 and broken.stdout.strip() == "5.0", what
            notes = [ln for ln in broken.stderr.splitlines() if "CacheWarning" in ln]
            assert len(notes) == 1 and "discarded, compiling again" in notes[0], what
            again = run()
            assert again.returncode == 0 and "CacheWarning" not in again.stderr, again.stderr


def test_the_cli_prints_a_cache_note_as_one_line(capsys):
    """The CacheWarning reaches the user as one line (Python's default is two, with
    a source line of twofinger's)."""
    from analytic.jit import CacheWarning
    from compare.cli import process

    process.show_note(CacheWarning("the cache was broken"), CacheWarning, "x.py", 1)
    assert capsys.readouterr().err == "twofinger: note: the cache was broken\n"


@pytest.mark.slow  # waits out the cluster's timeout, ~3 s
def test_a_cluster_with_no_worker_is_reported_after_a_timeout(tmp_path, monkeypatch):
    """With no Dask worker left, a sweep waited for ever with no message; now it stops
    after NO_WORKER_TIMEOUT with the count of members not run (exit 1 in the CLI),
    and the rows that came are kept for a resume.  A scheduler with no worker at all;
    the timeout shortened to 2 s."""
    from distributed import LocalCluster

    from compare.analyse import sweep as runs
    from compare.run import sweep_spec as specs

    monkeypatch.setattr(runs, "NO_WORKER_TIMEOUT", 2.0)
    spec = specs.from_data(
        {"base": "paper-disk", "axes": {"task.duration": {"list": [0.05]},
                                        "physics.mu": {"list": [0.2, 0.3]}}}
    )  # fmt: skip
    with LocalCluster(n_workers=0, dashboard_address=":0") as cluster:
        try:
            runs.sweep(spec, tmp_path / "o", cluster=cluster.scheduler_address)
        except runs.NoWorkersError as err:
            assert "no worker for 2 s: 2 members not run" in str(err), err
        else:
            raise AssertionError("a sweep with no worker returned")


def test_a_pinned_time_constant_bounds_the_chosen_timestep(tmp_path):
    """A scenario's own solref_contact = [5e-5, ζ] was refused ("below MuJoCo's safe
    limit 2·timestep = 0.0004 s") for a timestep the choice picked, not the user; the
    choice now looks only among the steps that the pinned time constant admits."""
    from compare.run.analytic_run import run_analytic
    from compare.run.choice import choose_settings

    text = scenario.resolve("paper-disk").read_text()
    text = text.replace("duration = 0.93", "duration = 0.05")
    scn = scenario.loads(text + "\n[mujoco]\nsolref_contact = [5e-05, 1.0]\n", "pin.toml")
    side, record = choose_settings(run_analytic(scn), scn)
    assert side.mujoco.solref_contact == (5e-05, 1.0)
    assert 2 * side.mujoco.timestep <= 5e-05
    assert record["fields"]["solref_contact"]["source"] == "scenario"


def test_an_impedance_falling_with_depth_is_refused():
    """dmin > dmax (each in its range) made MuJoCo's step unstable: 61 lines of "Nan,
    Inf or huge value in QACC" and a run called finished."""
    import pytest

    from analytic.errors import ParameterError
    from mujoco_model.settings import MujocoSettings

    for name in ("solimp_contact", "solimp_coupling"):
        with pytest.raises(ParameterError, match=rf"{name}: dmin \(0.9999\) must not exceed"):
            MujocoSettings(**{name: (0.9999, 0.0001, 0.001, 0.5, 2.0)})
