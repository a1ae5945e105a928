"""The ``twofinger`` command line, run as a user runs it: through a subprocess."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from compare import scenario


def run(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "compare.cli", *args], capture_output=True, text=True, cwd=cwd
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
    assert summary["paper_minus_exact_max_abs"] == pytest.approx(0.0, abs=1e-12)  # disk
    assert len(summary["at_rest_start"]["exact"]) == 8
    assert {"numpy", "scipy", "python"} <= set(summary["versions"])
    assert summary["parameters"]["hand"]["epsilon"]["unit"] == "-"
    assert not list(out.parent.glob(".*.tmp")), "a temporary file was left behind"


@pytest.mark.parametrize("name", scenario.builtin_names())
def test_every_builtin_scenario_evaluates(name):
    proc = run("evaluate", name)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_list_and_check_scenario():
    proc = run("list")
    assert proc.returncode == 0 and "paper-disk" in proc.stdout
    proc = run("check-scenario", "paper-disk")
    assert proc.returncode == 0
    resolved = json.loads(proc.stdout)
    assert resolved["object"]["m"] == pytest.approx(40.0 * 3.141592653589793 * 0.03**2)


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
