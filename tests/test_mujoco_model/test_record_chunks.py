"""The kinematic drive's compiled loop stepped and decoded in chunks
(mujoco_model.plant.RECORD_CHUNK_BYTES: a run's sensor rows are never all held) records
what one call of the loop and the Python loop record, bit for bit."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

import mujoco_model.plant
from compare.run import scenario
from compare.run.analytic_run import run_analytic
from mujoco_model.contacts import finger_contacts
from mujoco_model.plant import Plant
from mujoco_model.prescribe import Damper, prescribe

NSTEP = 300


@pytest.fixture(scope="module")
def disk():
    scn = scenario.load("paper-disk")
    return scn, run_analytic(scn).result


def _plant(scn, pads: bool) -> Plant:
    p = Plant(scn.system, scn.mujoco, pads=pads)
    p.place(scn.task.c0, scn.task.psi0)
    return p


def _inputs(plant: Plant, res):
    """paper-disk's analytic θ(t) over NSTEP steps, margins changing every step, and a
    damper at both contacts (acting), as the locked grasp's."""
    tk = plant.model.opt.timestep * np.arange(NSTEP)
    y = res.sol(tk).T
    refs = (y[:, :2], y[:, 2:4], res.driver.accelerations(tk, y.T, None).T)
    margin = 1e-6 * np.linspace(0.0, 5.0, 4 * NSTEP).reshape(NSTEP, 4)
    mujoco.mj_forward(plant.model, plant.data)
    fc = finger_contacts(plant.model, plant.data)
    body = np.array([[plant.ix.link_bodies[i][1] for i in (0, 1)]])
    point = np.array([[[*fc[i].point, 0.0] for i in (0, 1)]])
    mhat = np.array([[[*fc[i].normal, 0.0] for i in (0, 1)]])
    damper = Damper(
        plant.ix.object_body,
        np.repeat(body, NSTEP, 0),
        np.repeat(point, NSTEP, 0),
        np.repeat(mhat, NSTEP, 0),
        np.full((NSTEP, 2), 50.0),
    )
    return refs, margin, damper


def _same(a: dict, b: dict) -> None:
    assert set(a) == set(b)
    for key in a:
        np.testing.assert_array_equal(np.asarray(a[key]), np.asarray(b[key]), err_msg=key)


@pytest.mark.parametrize("with_damper", [True, False], ids=["damper", "none"])
@pytest.mark.parametrize("pads", [True, False], ids=["pads", "faces"])
def test_chunks_record_what_one_call_and_the_python_loop_record(
    disk, pads, with_damper, monkeypatch
):
    scn, res = disk
    probe = _plant(scn, pads)
    refs, margin, damper = _inputs(probe, res)
    damper = damper if with_damper else None
    rows = 37  # 300 steps: 8 whole chunks and a short one
    monkeypatch.setattr(
        mujoco_model.plant, "RECORD_CHUNK_BYTES", 8 * probe.model.nsensordata * rows
    )
    chunked = _plant(scn, pads).run_prescribed(*refs, margin, damper)
    monkeypatch.setattr(mujoco_model.plant, "RECORD_CHUNK_BYTES", 2**40)
    whole = _plant(scn, pads).run_prescribed(*refs, margin, damper)
    slow_plant = _plant(scn, pads)
    pin = prescribe(
        slow_plant, *refs, margin, damper or Damper.none(slow_plant.ix.object_body, NSTEP)
    )
    slow = slow_plant.record(NSTEP, pin, 1, np.full((NSTEP, 2), np.nan), margin)
    _same(chunked, whole)
    _same(chunked, slow)
    assert np.ptp(chunked["qpos"][:, 0]) > 0 and (chunked["link"] >= 0).any()  # moved, touched


def test_no_step_records_nothing(disk):
    scn, _ = disk
    plant = _plant(scn, True)
    empty = np.zeros((0, 2))
    out = plant.run_prescribed(empty, empty, empty)
    assert len(out["t"]) == 0 and out["link"].shape == (0, 2)
