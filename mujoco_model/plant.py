"""The MuJoCo plant: a system's MuJoCo model and data, with the paper's state in and
out, the stepping loops and their records, and the contact readings now.

Its parts live beside it: the state mapping (:mod:`mujoco_model.state`), the contact
decoding (:mod:`mujoco_model.contacts`), the kinematic drive's per-step writes
(:mod:`mujoco_model.prescribe`), the pre-loaded start (:mod:`mujoco_model.preload`)
and the manifest (:mod:`mujoco_model.manifest`).
"""

from __future__ import annotations

import functools
import os

import mujoco
import numpy as np

from analytic.errors import TwofingerError
from analytic.geometry import raise_status
from analytic.state import DPSI, DTHETA, PSI, THETA
from analytic.system import System
from mujoco_model.build import VERTEX_GEOM, build_model, vertex_spheres
from mujoco_model.contacts import ContactReading, ModeThresholds, decode_contacts
from mujoco_model.manifest import manifest
from mujoco_model.prescribe import Damper, pin_targets, prescribe
from mujoco_model.settings import MujocoSettings
from mujoco_model.state import Indices, PlantState, set_state

#: The sensor rows the kinematic drive's compiled loop records before it decodes them
#: (:meth:`Plant.run_prescribed`), bytes: a run is stepped in chunks of this many rows'
#: steps (910 at 72 sensor numbers a step), not all its steps' sensors held at once.
#: Each chunk costs one call of the loop and of the decoding (~0.1 ms, ~1 % of its
#: steps' time); a larger one holds more at once (1 MiB: ~2 MB more at paper-disk's
#: peak, measured), a smaller one costs more calls (256 KiB: no less memory).
RECORD_CHUNK_BYTES = 2**19


class PlantError(TwofingerError):
    """A MuJoCo warning or a non-finite state during a run (message has the time).

    Attributes:
        t: when it happened (s), or None.
        partial: the run's record up to that step (as :meth:`Plant.run` returns it), or
            None when nothing was recorded.
    """

    def __init__(self, message: str, t: float | None = None, partial: dict | None = None):
        super().__init__(message)
        self.t, self.partial = t, partial


def _truncated(out: dict, k: int) -> dict:
    """The first ``k`` steps of a run record."""
    return {
        key: val[:k] if isinstance(val, np.ndarray) and key not in ("qpos0", "qvel0") else val
        for key, val in out.items()
    }


class Plant:
    """The MuJoCo model of a scenario's system, with the paper's state and readings."""

    def __init__(
        self,
        system: System,
        settings: MujocoSettings | None = None,
        thresholds: ModeThresholds | None = None,
        pads: bool = False,
        choice: dict | None = None,
        sky: bool = True,
    ):
        """``pads``: build the model with the kinematic drive's normal-only pads
        (:func:`mujoco_model.build.build_spec`); they are held at the link faces
        between steps by :meth:`run_prescribed`.  ``choice``: how ``settings`` were
        chosen (:func:`mujoco_model.compliance.choose`), for the manifest.  ``sky``:
        with the viewer's skybox (a plant that is not rendered goes without: MuJoCo
        makes it at every build, ~14 ms)."""
        self.system = system
        self.choice = choice
        self.settings = settings or MujocoSettings()
        self.thresholds = thresholds or ModeThresholds()
        # A polygon's vertex spheres touch the link faces their radius behind the
        # analytic link lines: the readings move their points back onto the lines.
        self._shift = vertex_spheres(system, self.settings)
        self.model = build_model(system, self.settings, pads, sky)
        self.data = mujoco.MjData(self.model)
        self.ix = Indices.of(self.model)
        self._warnings = np.zeros(len(self.data.warning), dtype=int)
        self.pins = tuple(self.model.eq(f"f{i}_prescribe").id for i in (1, 2))

    # -------------------------------------------------------------------- state
    def set_state(self, theta, dtheta, c, psi, v=(0.0, 0.0), dpsi=0.0, t: float = 0.0):
        """Set the paper's state (the finger's lower joints exactly coupled) and forward."""
        set_state(self.model, self.data, self.system.hand.epsilon, theta, dtheta, c, psi, v, dpsi)
        self.data.qpos[self.ix.pad_qpos] = 0.0  # pads (if any) at the link faces
        self.data.qvel[self.ix.pad_dof] = 0.0
        self.data.time = t
        mujoco.mj_forward(self.model, self.data)

    def place(self, c, psi: float, t: float = 0.0):
        """Put the object at (c, ψ) at rest with the fingers touching it, by the analytic
        inverse kinematics; returns the IK solution.

        Raises:
            InverseKinematicsError: the links cannot reach the object there (before any
                stepping).
        """
        from analytic import ik

        sol = ik.solve(self.system, c, psi)
        self.set_state(sol.theta, (0.0, 0.0), c, psi, t=t)
        return sol

    def state(self) -> PlantState:
        """The paper's state now."""
        return self.state_of(self.data.time, self.data.qpos, self.data.qvel)

    def state_of(self, t, qpos, qvel) -> PlantState:
        """The paper's state of MuJoCo's ``qpos``, ``qvel`` at time ``t``."""
        q, dq = qpos[self._state_qpos], qvel[self._state_dof]
        theta, eps = q[0:2], self.system.hand.epsilon
        return PlantState(
            float(t),
            theta,
            dq[0:2],
            q[4:6],
            dq[2:4],
            float(q[6]),
            float(dq[4]),
            q[2:4] - eps * theta,
        )

    @functools.cached_property
    def _state_qpos(self) -> np.ndarray:
        """qpos indices of θ_1, θ_2, the lower joints, the object's x, y and rotation."""
        names = ("f1_upper", "f2_upper", "f1_lower", "f2_lower", "object_x", "object_y")
        return np.array([self.ix.qpos[k] for k in (*names, "object_rot")])

    @functools.cached_property
    def _state_dof(self) -> np.ndarray:
        """qvel indices of θ̇_1, θ̇_2 and the object's velocity (x, y, rotation)."""
        names = ("f1_upper", "f2_upper", "object_x", "object_y", "object_rot")
        return np.array([self.ix.dof[k] for k in names])

    # -------------------------------------------------------------------- stepping
    def step(self, tau, n: int = 1) -> None:
        """Apply joint torques τ (N m) for ``n`` steps.

        Raises:
            PlantError: a MuJoCo warning was raised or the state is not finite; the
                message names the warning and the time.
        """
        self.data.ctrl[:] = tau
        for _ in range(n):
            t = self.data.time
            mujoco.mj_step(self.model, self.data)
            if self.data.time < t:  # MuJoCo reset the unstable state: report when it was
                self._check(t)
        self._check(self.data.time)

    def _check(self, t: float) -> None:
        counts = np.array(self.data.warning.number)
        new = np.nonzero(counts > self._warnings)[0]
        self._warnings = counts
        t = float(t)
        if new.size:
            names = ", ".join(mujoco.mjtWarning(int(k)).name for k in new)
            raise PlantError(f"MuJoCo warning {names} at t = {t:.6g} s", t)
        if not (np.all(np.isfinite(self.data.qpos)) and np.all(np.isfinite(self.data.qvel))):
            raise PlantError(f"MuJoCo state became non-finite at t = {t:.6g} s", t)

    def run_prescribed(self, theta, dtheta, ddtheta, margin=None, damper=None) -> dict:
        """The kinematic modes: one step per row of the references θ, θ̇, θ̈ (nstep, 2)
        at the start of each step, with the upper joints pinned to θ_ref through the
        ``f{i}_prescribe`` equalities (switched on here; targets by
        :func:`pin_targets`, written before each step: the constraint is assembled
        from ``eq_data`` in ``mj_step1``).  Records like :meth:`run` (state after each
        step, contact readings of the state before it); the pins drive the fingers, so
        ``ctrl`` is NaN.

        With pads (``Plant(..., pads=True)``) each pad is put back on its link face,
        at rest relative to the link, before every step: within a step it may move
        along m̂ (the normal mobility MuJoCo's sliding contact needs), across steps the
        face follows the prescribed link.  The record's ``pad`` (nstep, 2, 2) is each
        pad's excursion at the end of its step (m; + towards the object): the drive's
        yield per step.

        ``margin`` (nstep, 4) m: the contact margins of the link geoms (f1 upper, f1
        lower, f2 upper, f2 lower) during each step — MuJoCo's force law acts on the
        distance minus the margin, so a margin carries the depth that law needs
        without the bodies overlapping (:mod:`mujoco_model.compliance`); the model's
        own margins (0) without.  The readings' distances and penetrations stay the
        bodies' own (a force beyond the margin is a force "at a distance"); the
        margins are restored after the run.

        ``damper`` (:class:`Damper`, None: none): before each step, its row's contact
        dampers are the step's ``qfrc_applied`` (zeroed after the run).

        The loop is compiled (:mod:`mujoco_model.stepping`): the same calls as
        :func:`prescribe`'s ``pin`` and ``mj_step`` from Python, without Python's cost
        per step.
        """
        from mujoco_model import stepping

        m, d = self.model, self.data
        margin = self.margins(len(theta), margin)
        keep = m.geom_margin[self.link_geoms].copy()
        try:
            if not stepping.available():
                damper = damper or Damper.none(self.ix.object_body, len(theta))
                pin = prescribe(self, theta, dtheta, ddtheta, margin, damper)
                nan = np.full((len(theta), 2), np.nan)
                return self.record(len(theta), pin, 1, nan, margin)
            first = {"t0": float(d.time), "qpos0": d.qpos.copy(), "qvel0": d.qvel.copy()}
            for e in self.pins:
                d.eq_active[e] = 1
            state, readings = self._prescribed_chunks(
                first, pin_targets(self.settings, theta, dtheta, ddtheta), margin, damper
            )
        finally:
            m.geom_margin[self.link_geoms] = keep
            d.qfrc_applied[:] = 0.0
        nan = np.full((len(theta), 2), np.nan)
        return self._finish(state, None, first, nan, margin, readings)

    def _prescribed_chunks(self, first, targets, margin, damper) -> tuple[np.ndarray, dict]:
        """:meth:`run_prescribed`'s compiled loop, :data:`RECORD_CHUNK_BYTES` of sensor
        rows at a time: each chunk of steps stepped (:func:`stepping.prescribed_loop`,
        continuing from the data where the last chunk left it: the same steps as one
        call) and its sensors decoded at once, so that the run's sensors (paper-disk:
        18,600 steps × 72 numbers, 10.7 MB) are never all held, nor the decoding's
        working arrays of every step.  The decoding is row by
        row (:func:`decode_contacts`), so the readings are those of the whole record,
        bit for bit (tested).  Returns (FULLPHYSICS states, readings) of every step."""
        from mujoco_model import stepping

        m, d, ix = self.model, self.data, self.ix
        n = len(targets)
        rows = max(1, RECORD_CHUNK_BYTES // (8 * max(m.nsensordata, 1)))
        state = np.empty((n, mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_FULLPHYSICS)))
        ups = np.array([ix.qpos["f1_upper"], ix.qpos["f2_upper"]])  # (in state: 1 + …)
        # no damper: one chunk's worth of zero rows, shared by every chunk
        zero = None if damper is not None else Damper.none(ix.object_body, min(n, rows))
        readings: dict = {}
        for k0 in range(0, max(n, 1), rows):  # (no step: one empty chunk, as one call)
            k1 = min(n, k0 + rows)
            part = damper.rows(k0, k1) if zero is None else zero.rows(0, k1 - k0)
            st, sensors = stepping.prescribed_loop(
                m, d, self.pins, targets[k0:k1], ix.pad_qpos, ix.pad_dof, self.link_geoms,
                margin[k0:k1], part,
            )  # fmt: skip
            state[k0:k1] = st
            before = first["qpos0"][ups] if k0 == 0 else state[k0 - 1, 1 + ups]
            got = self._decode(sensors, np.vstack([before, st[:-1, 1 + ups]]), margin[k0:k1])
            for key, val in got.items():
                if key not in readings:
                    readings[key] = np.empty((n, *val.shape[1:]), dtype=val.dtype)
                readings[key][k0:k1] = val
        return state, readings

    def _decode(self, sensors, theta_before, margin) -> dict:
        """:func:`decode_contacts` of recorded sensor rows, the joint angles before each
        step (T, 2) and the link geoms' margins of each step (T, 4)."""
        return decode_contacts(
            sensors, theta_before, self.system, self.thresholds, margin.reshape(-1, 2, 2),
            self._shift,
        )  # fmt: skip

    @functools.cached_property
    def link_geoms(self) -> np.ndarray:
        """The link geoms' ids: f1 upper, f1 lower, f2 upper, f2 lower."""
        return np.array([g for pair in self.ix.link_geoms for g in pair], dtype=int)

    def margins(self, nstep: int, margin) -> np.ndarray:
        """The link geoms' margins of each step (nstep, 4) m: ``margin`` checked, or the
        model's own."""
        if margin is None:
            return np.tile(self.model.geom_margin[self.link_geoms], (nstep, 1))
        margin = np.asarray(margin, dtype=float)
        if margin.shape != (nstep, 4) or not np.all(np.isfinite(margin) & (margin >= 0)):
            raise ValueError(
                f"margin must be finite, ≥ 0 and of shape ({nstep}, 4) (steps, link geoms), "
                f"got shape {margin.shape}"
            )
        return margin

    def run_feedback(
        self,
        policy,
        nstep: int,
        every: int,
        torque_delay: int = 0,
        measure_delay: int = 0,
        ctrl_noise=None,
    ) -> dict:
        """``nstep`` torque-driven steps; every ``every`` steps ``policy(plant,
        measured)`` returns the command τ (2,) N m, held until the next call
        (zero-order hold).  Records like :meth:`run`.

        The loop's plant-side perturbations (:class:`mujoco_model.settings.Perturbation`),
        in whole steps: ``measured`` is the :class:`PlantState` of ``measure_delay``
        steps ago (the start's before the start; ``plant.data.time`` is now); the motors
        apply the command of ``torque_delay`` steps ago (the first command before it),
        plus ``ctrl_noise`` (nstep, 2) N m if given.  The record's ``ctrl`` is the
        torque applied.

        Between two policy calls MuJoCo's ``rollout`` steps this plant's own data in C,
        recording the state and the sensors of every step (from the state, the
        warm start and the controls the Python loop would use: the same numbers, tested),
        so the per-step cost is MuJoCo's alone.  ``rollout`` sets ``eq_active`` to the
        model's defaults and clears the applied forces, so those must be at rest
        (:meth:`release` the pins first); it clears the warning counters and stops a
        chunk at a warning, which is then reported with its time and the record so far.

        A policy with a ``compiled(ticks)`` method that returns a
        :class:`mujoco_model.stepping.PDLaw` (the PD law's data, with the measurement
        noise of its ``ticks`` calls) runs in the compiled loop instead
        (:func:`mujoco_model.stepping.feedback_loop`: the law evaluated inside it, the
        same steps as ``rollout``'s, the same record and errors, bit for bit); None, no
        such method or ``NUMBA_DISABLE_JIT=1``: the Python loop.

        Raises:
            PlantError: a MuJoCo warning or a reset of a diverging state, with its time.
            ValueError: pins on, or applied forces set (``rollout`` would drop them).
        """
        from mujoco import rollout

        from mujoco_model import stepping

        m, d = self.model, self.data
        if np.any(d.eq_active != m.eq_active0) or d.qfrc_applied.any() or d.xfrc_applied.any():
            raise ValueError(
                "run_feedback steps with MuJoCo's rollout, which resets eq_active to the "
                "model's defaults and clears qfrc_applied/xfrc_applied: release() the pins "
                "and clear the applied forces first"
            )
        self._warnings[:] = 0  # rollout counts each chunk's warnings from zero
        # (the compiled loop has no mocap bodies to reset at each chunk as rollout does)
        if stepping.available() and m.nmocap == 0 and hasattr(policy, "compiled"):
            law = policy.compiled(-(-nstep // every))
            if law is not None:
                return self._run_law(law, nstep, every, torque_delay, measure_delay, ctrl_noise)
        spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
        state = np.empty((nstep, mujoco.mj_stateSize(m, spec)))
        sensors = np.empty((nstep, m.nsensordata))
        ctrl = np.empty((nstep, 2))
        command = np.empty((nstep, 2))
        first = {"t0": float(d.time), "qpos0": d.qpos.copy(), "qvel0": d.qvel.copy()}
        start = self.state()
        nq, nv = m.nq, m.nv
        x0 = np.empty((1, state.shape[1]))
        runner = rollout.Rollout(nthread=0)
        for k in range(0, nstep, every):
            n = min(every, nstep - k)
            r = k - 1 - measure_delay  # the row holding the state of measure_delay ago
            if measure_delay == 0:
                measured = self.state()
            elif r < 0:
                measured = start
            else:
                row = state[r]
                measured = self.state_of(row[0], row[1 : 1 + nq], row[1 + nq : 1 + nq + nv])
            command[k : k + n] = policy(self, measured)
            ctrl[k : k + n] = command[np.maximum(np.arange(k, k + n) - torque_delay, 0)]
            if ctrl_noise is not None:
                ctrl[k : k + n] += ctrl_noise[k : k + n]
            d.ctrl[:] = ctrl[k]
            mujoco.mj_getState(m, d, x0[0], spec)
            runner.rollout(
                [m],
                [d],
                x0,
                ctrl[None, k : k + n],
                nstep=n,
                skip_checks=True,
                initial_warmstart=d.qacc_warmstart[None],
                state=state[None, k : k + n],
                sensordata=sensors[None, k : k + n],
            )
            if d.warning.number.any():  # (one array: iterating the list costs 0.2 ms)
                return self._stopped(state, sensors, first, ctrl, k, n, x0[0, 0])
        return self._finish(state, sensors, first, ctrl)

    def _run_law(self, law, nstep, every, torque_delay, measure_delay, ctrl_noise) -> dict:
        """:meth:`run_feedback` in the compiled loop (:func:`stepping.feedback_loop`)."""
        from analytic.hybrid import INSTANT
        from mujoco_model import stepping

        d = self.data
        first = {"t0": float(d.time), "qpos0": d.qpos.copy(), "qvel0": d.qvel.copy()}
        state, sensors, ctrl, stop, buf = stepping.feedback_loop(
            self.model, d, law, nstep, every, torque_delay, measure_delay, ctrl_noise, self._y_at
        )
        k, why, status = (int(x) for x in stop)
        if why == stepping.RAISED:  # the Python policy raised this: not a TwofingerError
            raise_status(status, buf, INSTANT.offset["err"])
        if why == stepping.WARNED:
            before = first["t0"] if k == 0 else state[k - 1, 0]
            return self._stopped(state, sensors, first, ctrl, k, min(every, nstep - k), before)
        return self._finish(state, sensors, first, ctrl)

    def _stopped(self, state, sensors, first, ctrl, k: int, n: int, before: float) -> dict:
        """The record of a feedback run whose chunk of the steps k … k + n − 1 (from the
        time ``before``) a MuJoCo warning stopped: ``rollout`` stopped stepping there
        and repeats that state for the rest of the chunk.  A reset (time going back) is
        named by :meth:`_finish` with its time; another warning by :meth:`_check`, on the
        record up to it."""
        dt = np.diff(np.r_[before, state[k : k + n, 0]])
        stop = k + n
        if not np.any(dt < 0) and np.any(dt == 0):
            stop = k + int(np.argmax(dt == 0))
        return self._finish(state[:stop], sensors[:stop], first, ctrl[:stop])

    @functools.cached_property
    def _y_at(self) -> np.ndarray:
        """The offsets in MuJoCo's FULLPHYSICS state (time, qpos, qvel, …) of the paper's
        y = (θ_1, θ_2, θ̇_1, θ̇_2, ψ, ψ̇), as :meth:`state_of` reads them."""
        q, v = 1 + self._state_qpos, 1 + self.model.nq + self._state_dof
        y = np.empty(6, dtype=np.int64)
        y[THETA], y[DTHETA], y[PSI], y[DPSI] = q[0:2], v[0:2], q[6], v[4]
        return y

    def record(self, nstep: int, before, every: int, ctrl, margin=None) -> dict:
        """The stepping loop of :meth:`run_prescribed` (and of feedback in Python): the
        bare minimum per step (``before(k)`` every ``every`` steps, ``mj_step``, one
        state and one sensor copy); divergence is detected afterwards from the recorded
        times and states and reported with its time; readings decoded once at the end.
        """
        m, d = self.model, self.data
        spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
        # The FULLPHYSICS layout (time, qpos, qvel, …), of which _finish reads the first
        # three: copied from views bound once, cheaper per step than mj_getState.
        state = np.zeros((nstep, mujoco.mj_stateSize(m, spec)))
        sensors = np.empty((nstep, m.nsensordata))
        first = {"t0": float(d.time), "qpos0": d.qpos.copy(), "qvel0": d.qvel.copy()}
        times, qpos = state[:, 0], state[:, 1 : 1 + m.nq]
        qvel = state[:, 1 + m.nq : 1 + m.nq + m.nv]
        step, sensordata, dq, dv = mujoco.mj_step, d.sensordata, d.qpos, d.qvel
        for k in range(nstep):
            if k % every == 0:
                before(k)
            step(m, d)
            times[k] = d.time
            qpos[k] = dq
            qvel[k] = dv
            sensors[k] = sensordata
        return self._finish(state, sensors, first, ctrl, margin)

    def _finish(self, state, sensors, first, ctrl, margin=None, readings=None) -> dict:
        """Decode a stepped record (FULLPHYSICS states after each step, sensors before
        it, or their ``readings`` decoded already; ``margin`` the link geoms' margins of
        each step (nstep, 4), the model's without); a reset of a diverging state inside
        it raises :class:`PlantError` with the time and the record up to that step."""
        m, d, ix = self.model, self.data, self.ix
        nq, nv = m.nq, m.nv
        t, qpos, qvel = state[:, 0], state[:, 1 : 1 + nq], state[:, 1 + nq : 1 + nq + nv]
        out = {"t": t, "qpos": qpos, "qvel": qvel, "ctrl": ctrl, **first}
        if ix.pad_qpos.size:
            out["pad"] = qpos[:, ix.pad_qpos].reshape(-1, 2, 2)
        margin = self.margins(len(t), None if margin is None else margin[: len(t)])
        out["margin"] = margin.reshape(-1, 2, 2)
        if readings is None:
            ups = [ix.qpos["f1_upper"], ix.qpos["f2_upper"]]
            theta_before = np.vstack([first["qpos0"][ups], qpos[:-1, ups]])
            readings = self._decode(sensors, theta_before, margin)
        out.update(readings)
        steps = np.diff(np.r_[first["t0"], t])
        if np.any(steps <= 0):  # MuJoCo reset a diverging state
            k = int(np.argmax(steps <= 0))
            when = first["t0"] + k * m.opt.timestep
            raise PlantError(
                f"MuJoCo reset a diverging state at t = {when:.6g} s", when, _truncated(out, k)
            )
        try:
            self._check(d.time)
        except PlantError as err:
            raise PlantError(str(err), err.t, out) from None
        return out

    def release(self) -> None:
        """Switch the prescribed-finger equalities off (torque-driven again)."""
        for e in self.pins:
            self.data.eq_active[e] = 0

    # -------------------------------------------------------------------- contacts
    def decode_now(self) -> dict:
        """:func:`decode_contacts` of the current sensors, state and margins (one step)."""
        margin = self.model.geom_margin[self.link_geoms].reshape(1, 2, 2)
        return decode_contacts(
            self.data.sensordata[None],
            self.state().theta[None],
            self.system,
            self.thresholds,
            margin,
            self._shift,
        )

    def contacts(self) -> list[ContactReading]:
        """Both fingers' contacts as MuJoCo solved them, from the contact sensors.

        After ``mj_step`` they describe the state *before* that step's integration
        (MuJoCo computes contacts and forces, then integrates).
        """
        r = self.decode_now()
        return [
            ContactReading(
                None if r["link"][0, i] < 0 else int(r["link"][0, i]),
                r["point"][0, i],
                r["normal"][0, i],
                float(r["f_l"][0, i]),
                float(r["f_m"][0, i]),
                float(r["slip"][0, i]),
                float(r["normal_speed"][0, i]),
                float(r["penetration"][0, i]),
                float(r["dist"][0, i]),
                str(r["mode"][0, i]),
                float(r["cone_violation"][0, i]),
                float(r["force_at_distance"][0, i]),
            )
            for i in (0, 1)
        ]

    def touching_vertices(self) -> list[tuple[int, ...]]:
        """Per finger, the polygon vertices whose spheres (:data:`VERTEX_GEOM`) press on
        the finger's link with a positive normal force now, ascending: one for a vertex
        contact, the two ends of an edge lying flush on the link; () for an object
        without vertex spheres or a finger without such a contact."""
        m, d, ix = self.model, self.data, self.ix
        out: list[set] = [set(), set()]
        for k in range(d.ncon):
            con = d.contact[k]
            if con.efc_address < 0 or d.efc_force[con.efc_address] <= 0.0:
                continue
            g1, g2 = int(con.geom1), int(con.geom2)
            obj = g2 if g2 in ix.vertex_geoms else g1 if g1 in ix.vertex_geoms else None
            if obj is None:
                continue
            for i in (0, 1):
                if (g1 if obj == g2 else g2) in ix.link_geoms[i]:
                    out[i].add(int(m.geom(obj).name.removeprefix(VERTEX_GEOM)))
        return [tuple(sorted(v)) for v in out]

    def run(self, ctrl) -> dict:
        """Step with ``ctrl`` (nstep, 2) N m from the current state, recording the state
        and the contact sensors every step; the readings are decoded once, vectorized.

        Returns arrays over the steps: ``t`` (time after each step), ``qpos``, ``qvel``,
        and the contact readings of :func:`decode_contacts` for the state *before* each
        step's integration (when MuJoCo computed them).

        Raises:
            PlantError: a MuJoCo warning or a reset of a diverging state, with its time.
        """
        from mujoco import rollout

        ctrl = np.asarray(ctrl, dtype=float).reshape(-1, 2)
        m, d = self.model, self.data
        spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
        x0 = np.empty(mujoco.mj_stateSize(m, spec))
        mujoco.mj_getState(m, d, x0, spec)
        first = {"t0": float(d.time), "qpos0": d.qpos.copy(), "qvel0": d.qvel.copy()}
        state, sensors = rollout.rollout(m, d, x0, ctrl[None])  # the mj_step loop, in C
        mujoco.mj_setState(m, d, state[0, -1], spec)
        mujoco.mj_forward(m, d)
        return self._finish(state[0], sensors[0], first, ctrl)

    def run_batch(self, x0, ctrl, nthread: int | None = None) -> np.ndarray:
        """Independent runs from the FULLPHYSICS states x0 (nbatch, nstate) under the
        controls ctrl (nbatch, nstep, 2) N m, on ``nthread`` threads (default: the cores
        this process may use), each from a zero warm start — so a run's result depends
        on its own inputs only, not on the order or the thread it ran in.  The plant's
        own data is left as it was.

        Returns the state after the last step of each run (nbatch, nstate), NaN for a
        run that MuJoCo reset (a diverging state: its time stops advancing) or that is
        not finite.
        """
        from mujoco import rollout

        m = self.model
        x0 = np.ascontiguousarray(x0, dtype=float)
        ctrl = np.ascontiguousarray(ctrl, dtype=float)
        if nthread is None:
            cores = getattr(os, "sched_getaffinity", None)
            nthread = len(cores(0)) if cores else os.cpu_count() or 1
        nb, n = ctrl.shape[:2]
        if nb == 0 or n == 0:  # mujoco.rollout crashes (SIGSEGV) on an empty batch
            return x0.copy()  # no run, or runs of no step: where they start
        nstate = mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_FULLPHYSICS)
        if x0.shape != (nb, nstate) or ctrl.shape != (nb, n, m.nu):
            raise ValueError(
                f"run_batch takes x0 ({nb}, {nstate}) and ctrl ({nb}, nstep, {m.nu}), "
                f"got {x0.shape} and {ctrl.shape}"
            )
        datas = [mujoco.MjData(m) for _ in range(max(1, min(nthread, nb)))]
        # The states alone (shapes checked above): rollout's own checks would also fill
        # every step's sensor data, which nothing reads (nbatch × nstep × nsensordata:
        # 21 MB for paper-disk's local errors).
        state = np.empty((nb, n, nstate))
        with rollout.Rollout(nthread=len(datas)) as runner:
            runner.rollout(
                [m] * nb,
                datas,
                x0,
                ctrl,
                initial_warmstart=np.zeros((nb, m.nv)),
                nstep=n,
                skip_checks=True,
                state=state,
            )
        end = state[:, -1].copy()
        ok = np.all(np.isfinite(state), axis=(1, 2)) & np.all(
            np.diff(np.concatenate([x0[:, None, 0], state[:, :, 0]], axis=1), axis=1) > 0, axis=1
        )
        end[~ok] = np.nan
        return end

    # -------------------------------------------------------------------- manifest
    @property
    def timestep(self) -> float:
        """MuJoCo's step, s."""
        return float(self.model.opt.timestep)

    def manifest(self) -> dict:
        """Every MuJoCo option and contact parameter in effect (attach to outputs), and
        how the settings were chosen (``choice``: None where they are the scenario's)."""
        return manifest(self.model, self.settings) | {"choice": self.choice}
