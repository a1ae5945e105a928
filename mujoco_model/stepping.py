"""The kinematic drive's stepping loop compiled: MuJoCo's ``mj_step`` called from
numba, with the per-step writes the drive needs between steps.

The kinematic modes pin the upper joints to the analytic θ(t) through equality
targets (``eq_data``, model data that MuJoCo's ``rollout`` cannot vary per step) and
put the pads back on their faces before every step (state that ``rollout`` would not
touch), so their loop cannot run in ``rollout``.  Run from Python, the writes, the
call and the copies cost ~10 µs a step beside MuJoCo's ~20 µs.  Here the same loop is
compiled: MuJoCo's own C functions ``mj_step`` and ``mj_getState`` are called by name
from the shared library the ``mujoco`` package ships (loaded into LLVM's symbol
table, so the compiled code is cached on disk like the model's kernels), on the
addresses of the plant's ``MjModel``/``MjData`` and numpy views of their arrays.
The numbers are those of the Python loop, bit for bit (tested): same calls, same
order.  With ``NUMBA_DISABLE_JIT=1`` (:func:`available` is False) the plant runs its
Python loop.
"""

from __future__ import annotations

import functools
import glob
import os

import mujoco
import numba
import numpy as np
from numba import types

from analytic.jit import kernel

# mujoco.h: void mj_step(const mjModel*, mjData*); void mj_getState(const mjModel*,
# const mjData*, mjtNum* state, int sig).  Pointers pass as machine-word integers;
# the symbols resolve when the loop is first compiled or loaded (:func:`_library`).
_MJ_STEP = types.ExternalFunction("mj_step", types.void(types.intp, types.intp))
_MJ_GET_STATE = types.ExternalFunction(
    "mj_getState", types.void(types.intp, types.intp, types.intp, types.intc)
)
# void mj_jac(const mjModel*, const mjData*, mjtNum* jacp, mjtNum* jacr,
#             const mjtNum point[3], int body)
_MJ_JAC = types.ExternalFunction(
    "mj_jac", types.void(types.intp, types.intp, types.intp, types.intp, types.intp, types.intc)
)


@kernel
def damp(jobj, jlink, qvel, xmat, body, mhat, coef, qfrc):
    """The kinematic drive's contact damper, added to ``qfrc`` (nv,): the object's
    velocity relative to the link ``body`` at the contact, along the link's normal
    (``mhat`` in the link's frame, turned by its ``xmat`` (nbody, 9)), opposed with
    ``coef`` N s/m.  ``jobj``, ``jlink`` (3, nv): the two bodies' translational
    Jacobians at the contact point (mj_jac)."""
    r = xmat[body]
    n0 = r[0] * mhat[0] + r[1] * mhat[1] + r[2] * mhat[2]
    n1 = r[3] * mhat[0] + r[4] * mhat[1] + r[5] * mhat[2]
    n2 = r[6] * mhat[0] + r[7] * mhat[1] + r[8] * mhat[2]
    # the relative normal velocity's row: vn = g · qvel, and the force's Jᵀ is g
    g = n0 * (jobj[0] - jlink[0]) + n1 * (jobj[1] - jlink[1]) + n2 * (jobj[2] - jlink[2])
    vn = 0.0
    for j in range(qvel.size):
        vn += g[j] * qvel[j]
    for j in range(qvel.size):
        qfrc[j] -= coef * vn * g[j]


@functools.cache
def _library() -> str:
    """Put the MuJoCo library the ``mujoco`` package loaded into LLVM's symbol table
    (the same file: dlopen gives the same handle, so the same global state)."""
    import llvmlite.binding as llvm

    here = os.path.dirname(mujoco.__file__)
    libs = sorted(glob.glob(os.path.join(here, "libmujoco*")))
    if not libs:
        raise ImportError(f"no libmujoco shared library next to the mujoco package in {here}")
    llvm.load_library_permanently(libs[0])
    return libs[0]


@kernel
def _loop(
    m,
    d,
    sig,
    eq,
    e1,
    e2,
    targets,
    qpos,
    qvel,
    pq,
    pv,
    gm,
    geoms,
    margin,
    sensordata,
    state,
    sensors,
    qfrc,
    xmat,
    obj,
    dbody,
    dpoint,
    dmhat,
    dcoef,
    jobj,
    jlink,
):
    """The loop of :func:`prescribed_loop`, compiled."""
    for k in range(targets.shape[0]):
        eq[e1, 0] = targets[k, 0]
        eq[e2, 0] = targets[k, 1]
        for i in pq:
            qpos[i] = 0.0
        for i in pv:
            qvel[i] = 0.0
        for j in range(geoms.size):
            gm[geoms[j]] = margin[k, j]
        qfrc[:] = 0.0
        for c in range(dcoef.shape[1]):
            if dcoef[k, c] > 0.0:
                point = dpoint[k, c]
                _MJ_JAC(m, d, jobj.ctypes.data, 0, point.ctypes.data, obj)
                _MJ_JAC(m, d, jlink.ctypes.data, 0, point.ctypes.data, dbody[k, c])
                damp(jobj, jlink, qvel, xmat, dbody[k, c], dmhat[k, c], dcoef[k, c], qfrc)
        _MJ_STEP(m, d)
        _MJ_GET_STATE(m, d, state[k].ctypes.data, sig)
        sensors[k, :] = sensordata


def available() -> bool:
    """Whether the loop is compiled (numba's JIT is on)."""
    return not numba.config.DISABLE_JIT


def prescribed_loop(
    model, data, pins, targets, pad_qpos, pad_dof, geoms, margin, damper
) -> tuple[np.ndarray, ...]:
    """One step per row of ``targets`` (nstep, 2): before each, the pin equalities
    ``pins`` get the row as their targets (``eq_data[e, 0]``), the pads (qpos and dof
    indices) are put back on their faces at rest, the geoms ``geoms`` get row k of
    ``margin`` (nstep, ngeom) m as their contact margins and ``qfrc_applied`` the
    contact dampers of row k of ``damper`` (:class:`mujoco_model.prescribe.Damper`); after
    it, MuJoCo's FULLPHYSICS state and the sensors are recorded.

    Returns (state (nstep, nstate), sensors (nstep, nsensordata)).
    """
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    n = len(targets)
    state = np.zeros((n, mujoco.mj_stateSize(model, spec)))
    sensors = np.empty((n, model.nsensordata))
    targets = np.ascontiguousarray(targets, dtype=float)
    pq = np.asarray(pad_qpos, dtype=np.int64)
    pv = np.asarray(pad_dof, dtype=np.int64)
    gid = np.asarray(geoms, dtype=np.int64)
    margin = np.ascontiguousarray(margin, dtype=float).reshape(n, gid.size)
    e1, e2 = (int(e) for e in pins)
    _library()
    _loop(
        model._address,
        data._address,
        int(spec),
        model.eq_data,
        e1,
        e2,
        targets,
        data.qpos,
        data.qvel,
        pq,
        pv,
        model.geom_margin,
        gid,
        margin,
        data.sensordata,
        state,
        sensors,
        data.qfrc_applied,
        data.xmat,
        int(damper.obj),
        np.ascontiguousarray(damper.body, dtype=np.int64),
        np.ascontiguousarray(damper.point, dtype=float),
        np.ascontiguousarray(damper.mhat, dtype=float),
        np.ascontiguousarray(damper.coef, dtype=float),
        np.zeros((3, model.nv)),
        np.zeros((3, model.nv)),
    )
    data.qfrc_applied[:] = 0.0
    return state, sensors
