"""The MuJoCo side of a comparison held in chunks (the kinematic record,
mujoco_model.plant.RECORD_CHUNK_BYTES) gives what it gave in one piece, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

import mujoco_model.plant
from compare.run import scenario
from compare.run.analytic_run import run_analytic
from compare.run.mujoco_run import run_mujoco


@pytest.fixture(scope="module")
def refs():
    return {name: run_analytic(scenario.load(name)) for name in ("paper-disk", "square")}


@pytest.mark.parametrize(
    ("name", "mode"),
    [("paper-disk", "kinematic"), ("square", "kinematic"), ("square", "kinematic-rigid")],
)
def test_a_run_in_chunks_is_the_run_in_one_piece(refs, name, mode, monkeypatch):
    """The comparison's MuJoCo columns and the plant's state after the run, with the
    default chunks and with everything in one piece."""
    cols, plant, start = run_mujoco(refs[name], mode)
    with monkeypatch.context() as mp:
        mp.setattr(mujoco_model.plant, "RECORD_CHUNK_BYTES", 2**50)
        whole, plant1, start1 = run_mujoco(refs[name], mode)
    assert start == start1
    assert set(cols) == set(whole)
    for key in cols:
        np.testing.assert_array_equal(np.asarray(cols[key]), np.asarray(whole[key]), err_msg=key)
    np.testing.assert_array_equal(plant.data.qpos, plant1.data.qpos)
    np.testing.assert_array_equal(plant.data.qvel, plant1.data.qvel)
    nstep = round((refs[name].result.t[-1] - refs[name].result.t[0]) / plant.model.opt.timestep)
    rows = mujoco_model.plant.RECORD_CHUNK_BYTES // (8 * plant.model.nsensordata)
    assert nstep > 2 * rows  # several chunks ran
