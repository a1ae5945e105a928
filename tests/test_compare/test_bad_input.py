"""Bad input is refused before anything runs, with an error that names the field:
every input the issue-12 probe found to crash or to pass silently is a case here."""

from __future__ import annotations

import copy
import os
import signal
import subprocess
import sys
import tomllib

import pytest

from analytic.errors import ParameterError
from compare import cli
from compare.cli import process
from compare.run import scenario
from compare.run.options import RunOptions

BASE = tomllib.loads((scenario.SCENARIO_DIR / "paper-disk.toml").read_text())
HUGE = 10**309  # an integer literal beyond the float range


def _nested(depth: int):
    v = 0.0
    for _ in range(depth):
        v = [v]
    return v


#: (table or None for the top level, key, value, a word the error must contain)
CASES = {
    "kp huge int": ("task", "kp", HUGE, "Task.kp"),
    "c0 huge int": ("task", "c0", [HUGE, 0.0], "Task.c0[0]"),
    "radius huge int": ("object", "radius", HUGE, "Disk.radius"),
    "solref huge int": ("mujoco", "solref_contact", [HUGE, 1.0], "solref_contact[0]"),
    "hand scalar": (None, "hand", 5, "[hand]"),
    "task array": (None, "task", [1, 2], "[task]"),
    "object string": (None, "object", "disk", "[object]"),
    "task array of tables": (None, "task", [{"kp": 1.0}], "[task]"),
    "solref string": ("mujoco", "solref_contact", "ab", "solref_contact"),
    "solref number": ("mujoco", "solref_contact", 5, "solref_contact"),
    "solref nested": ("mujoco", "solref_contact", [[1, 2]], "solref_contact"),
    "shape array": ("object", "shape", ["disk"], "[object].shape"),
    "radius 1e300": ("object", "radius", 1e300, "Disk.radius"),
    "nested 1000": ("task", "c0", _nested(1000), "Task.c0"),
    "duration below a step": ("task", "duration", 1e-6, "[task].duration"),
    "l_u 1e300": ("hand", "l_u", 1e300, "Hand.l_u"),
    "mu 1e300": ("physics", "mu", 1e300, "System.mu"),
    "timestep 1e-300": ("mujoco", "timestep", 1e-300, "[mujoco].timestep"),
    "solref inf": ("mujoco", "solref_contact", [float("inf"), 1.0], "solref_contact[0]"),
    "solref nan": ("mujoco", "solref_contact", [float("nan"), 1.0], "solref_contact[0]"),
    "solref soft": ("mujoco", "solref_contact", [1.0, 1.0], "solref_contact[0]"),
    "solimp nan": ("mujoco", "solimp_contact", [float("nan"), 0.999, 0.001, 0.5, 2], "solimp"),
    "gravity strings": ("physics", "gravity", ["0", "-9.81"], "System.gravity[0]"),
    "gravity booleans": ("physics", "gravity", [True, True], "System.gravity[0]"),
    "c0 nested": ("task", "c0", [[-0.02, -0.13]], "Task.c0"),
    "noslip 1.5": ("mujoco", "noslip_iterations", 1.5, "noslip_iterations"),
    "recentre string": ("object", "recentre", "false", "[object].recentre"),
    "name array": (None, "name", [1], "name"),
    "duration 30 s at 1e-6 s": ("task", "duration", 30.0, "MuJoCo steps"),
}


def _mutated(table, key, value, extra=None) -> dict:
    data = copy.deepcopy(BASE)
    (data if table is None else data.setdefault(table, {}))[key] = value
    for t, k, v in extra or ():
        data.setdefault(t, {})[k] = v
    return data


@pytest.mark.parametrize("label", list(CASES))
def test_each_probed_input_is_refused_naming_its_field(label):
    table, key, value, needle = CASES[label]
    extra = [("mujoco", "timestep", 1e-6)] if label.startswith("duration 30") else None
    with pytest.raises(ParameterError) as info:
        scenario.from_data(_mutated(table, key, value, extra), "<probe>")
    assert needle in str(info.value), str(info.value)
    assert len(str(info.value)) < 400  # a huge or deep value is shortened in the message


@pytest.mark.parametrize(
    "shape, needle",
    [
        ({"shape": "polygon", "vertices": [], "recentre": True, "density": 1.0}, "at least 3"),
        ({"shape": "polygon", "vertices": [1, 2, 3], "density": 1.0}, "vertices[0]"),
        (
            {"shape": "polygon", "vertices": [[1e200, 0], [0, 1], [1, 1]], "density": 1.0},
            "vertices[0][0]",
        ),
        ({"shape": "ellipse", "a": 1e300, "b": 0.02, "density": 1.0}, "Ellipse.a"),
        ({"shape": "disk", "radius": 0.03, "mass": 1e-300}, "Disk.mass"),
        ({"shape": "disk", "radius": 1e-4, "density": 1000.0}, "inertia"),  # derived: too small
    ],
)
def test_bad_objects_are_refused(shape, needle):
    data = copy.deepcopy(BASE)
    data["object"] = shape
    with pytest.raises(ParameterError) as info:
        scenario.from_data(data, "<probe>")
    assert needle in str(info.value), str(info.value)


def test_file_level_faults(tmp_path, monkeypatch):
    text = (scenario.SCENARIO_DIR / "paper-disk.toml").read_text()
    bom = tmp_path / "bom.toml"
    bom.write_bytes(b"\xef\xbb\xbf" + text.encode())
    assert scenario.load(str(bom)).name == "paper-disk"  # a byte-order mark is fine
    latin = tmp_path / "latin.toml"
    latin.write_bytes(text.encode() + "# caf\xe9\n".encode("latin-1"))
    with pytest.raises(ParameterError, match=r"latin\.toml: not a UTF-8 text file"):
        scenario.load(str(latin))
    deep = tmp_path / "deep.toml"
    deep.write_text(text.replace("c0 = [-0.02, -0.13]", "c0 = " + "[" * 2000 + "]" * 2000))
    with pytest.raises(ParameterError, match=r"deep\.toml"):
        scenario.load(str(deep))
    huge = tmp_path / "huge.toml"
    huge.write_text(text.replace("kp = 36.0", "kp = 1" + "0" * 309))
    with pytest.raises(ParameterError, match=r"Task\.kp is too large"):
        scenario.load(str(huge))
    # a local file with a built-in's name: an error naming both, not a silent choice
    monkeypatch.chdir(tmp_path)
    (tmp_path / "paper-disk").write_text(text)
    with pytest.raises(ParameterError, match="both a file here and a built-in"):
        scenario.load("paper-disk")
    assert scenario.load("./paper-disk").source.endswith("paper-disk")


@pytest.mark.parametrize("rate", ["0", "nan", "-5", "inf", "1e9"])
def test_bad_control_rates_exit_2_before_running(rate, capsys):
    assert (
        cli.main(["compare", "paper-disk", "--mode", "closed-loop", f"--control-rate={rate}"]) == 2
    )
    assert "control_rate must be a number in (0, 1/timestep" in capsys.readouterr().err


def test_a_huge_sample_rate_exits_2(tmp_path, capsys):
    assert (
        cli.main(["simulate", "paper-disk", "--rate", "1e9", "--out", str(tmp_path / "s.parquet")])
        == 2
    )
    assert "SimOptions.sample_rate" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())


def test_an_internal_error_exits_3_in_one_line(monkeypatch, capsys):
    def boom(*_a, **_k):
        raise RuntimeError("a bug")

    monkeypatch.setattr("compare.run.scenario.load", boom)
    assert cli.main(["check-scenario", "paper-disk"]) == process.EXIT_INTERNAL
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "internal error: RuntimeError: a bug" in err
    assert "--debug" in err
    assert cli.main(["--debug", "check-scenario", "paper-disk"]) == process.EXIT_INTERNAL
    assert "Traceback" in capsys.readouterr().err


@pytest.mark.slow
@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_signals_end_cleanly_with_their_code(tmp_path, sig, code):
    """The signal follows the process's own "comparing …" line, which it prints as the
    run starts: inside the run on any machine, however fast or loaded (a 2 s sleep
    arrived after a warm run had finished)."""
    exe = os.path.join(os.path.dirname(sys.executable), "twofinger")
    proc = subprocess.Popen(
        [exe, "compare", "pentagon", "--summary", "s.json", "--rrd", "r.rrd"],
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    for line in proc.stdout:
        if line.startswith("comparing "):
            break
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == code, err
    assert "Traceback" not in err
    assert not list(tmp_path.glob("*.json")) and not list(tmp_path.glob(".*tmp"))


@pytest.mark.parametrize(
    ("kwargs", "needle"),
    [
        ({"mode": "kinematc"}, "comparison mode must be one of"),
        ({"mode_source": "x"}, "mode_source"),
    ],
)
def test_the_python_api_refuses_a_bad_mode_before_running(kwargs, needle, monkeypatch):
    """compare()'s options name a bad mode or mode source as a ParameterError (a
    TwofingerError and a ValueError) before any model runs."""
    from compare.analyse import comparison

    def never(*args, **kw):
        raise AssertionError("the analytic run started")

    monkeypatch.setattr(comparison, "run_analytic", never)
    args = {"mode": "kinematic", **kwargs}
    with pytest.raises(ParameterError, match=needle):
        comparison.compare(scenario.load("paper-disk"), RunOptions(**args))


def test_an_uncentred_polygon_without_recentre_names_recentre():
    """A polygon whose vertices are not centred, with ``recentre = false``, is refused
    naming the field that would shift them (the scenario fuzz found it unnamed)."""
    text = (scenario.SCENARIO_DIR / "pentagon.toml").read_text()
    assert "recentre = true" in text  # the built-in's vertices are not centred
    with pytest.raises(ParameterError, match=r"\[object\]\.recentre = true"):
        scenario.loads(text.replace("recentre = true", "recentre = false"), "<test>")
