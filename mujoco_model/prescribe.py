"""The kinematic drive's writes before each MuJoCo step: the pins' targets, the pads put
back on their link faces, the link geoms' margins and the contact dampers.

:meth:`mujoco_model.plant.Plant.run_prescribed` makes them before every step, in the
compiled loop (:mod:`mujoco_model.stepping`) or, without numba's JIT, through
:func:`prescribe`'s writer in Python, which a start set up for the drive calls once.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from mujoco_model.settings import MujocoSettings


@dataclasses.dataclass(frozen=True)
class Damper:
    """The kinematic drive's contact dampers, one row per step (:meth:`Plant.run_prescribed`):
    per finger a damper on the object's velocity relative to the link ``body`` at
    ``point``, along the link's normal ``mhat`` (given in the link's frame), of
    ``coef`` N s/m (0: none).  ``obj``: the object's body.

    Attributes:
        obj: the object body's id.
        body: (nstep, 2) the link bodies' ids (the link itself, not its pad: the pad
            is at rest on it at each step's start, and a force on the pad's small mass
            would move it within the step).
        point: (nstep, 2, 3) the contact points, world, m.
        mhat: (nstep, 2, 3) the link normals in the links' frames.
        coef: (nstep, 2) N s/m.
    """

    obj: int
    body: np.ndarray
    point: np.ndarray
    mhat: np.ndarray
    coef: np.ndarray

    @classmethod
    def none(cls, obj: int, nstep: int) -> Damper:
        return cls(
            obj, np.zeros((nstep, 2), int), np.zeros((nstep, 2, 3)), np.zeros((nstep, 2, 3)),
            np.zeros((nstep, 2)),
        )  # fmt: skip

    def rows(self, k0: int, k1: int) -> Damper:
        """The dampers of steps k0 … k1 − 1 (views)."""
        return Damper(
            self.obj, self.body[k0:k1], self.point[k0:k1], self.mhat[k0:k1], self.coef[k0:k1]
        )


def pin_targets(settings: MujocoSettings, theta, dtheta, ddtheta):
    """Equality targets that make the pinned upper joints follow θ_ref; arrays
    broadcast.

    The ``f{i}_prescribe`` targets carry a lead, ``θ_ref + (b θ̇_ref + θ̈_ref)/k``:
    MuJoCo's constraint reference acceleration is ``−b v − k r`` (b = 2/(d_w t_c),
    k = d_0/(d_w² t_c² ζ²) from the equality's solref (t_c, ζ) and solimp (d_0,
    d_w)), so with this lead it becomes ``θ̈_ref − b(θ̇ − θ̇_ref) − k(θ − θ_ref)``:
    the finger follows θ_ref with its true velocity, rigid against the contact.
    (Measured: 5e-7 rad on paper-disk.)
    """
    tc, zeta = settings.solref_coupling
    d0, dw = settings.solimp_coupling[:2]
    b, k = 2.0 / (dw * tc), d0 / (dw**2 * tc**2 * zeta**2)
    return np.asarray(theta) + (b * np.asarray(dtheta) + np.asarray(ddtheta)) / k


def prescribe(plant, theta, dtheta, ddtheta, margin=None, damper=None):
    """Switch the pins of ``plant`` (a :class:`mujoco_model.plant.Plant`, which imports
    this module) on for the references (nstep, 2) and return ``pin(k)``, which
    writes step k's targets (and puts the pads back, sets the link geoms' margins
    to row k of ``margin`` and the dampers of row k of ``damper``:
    :meth:`mujoco_model.plant.Plant.run_prescribed`): what
    :meth:`~mujoco_model.plant.Plant.run_prescribed` calls before every step, and what
    a start set up for it calls once."""
    targets = pin_targets(plant.settings, theta, dtheta, ddtheta).tolist()  # floats: cheaper
    margins = plant.margins(len(targets), margin)
    e1, e2 = plant.pins
    plant.data.eq_active[e1] = plant.data.eq_active[e2] = 1
    # Views bound once (MjData's arrays do not move); the pads' indices as slices
    # where they are evenly spaced: this runs before every one of ~40k steps.
    eq, qpos, qvel = plant.model.eq_data, plant.data.qpos, plant.data.qvel
    gm, geoms = plant.model.geom_margin, plant.link_geoms
    pq, pv = _index(plant.ix.pad_qpos), _index(plant.ix.pad_dof)
    from mujoco_model import stepping

    m, d = plant.model, plant.data
    jobj, jlink = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    qfrc = d.qfrc_applied

    def pin(k):
        eq[e1, 0], eq[e2, 0] = targets[k]  # qpos0 = 0
        qpos[pq] = 0.0
        qvel[pv] = 0.0
        gm[geoms] = margins[k]
        if damper is None:
            return
        qfrc[:] = 0.0  # as the compiled loop (mujoco_model.stepping): same calls
        for c in range(2):
            if damper.coef[k, c] > 0.0:
                point, body = damper.point[k, c], int(damper.body[k, c])
                mujoco.mj_jac(m, d, jobj, None, point, damper.obj)
                mujoco.mj_jac(m, d, jlink, None, point, body)
                stepping.damp(
                    jobj, jlink, qvel, d.xmat, body, damper.mhat[k, c], damper.coef[k, c], qfrc
                )

    return pin


def _index(idx: np.ndarray):
    """Indices as a slice where they are evenly spaced (a faster assignment), else as
    they are."""
    idx = np.asarray(idx)
    if idx.size >= 2 and np.all(np.diff(idx) == idx[1] - idx[0]) and idx[1] > idx[0]:
        return slice(int(idx[0]), int(idx[-1]) + 1, int(idx[1] - idx[0]))
    return idx
