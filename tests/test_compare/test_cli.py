"""The ``twofinger`` command line, run as a user runs it: through a subprocess."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

from compare import cli
from compare.run import scenario


def run(*args, cwd=None, env=None):
    return subprocess.run(
        [sys.executable, "-m", "compare.cli", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        env=env,
    )


def test_help_everywhere():
    for args in ([], ["evaluate"], ["check-scenario"], ["list"]):
        proc = run(*args, "--help")
        assert proc.returncode == 0 and "usage: twofinger" in proc.stdout


def test_evaluate_paper_disk_writes_summary(tmp_path):
    """The README's main job: IK at the paper's c_0 gives the notes' d ≈ 0.084, 0.095 m."""
    out = tmp_path / "sub" / "paper-disk.json"
    proc = run("evaluate", "paper-disk", "--summary", str(out))
    assert proc.returncode == 0, proc.stderr
    summary = json.loads(out.read_text())
    assert summary["status"] == "ok"
    assert summary["start"]["links"] == ["lower", "lower"] and summary["start"]["valid"]
    assert summary["start"]["d"] == pytest.approx([0.0844, 0.0952], abs=1e-4)
    assert summary["paper_minus_exact_tau_pd_max_N_m"] == pytest.approx(0.0, abs=1e-12)  # disk
    assert summary["paper_minus_exact_f_m_max_N"] == pytest.approx(0.0, abs=1e-12)
    assert len(summary["at_rest_start"]["exact"]) == 8
    assert {"numpy", "scipy", "python"} <= set(summary["versions"])
    assert summary["parameters"]["hand"]["epsilon"]["unit"] == "-"
    assert not list(out.parent.glob(".*.tmp")), "a temporary file was left behind"


@pytest.mark.parametrize("name", scenario.builtin_names())
def test_every_builtin_scenario_evaluates(name):
    proc = run("evaluate", name)
    assert proc.returncode == 0, proc.stdout + proc.stderr


@pytest.mark.slow  # compiles the kernels `evaluate` uses into an empty cache, ~10 s
def test_a_first_run_says_it_compiles_and_a_warm_one_says_nothing(tmp_path):
    """On an empty compiled-code cache the command says on stderr, once, that it
    compiles (and where the code is kept), and at its end how long that took; the next
    run loads everything from the cache and says nothing of it."""
    import os

    env = {**os.environ, "XDG_CACHE_HOME": str(tmp_path)}
    env.pop("NUMBA_CACHE_DIR", None)  # it would take precedence over XDG_CACHE_HOME
    cold = run("evaluate", "paper-disk", env=env)
    assert cold.returncode == 0, cold.stderr
    notes = [ln for ln in cold.stderr.splitlines() if "compil" in ln]
    assert len(notes) == 2, cold.stderr
    assert "compiling the model's equations, first run only" in notes[0]
    assert str(tmp_path / "twofinger" / "numba-") in notes[0]
    assert re.match(r"twofinger: compiled in \d+\.\d s", notes[1]), notes[1]
    warm = run("evaluate", "paper-disk", env=env)
    assert warm.returncode == 0, warm.stderr
    assert "compil" not in warm.stderr, warm.stderr
    assert warm.stdout == cold.stdout  # the same evaluation


def test_list_and_check_scenario():
    proc = run("list")
    assert proc.returncode == 0 and "paper-disk" in proc.stdout
    proc = run("check-scenario", "paper-disk")
    assert proc.returncode == 0
    resolved = json.loads(proc.stdout)
    assert resolved["object_resolved"]["m"]["value"] == pytest.approx(
        40.0 * 3.141592653589793 * 0.03**2
    )
    assert resolved["object_resolved"]["m"]["unit"] == "kg"


@pytest.mark.parametrize(
    "text, needle",
    [
        ("[object]\nshape = 'disk'\nradius = 0.03\ndensity = 40\n[hand]\nl_uu = 1\n", "l_uu"),
        ("[object]\nshape = 'disk'\nradius = -0.03\ndensity = 40\n", "Disk.radius"),
        ("[object]\nshape = 'cube'\n", "[object].shape"),
        ("[object\n", "not valid TOML"),
        (
            "[object]\nshape = 'disk'\nradius = 0.03\ndensity = 40\n[physics]\nmu = -1\n",
            "System.mu",
        ),
    ],
)
def test_bad_scenarios_exit_2_naming_the_field(tmp_path, text, needle):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    for command in ("check-scenario", "evaluate"):
        proc = run(command, str(path))
        assert proc.returncode == 2, proc.stdout + proc.stderr
        assert needle in proc.stderr and "Traceback" not in proc.stderr


def test_unknown_scenario_exits_2():
    proc = run("evaluate", "no-such-scenario")
    assert proc.returncode == 2 and "paper-disk" in proc.stderr


def test_unreachable_pose_exits_1(tmp_path):
    """A run that fails (no IK solution) is exit code 1 with the reason in the summary."""
    path = tmp_path / "far.toml"
    path.write_text(
        "[object]\nshape = 'disk'\nradius = 0.03\ndensity = 40\n[task]\nc0 = [0.0, -1.0]\n"
    )
    out = tmp_path / "far.json"
    proc = run("evaluate", str(path), "--summary", str(out))
    assert proc.returncode == 1
    summary = json.loads(out.read_text())
    assert summary["status"] == "failed" and "no IK solution" in summary["message"]


REQUIRED_COLUMNS = (
    "t theta1 theta2 dtheta1 dtheta2 psi dpsi cx cy vx vy mode1 mode2 link1 link2 "
    "p1x p1y p2x p2y f1l f1m f2l f2m tau1 tau2"
).split()


def test_simulate_writes_parquet_with_metadata(tmp_path):
    """`twofinger simulate paper-disk --out F.parquet`: the issue's columns at 1 kHz plus
    every event time, the resolved parameters, variant, versions and status."""
    import numpy as np

    from compare.io import read_parquet

    out = tmp_path / "pd.parquet"
    proc = run("simulate", "paper-disk", "--out", str(out))
    assert proc.returncode == 0, proc.stdout + proc.stderr
    cols, meta = read_parquet(out)
    assert set(REQUIRED_COLUMNS) <= set(cols)
    t = cols["t"]
    assert t[0] == 0.0 and t[-1] == pytest.approx(0.93)
    assert np.all(np.diff(t) > 0)
    events = meta["twofinger.events"]
    assert all(any(abs(tt - e["t"]) < 1e-12 for tt in t) for e in events)
    assert np.all(np.diff(t) <= 1e-3 + 1e-12)  # at least the fixed rate
    assert set(np.unique(cols["mode1"])) <= {"stick", "slide+", "slide-", "none"}
    assert set(np.unique(cols["link1"])) <= {"upper", "lower"}
    assert meta["twofinger.status"]["status"] == "finished"
    assert meta["twofinger.variant"] == "exact"
    assert meta["twofinger.parameters"]["mu"]["value"] == 0.2
    assert "numpy" in meta["twofinger.versions"]
    for name in REQUIRED_COLUMNS:
        if cols[name].dtype.kind == "f":
            assert np.all(np.isfinite(cols[name])), name


def test_simulate_is_deterministic(tmp_path):
    """The same run twice gives byte-identical parquet files."""
    a, b = tmp_path / "a.parquet", tmp_path / "b.parquet"
    for path in (a, b):
        assert run("simulate", "ellipse", "--out", str(path)).returncode == 0
    assert a.read_bytes() == b.read_bytes()


def test_simulate_infeasible_start_is_a_clear_error(tmp_path):
    """No IK solution, or no consistent initial mode: exit 2 before any simulation."""
    far = tmp_path / "far.toml"
    far.write_text(
        "[object]\nshape = 'disk'\nradius = 0.03\ndensity = 40\n[task]\nc0 = [0.0, -1.0]\n"
    )
    up = tmp_path / "up.toml"
    up.write_text(
        "[hand]\ncontact_length_l = 0.13\n[object]\nshape = 'disk'\nradius = 0.03\n"
        "density = 40\n[physics]\ngravity = [0.0, 9.81]\n"
    )
    for path, needle in ((far, "no IK solution"), (up, "consistent initial contact modes")):
        out = tmp_path / "x.parquet"
        proc = run("simulate", str(path), "--out", str(out))
        assert proc.returncode == 2, proc.stdout + proc.stderr
        assert needle in proc.stderr and "Traceback" not in proc.stderr
        assert not out.exists()


@pytest.mark.slow  # every built-in through the CLI, ~9 s
def test_export_mjcf_for_every_builtin_scenario(tmp_path):
    import mujoco

    for name in scenario.builtin_names():
        out = tmp_path / f"{name}.xml"
        proc = run("export-mjcf", name, "--out", str(out))
        assert proc.returncode == 0, proc.stdout + proc.stderr
        model = mujoco.MjModel.from_xml_path(str(out))
        assert model.nu == 2 and model.joint("object_rot").id >= 0


def test_export_mjcf_rejects_unsafe_settings(tmp_path):
    path = tmp_path / "soft.toml"
    path.write_text(
        "[object]\nshape = 'disk'\nradius = 0.03\ndensity = 40\n"
        "[mujoco]\ntimestep = 1e-4\nsolref_contact = [1e-4, 1.0]\n"
    )
    proc = run("export-mjcf", str(path), "--out", str(tmp_path / "x.xml"))
    assert proc.returncode == 2 and "safe limit" in proc.stderr
    assert not (tmp_path / "x.xml").exists()


@pytest.mark.slow  # a comparison through the CLI, ~3 s each
@pytest.mark.parametrize("mode", ["kinematic", "replay", "closed-loop"])
def test_compare_writes_summary_and_trajectories(tmp_path, mode):
    from compare.io import read_parquet

    summ, traj = tmp_path / "s.json", tmp_path / "traj"
    proc = run(
        "compare", "paper-disk", "--mode", mode, "--summary", str(summ), "--trajectories", str(traj)
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    s = json.loads(summ.read_text())
    assert s["mode"] == mode and s["status"]["mujoco"] == "finished"
    assert {"theta1", "psi", "c", "f1m", "slip2"} <= set(s["divergence"]["signals"])
    assert "option" in s["mujoco"]["manifest"]
    cols, meta = read_parquet(traj / "mujoco.parquet")
    assert meta["twofinger.model"] == "mujoco" and len(cols["t"]) == 932


def test_a_mujoco_run_failing_mid_way_still_writes_marked_outputs(tmp_path):
    """A closed loop that diverges in MuJoCo (the pentagon started 0.07° outside a
    friction-cone edge, τ(0) = 59 N m, on a 1 ms step: MuJoCo resets at 44 ms) exits 1
    and still writes
    a complete summary, recording and MuJoCo table, each marked with the failure and
    its time."""
    from rerun.chunk import RrdReader

    from compare.io import read_parquet

    data = Path(__file__).resolve().parents[1] / "data" / "pentagon-cone-edge.toml"
    summ, rrd, traj = tmp_path / "s.json", tmp_path / "r.rrd", tmp_path / "traj"
    proc = run(
        "compare", str(data), "--mode", "closed-loop", "--summary", str(summ), "--rrd", str(rrd),
        "--trajectories", str(traj), cwd=tmp_path,
    )  # fmt: skip
    assert proc.returncode == 1, proc.stdout + proc.stderr
    # MuJoCo's warnings go to stderr, not into a MUJOCO_LOG.TXT in the working folder
    assert "MuJoCo warning: Nan, Inf or huge value" in proc.stderr
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
    assert "Traceback" not in proc.stderr and "not reached" in proc.stdout
    st = json.loads(summ.read_text())["status"]
    assert st["mujoco"] == "failed" and "diverging" in st["mujoco_message"]
    assert 0.0 < st["mujoco_failed_at"] < 0.1
    reader = RrdReader(str(rrd))  # complete and readable: closed
    rb = next(iter(reader.stream().filter(content="/info/status"))).to_record_batch()
    status = json.loads(rb.column("TextDocument:text").to_pylist()[0][0])
    assert status == st
    assert list(reader.stream().filter(content="/events"))
    cols, meta = read_parquet(traj / "mujoco.parquet")
    assert meta["twofinger.status"]["mujoco"] == "failed"
    assert 0 < len(cols["t"]) and cols["t"][-1] <= st["mujoco_failed_at"] + 1e-9
    assert not list(tmp_path.rglob(".*.tmp"))  # nothing half-written left behind


def test_compare_refuses_an_unwritable_output_before_running(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    proc = run("compare", "paper-disk", "--rrd", str(blocker / "sub" / "x.rrd"))
    assert proc.returncode == 2 and "cannot write" in proc.stderr
    assert "comparing" not in proc.stdout  # refused before the run, not after it
    assert "Traceback" not in proc.stderr


def test_unwritable_output_is_a_clear_error(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    proc = run("simulate", "paper-disk", "--out", str(blocker / "sub" / "t.parquet"))
    assert proc.returncode == 2 and "cannot write" in proc.stderr
    assert "Traceback" not in proc.stderr


@pytest.mark.slow
def test_baseline_check_and_update_name_what_moved(tmp_path, monkeypatch, capsys):
    """`twofinger baseline check` on a baseline whose value was edited fails, names the
    metric from what to what and leaves the run's recording; `baseline update` then
    prints the diff against it and rewrites it, after which `check` passes.

    `check` runs as a user runs it (a subprocess). `update` runs in-process with a
    two-member probe ensemble and no platform members — the command's diff, printing
    and writing are what is tested here; the full ensemble (32 probes and 2 platform
    members, ~3 min) sets the committed bands, whose out-of-sample check is
    tests/benchmarks/band_study.py."""
    import mujoco

    from compare.analyse import baseline_build, baseline_files

    src = baseline_files.path_for(baseline_files.default_dir(), "paper-disk", "replay")
    doc = baseline_files.load(src)
    old = doc["metrics"]["divergence.theta1.max"]["value"]
    doc["metrics"]["divergence.theta1.max"]["value"] = 2 * old
    edited = baseline_files.write(doc, baseline_files.path_for(tmp_path, "paper-disk", "replay"))
    args = ("paper-disk", "--mode", "replay", "--dir", str(tmp_path))
    proc = run("baseline", "check", *args, "--rrd-dir", str(tmp_path / "fail"))
    assert proc.returncode == 1, proc.stdout + proc.stderr
    # The value measured here: replay is torque driven and its bits differ between
    # machines (the committed band covers that), so it is read, not assumed to be `old`.
    line = rf"divergence\.theta1\.max: {2 * old:.6g} → (\S+) \(band ±(\S+),"
    moved = re.search(line, proc.stdout)
    assert moved, proc.stdout
    now, band = float(moved[1]), float(moved[2])
    assert abs(now - old) <= band
    assert (tmp_path / "fail" / "paper-disk--replay.rrd").stat().st_size > 0
    probes = baseline_build.probe_scenarios
    monkeypatch.setattr(baseline_build, "probe_scenarios", lambda scn: probes(scn)[:2])
    monkeypatch.setattr(baseline_build, "PLATFORM_VARIANTS", ())
    try:
        assert cli.main(["baseline", "update", *args]) == 0
    finally:
        mujoco.set_mju_user_warning(None)  # the command routed MuJoCo's warnings
    printed = capsys.readouterr().out
    assert "1 quantities moved" in printed and "divergence.theta1.max" in printed
    # ≥ 1: on a machine whose bits differ from the committing one, other quantities
    # are rewritten too (within their bands), and the small ensemble moves bands.
    assert int(re.search(r"text diff: (\d+) lines changed", printed)[1]) >= 1
    written = baseline_files.load(edited)["metrics"]["divergence.theta1.max"]["value"]
    assert written == pytest.approx(now, rel=1e-5)  # the check printed 6 digits
    proc = run("baseline", "check", *args)
    assert proc.returncode == 0 and "agrees with its baseline" in proc.stdout


def test_baseline_of_an_unknown_scenario_exits_2():
    proc = run("baseline", "check", "no-such-scenario")
    assert proc.returncode == 2 and "paper-disk" in proc.stderr and "Traceback" not in proc.stderr


def test_version_names_the_engines(capsys):
    with pytest.raises(SystemExit) as info:
        cli.main(["--version"])
    assert info.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith("twofinger ") and "mujoco" in out and "rerun-sdk" in out


def test_view_serves_on_localhost_and_hints_at_web_without_a_display(tmp_path, monkeypatch, capsys):
    from compare.output.recording.stream import _stream

    rrd = tmp_path / "r.rrd"
    with _stream(rrd, "tiny", "tiny"):  # a readable recording (view verifies it first)
        pass
    from compare.output import viewer

    calls = []
    monkeypatch.setattr(viewer, "run", lambda *a, **k: calls.append(a) or 0)
    assert cli.main(["view", str(rrd), "--web"]) == 0
    assert calls[-1][2:] == (True, viewer.WEB_PORT)
    cmd = viewer.command("rerun", str(rrd), True, 9090, 9999)
    assert cmd[cmd.index("--bind") + 1] == "127.0.0.1" and "--web-viewer" in cmd
    assert cmd[cmd.index("--web-viewer-port") + 1] == "9090"
    assert cmd[cmd.index("--port") + 1] == "9999"
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr(sys, "platform", "linux")
    assert cli.main(["view", str(rrd)]) == 2
    assert "--web" in capsys.readouterr().err and len(calls) == 1


def test_every_option_has_help_and_states_its_default():
    """Every argument of every subcommand is explained; every option that takes a
    value says its default ("default …"), or is required."""
    import argparse

    from compare.cli.parser import build_parser

    parser = build_parser()
    (sub,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    for name, command in sub.choices.items():
        assert command.description, name
        for action in command._actions:
            if isinstance(action, argparse._HelpAction):
                continue
            where = f"{name} {action.option_strings or action.dest}"
            assert action.help, where
            takes_value = action.option_strings and action.nargs != 0
            if takes_value and not action.required:
                assert "default" in action.help, where


def test_a_signal_after_the_command_has_finished_changes_nothing(monkeypatch, capsys):
    """The console script: while the command runs, SIGINT and SIGTERM are caught (by
    the command's handlers, and a do-nothing one around them: a caught signal is reset
    to its default in a child process); once it has returned they are ignored, so one
    arriving during the interpreter's shutdown cannot end the process by the signal
    after the outputs are in place (seen: exit −2 for a Ctrl-C 3.5 s into a 3.5 s run)."""
    import signal

    from compare import entry

    seen = {}
    real = cli.main

    def command(argv=None):
        seen["during"] = [signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)]
        return real(["list"])

    saved = [signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)]
    monkeypatch.setattr(cli, "main", command)
    try:
        assert entry.main() == 0
        after = [signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)]
    finally:
        for sig, handler in zip((signal.SIGINT, signal.SIGTERM), saved, strict=True):
            signal.signal(sig, handler)
    assert all(callable(h) for h in seen["during"])  # caught: children get the default
    assert after == [signal.SIG_IGN, signal.SIG_IGN]
    assert "paper-disk" in capsys.readouterr().out
