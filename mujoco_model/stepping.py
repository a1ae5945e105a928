"""The plant's stepping loops compiled: MuJoCo's ``mj_step`` called from numba, with
the per-step writes the kinematic drive needs, or the closed loop's PD law, in between.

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

The closed loop's stepping is compiled the same way (:func:`feedback_loop`): the PD law
(50) is :func:`analytic.hybrid.evaluate_kernel` called from the loop at every control
tick, on the measured state, in the hybrid mode the analytic run gives for the time
(:class:`PDLaw`), with the loop's delays and noises; between ticks the steps of
MuJoCo's ``rollout`` (its warning checks included), so the record is
:meth:`mujoco_model.plant.Plant.run_feedback`'s Python path's, bit for bit (tested).
"""

from __future__ import annotations

import dataclasses
import functools
import glob
import os

import mujoco
import numba
import numpy as np
from numba import types

from analytic import geometry as gm
from analytic.hybrid import INSTANT, evaluate_kernel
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


#: How the compiled closed loop ended (:func:`feedback_loop`'s ``stop``).
FINISHED, WARNED, RAISED = 0, 1, 2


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
    # the relative normal velocity's row: vn = g · qvel, and the force's Jᵀ is g (loops,
    # not array expressions: the same arithmetic, a fraction of the compile time)
    g = np.empty(qvel.size)
    for j in range(qvel.size):
        g[j] = (
            n0 * (jobj[0, j] - jlink[0, j])
            + n1 * (jobj[1, j] - jlink[1, j])
            + n2 * (jobj[2, j] - jlink[2, j])
        )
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
        for j in range(sensordata.size):  # a loop: an array copy compiles a shape check's message
            sensors[k, j] = sensordata[j]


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


@dataclasses.dataclass(frozen=True)
class PDLaw:
    """The closed loop's PD law (50) as :func:`feedback_loop` evaluates it at each control
    tick: :func:`analytic.hybrid.evaluate_kernel` of the packed system ``packed`` under
    the driver parameters ``driver`` (``PDDriver.compiled``), in the hybrid mode of the
    analytic run at the tick's time t — the codes ``codes[j]`` of the last segment whose
    start ``starts[j]`` is at or before min(t, ``t_end``), as ``SimResult.mode_at`` picks
    it —, at the measured state plus ``noise[tick]`` (ticks, 6) (pack's order).  A
    status the Python API raises a :class:`analytic.errors.TwofingerError` for holds the
    last torque (zero before the first), as the Python policy does."""

    packed: np.ndarray
    driver: np.ndarray
    starts: np.ndarray
    codes: np.ndarray
    t_end: float
    noise: np.ndarray


@functools.cache
def _held() -> np.ndarray:
    """held[s]: a compiled evaluation's status s is one the Python API turns into a
    :class:`analytic.errors.TwofingerError` (the policy then holds its torque); any other
    non-OK status raises something else, which the loop reproduces by stopping there."""
    from analytic.errors import TwofingerError

    held = np.zeros(64, dtype=np.bool_)  # past these: raise_status has none (KeyError)
    buf = np.zeros(INSTANT.size)
    for s in range(held.size):
        try:
            gm.raise_status(s, buf, INSTANT.offset["err"])
        except TwofingerError:
            held[s] = True
        except Exception:  # another error: raised at its tick, as the Python path does
            pass
    return held


@kernel
def _feedback(
    m,
    d,
    sig,
    ctrl_d,
    warn,
    sensordata,
    hist,
    at,
    row,
    sensors,
    ctrl,
    command,
    every,
    tdelay,
    mdelay,
    ctrl_noise,
    noisy,
    yidx,
    P,
    drv,
    starts,
    codes,
    t_end,
    mnoise,
    held,
    tau_at,
    B,
    info,
):
    """The loop of :func:`feedback_loop`, compiled.  ``hist`` (nstep + 1, nstate): the
    start's FULLPHYSICS state, then each step's (``at`` its address, ``row`` a row's
    bytes)."""
    nstep = sensors.shape[0]
    y = np.empty(6)
    tau0 = 0.0
    tau1 = 0.0
    tick = 0
    for k in range(0, nstep, every):
        n = min(every, nstep - k)
        # the policy: the state of mdelay steps ago (the start's before it), now's time,
        # the analytic run's mode then (bisect_right of the segments' starts)
        src = hist[max(k - mdelay, 0)]
        tc = min(hist[k, 0], t_end)
        lo, hi = 0, starts.size
        while lo < hi:
            mid = (lo + hi) // 2
            if tc < starts[mid]:
                hi = mid
            else:
                lo = mid + 1
        for i in range(6):
            y[i] = src[yidx[i]] + mnoise[tick, i]
        status = evaluate_kernel(P, y, codes[max(lo - 1, 0)], drv, B)
        if status == gm.OK:
            tau0 = B[tau_at]
            tau1 = B[tau_at + 1]
        elif status < 0 or status >= held.size or not held[status]:
            info[0], info[1], info[2] = k, RAISED, status
            return
        tick += 1
        # the command held, applied torque_delay steps late, plus the actuator noise
        for i in range(k, k + n):
            command[i, 0] = tau0
            command[i, 1] = tau1
        for i in range(k, k + n):
            a = max(i - tdelay, 0)
            ctrl[i, 0] = command[a, 0]
            ctrl[i, 1] = command[a, 1]
            if noisy:
                ctrl[i, 0] += ctrl_noise[i, 0]
                ctrl[i, 1] += ctrl_noise[i, 1]
        # rollout's chunk: the warning counters cleared; a warning stops the stepping,
        # the rest of the chunk repeating the state it stopped at
        for w in range(warn.size):
            warn[w] = 0
        for i in range(k, k + n + 1):
            warned = False
            for w in range(warn.size):
                if warn[w] != 0:
                    warned = True
            if warned:
                for f in range(i, k + n):
                    _MJ_GET_STATE(m, d, at + (f + 1) * row, sig)
                    for s in range(sensordata.size):
                        sensors[f, s] = sensordata[s]
                info[0], info[1], info[2] = k, WARNED, 0
                return
            if i == k + n:
                break
            ctrl_d[0] = ctrl[i, 0]
            ctrl_d[1] = ctrl[i, 1]
            _MJ_STEP(m, d)
            _MJ_GET_STATE(m, d, at + (i + 1) * row, sig)
            for s in range(sensordata.size):
                sensors[i, s] = sensordata[s]
    info[0], info[1], info[2] = -1, FINISHED, 0


def feedback_loop(
    model, data, law: PDLaw, nstep, every, torque_delay, measure_delay, ctrl_noise, yidx
) -> tuple[np.ndarray, ...]:
    """``nstep`` steps under :class:`PDLaw`, evaluated every ``every`` steps, as
    :meth:`mujoco_model.plant.Plant.run_feedback`'s Python path (MuJoCo's ``rollout``
    between its policy calls) steps them: the measured state is that of
    ``measure_delay`` steps ago (the start's before it; ``yidx``: the FULLPHYSICS
    offsets of pack's θ, θ̇, ψ, ψ̇), the command is applied ``torque_delay`` steps late
    plus ``ctrl_noise`` (nstep, 2) N m (None: none), and MuJoCo's FULLPHYSICS state and
    sensors are recorded after each step.

    Returns (state, sensors, ctrl, stop, buffer): ``stop`` is (−1, FINISHED, 0) for a
    finished run, (k, WARNED, 0) when a MuJoCo warning stopped the chunk that starts at
    step k (rollout's rows: the rest of that chunk repeats the state it stopped at),
    (k, RAISED, s)
    when the evaluation at step k returned a status s for which the Python API raises
    something other than a :class:`analytic.errors.TwofingerError` (nothing stepped
    from k on; ``buffer`` is that evaluation's :data:`analytic.hybrid.INSTANT`).
    """
    ticks = -(-nstep // every)
    if law.noise.shape != (ticks, 6) or model.nu != 2:
        raise ValueError(
            f"PDLaw.noise must be of shape ({ticks}, 6) (the ticks of {nstep} steps every "
            f"{every}) and the model have 2 motors, got {law.noise.shape} and {model.nu}"
        )
    if ctrl_noise is not None and np.shape(ctrl_noise) != (nstep, 2):
        raise ValueError(f"ctrl_noise must be of shape ({nstep}, 2), got {np.shape(ctrl_noise)}")
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    hist = np.empty((nstep + 1, mujoco.mj_stateSize(model, spec)))
    mujoco.mj_getState(model, data, hist[0], spec)
    sensors = np.empty((nstep, model.nsensordata))
    ctrl = np.empty((nstep, 2))
    info = np.zeros(3, dtype=np.int64)
    buf = np.empty(INSTANT.size)
    noisy = ctrl_noise is not None
    _library()
    _feedback(
        model._address,
        data._address,
        int(spec),
        data.ctrl,
        data.warning.number,
        data.sensordata,
        hist,
        hist.ctypes.data,
        hist.strides[0],
        sensors,
        ctrl,
        np.empty((nstep, 2)),
        int(every),
        int(torque_delay),
        int(measure_delay),
        np.ascontiguousarray(ctrl_noise, dtype=float) if noisy else np.zeros((1, 2)),
        noisy,
        np.ascontiguousarray(yidx, dtype=np.int64),
        law.packed,
        law.driver,
        np.ascontiguousarray(law.starts, dtype=float),
        np.ascontiguousarray(law.codes, dtype=np.int64),
        float(law.t_end),
        np.ascontiguousarray(law.noise, dtype=float),
        _held(),
        int(INSTANT.offset["tau"]),
        buf,
        info,
    )
    return hist[1:], sensors, ctrl, info, buf
