"""The baseline format and its check, on inputs with known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from compare.analyse import baseline, baseline_build, baseline_check, baseline_files
from compare.analyse.comparison import Comparison

#: A comparison without tables (the extraction is patched in these tests).
NO_RUN = Comparison(None, None, None, {"mujoco": None})


def _doc(metrics=None, labels=None, series=None, t=(0.0, 0.02)):
    return {
        "format": baseline.FORMAT,
        "metrics": metrics or {},
        "labels": labels or {},
        "series": {"t": list(t), "t_force": [0.1], **(series or {})},
    }


def _patch_extract(monkeypatch, metrics=None, labels=None, series=None):
    series = {"t": np.array([0.0, 0.02]), "t_force": np.array([0.1]), **(series or {})}
    monkeypatch.setattr(baseline, "extract", lambda *a: (metrics or {}, labels or {}, series))


def test_a_number_inside_its_band_passes_and_outside_fails(monkeypatch):
    doc = _doc({"x": {"value": 1.0, "band": 0.1, "tier": "mujoco"}})
    _patch_extract(monkeypatch, {"x": (1.0999, "mujoco")})
    assert baseline_check.check(doc, NO_RUN) == []
    _patch_extract(monkeypatch, {"x": (1.2, "mujoco")})
    (dev,) = baseline_check.check(doc, NO_RUN)
    assert dev.name == "x" and dev.old == 1.0 and dev.new == 1.2
    assert math.isclose(dev.severity, 2.0)
    assert str(dev) == "x: 1 → 1.2 (band ±0.1, tier mujoco)"


def test_none_to_a_value_is_a_change_and_nan_never_passes(monkeypatch):
    doc = _doc(
        {
            "onset": {"value": None, "band": None, "tier": "onset"},
            "y": {"value": 0.0, "band": 1.0, "tier": "mujoco"},
        }
    )
    _patch_extract(monkeypatch, {"onset": (0.2, "onset"), "y": (float("nan"), "mujoco")})
    devs = baseline_check.check(doc, NO_RUN)
    assert {d.name for d in devs} == {"onset", "y"}
    assert all(math.isinf(d.severity) or d.name == "y" for d in devs)


def test_labels_compare_only_when_stable(monkeypatch):
    doc = _doc(
        labels={
            "a": {"value": "stick/1", "stable": True},
            "b": {"value": "start (both)", "stable": False},
        }
    )
    _patch_extract(monkeypatch, labels={"a": "stick/1 slip/2", "b": "stick (analytic)"})
    (dev,) = baseline_check.check(doc, NO_RUN)
    assert dev.name == "a" and dev.new == "stick/1 slip/2"


def test_series_point_outside_band_is_named_with_its_time(monkeypatch):
    doc = _doc(series={"mujoco.psi": {"value": [0.0, 0.1], "band": [0.01, 0.01], "tier": "mujoco"}})
    _patch_extract(monkeypatch, series={"mujoco.psi": np.array([0.0, 0.2])})
    (dev,) = baseline_check.check(doc, NO_RUN)
    assert dev.name == "series.mujoco.psi" and dev.at == 0.02 and dev.new == 0.2
    # A run that ends early (NaN where the baseline has a value) is a deviation too.
    _patch_extract(monkeypatch, series={"mujoco.psi": np.array([0.0, np.nan])})
    (dev,) = baseline_check.check(doc, NO_RUN)
    assert dev.at == 0.02


def test_deviations_are_ranked_by_severity(monkeypatch):
    doc = _doc(
        {
            "small": {"value": 0.0, "band": 1.0, "tier": "mujoco"},
            "big": {"value": 0.0, "band": 1.0, "tier": "mujoco"},
        }
    )
    _patch_extract(monkeypatch, {"small": (2.0, "mujoco"), "big": (50.0, "mujoco")})
    devs = baseline_check.check(doc, NO_RUN)
    assert [d.name for d in devs] == ["big", "small"]
    assert "big: 0 → 50" in baseline_check.report("s", "m", devs)


def test_bands_follow_their_tiers():
    # analytic tier: floor 1e-7 relative + 1e-9, widened by the ensemble's spread.
    assert math.isclose(baseline_build._band(2.0, [2.0, 2.0], "analytic"), 2e-7 + 1e-9)
    assert math.isclose(baseline_build._band(2.0, [2.0 + 1e-3], "mujoco"), 3e-3)
    assert baseline_build._band(0.101, [0.101], "onset") == baseline.ONSET_FLOOR  # one sample
    assert baseline_build._band(3, [5], "exact") == 0.0  # counts are not probed
    assert baseline_build._band(None, [1.0], "mujoco") is None


def test_text_format_round_trips_one_entry_per_line(tmp_path):
    doc = _doc(
        {"x": {"value": 1.5, "band": 0.1, "tier": "mujoco"}},
        {"s": {"value": "finished", "stable": True}},
        {
            "mujoco.psi": {
                "value": [0.0, float("nan")],
                "band": [0.1, float("nan")],
                "tier": "mujoco",
            }
        },
    )
    text = baseline_files.dumps(doc)
    assert '    "x": {"band": 0.1, "tier": "mujoco", "value": 1.5}' in text.splitlines()
    assert "nan" not in text  # null, plain JSON
    path = baseline_files.write(doc, tmp_path / "b.json")
    back = baseline_files.load(path)
    assert back["metrics"] == doc["metrics"] and back["labels"] == doc["labels"]
    assert np.isnan(np.asarray(back["series"]["mujoco.psi"]["value"], float)[1])


def test_a_file_of_another_format_is_rejected(tmp_path):
    p = tmp_path / "x.json"
    p.write_text('{"format": "something-else"}')
    with pytest.raises(ValueError, match="not a twofinger-baseline/1 baseline"):
        baseline_files.load(p)


def test_the_failure_message_names_versions_that_differ():
    dev = baseline_check.Deviation("x", 1.0, 2.0, 0.1, "mujoco")
    doc = {"generated_with": {"versions": {"mujoco": "4.0.1", "numpy": "2.4.6"}}}
    out = Comparison(None, {"versions": {"mujoco": "4.0.2", "numpy": "2.4.6"}}, None, {})
    text = baseline_check.report("s", "m", [dev], doc=doc, out=out)
    assert "versions differ from the baseline's: mujoco 4.0.1 → 4.0.2" in text
    assert "numpy" not in text


def test_the_quantity_diff_ignores_provenance_and_names_it_apart():
    """`baseline update`'s line count is about quantities: a baseline made with other
    package versions (another machine) differs there only in ``generated_with``."""
    old = {
        "format": baseline.FORMAT,
        "generated_with": {"versions": {"numpy": "2.4.6"}},
        "metrics": {"a": {"value": 1.0, "band": 0.1, "tier": "mujoco"}},
    }
    new = {**old, "generated_with": {"versions": {"numpy": "2.5.0"}}}
    assert baseline_files.quantity_diff(old, new) == []
    assert baseline_files.provenance_changes(old, new) == ["versions.numpy: 2.4.6 → 2.5.0"]
    # Settings held as tuples in memory are the lists a loaded file holds: no change.
    loaded = {**old, "generated_with": {"mujoco_settings": {"solref_contact": [5e-05, 1.0]}}}
    made = {**old, "generated_with": {"mujoco_settings": {"solref_contact": (5e-05, 1.0)}}}
    assert baseline_files.provenance_changes(loaded, made) == []
    made["generated_with"]["mujoco_settings"]["solref_contact"] = (1e-4, 1.0)
    assert baseline_files.provenance_changes(loaded, made) == [
        "mujoco_settings.solref_contact: [5e-05, 1.0] → [0.0001, 1.0]"
    ]
    moved = {**new, "metrics": {"a": {"value": 2.0, "band": 0.1, "tier": "mujoco"}}}
    diff = baseline_files.quantity_diff(old, moved)
    assert [x for x in diff if x.startswith("+") and not x.startswith("+++")] == [
        '+    "a": {"band": 0.1, "tier": "mujoco", "value": 2.0}'
    ]
