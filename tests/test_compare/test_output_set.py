"""A run's outputs are replaced as a set or not at all (compare.io.OutputSet): checked
before the run, never half-written, never mixed with another run's, after a SIGKILL
at any moment — including inside the commit — and after SIGINT."""

from __future__ import annotations

import errno
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from compare import cli, io
from compare.cli import process

EXE = os.path.join(os.path.dirname(sys.executable), "twofinger")


def _run_ids(folder: Path) -> dict[str, str]:
    """The run id each output of the set in ``folder`` carries (every file parsed in
    full: a half-written one fails here)."""
    from rerun.chunk import RrdReader

    out = {}
    if (folder / "s.json").exists():
        out["summary"] = json.loads((folder / "s.json").read_text())["run_id"]
    if (folder / "r.rrd").exists():
        chunks = list(RrdReader(str(folder / "r.rrd")).stream().filter(content="/info/run_id"))
        out["rrd"] = chunks[0].to_record_batch().column("TextDocument:text").to_pylist()[0][0]
    for model in ("analytic", "mujoco"):
        path = folder / "traj" / f"{model}.parquet"
        if path.exists():
            out[model] = io.read_parquet(path)[1]["twofinger.run_id"]
    return out


def _compare(folder: Path, name: str, stdout=subprocess.DEVNULL) -> subprocess.Popen:
    args = [EXE, "compare", name, "--summary", "s.json", "--rrd", "r.rrd", "--trajectories", "traj"]
    return subprocess.Popen(args, cwd=folder, stdout=stdout, stderr=subprocess.PIPE)


@pytest.fixture(scope="module")
def old_set(tmp_path_factory) -> Path:
    """A complete output set of another scenario, to be replaced."""
    folder = tmp_path_factory.mktemp("old")
    assert _compare(folder, "ellipse").wait(timeout=300) == 0
    ids = _run_ids(folder)
    assert len(ids) == 4 and len(set(ids.values())) == 1
    return folder


def _copy(src: Path, dst: Path) -> None:
    import shutil

    shutil.copytree(src, dst, dirs_exist_ok=True)


@pytest.mark.slow
@pytest.mark.parametrize("delay", [0.5, 1.5, 2.5, 3.0, 3.5, 4.0, 4.5])
def test_a_sigkill_at_any_moment_leaves_one_whole_set(old_set, tmp_path, delay):
    _copy(old_set, tmp_path)
    (old,) = set(_run_ids(tmp_path).values())
    proc = _compare(tmp_path, "pentagon")  # ~4 s: the kills land in the run and its writes
    time.sleep(delay)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=60)
    io.recover(tmp_path)  # what the next run writing there does first
    io.recover(tmp_path / "traj")
    ids = _run_ids(tmp_path)
    assert len(ids) == 4 and len(set(ids.values())) == 1, ids  # all old or all new
    assert not list(tmp_path.rglob(".tf-*")), list(tmp_path.rglob(".tf-*"))
    print(delay, "old" if ids["summary"] == old else "new")


def test_a_kill_inside_the_commit_is_rolled_forward(tmp_path):
    """SIGKILL after the first of three renames: the journal makes the next run finish
    the commit, so the folder holds the new set, not a mix."""
    for name in ("a", "b", "c"):
        (tmp_path / name).write_text("old")
    script = textwrap.dedent(
        f"""
        import os, signal
        from compare import io
        outputs = io.OutputSet(io.new_run_id())
        for name in ("a", "b", "c"):
            outputs.stage({str(tmp_path)!r} + "/" + name).write_text("new")
        real, calls = os.replace, []
        def replace(a, b):
            real(a, b)
            if not os.path.basename(b).startswith("."):  # a target, not the journal
                calls.append(b)
            if len(calls) == 1:
                os.kill(os.getpid(), signal.SIGKILL)
        io.os.replace = replace
        outputs.commit()
        """
    )
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert proc.returncode == -signal.SIGKILL, proc.stderr
    texts = sorted((tmp_path / n).read_text() for n in "abc")
    assert texts == ["new", "old", "old"]  # killed mid-commit: a mix, for now
    assert list(tmp_path.glob(".tf-*.commit"))
    io.recover(tmp_path)
    assert [(tmp_path / n).read_text() for n in "abc"] == ["new"] * 3
    assert not list(tmp_path.glob(".tf-*"))


@pytest.mark.slow
@pytest.mark.parametrize("delay", ["in the run", 1.5, 2.5, 3.5])
def test_sigint_keeps_the_old_set_and_removes_the_staged_files(old_set, tmp_path, delay):
    """Ctrl-C in the run keeps the old set; held during a commit, it lets the commit
    finish first: either way one whole set, nothing staged left, no traceback.

    "in the run": the signal follows the process's own "comparing …" line, which it
    prints as the run starts — on any machine, however loaded, before the commit (a
    sleep of 0.5 s failed under load).  The timed delays land wherever they land."""
    _copy(old_set, tmp_path)
    before = _run_ids(tmp_path)
    synced = not isinstance(delay, float)
    proc = _compare(tmp_path, "pentagon", subprocess.PIPE if synced else subprocess.DEVNULL)
    if synced:
        for line in proc.stdout:
            if line.startswith(b"comparing "):
                break
    else:
        time.sleep(delay)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode in (process.EXIT_SIGINT, 0) and b"Traceback" not in err, err
    ids = _run_ids(tmp_path)
    assert len(ids) == 4 and len(set(ids.values())) == 1, ids
    if synced:  # inside the run: nothing replaced
        assert proc.returncode == process.EXIT_SIGINT and ids == before
    assert not list(tmp_path.rglob(".tf-*"))


def test_outputs_are_checked_before_the_run(tmp_path, capsys):
    (tmp_path / "s.json").mkdir()
    code = cli.main(["compare", "paper-disk", "--summary", str(tmp_path / "s.json")])
    out, err = capsys.readouterr()
    assert code == process.EXIT_BAD_INPUT and "comparing" not in out  # refused before the run
    assert "s.json" in err and "folder" in err and ".tf-" not in err
    assert not list(tmp_path.glob(".tf-*"))


def test_a_long_legal_name_works_and_a_too_long_one_names_the_path(tmp_path):
    outputs = io.OutputSet(io.new_run_id())
    long_name = tmp_path / ("s" * 240 + ".json")  # 245 bytes: legal
    outputs.stage(long_name).write_text("{}")
    outputs.commit()
    assert long_name.read_text() == "{}"
    with pytest.raises(OSError) as info:
        io.OutputSet(io.new_run_id()).stage(tmp_path / ("s" * 300 + ".json"))
    assert info.value.errno == errno.ENAMETOOLONG and info.value.filename.endswith("s.json")


def test_staged_files_of_a_dead_process_are_removed_by_the_next_run(tmp_path):
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True).stdout.strip()  # fmt: skip
    stale = tmp_path / f".tf-{dead}-0123456789abcdef-0.tmp"
    stale.write_text("half")
    mine = tmp_path / f".tf-{os.getpid()}-0123456789abcdef-0.tmp"  # a live process's
    mine.write_text("in use")
    io.OutputSet(io.new_run_id()).stage(tmp_path / "s.json")
    assert not stale.exists() and mine.exists()


def test_a_member_this_run_does_not_write_is_removed(tmp_path):
    """A set whose MuJoCo run did not happen drops the old mujoco table: the folder
    never pairs a new analytic table with another run's MuJoCo one."""
    (tmp_path / "mujoco.parquet").write_text("old run")
    outputs = io.OutputSet(io.new_run_id())
    outputs.stage(tmp_path / "analytic.parquet").write_text("new")
    outputs.stage(tmp_path / "mujoco.parquet")
    outputs.drop(tmp_path / "mujoco.parquet")
    outputs.commit()
    assert (tmp_path / "analytic.parquet").read_text() == "new"
    assert not (tmp_path / "mujoco.parquet").exists()
    assert not list(tmp_path.glob(".tf-*"))
