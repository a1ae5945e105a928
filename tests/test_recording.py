"""The comparison's Rerun recording, read back with rerun.chunk.RrdReader."""

from __future__ import annotations

import numpy as np
import pytest

from compare import scenario
from compare.comparison import compare
from compare.recording import write_recording


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    scn = scenario.load("paper-disk")
    out = compare(scn, "kinematic")
    path = tmp_path_factory.mktemp("rrd") / "pd.rrd"
    write_recording(path, scn, "kinematic", out["analytic"], out["mujoco"], out["summary"])
    return path, out


def _scalars(path, entity) -> np.ndarray:
    from rerun.chunk import RrdReader

    chunks = list(RrdReader(str(path)).stream().filter(content=entity))
    assert chunks, f"no chunk for {entity}"
    values = []
    for ch in chunks:
        rb = ch.to_record_batch()
        col = next(n for n in rb.schema.names if n.endswith("Scalars:scalars"))
        values.extend(v[0] for v in rb.column(col).to_pylist())
    return np.array(values)


def test_recording_holds_both_models_and_the_errors(recorded):
    path, out = recorded
    assert path.stat().st_size > 0
    psi_mj = _scalars(path, "/mujoco/series/psi")
    np.testing.assert_array_equal(psi_mj, out["mujoco"]["psi"])  # bit-exact round trip
    psi_an = _scalars(path, "/analytic/series/psi")
    np.testing.assert_array_equal(psi_an, out["analytic"]["psi"])
    np.testing.assert_allclose(_scalars(path, "/diff/psi"), psi_mj - psi_an, rtol=0, atol=0)
    modes = _scalars(path, "/analytic/modes/contact1")
    assert set(np.unique(modes)) <= {0.0, 1.0, 2.0, 3.0} and 1.0 in modes  # F1 sticks


def test_recording_has_scene_events_info_and_a_blueprint(recorded):
    from rerun.chunk import RrdReader

    path, _ = recorded
    reader = RrdReader(str(path))
    for entity in (
        "/scene/analytic/hand",
        "/scene/mujoco/object",
        "/events",
        "/info/status",
        "/info/mujoco_manifest",
    ):
        assert list(reader.stream().filter(content=entity)), entity
    assert reader.blueprints()  # the layout travels in the file


def test_failed_write_leaves_no_file(tmp_path):
    scn = scenario.load("paper-disk")
    target = tmp_path / "x.rrd"
    with pytest.raises(KeyError):
        write_recording(target, scn, "kinematic", {"t": [0.0, 0.1]}, None, {})
    assert not target.exists() and not list(tmp_path.glob(".*.tmp"))
