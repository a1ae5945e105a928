"""The local one-step error pass without MuJoCo's sensors: its plant computes no
contact readings and its batch records no sensor data, and its numbers are those of
the pass with both, bit for bit."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from mujoco import rollout

from compare.run import scenario
from compare.run.analytic_run import run_analytic
from compare.run.mujoco_run import local_errors
from mujoco_model.plant import Plant


def _with_sensors(self, x0, ctrl, nthread=None):
    """Plant.run_batch as it was: mujoco's checked rollout, the sensors computed and
    every step's sensor data recorded."""
    m = self.model
    m.opt.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_SENSOR)
    nb, n = ctrl.shape[:2]
    datas = [mujoco.MjData(m) for _ in range(2)]
    with rollout.Rollout(nthread=2) as runner:
        state, sensors = runner.rollout(
            m, datas, x0, ctrl, initial_warmstart=np.zeros((nb, m.nv)), nstep=n
        )
    assert np.any(sensors != 0.0)  # the sensors were computed: the contacts read
    end = state[:, -1].copy()
    ok = np.all(np.isfinite(state), axis=(1, 2)) & np.all(
        np.diff(np.concatenate([x0[:, None, 0], state[:, :, 0]], axis=1), axis=1) > 0, axis=1
    )
    end[~ok] = np.nan
    return end


@pytest.mark.parametrize("name", ["paper-disk", "pentagon"])
def test_local_errors_are_those_computed_with_the_sensors(name, monkeypatch):
    ref = run_analytic(scenario.load(name))
    ours = local_errors(ref, 0.01)
    monkeypatch.setattr(Plant, "run_batch", _with_sensors)
    theirs = local_errors(ref, 0.01)
    assert ours["t"].size >= 50  # seeds to compare
    assert set(ours) == set(theirs)
    for key in ours:
        np.testing.assert_array_equal(ours[key], theirs[key], err_msg=key)


def test_run_batch_names_the_shapes_it_takes():
    """rollout runs unchecked (no sensor data allocated): a wrong shape is refused
    here instead of read past its end."""
    scn = scenario.load("paper-disk")
    plant = Plant(scn.system, scn.mujoco)
    size = mujoco.mj_stateSize(plant.model, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    with pytest.raises(ValueError, match=rf"x0 \(3, {size}\) and ctrl \(3, nstep, 2\)"):
        plant.run_batch(np.zeros((3, size - 1)), np.zeros((3, 5, 2)))
    with pytest.raises(ValueError, match="got"):
        plant.run_batch(np.zeros((3, size)), np.zeros((3, 5, 1)))
