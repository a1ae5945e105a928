"""The MuJoCo plant: the paper's state in and out, stepping, and contact readings.

State mapping: the finger joints are ``(θ_i, εθ_i)`` and their rates; the object's
joints are ``(c_x, c_y, ψ)`` and ``(v_x, v_y, ψ̇)``.  Contact forces are reported as
the force *on the object* in the link's (l̂_i, m̂_i) frame of the paper, like the
analytic ``f_il, f_im``; slip is ``(v_object − v_link)·l̂_i`` at the contact point, as in
the analytic (16)–(17).
"""

from __future__ import annotations

import dataclasses
import functools
import os

import mujoco
import numpy as np

from analytic.contact import MODE_NAMES
from analytic.errors import TwofingerError
from analytic.kinematics import link_axes
from analytic.system import System
from mujoco_model.build import (
    JOINTS,
    LINK_GEOMS,
    PAD_JOINTS,
    SENSOR_BLOCK,
    SENSOR_NEAR,
    SENSOR_NET,
    VERTEX_GEOM,
    build_model,
    vertex_spheres,
)
from mujoco_model.settings import MujocoSettings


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


@dataclasses.dataclass(frozen=True)
class Indices:
    """qpos / qvel addresses of the public joints, and geom ids."""

    qpos: dict
    dof: dict
    link_geoms: tuple  # ((f1 upper, f1 lower), (f2 upper, f2 lower)) geom ids
    object_geoms: frozenset
    vertex_geoms: frozenset  # the object's vertex spheres (a polygon's), or none
    link_bodies: tuple  # ((f1 upper, f1 lower), (f2 upper, f2 lower)) body ids
    object_body: int
    pad_qpos: np.ndarray  # (4,) qpos of the pad slides (f1 upper … f2 lower), or (0,)
    pad_dof: np.ndarray

    @classmethod
    def of(cls, model: mujoco.MjModel) -> Indices:
        qpos = {n: int(model.joint(n).qposadr[0]) for n in JOINTS}
        dof = {n: int(model.joint(n).dofadr[0]) for n in JOINTS}
        links = tuple(tuple(model.geom(n).id for n in pair) for pair in LINK_GEOMS)
        bodies = tuple(tuple(int(model.geom_bodyid[g]) for g in pair) for pair in links)
        obj = frozenset(
            g for g in range(model.ngeom) if (model.geom(g).name or "").startswith("object")
        )
        vertex = frozenset(g for g in obj if model.geom(g).name.startswith(VERTEX_GEOM))
        names = [
            n for n in PAD_JOINTS if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n) >= 0
        ]
        pad_q = np.array([int(model.joint(n).qposadr[0]) for n in names], dtype=int)
        pad_v = np.array([int(model.joint(n).dofadr[0]) for n in names], dtype=int)
        body = int(model.body("object").id)
        return cls(qpos, dof, links, obj, vertex, bodies, body, pad_q, pad_v)


def set_state(model, data, epsilon: float, theta, dtheta, c, psi, v=(0.0, 0.0), dpsi=0.0):
    """Write the paper's state into ``data`` (then call mj_forward for derived data)."""
    ix = Indices.of(model)
    for i, f in enumerate(("f1", "f2")):
        data.qpos[ix.qpos[f"{f}_upper"]] = theta[i]
        data.qpos[ix.qpos[f"{f}_lower"]] = epsilon * theta[i]
        data.qvel[ix.dof[f"{f}_upper"]] = dtheta[i]
        data.qvel[ix.dof[f"{f}_lower"]] = epsilon * dtheta[i]
    for name, q, dq in (
        ("object_x", c[0], v[0]),
        ("object_y", c[1], v[1]),
        ("object_rot", psi, dpsi),
    ):
        data.qpos[ix.qpos[name]] = q
        data.qvel[ix.dof[name]] = dq


def start_qpos(model, epsilon: float, theta, c, psi: float) -> np.ndarray:
    """qpos of the paper's pose (θ, c, ψ) at rest, e.g. for a ``start`` keyframe."""
    data = mujoco.MjData(model)
    set_state(model, data, epsilon, theta, (0.0, 0.0), c, psi)
    return data.qpos.copy()


@dataclasses.dataclass(frozen=True)
class FingerContact:
    """The geometric contact of one finger (grouped over its points along z).

    Attributes:
        link: 0 upper, 1 lower, or None without contact.
        point: (2,) mean contact position in the plane, m.
        normal: (2,) unit normal from the link into the object.
        dist: signed distance (negative: penetration), m.
        count: number of MuJoCo contacts grouped.
    """

    link: int | None
    point: np.ndarray
    normal: np.ndarray
    dist: float
    count: int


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


def _finger_rows(model, data, ix: Indices, i: int) -> dict:
    """{link: [(contact index, dist, pos (2,), normal link→object (2,), sign)]}."""
    rows: dict = {}
    for k in range(data.ncon):
        c = data.contact[k]
        g1, g2 = int(c.geom1), int(c.geom2)
        for link, gid in enumerate(ix.link_geoms[i]):
            if gid in (g1, g2) and (g1 in ix.object_geoms or g2 in ix.object_geoms):
                sign = 1.0 if g1 == gid else -1.0  # frame normal points geom1 → geom2
                n = sign * np.array(c.frame[:2])
                # A vertex sphere touches the link its radius behind the analytic line.
                og = g2 if g1 == gid else g1
                r = model.geom_size[og][0] if og in ix.vertex_geoms else 0.0
                pos = np.array(c.pos[:2]) + r * n
                rows.setdefault(link, []).append((k, float(c.dist), pos, n, sign))
    return rows


def finger_contacts(model, data) -> list[FingerContact]:
    """Per finger, its closest link–object contact (after mj_forward or mj_step)."""
    ix = Indices.of(model)
    out = []
    for i in (0, 1):
        rows = _finger_rows(model, data, ix, i)
        if not rows:
            out.append(FingerContact(None, np.full(2, np.nan), np.full(2, np.nan), np.inf, 0))
            continue
        link = min(rows, key=lambda k: min(r[1] for r in rows[k]))
        dmin = min(r[1] for r in rows[link])
        near = [r for r in rows[link] if r[1] <= dmin + 1e-9]
        point = np.mean([r[2] for r in near], axis=0)
        normal = np.mean([r[3] for r in near], axis=0)
        out.append(FingerContact(link, point, normal / np.linalg.norm(normal), dmin, len(near)))
    return out


@dataclasses.dataclass(frozen=True)
class ModeThresholds:
    """How a MuJoCo contact reading becomes a mode (stick / slide+ / slide− / none).

    A finger is ``none`` without an active contact pushing with more than
    ``min_normal_force`` (N).  Otherwise it slides (σ = −sign(slip), or the friction's
    direction at zero slip) when its friction force is on the cone — |F_t| ≥
    (1 − ``cone_margin``) μ F_n in MuJoCo's own contact frame — or when it slips faster
    than ``stick_speed`` (m/s); else it sticks.  Saturation is what sliding *is* in
    Coulomb's law: a speed threshold alone calls a slowly decaying slide a stick
    (measured: the pentagon's contact 1 slides at < 1 mm/s from 0.78 s on, in both
    models, with MuJoCo's cone ratio 1 − 1e-8), while MuJoCo's sticking contacts stay
    well inside the cone (ratio ≤ 0.95 on the built-ins) and creep at µm/s
    (mujoco_model/README.md).  Single-step flicker is left to the comparison's filters.
    """

    stick_speed: float = 1e-3
    min_normal_force: float = 1e-6
    #: MuJoCo's elliptic-cone solve puts a sliding contact's friction on the cone to
    #: ~1e-8 relative (its solver tolerance 1e-8); 1e-4 leaves room for that and for
    #: the pyramidal cone's facets.
    cone_margin: float = 1e-4


@dataclasses.dataclass(frozen=True)
class ContactReading:
    """One finger's contact as MuJoCo solved it.

    Attributes:
        link: 0 upper, 1 lower, None.
        point: (2,) contact point (force-weighted over the finger's active contacts), m.
        normal: (2,) unit normal link → object (MuJoCo's).
        f_l, f_m: force on the object in the paper's (l̂_i, m̂_i) frame, N.
        slip: (v_object − v_link)·l̂_i at the point, m/s.
        normal_speed: the nearest contact's relative velocity along its normal (object
            w.r.t. link; + separating), m/s.
        penetration: max(0, −dist), m.
        dist: signed distance of the closest contact point, m.
        mode: "stick", "slide+", "slide-" or "none".
        cone_violation: max(0, |f_l| − μ f_m), N (the elliptic cone allows none).
        force_at_distance: normal force carried at positive distance, N.
    """

    link: int | None
    point: np.ndarray
    normal: np.ndarray
    f_l: float
    f_m: float
    slip: float
    normal_speed: float
    penetration: float
    dist: float
    mode: str
    cone_violation: float
    force_at_distance: float


@dataclasses.dataclass(frozen=True)
class PlantState:
    """The paper's state read from MuJoCo, plus the coupling residuals."""

    t: float
    theta: np.ndarray  # (2,) upper joint angles, rad
    dtheta: np.ndarray  # (2,) rad/s
    c: np.ndarray  # (2,) m
    v: np.ndarray  # (2,) m/s
    psi: float
    dpsi: float
    coupling: np.ndarray  # (2,) q_lower − ε q_upper, rad


class Plant:
    """The MuJoCo model of a scenario's system, with the paper's state and readings."""

    def __init__(
        self,
        system: System,
        settings: MujocoSettings | None = None,
        thresholds: ModeThresholds | None = None,
        pads: bool = False,
        choice: dict | None = None,
    ):
        """``pads``: build the model with the kinematic drive's normal-only pads
        (:func:`mujoco_model.build.build_spec`); they are held at the link faces
        between steps by :meth:`run_prescribed`.  ``choice``: how ``settings`` were
        chosen (:func:`mujoco_model.compliance.choose`), for the manifest."""
        self.system = system
        self.choice = choice
        self.settings = settings or MujocoSettings()
        self.thresholds = thresholds or ModeThresholds()
        # A polygon's vertex spheres touch the link faces their radius behind the
        # analytic link lines: the readings move their points back onto the lines.
        self._shift = vertex_spheres(system, self.settings)
        self.model = build_model(system, self.settings, pads)
        self.data = mujoco.MjData(self.model)
        self.ix = Indices.of(self.model)
        self._warnings = np.zeros(len(self.data.warning), dtype=int)
        self._pins = tuple(self.model.eq(f"f{i}_prescribe").id for i in (1, 2))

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

    def _pin_targets(self, theta, dtheta, ddtheta):
        """Equality targets that make the pinned upper joints follow θ_ref; arrays
        broadcast.

        The ``f{i}_prescribe`` targets carry a lead, ``θ_ref + (b θ̇_ref + θ̈_ref)/k``:
        MuJoCo's constraint reference acceleration is ``−b v − k r`` (b = 2/(d_w t_c),
        k = d_0/(d_w² t_c² ζ²) from the equality's solref (t_c, ζ) and solimp (d_0,
        d_w)), so with this lead it becomes ``θ̈_ref − b(θ̇ − θ̇_ref) − k(θ − θ_ref)``:
        the finger follows θ_ref with its true velocity, rigid against the contact.
        (Measured: 5e-7 rad on paper-disk.)
        """
        tc, zeta = self.settings.solref_coupling
        d0, dw = self.settings.solimp_coupling[:2]
        b, k = 2.0 / (dw * tc), d0 / (dw**2 * tc**2 * zeta**2)
        return np.asarray(theta) + (b * np.asarray(dtheta) + np.asarray(ddtheta)) / k

    def run_prescribed(self, theta, dtheta, ddtheta, margin=None, damper=None) -> dict:
        """The kinematic modes: one step per row of the references θ, θ̇, θ̈ (nstep, 2)
        at the start of each step, with the upper joints pinned to θ_ref through the
        ``f{i}_prescribe`` equalities (switched on here; targets by
        :meth:`_pin_targets`, written before each step: the constraint is assembled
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
        :meth:`prescribe`'s ``pin`` and ``mj_step`` from Python, without Python's cost
        per step.
        """
        from mujoco_model import stepping

        m, d = self.model, self.data
        margin = self._margins(len(theta), margin)
        damper = damper or Damper.none(self.ix.object_body, len(theta))
        keep = m.geom_margin[self._link_geoms].copy()
        try:
            if not stepping.available():
                pin = self.prescribe(theta, dtheta, ddtheta, margin, damper)
                nan = np.full((len(theta), 2), np.nan)
                return self._record(len(theta), pin, 1, nan, margin)
            first = {"t0": float(d.time), "qpos0": d.qpos.copy(), "qvel0": d.qvel.copy()}
            for e in self._pins:
                d.eq_active[e] = 1
            state, sensors = stepping.prescribed_loop(
                m,
                d,
                self._pins,
                self._pin_targets(theta, dtheta, ddtheta),
                self.ix.pad_qpos,
                self.ix.pad_dof,
                self._link_geoms,
                margin,
                damper,
            )
        finally:
            m.geom_margin[self._link_geoms] = keep
            d.qfrc_applied[:] = 0.0
        return self._finish(state, sensors, first, np.full((len(theta), 2), np.nan), margin)

    @functools.cached_property
    def _link_geoms(self) -> np.ndarray:
        """The link geoms' ids: f1 upper, f1 lower, f2 upper, f2 lower."""
        return np.array([g for pair in self.ix.link_geoms for g in pair], dtype=int)

    def _margins(self, nstep: int, margin) -> np.ndarray:
        """The link geoms' margins of each step (nstep, 4) m: ``margin`` checked, or the
        model's own."""
        if margin is None:
            return np.tile(self.model.geom_margin[self._link_geoms], (nstep, 1))
        margin = np.asarray(margin, dtype=float)
        if margin.shape != (nstep, 4) or not np.all(np.isfinite(margin) & (margin >= 0)):
            raise ValueError(
                f"margin must be finite, ≥ 0 and of shape ({nstep}, 4) (steps, link geoms), "
                f"got shape {margin.shape}"
            )
        return margin

    def prescribe(self, theta, dtheta, ddtheta, margin=None, damper=None):
        """Switch the pins on for the references (nstep, 2) and return ``pin(k)``, which
        writes step k's targets (and puts the pads back, sets the link geoms' margins
        to row k of ``margin`` and the dampers of row k of ``damper``:
        :meth:`run_prescribed`): what
        :meth:`run_prescribed` calls before every step, and what a start set up for it
        calls once."""
        targets = self._pin_targets(theta, dtheta, ddtheta).tolist()  # floats: cheaper
        margins = self._margins(len(targets), margin)
        e1, e2 = self._pins
        self.data.eq_active[e1] = self.data.eq_active[e2] = 1
        # Views bound once (MjData's arrays do not move); the pads' indices as slices
        # where they are evenly spaced: this runs before every one of ~40k steps.
        eq, qpos, qvel = self.model.eq_data, self.data.qpos, self.data.qvel
        gm, geoms = self.model.geom_margin, self._link_geoms
        pq, pv = _index(self.ix.pad_qpos), _index(self.ix.pad_dof)
        from mujoco_model import stepping

        m, d = self.model, self.data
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

        Raises:
            PlantError: a MuJoCo warning or a reset of a diverging state, with its time.
            ValueError: pins on, or applied forces set (``rollout`` would drop them).
        """
        from mujoco import rollout

        m, d = self.model, self.data
        if np.any(d.eq_active != m.eq_active0) or d.qfrc_applied.any() or d.xfrc_applied.any():
            raise ValueError(
                "run_feedback steps with MuJoCo's rollout, which resets eq_active to the "
                "model's defaults and clears qfrc_applied/xfrc_applied: release() the pins "
                "and clear the applied forces first"
            )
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
        self._warnings[:] = 0  # rollout counts each chunk's warnings from zero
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
                # The chunk stopped stepping at the warning and repeats that state: a
                # reset (time going back) is named by _finish with its time; another
                # warning by _check, on the record up to it.
                dt = np.diff(np.r_[x0[0, 0], state[k : k + n, 0]])
                stop = k + n
                if not np.any(dt < 0) and np.any(dt == 0):
                    stop = k + int(np.argmax(dt == 0))
                return self._finish(state[:stop], sensors[:stop], first, ctrl[:stop])
        return self._finish(state, sensors, first, ctrl)

    def _record(self, nstep: int, before, every: int, ctrl, margin=None) -> dict:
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

    def _finish(self, state, sensors, first, ctrl, margin=None) -> dict:
        """Decode a stepped record (FULLPHYSICS states after each step, sensors before
        it; ``margin`` the link geoms' margins of each step (nstep, 4), the model's
        without); a reset of a diverging state inside it raises :class:`PlantError`
        with the time and the record up to that step."""
        m, d, ix = self.model, self.data, self.ix
        nq, nv = m.nq, m.nv
        t, qpos, qvel = state[:, 0], state[:, 1 : 1 + nq], state[:, 1 + nq : 1 + nq + nv]
        ups = [ix.qpos["f1_upper"], ix.qpos["f2_upper"]]
        theta_before = np.vstack([first["qpos0"][ups], qpos[:-1, ups]])
        out = {"t": t, "qpos": qpos, "qvel": qvel, "ctrl": ctrl, **first}
        if ix.pad_qpos.size:
            out["pad"] = qpos[:, ix.pad_qpos].reshape(-1, 2, 2)
        margin = self._margins(len(t), None if margin is None else margin[: len(t)])
        out["margin"] = margin.reshape(-1, 2, 2)
        out.update(
            decode_contacts(
                sensors, theta_before, self.system, self.thresholds, out["margin"], self._shift
            )
        )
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

    def preload(self, f_m, normals, prepare=None, tol: float = 1e-7) -> dict:
        """Move the object's centre so that MuJoCo's contact solve at the current state
        gives both fingers the normal forces ``f_m`` (2,) N — a start that carries the
        analytic contact forces instead of building them over the first steps.

        MuJoCo's soft contact force depends on the penetration (its solref/solimp law)
        and on what presses the bodies together; rather than inverting that law, the
        offset δc (2,) m solves ``f_m^MuJoCo(c + δc) = f_m``, each evaluation an
        ``mj_forward`` of the state after ``prepare()`` has set the first step's drive
        (pins or torques).  δc is written in the dual basis of the contact normals
        ``normals`` (2, 2) (m̂_i, link → object): δc = −N⁻¹ a moves the object by a_i
        into contact i alone, so each a_i starts at contact i's gap (a contact a hair
        apart carries no force and has no gradient, a prism's facet may sit 0.1 µm
        inside the curve).  First a common depth for the mean force (scipy's brentq on
        a bracket grown from 1 µm), then both a_i for both forces (scipy's
        least_squares).  Only c moves: ψ, the velocities and the fingers stay.

        Returns ``{"offset": δc, "f_m": reached (2,), "target": f_m, "converged"}``.
        """
        target = np.asarray(f_m, dtype=float)
        reading, dual, gap = self._moving_object(normals, prepare)

        def forces(a):
            return reading(a)["f_m"][0]

        a0 = gap + _mean_depth(lambda s: forces(gap + s).mean() - target.mean())
        a = _plane_depths(lambda x: forces(x) - target, a0, gap)
        reached = forces(a)  # leaves the state at the solution, forwarded
        ok = bool(np.all(np.abs(reached - target) <= tol * np.maximum(1.0, np.abs(target))))
        return {"offset": dual @ a, "f_m": reached, "target": target, "converged": ok}

    def _moving_object(self, normals, prepare=None):
        """(reading, dual, gap) for moving the object's centre from where it is: the
        contacts' reading (:meth:`_decode_now`) with c moved by ``dual @ a`` into
        contact i by a_i (``dual`` the dual basis of the contact normals ``normals``,
        link → object) after ``prepare()`` has set the first step's drive, and each
        contact's gap at a = 0 (0 where it touches or has no reading)."""
        m, d, ix = self.model, self.data, self.ix
        qx, qy = ix.qpos["object_x"], ix.qpos["object_y"]
        c0 = d.qpos[[qx, qy]].copy()
        dual = -np.linalg.inv(np.asarray(normals, dtype=float))  # δc = dual @ a
        prepare = prepare or (lambda: None)

        def reading(a):
            d.qpos[[qx, qy]] = c0 + dual @ a
            prepare()
            mujoco.mj_forward(m, d)
            return self._decode_now()

        r0 = reading(np.zeros(2))
        gap = np.where(np.isfinite(r0["dist"][0]), np.maximum(r0["dist"][0], 0.0), 0.0)
        return reading, dual, gap

    def settle(self, f_m, normals, prepare=None) -> dict:
        """Move the object's centre so that each contact sits at the depth MuJoCo's
        soft contact settles to under its analytic normal force, the static depth
        ``r_i = (1 − d)/d · Â_i f_i · (d_max t_c ζ)²`` (MuJoCo's a = a_ref − R f at
        rest: ``d k r = (1 − d) Â f``, ``k = 1/(d_max t_c ζ)²``, R = (1 − d)/d Â with Â
        MuJoCo's own diagonal ``efc_diagA`` of the contact's normal row) — the start of
        a torque-driven run on a soft contact.  There :meth:`preload`'s force match is
        ill-posed: a touching soft contact already carries d times the rigid solve's
        force (paper-disk at t_c 7e-3 s: 4.598 of 4.606 N at 1 µm, 4.604 at 30 µm,
        4.618 at 100 µm), so matching the last 0.2 % costs ~100 µm of offset, and at
        t_c 1.3e-2 s the force falls with depth and the search fails.  The contact
        then sinks to this depth within ~t_c whatever the start; starting there leaves
        no such transient.  Only c moves, along the dual basis of ``normals`` (as
        :meth:`preload`).

        Returns ``{"offset": δc, "f_m": reached (2,), "target": f_m, "depth": (2,)}``.
        """
        tc, zeta = self.settings.solref_contact
        dmin, dmax = self.settings.solimp_contact[:2]
        reading, dual, gap = self._moving_object(normals, prepare)
        reading(gap + 1e-9)  # touching: the contacts' rows exist, with their diagonal Â
        diag = self._normal_diagonals()
        depth = (1 - dmin) / dmin * diag * np.asarray(f_m, dtype=float) * (dmax * tc * zeta) ** 2
        got = reading(gap + depth)
        return {
            "offset": dual @ (gap + depth),
            "f_m": got["f_m"][0],
            "target": np.asarray(f_m),
            "depth": depth,
        }

    def _normal_diagonals(self) -> np.ndarray:
        """MuJoCo's ``efc_diagA`` of each finger's deepest object contact's normal row
        (NaN for a finger without one)."""
        d, ix = self.data, self.ix
        out = np.full(2, np.nan)
        best = np.full(2, np.inf)
        obj = set(int(g) for g in ix.object_geoms)
        for k in range(d.ncon):
            con = d.contact[k]
            if con.efc_address < 0:
                continue
            g1, g2 = int(con.geom1), int(con.geom2)
            for i in (0, 1):
                links = set(int(g) for g in np.ravel(ix.link_geoms[i]))
                if ((g1 in links and g2 in obj) or (g2 in links and g1 in obj)) and con.dist < best[
                    i
                ]:
                    best[i], out[i] = con.dist, float(d.efc_diagA[con.efc_address])
        return out

    def release(self) -> None:
        """Switch the prescribed-finger equalities off (torque-driven again)."""
        for e in self._pins:
            self.data.eq_active[e] = 0

    # -------------------------------------------------------------------- contacts
    def _decode_now(self) -> dict:
        """:func:`decode_contacts` of the current sensors, state and margins (one step)."""
        margin = self.model.geom_margin[self._link_geoms].reshape(1, 2, 2)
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
        r = self._decode_now()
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
        datas = [mujoco.MjData(m) for _ in range(max(1, min(nthread, nb)))]
        with rollout.Rollout(nthread=len(datas)) as runner:
            state, _ = runner.rollout(
                m, datas, x0, ctrl, initial_warmstart=np.zeros((nb, m.nv)), nstep=n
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


def _index(idx: np.ndarray):
    """Indices as a slice where they are evenly spaced (a faster assignment), else as
    they are."""
    idx = np.asarray(idx)
    if idx.size >= 2 and np.all(np.diff(idx) == idx[1] - idx[0]) and idx[1] > idx[0]:
        return slice(int(idx[0]), int(idx[-1]) + 1, int(idx[1] - idx[0]))
    return idx


def _mean_depth(mean) -> float:
    """The common depth s (m) into both contacts at which ``mean(s)``, the mean normal
    force's excess over the target, vanishes: scipy's brentq on a bracket grown from
    1 µm (×4, up to 1 cm); 0 when no bracket is found.

    Touching may already carry more than the target (MuJoCo's force at zero
    penetration is its impedance d times the rigid solve's): then no depth helps the
    mean, and the plane search starts at the gaps.
    """
    from scipy.optimize import brentq

    s0, hi = 0.0, 1e-6
    if mean(0.0) < 0:
        while hi < 1e-2 and mean(hi) < 0:
            hi *= 4.0
        if mean(hi) >= 0:
            s0 = brentq(mean, 0.0, hi, xtol=1e-15)
    return s0


def _plane_depths(residual, a0, gap=None) -> np.ndarray:
    """Depths a (2,) m into each contact with ``residual(a)`` (2,) N = 0, from ``a0``:
    scipy's least_squares, in units of the depth, so that the finite-difference steps
    (scipy's diff_step, relative to max(1, |z|)) are 1e-3 of it: pm on fixed faces,
    tens of nm on the pads — the force is smooth in penetration on that scale.  Each
    a_i stays at least its contact's ``gap`` (m): short of it the contact is open,
    carries no force and has no gradient, where a soft contact's search could stall
    (a torque-driven start at t_c 1.3e-2 s did, with one contact at zero force)."""
    from scipy.optimize import least_squares

    scale = max(float(np.max(a0)), 1e-12)
    lo = -np.inf if gap is None else np.asarray(gap, dtype=float) / scale
    x0 = a0 / scale if gap is None else np.maximum(a0 / scale, lo)
    sol = least_squares(
        lambda z: residual(z * scale),
        x0,
        bounds=(lo, np.inf),
        diff_step=1e-3,
        xtol=1e-12,
        ftol=1e-12,
        gtol=1e-12,
        max_nfev=60,
    )
    return sol.x * scale


def _contact_geoms(model: mujoco.MjModel) -> dict:
    """Contact parameters of every named geom that collides."""
    geoms = {}
    for g in range(model.ngeom):
        name = model.geom(g).name
        if not name or model.geom_contype[g] == model.geom_conaffinity[g] == 0:
            continue
        geoms[name] = {
            "type": mujoco.mjtGeom(int(model.geom_type[g])).name,
            "friction": model.geom_friction[g].tolist(),
            "solref": model.geom_solref[g].tolist(),
            "solimp": model.geom_solimp[g].tolist(),
            "margin": float(model.geom_margin[g]),
            "gap": float(model.geom_gap[g]),
            "condim": int(model.geom_condim[g]),
            "contype": int(model.geom_contype[g]),
            "conaffinity": int(model.geom_conaffinity[g]),
        }
    return geoms


def _options(opt) -> dict:
    """The solver options of ``model.opt``."""
    return {
        "timestep": opt.timestep,
        "integrator": mujoco.mjtIntegrator(opt.integrator).name,
        "cone": mujoco.mjtCone(opt.cone).name,
        "solver": mujoco.mjtSolver(opt.solver).name,
        "impratio": opt.impratio,
        "iterations": opt.iterations,
        "tolerance": opt.tolerance,
        "noslip_iterations": opt.noslip_iterations,
        "noslip_tolerance": opt.noslip_tolerance,
        "ccd_tolerance": opt.ccd_tolerance,
        "ccd_iterations": opt.ccd_iterations,
        "gravity": opt.gravity.tolist(),
        "disableflags": int(opt.disableflags),
        "enableflags": int(opt.enableflags),
    }


def manifest(model: mujoco.MjModel, settings: MujocoSettings) -> dict:
    """Options, per-geom contact parameters, equalities and versions of a compiled model."""
    eqs = {
        model.eq(k).name: {
            "polycoef": model.eq_data[k][:5].tolist(),
            "solref": model.eq_solref[k].tolist(),
            "solimp": model.eq_solimp[k].tolist(),
        }
        for k in range(model.neq)
    }
    return {
        "mujoco_version": mujoco.__version__,
        "settings": dataclasses.asdict(settings),
        "option": _options(model.opt),
        "geoms": _contact_geoms(model),
        "equalities": eqs,
        **{
            key: {n: float(getattr(model, key)[model.joint(n).dofadr[0]]) for n in JOINTS[:4]}
            for key in ("dof_armature", "dof_frictionloss", "dof_damping")
        },
    }


def _link_readings(sensordata) -> dict:
    """The contact sensors of every link, (T, finger, link) arrays: ``found``, ``dist``
    (m, inf without contact), ``F`` (2,) the net force on the object in the world frame
    (N) and ``FN`` its part along the nearest contact's normal, ``point`` (2,) their
    force-weighted centroid (NaN without force), ``normal`` (2,) the nearest contact's
    normal, ``v_rel`` (2,) its relative velocity (object w.r.t. link) in the world and
    ``v_normal`` that along its normal (m/s; + separating)."""
    S = np.asarray(sensordata, dtype=float).reshape(-1, 2, 2, SENSOR_BLOCK)
    net, near = S[..., :7], S[..., 7:]
    found = near[..., SENSOR_NEAR["found"]] > 0  # (T, finger, link)
    n = near[..., SENSOR_NEAR["normal"]]
    t1 = near[..., SENSOR_NEAR["tangent"]]
    lv = near[..., SENSOR_NEAR["linvel"]]
    F = net[..., SENSOR_NET["force"]][..., :2]  # world frame, on the object
    # Relative velocity (object w.r.t. link) of the nearest contact, in the world.
    t2 = np.stack(
        [
            n[..., 1] * t1[..., 2] - n[..., 2] * t1[..., 1],
            n[..., 2] * t1[..., 0] - n[..., 0] * t1[..., 2],
        ],
        axis=-1,
    )
    return {
        "found": found,
        "dist": np.where(found, near[..., SENSOR_NEAR["dist"]], np.inf),
        "F": F,
        "FN": np.where(found, (F * n[..., :2]).sum(-1), 0.0),
        "point": np.where(
            (net[..., 0] > 0)[..., None], net[..., SENSOR_NET["pos"]][..., :2], np.nan
        ),
        "normal": n[..., :2],
        "v_rel": lv[..., 0:1] * n[..., :2] + lv[..., 1:2] * t1[..., :2] + lv[..., 2:3] * t2,
        "v_normal": lv[..., 0],
    }


def _finger_link(found, FN, dist) -> np.ndarray:
    """(T, 2) True where the finger's link is the lower one: more normal force wins,
    else the nearer one; a link without contact never."""
    lower = (FN[..., 1] > FN[..., 0]) | ((FN[..., 1] == FN[..., 0]) & (dist[..., 1] < dist[..., 0]))
    return (lower & found[..., 1]) | (~found[..., 0] & found[..., 1])


def _in_link_frame(hand, theta, lower, F, v_rel):
    """``f_l = F·l̂_i``, ``f_m = F·m̂_i`` and ``slip = v_rel·l̂_i`` (T, 2) in the paper's
    frame of each finger's chosen link (``lower``: (T, 2) bool) at θ (T, 2) rad: the
    link angle of eq. (1), its axes by eq. (2) (:func:`analytic.kinematics.link_axes`)."""
    phi = hand.alpha + theta + lower * (hand.beta + hand.epsilon * theta)
    lhat, mhat = (a.swapaxes(0, 1) for a in link_axes(phi.T))  # (T, finger, 2)
    f_l = F[..., 0] * lhat[..., 0] + F[..., 1] * lhat[..., 1]
    f_m = F[..., 0] * mhat[..., 0] + F[..., 1] * mhat[..., 1]
    slip = v_rel[..., 0] * lhat[..., 0] + v_rel[..., 1] * lhat[..., 1]
    return f_l, f_m, slip


def _mode_codes(f_l, f_m, slip, F, normal, has, mu: float, thresholds: ModeThresholds):
    """Mode codes (indices into ``MODE_NAMES``) of :class:`ModeThresholds`."""
    # Cone saturation in MuJoCo's own frame (its normal; the tangent in the plane).
    F_n = (F * normal).sum(-1)
    F_t = np.abs(F[..., 0] * normal[..., 1] - F[..., 1] * normal[..., 0])
    saturated = F_t >= (1.0 - thresholds.cone_margin) * mu * np.maximum(F_n, 0.0)
    sliding = saturated | (np.abs(slip) > thresholds.stick_speed)
    # slip > 0 is slide− (σ = −sign(slip)); at zero slip the friction on the object,
    # which opposes the slip, gives the direction.
    positive = np.where(slip != 0, slip > 0, f_l < 0)
    return np.where(
        ~(has & (f_m > thresholds.min_normal_force)),
        0,
        np.where(sliding, np.where(positive, 2, 3), 1),
    )


def decode_contacts(
    sensordata, theta, system: System, thresholds: ModeThresholds, margin=None, shift=0.0
) -> dict:
    """Per-finger contact readings from the contact sensors, vectorized over steps.

    Args:
        sensordata: (T, 4 · SENSOR_BLOCK) rows of ``mjData.sensordata`` (per link: the
            net-force sensor, then the nearest-contact sensor; mujoco_model.build).
        theta: (T, 2) finger joint angles of the same states, rad (for l̂_i, m̂_i).
        margin: (T, 2, 2) the link geoms' contact margins (finger, upper/lower), m, or
            None (0): MuJoCo's force law acts on the distance minus the margin, so a
            force "at a distance" is one beyond the margin (the kinematic drive's
            margins carry the law's depth), while ``dist`` and ``penetration`` stay
            the bodies' own.
        shift: the radius of the object's vertex spheres, m
            (:func:`mujoco_model.build.vertex_spheres`): their contact points lie that
            far behind the analytic link line, along the normal; the points are moved
            onto it.

    Returns (T, 2) arrays ``link`` (−1 none, 0 upper, 1 lower), ``f_l, f_m`` (net
    force on the object in the link frame, N), ``slip`` (at the nearest contact, m/s),
    ``normal_speed`` (the nearest contact's relative velocity along its normal, object
    w.r.t. link, m/s; + separating),
    ``dist`` (m), ``penetration``, ``mode`` (str), ``cone_violation``,
    ``force_at_distance`` (the net normal force when the nearest point is apart); and
    (T, 2, 2) ``point`` (the force-weighted centroid, or the nearest point),
    ``normal``.  The finger's link is the one carrying more normal force (the nearer
    one when neither pushes).
    """
    r = _link_readings(sensordata)
    # MuJoCo's force law acts on the distance minus the margin: a link's force starts
    # there (the nearer link, a force "at a distance"); the overlap is the bodies'.
    law = r["dist"] if margin is None else r["dist"] - np.asarray(margin, dtype=float)
    lower = _finger_link(r["found"], r["FN"], law)
    has = r["found"].any(-1)

    def pick(a):
        sel = lower.reshape(lower.shape + (1,) * (a.ndim - 3))
        return np.where(sel, a[:, :, 1], a[:, :, 0])

    F, FN, v_rel, d_link, normal, point = (
        pick(r[k]) for k in ("F", "FN", "v_rel", "dist", "normal", "point")
    )
    d_law = pick(law)
    f_l, f_m, slip = _in_link_frame(system.hand, theta, lower, F, v_rel)
    code = _mode_codes(f_l, f_m, slip, F, normal, has, system.mu, thresholds)
    zero = np.zeros_like(f_l)
    finite_d = np.where(np.isfinite(d_link), d_link, 0.0)
    return {
        "link": np.where(has, lower.astype(int), -1),
        "f_l": np.where(has, f_l, zero),
        "f_m": np.where(has, f_m, zero),
        "slip": np.where(has, slip, zero),
        "normal_speed": np.where(has, pick(r["v_normal"]), zero),
        "dist": np.where(has, d_link, np.inf),
        "penetration": np.where(has, np.maximum(0.0, -finite_d), zero),
        "point": np.where(has[..., None], point + shift * normal, np.nan),
        "normal": np.where(has[..., None], normal, np.nan),
        "mode": _MODE_NAMES[code],
        "cone_violation": np.where(has, np.maximum(0.0, np.abs(f_l) - system.mu * f_m), zero),
        "force_at_distance": np.where(has & (np.nan_to_num(d_law) > 0), FN, zero),
    }


#: Contact modes by code (σ = −sign(slip), §IV-A): 0 none, 1 stick, 2 slide−, 3 slide+.
_MODE_NAMES = np.array(MODE_NAMES)


def smooth_modes(modes, window: int = 11) -> np.ndarray:
    """Majority mode over a centred window of ``window`` steps (per finger).

    MuJoCo's contacts flicker within a few steps (a sliding flat face hops, a rigid
    finger rattles the object — mujoco_model/README.md); a single step's mode is not a
    mode change.  Ties keep the step's own mode.  ``modes``: (T,) or (T, k) strings.
    """
    modes = np.asarray(modes)
    if window < 1 or window % 2 == 0:
        raise ValueError(f"window must be an odd number of steps ≥ 1, got {window}")
    codes = np.searchsorted(_MODE_NAMES_SORTED, modes)
    onehot = np.eye(len(_MODE_NAMES_SORTED), dtype=int)[codes]  # (T, ..., 4)
    csum = np.concatenate([np.zeros((1, *onehot.shape[1:]), dtype=int), np.cumsum(onehot, 0)])
    T, h = len(modes), window // 2
    lo = np.clip(np.arange(T) - h, 0, T)
    hi = np.clip(np.arange(T) + h + 1, 0, T)
    counts = csum[hi] - csum[lo]
    best = counts.argmax(-1)
    own = np.take_along_axis(counts, codes[..., None], -1)[..., 0]
    keep = own == counts.max(-1)
    return np.where(keep, modes, _MODE_NAMES_SORTED[best])


_MODE_NAMES_SORTED = np.sort(_MODE_NAMES)
