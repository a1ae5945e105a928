"""The comparison's Rerun recording, read back with rerun.chunk.RrdReader."""

from __future__ import annotations

import numpy as np
import pytest

from compare.analyse.comparison import compare
from compare.output.recording import write_recording
from compare.run import scenario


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
        "/info/divergence",
        "/scene/analytic/forces",
        "/scene/mujoco/forces",
    ):
        assert list(reader.stream().filter(content=entity)), entity
    assert reader.blueprints()  # the layout travels in the file


def test_failed_write_leaves_no_file(tmp_path):
    scn = scenario.load("paper-disk")
    target = tmp_path / "x.rrd"
    with pytest.raises(KeyError):
        write_recording(target, scn, "kinematic", {"t": [0.0, 0.1]}, None, {})
    assert not target.exists() and not list(tmp_path.glob(".*.tmp"))


def test_physics_residual_series_are_recorded(recorded):
    path, out = recorded
    np.testing.assert_array_equal(
        _scalars(path, "/analytic/residuals/energy_residual"), out["analytic"]["energy_residual"]
    )
    for name in ("penetration1", "cone_violation2", "force_at_distance1", "coupling2"):
        np.testing.assert_array_equal(
            _scalars(path, f"/mujoco/residuals/{name}"), out["mujoco"][name]
        )


def test_force_arrows_obey_newton_on_the_analytic_object():
    """The scene's arrows (f_l l̂ + f_m m̂ of the contact link, world frame) are the
    forces on the object: with gravity they equal m v̇, v̇ by central differences of
    the recorded velocity (1 ms samples; their O(h²) error is ~1e-6 of the forces,
    bound 1e-4)."""
    from compare.output.recording import _contact_forces
    from compare.run.analytic_run import run_analytic

    scn = scenario.load("paper-disk")
    cols = run_analytic(scn).columns
    t, m, g = cols["t"], scn.system.obj.m, np.asarray(scn.system.g)
    worst, scale = 0.0, 0.0
    for k in range(50, 450, 10):  # inside the first segment (F1 sticks at 0.49 s)
        force = _contact_forces(scn.system, cols, k).sum(axis=0) + m * g
        dv = [(cols[v][k + 1] - cols[v][k - 1]) / (t[k + 1] - t[k - 1]) for v in ("vx", "vy")]
        worst = max(worst, float(np.max(np.abs(force - m * np.array(dv)))))
        scale = max(scale, float(np.max(np.abs(force))))
    assert worst < 1e-4 * scale, (worst, scale)
