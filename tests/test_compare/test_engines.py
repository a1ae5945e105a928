"""The engine registry (compare/run/engines.py): choices checked by name before any
run, an absent optional engine named with its extra, and the three-way comparison's
summary (analytic against each engine, and MuJoCo against Drake)."""

from __future__ import annotations

import dataclasses
import importlib.util

import numpy as np
import pytest

from analytic.errors import ParameterError
from compare.run import engines, scenario


def test_choices_are_checked_by_name():
    assert engines.resolve("mujoco", "kinematic") == ("mujoco",)
    with pytest.raises(ParameterError, match="engine must be one of mujoco, drake, both"):
        engines.resolve("bullet", "replay")
    with pytest.raises(ParameterError, match="drake engine runs the modes replay, closed-loop"):
        engines.resolve("drake", "kinematic")
    with pytest.raises(ParameterError, match="drake engine runs the modes"):
        engines.resolve("both", "kinematic-rigid")


def test_an_absent_engine_names_its_extra(monkeypatch):
    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util, "find_spec", lambda name, *a: None if name == "pydrake" else real(name, *a)
    )
    with pytest.raises(ParameterError, match=r"pip install 'twofinger\[drake\]'"):
        engines.resolve("drake", "replay")


@pytest.mark.slow
def test_both_engines_give_three_comparisons(tmp_path):
    """paper-disk's first 50 ms replayed in both engines: the top level is MuJoCo's
    comparison (as before there were engines), ``drake`` holds Drake's, ``engines``
    MuJoCo against Drake, each with every signal."""
    pytest.importorskip("pydrake", reason=engines.ENGINES["drake"].missing())
    from compare.analyse.comparison import compare

    scn = scenario.load("paper-disk")
    scn = dataclasses.replace(scn, task=dataclasses.replace(scn.task, duration=0.05))
    out = compare(scn, "replay", engine="both", local_error=False)
    s = out.summary
    assert out.mujoco is not None and out.drake is not None
    assert s["status"]["mujoco"] == s["status"]["drake"] == "finished"
    signals = set(s["divergence"]["signals"])
    assert set(s["drake"]["divergence"]["signals"]) == signals
    assert set(s["engines"]["divergence"]["signals"]) == signals
    assert (s["engines"]["reference"], s["engines"]["other"]) == ("mujoco", "drake")
    assert set(s["drake"]["goal"]) == {"analytic", "drake"}
    assert s["drake"]["manifest"]["discrete_contact_approximation"] == "sap"
    assert s["drake"]["early"]["samples"] > 0
    # Each comparison's events and residuals are named by the engine it read.
    assert set(s["residuals"]) == {"analytic", "mujoco"}
    assert set(s["drake"]["residuals"]) == {"analytic", "drake"}
    assert {e["source"] for e in s["divergence"]["events"]} <= {"analytic", "mujoco"}
    assert {e["source"] for e in s["drake"]["divergence"]["events"]} <= {"analytic", "drake"}
    assert {e["source"] for e in s["engines"]["divergence"]["events"]} <= {"drake"}
    onsets = {k: v for k, v in s["divergence"]["signals"].items() if v["onset"] is not None}
    for name, v in onsets.items():  # each MuJoCo onset labelled by Drake's error there
        lab = v["engines"]
        assert lab["label"] in ("engine-specific", "shared") and lab["other"] == "drake"
        drake_ok = lab["other_error_at_onset"] is not None and (
            lab["other_error_at_onset"] <= lab["tolerance"]
        )
        assert (lab["label"] == "engine-specific") <= drake_ok, name
    _drake_in_the_recording(scn, out, tmp_path)
    from compare.output.report.sections import _section

    page = "\n".join(_section("paper-disk", "replay", out, tmp_path, scn.system.obj.size))
    assert "#### Drake beside MuJoCo" in page and "Drake against the analytic model" in page
    for name in onsets:  # each labelled onset is a row of the report's table
        assert (
            f"| {name} | {onsets[name]['onset']:.3f} | {onsets[name]['engines']['label']} |" in page
        )
    mujoco_only = compare(scn, "replay", local_error=False).summary
    assert mujoco_only["run_id"] != s["run_id"]  # the engines are part of what made it


def _drake_in_the_recording(scn, out, tmp_path) -> None:
    """The recording holds Drake's run beside MuJoCo's: its series, modes, scene and
    manifest, and the layout names it in its own colour."""
    from rerun.chunk import RrdReader

    from compare.output.recording.comparison import write_recording

    path = write_recording(
        tmp_path / "r.rrd", scn, "replay", out.analytic, out.mujoco, out.summary,
        out.ensemble, drake=out.drake,
    )  # fmt: skip
    paths = {str(c.entity_path) for c in RrdReader(str(path)).stream()}
    for entity in ("/drake/series/psi", "/modes/contact1/drake", "/scene/drake/object",
                   "/info/drake_manifest", "/mujoco/series/psi"):  # fmt: skip
        assert entity in paths, entity
    texts = " ".join(
        str(c.to_record_batch().to_pylist()) for c in RrdReader(str(path)).stream()
        if str(c.entity_path) == "/info/key"
    )  # fmt: skip
    assert "Drake magenta" in texts and "MuJoCo orange" in texts


def test_a_sweep_runs_drake_members(tmp_path):
    """A spec's ``engine = "drake"``: each member's row says which engine ran, with
    Drake's status and goal; a mode Drake does not run is refused when the spec
    loads; a MuJoCo spec's member ids are as before there were engines."""
    pytest.importorskip("pydrake", reason=engines.ENGINES["drake"].missing())
    from compare.analyse.sweep import sweep
    from compare.run import sweep_spec as specs

    axes = {"task.duration": {"list": [0.02]}, "physics.mu": {"list": [0.2, 0.25]}}
    spec = specs.from_data({"base": "paper-disk", "modes": ["replay"], "engine": "drake",
                            "axes": axes})  # fmt: skip
    table = sweep(spec, tmp_path / "o", workers=1)
    assert list(table["engine"]) == ["drake", "drake"] and set(table["status"]) == {"ok"}
    assert set(table["drake_status"]) == {"finished"} and set(table["mujoco_status"]) == {""}
    assert all(np.isfinite(table["goal_c_drake"])) and not any(np.isfinite(table["goal_c_mujoco"]))
    with pytest.raises(ParameterError, match="drake engine runs the modes"):
        specs.from_data({"base": "paper-disk", "engine": "drake", "axes": axes})  # kinematic
    mujoco = specs.from_data({"base": "paper-disk", "modes": ["replay"], "axes": axes})
    explicit = specs.from_data(
        {"base": "paper-disk", "modes": ["replay"], "engine": "mujoco", "axes": axes}
    )
    assert [m.id for m in mujoco.members()] == [m.id for m in explicit.members()]
    assert [m.id for m in mujoco.members()] != [m.id for m in spec.members()]
