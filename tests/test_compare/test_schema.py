"""compare.schema is the one definition of the tables, the signals and the summary:
both models' tables, a real summary and every consumer's selection follow it."""

from __future__ import annotations

import typing

import numpy as np
import pytest

from compare import schema
from compare.analyse import baseline, explain, metrics
from compare.analyse.comparison import compare
from compare.output.recording import common
from compare.output.report import figures
from compare.run import modes, scenario
from compare.run.mujoco_run import DRIVERS


@pytest.fixture(scope="module", params=["kinematic", "replay"])
def out(request):
    return compare(scenario.load("paper-disk"), request.param)


def test_both_tables_have_exactly_the_schema_columns(out):
    assert set(out.analytic) == set(schema.columns_of("analytic"))
    expected = set(schema.columns_of("mujoco"))
    if not modes.MODES[out.summary["mode"]].pads:  # pad excursions only with pads
        expected -= set(schema.COLUMN["pad1"].names())
    assert set(out.mujoco) == expected


def test_the_summary_has_the_schema_keys_and_signals(out):
    s = out.summary
    assert set(s) <= set(typing.get_type_hints(schema.Summary))
    ran = {"both": ("mujoco", "drake")}.get(s["engine"], (s["engine"],))
    status = {"analytic", "analytic_message"} | {
        f"{n}{k}" for n in ran for k in ("", "_message", "_failed_at")
    }
    assert set(s["status"]) == status <= set(typing.get_type_hints(schema.Status))
    assert set(s["divergence"]) == set(typing.get_type_hints(schema.Divergence))
    torque = out.summary["mode"] == "replay"
    expected = [g.name for g in schema.SIGNALS if torque or not g.torque_driven_only]
    assert list(s["divergence"]["signals"]) == expected
    keys = set(typing.get_type_hints(schema.SignalDivergence))
    for name, d in s["divergence"]["signals"].items():
        assert set(d) <= keys, name
        assert d["tolerance"] == schema.SIGNAL[name].tolerance
    assert set(s["mujoco"]["final"]) == set(schema.POSE)


def test_every_selection_names_a_schema_column_or_signal():
    columns = [
        *common.SERIES,
        *common.RESIDUALS["analytic"],
        *common.RESIDUALS["mujoco"],
        *baseline.SERIES,
        *baseline.MEAN_SERIES,
        *schema.POSE,
    ]
    assert set(columns) <= set(schema.COLUMN), set(columns) - set(schema.COLUMN)
    signals = [*figures.ERROR_SIGNALS, *baseline.STATE_SIGNALS]
    assert set(signals) <= set(schema.SIGNAL)
    for sig in schema.SIGNALS:  # a signal is built from columns both models have
        for col in sig.columns:
            assert schema.COLUMN[col].models == ("analytic", "mujoco"), col
    assert schema.unit("f1m") == "N" and schema.unit("c") == "object sizes"


def test_one_registry_of_comparison_modes():
    """Every mode is registered once, with its drive; what other modules need of a mode
    is read from its entry (no mode name elsewhere in package code: a mode added to
    the registry reaches the CLI, the perturbation checks, the report's colours, the
    engines and the study from there)."""
    assert set(DRIVERS) == set(modes.MODES)
    assert modes.STUDY_MODES == tuple(n for n, m in modes.MODES.items() if m.study)
    assert modes.DEFAULT == next(iter(modes.MODES))
    assert modes.MODES[modes.PAD_MODE].pads
    for m in modes.MODES.values():
        assert m.torque_driven != m.kinematic
        assert not (m.feedback and m.kinematic)
        assert m.open_loop == (m.torque_driven and not m.feedback)
        assert not (m.drake and m.kinematic)  # Drake's drives are torque drives
    from compare.run.engines import ENGINES

    assert ENGINES["drake"].modes == tuple(n for n, m in modes.MODES.items() if m.drake)
    assert len({m.colour for m in modes.MODES.values()}) == len(modes.MODES)
    with pytest.raises(ValueError, match=", ".join(modes.MODES)):
        modes.get("telepathic")
    twice = (modes.MODES[modes.DEFAULT],) * 2
    with pytest.raises(ValueError, match="registered twice"):
        modes._by_name(twice)
    from compare.run.mujoco_run import drive

    with pytest.raises(ValueError, match="telepathic"):
        drive("telepathic")(lambda run: None)
    with pytest.raises(ValueError, match="two MuJoCo drives"):
        drive(modes.DEFAULT)(lambda run: None)


def test_no_comparison_mode_name_outside_its_registration():
    """Package code names no comparison mode by a string literal, except the modes'
    registry (compare/run/modes.py) and the drives' registration (mujoco_run's
    ``@drive``)."""
    import ast
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    allowed = {root / "compare" / "run" / "modes.py"}
    found = []
    for pkg in ("analytic", "mujoco_model", "compare", "drake_model"):
        for path in (root / pkg).rglob("*.py"):
            if path in allowed:
                continue
            tree = ast.parse(path.read_text())
            drives = {
                id(a)
                for node in ast.walk(tree)
                if isinstance(node, ast.Call) and getattr(node.func, "id", None) == "drive"
                for a in node.args
            }
            for node in ast.walk(tree):
                if (
                    isinstance(node, ast.Constant)
                    and node.value in modes.MODES
                    and id(node) not in drives
                ):
                    found.append(f"{path.relative_to(root)}:{node.lineno} {node.value!r}")
    assert not found, found


def test_one_contact_mode_vocabulary():
    assert set(metrics.CONTACT_MODES) == set(schema.MODE_NAMES)
    assert [schema.MODE_CODE[m] for m in ("none", "stick", "slide-", "slide+")] == [0, 1, 2, 3]


def test_the_most_common_mode_breaks_ties_in_vocabulary_order():
    # A tie must not depend on a set's order (the string-hash seed of the process).
    tie = np.array(["slide+", "stick", "slide+", "stick"])
    assert explain._most_common(tie) == "stick"
    assert explain._most_common(np.array(["slide-", "slide+", "slide+"])) == "slide+"


def _numbers(obj, path=""):
    """(dotted path, value) of every number in a summary; ``[]`` for list items."""
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _numbers(v, f"{path}.{k}" if path else str(k))
    elif isinstance(obj, list | tuple):
        for v in obj:
            yield from _numbers(v, f"{path}[]")
    elif isinstance(obj, int | float) and not isinstance(obj, bool):
        yield path, obj


@pytest.fixture(scope="module")
def hexagon():
    """A polygon run (its stick event carries the ψ̇ projection; the impact's
    information is checked on an impact run in test_hybrid.py)."""
    return compare(scenario.load("paper-hexagon"), "kinematic").summary


def test_every_number_of_a_summary_has_a_unit(out, hexagon):
    """No number a person reads from the JSON is without its unit: the summary's own
    ``units`` map (schema.SUMMARY_UNITS) covers every number outside the parameters
    (each with its ``unit`` field) and MuJoCo's manifest."""
    for s in (out.summary, hexagon):
        assert s["units"] == schema.SUMMARY_UNITS
        missing = [
            path
            for path, _ in _numbers({k: v for k, v in s.items() if k != "parameters"})
            if not path.startswith("mujoco.manifest") and schema.summary_unit(path) is None
        ]
        assert not missing, missing
        for path, _ in _numbers(s["parameters"]):
            group = s["parameters"]
            for part in path.split(".")[:-1]:
                group = group[part.removesuffix("[]")]
            assert "unit" in group, path


def test_summary_unit_patterns_match_whole_components():
    assert schema.summary_unit("goal.mujoco.c_error") == "m"
    assert schema.summary_unit("divergence.signals.psi.onset") == "s"
    assert schema.summary_unit("divergence.modes.contact1.transitions[].offset").startswith("s")
    assert schema.summary_unit("goal.c_error") is None  # * is one key, not any number
    assert schema.summary_unit("early.window_s") is None  # a list's items, not the list


def test_one_definition_of_the_error_statistics():
    """The error statistics are schema.ErrorSummary's fields: summarize computes each,
    the summary's units table states each, the divergence entry has each, and the
    baselines record those its metadata names (the state signals' final error only)."""
    import dataclasses

    import numpy as np

    from compare.analyse import metrics

    t = np.linspace(0.0, 1.0, 11)
    got = dataclasses.asdict(metrics.summarize(t, np.sin(t)))
    assert tuple(got) == schema.STATISTICS
    for name in schema.STATISTICS:
        assert f"divergence.signals.*.{name}" in schema.SUMMARY_UNITS
        assert name in schema.SignalDivergence.__annotations__
    for f in dataclasses.fields(schema.ErrorSummary):
        assert f.metadata["baseline"] in ("all", "state", None), f.name
