"""The MuJoCo plant: the paper's state in and out, stepping, and contact readings.

State mapping: the finger joints are ``(θ_i, εθ_i)`` and their rates; the object's
joints are ``(c_x, c_y, ψ)`` and ``(v_x, v_y, ψ̇)``.  Contact forces are reported as
the force *on the object* in the link's (l̂_i, m̂_i) frame of the paper, like the
analytic ``f_il, f_im``; slip is ``(v_object − v_link)·l̂_i`` at the contact point, as in
the analytic (16)–(17).
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from analytic.errors import TwofingerError
from analytic.system import System
from mujoco_model.build import JOINTS, LINK_GEOMS, SENSOR_SLOT, SENSOR_SLOTS, build_model
from mujoco_model.settings import MujocoSettings


class PlantError(TwofingerError):
    """A MuJoCo warning or a non-finite state during a run (message has the time)."""


@dataclasses.dataclass(frozen=True)
class Indices:
    """qpos / qvel addresses of the public joints, and geom ids."""

    qpos: dict
    dof: dict
    link_geoms: tuple  # ((f1 upper, f1 lower), (f2 upper, f2 lower)) geom ids
    object_geoms: frozenset
    link_bodies: tuple  # ((f1 upper, f1 lower), (f2 upper, f2 lower)) body ids
    object_body: int

    @classmethod
    def of(cls, model: mujoco.MjModel) -> Indices:
        qpos = {n: int(model.joint(n).qposadr[0]) for n in JOINTS}
        dof = {n: int(model.joint(n).dofadr[0]) for n in JOINTS}
        links = tuple(tuple(model.geom(n).id for n in pair) for pair in LINK_GEOMS)
        bodies = tuple(tuple(int(model.geom_bodyid[g]) for g in pair) for pair in links)
        obj = frozenset(
            g for g in range(model.ngeom) if (model.geom(g).name or "").startswith("object")
        )
        return cls(qpos, dof, links, obj, bodies, int(model.body("object").id))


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
                rows.setdefault(link, []).append((k, float(c.dist), np.array(c.pos[:2]), n, sign))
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
    ``min_normal_force`` (N).  Otherwise it sticks while its slip speed is below
    ``stick_speed`` (m/s) — MuJoCo's sticking creeps at µm/s with the default settings
    (mujoco_model/README.md), sliding is orders faster — and slides (σ = −sign(slip))
    above it.  Single-step flicker is left to the comparison's filters.
    """

    stick_speed: float = 1e-3
    min_normal_force: float = 1e-6


@dataclasses.dataclass(frozen=True)
class ContactReading:
    """One finger's contact as MuJoCo solved it.

    Attributes:
        link: 0 upper, 1 lower, None.
        point: (2,) contact point (force-weighted over the finger's active contacts), m.
        normal: (2,) unit normal link → object (MuJoCo's).
        f_l, f_m: force on the object in the paper's (l̂_i, m̂_i) frame, N.
        slip: (v_object − v_link)·l̂_i at the point, m/s.
        penetration: max(0, −dist), m.
        dist: signed distance of the closest contact point, m.
        mode: "stick", "slide+", "slide-" or "none".
        cone_violation: max(0, |f_l| − μ f_m), N (the elliptic cone allows none).
        force_at_distance: normal force carried at positive distance, N.
        signorini: f_m · dist, N m (0 for an ideal contact).
    """

    link: int | None
    point: np.ndarray
    normal: np.ndarray
    f_l: float
    f_m: float
    slip: float
    penetration: float
    dist: float
    mode: str
    cone_violation: float
    force_at_distance: float
    signorini: float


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
    ):
        self.system = system
        self.settings = settings or MujocoSettings()
        self.thresholds = thresholds or ModeThresholds()
        self.model = build_model(system, self.settings)
        self.data = mujoco.MjData(self.model)
        self.ix = Indices.of(self.model)
        self._warnings = np.zeros(len(self.data.warning), dtype=int)

    # -------------------------------------------------------------------- state
    def set_state(self, theta, dtheta, c, psi, v=(0.0, 0.0), dpsi=0.0, t: float = 0.0):
        """Set the paper's state (the finger's lower joints exactly coupled) and forward."""
        set_state(self.model, self.data, self.system.hand.epsilon, theta, dtheta, c, psi, v, dpsi)
        self.data.time = t
        mujoco.mj_forward(self.model, self.data)

    def state(self) -> PlantState:
        q, dq, ix = self.data.qpos, self.data.qvel, self.ix
        eps = self.system.hand.epsilon
        theta = np.array([q[ix.qpos["f1_upper"]], q[ix.qpos["f2_upper"]]])
        lower = np.array([q[ix.qpos["f1_lower"]], q[ix.qpos["f2_lower"]]])
        return PlantState(
            float(self.data.time),
            theta,
            np.array([dq[ix.dof["f1_upper"]], dq[ix.dof["f2_upper"]]]),
            np.array([q[ix.qpos["object_x"]], q[ix.qpos["object_y"]]]),
            np.array([dq[ix.dof["object_x"]], dq[ix.dof["object_y"]]]),
            float(q[ix.qpos["object_rot"]]),
            float(dq[ix.dof["object_rot"]]),
            lower - eps * theta,
        )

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
        counts = np.array([w.number for w in self.data.warning])
        new = np.nonzero(counts > self._warnings)[0]
        self._warnings = counts
        t = float(t)
        if new.size:
            names = ", ".join(mujoco.mjtWarning(int(k)).name for k in new)
            raise PlantError(f"MuJoCo warning {names} at t = {t:.6g} s")
        if not (np.all(np.isfinite(self.data.qpos)) and np.all(np.isfinite(self.data.qvel))):
            raise PlantError(f"MuJoCo state became non-finite at t = {t:.6g} s")

    # -------------------------------------------------------------------- contacts
    def contacts(self) -> list[ContactReading]:
        """Both fingers' contacts as MuJoCo solved them, from the contact sensors.

        After ``mj_step`` they describe the state *before* that step's integration
        (MuJoCo computes contacts and forces, then integrates).
        """
        r = decode_contacts(
            self.data.sensordata[None], self.state().theta[None], self.system, self.thresholds
        )
        return [
            ContactReading(
                None if r["link"][0, i] < 0 else int(r["link"][0, i]),
                r["point"][0, i],
                r["normal"][0, i],
                float(r["f_l"][0, i]),
                float(r["f_m"][0, i]),
                float(r["slip"][0, i]),
                float(r["penetration"][0, i]),
                float(r["dist"][0, i]),
                str(r["mode"][0, i]),
                float(r["cone_violation"][0, i]),
                float(r["force_at_distance"][0, i]),
                float(r["signorini"][0, i]),
            )
            for i in (0, 1)
        ]

    def run(self, ctrl) -> dict:
        """Step with ``ctrl`` (nstep, 2) N m from the current state, recording the state
        and the contact sensors every step; the readings are decoded once, vectorized.

        Returns arrays over the steps: ``t`` (time after each step), ``qpos``, ``qvel``,
        and the contact readings of :func:`decode_contacts` for the state *before* each
        step's integration (when MuJoCo computed them).

        Raises:
            PlantError: a MuJoCo warning or a reset of a diverging state, with its time.
        """
        ctrl = np.asarray(ctrl, dtype=float).reshape(-1, 2)
        m, d, ix = self.model, self.data, self.ix
        n = len(ctrl)
        ups = [ix.qpos["f1_upper"], ix.qpos["f2_upper"]]
        t = np.empty(n)
        qpos, qvel = np.empty((n, m.nq)), np.empty((n, m.nv))
        sensors, theta = np.empty((n, m.nsensordata)), np.empty((n, 2))
        for k in range(n):
            d.ctrl[:] = ctrl[k]
            tk = d.time
            theta[k] = d.qpos[ups]
            mujoco.mj_step(m, d)
            if d.time < tk:  # MuJoCo reset a diverging state
                self._check(tk)
                raise PlantError(f"MuJoCo reset a diverging state at t = {tk:.6g} s")
            t[k], qpos[k], qvel[k], sensors[k] = d.time, d.qpos, d.qvel, d.sensordata
        self._check(d.time)
        out = {"t": t, "qpos": qpos, "qvel": qvel}
        out.update(decode_contacts(sensors, theta, self.system, self.thresholds))
        return out

    def _mode(self, f_m: float, slip: float) -> str:
        th = self.thresholds
        if not f_m > th.min_normal_force:
            return "none"
        if abs(slip) <= th.stick_speed:
            return "stick"
        return "slide-" if slip > 0 else "slide+"  # σ = −sign(slip), §IV-A

    # -------------------------------------------------------------------- manifest
    def manifest(self) -> dict:
        """Every MuJoCo option and contact parameter in effect (attach to outputs)."""
        return manifest(self.model, self.settings)


def manifest(model: mujoco.MjModel, settings: MujocoSettings) -> dict:
    """Options, per-geom contact parameters, equalities and versions of a compiled model."""
    opt = model.opt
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
        "option": {
            "timestep": opt.timestep,
            "integrator": mujoco.mjtIntegrator(opt.integrator).name,
            "cone": mujoco.mjtCone(opt.cone).name,
            "solver": mujoco.mjtSolver(opt.solver).name,
            "impratio": opt.impratio,
            "iterations": opt.iterations,
            "tolerance": opt.tolerance,
            "noslip_iterations": opt.noslip_iterations,
            "noslip_tolerance": opt.noslip_tolerance,
            "gravity": opt.gravity.tolist(),
            "disableflags": int(opt.disableflags),
            "enableflags": int(opt.enableflags),
        },
        "geoms": geoms,
        "equalities": eqs,
        "armature": {n: float(model.dof_armature[model.joint(n).dofadr[0]]) for n in JOINTS[:4]},
    }


def decode_contacts(sensordata, theta, system: System, thresholds: ModeThresholds) -> dict:
    """Per-finger contact readings from the contact sensors, vectorized over steps.

    Args:
        sensordata: (T, 4 · SENSOR_SLOTS · 17) rows of ``mjData.sensordata`` (one
            sensor per link, mujoco_model.build.SENSOR_SLOT).
        theta: (T, 2) finger joint angles of the same states, rad (for l̂_i, m̂_i).

    Returns (T, 2) arrays ``link`` (−1 none, 0 upper, 1 lower), ``f_l, f_m`` (force on
    the object in the link frame, N), ``slip`` (m/s), ``dist`` (m), ``penetration``,
    ``mode`` (str), ``cone_violation``, ``force_at_distance``, ``signorini``; and
    (T, 2, 2) ``point``, ``normal``.  The finger's link is the one carrying more normal
    force (the nearer one when neither pushes).
    """
    S = np.asarray(sensordata, dtype=float).reshape(-1, 2, 2, SENSOR_SLOTS, 17)
    T = S.shape[0]
    count = S[..., 0, SENSOR_SLOT["found"]]  # matched contacts, (T, finger, link)
    valid = np.arange(SENSOR_SLOTS) < np.minimum(count, SENSOR_SLOTS)[..., None]
    fc, dist = S[..., SENSOR_SLOT["force"]], S[..., SENSOR_SLOT["dist"]]
    n, t1 = S[..., SENSOR_SLOT["normal"]], S[..., SENSOR_SLOT["tangent"]]
    lv, pos = S[..., SENSOR_SLOT["linvel"]], S[..., SENSOR_SLOT["pos"]]
    t2 = np.cross(n, t1)

    def world(a):  # contact-frame vector → world (xy)
        return (a[..., 0:1] * n + a[..., 1:2] * t1 + a[..., 2:3] * t2)[..., :2]

    fn = np.where(valid, fc[..., 0], 0.0)
    f_w = np.where(valid[..., None], world(fc), 0.0)
    v_w = world(lv)  # object relative to link at the contact point
    FN = fn.sum(axis=-1)  # (T, finger, link)
    dmin = np.where(valid, dist, np.inf).min(axis=-1)
    any_valid = valid.any(axis=-1)
    score = np.where(any_valid, FN - 1e-12 * np.where(np.isfinite(dmin), dmin, 0.0), -np.inf)
    link = np.argmax(score, axis=-1)  # (T, finger)
    has = np.take_along_axis(any_valid, link[..., None], -1)[..., 0]
    pick = np.arange(T)[:, None], np.arange(2)[None, :], link
    w_force = fn[pick]  # (T, finger, slot)
    w = np.where(w_force.sum(-1, keepdims=True) > 0, w_force, valid[pick].astype(float))
    w = w / np.maximum(w.sum(-1, keepdims=True), 1e-300)
    point = (w[..., None] * pos[pick][..., :2]).sum(-2)
    normal = (w[..., None] * n[pick][..., :2]).sum(-2)
    normal /= np.maximum(np.linalg.norm(normal, axis=-1, keepdims=True), 1e-300)
    F = f_w[pick].sum(-2)
    v_rel = (w[..., None] * v_w[pick]).sum(-2)
    # The paper's link frames at θ (eq. (2)) for the chosen link.
    hand, side = system.hand, np.array([1.0, -1.0])
    phi = hand.alpha + theta + link * (hand.beta + hand.epsilon * theta)
    lh = np.stack([-np.cos(phi), -side * np.sin(phi)], axis=-1)
    mh = np.stack([side * np.sin(phi), -np.cos(phi)], axis=-1)
    f_l, f_m = (F * lh).sum(-1), (F * mh).sum(-1)
    slip = (v_rel * lh).sum(-1)
    d_link = dmin[pick[0], pick[1], link]
    at_distance = np.where(valid[pick] & (dist[pick] > 0), fn[pick], 0.0).sum(-1)
    signorini = np.where(valid[pick], fn[pick] * dist[pick], 0.0).sum(-1)
    pushing = f_m > thresholds.min_normal_force
    mode = np.where(
        ~(has & pushing),
        "none",
        np.where(
            np.abs(slip) <= thresholds.stick_speed, "stick", np.where(slip > 0, "slide-", "slide+")
        ),
    )
    return {
        "link": np.where(has, link, -1),
        "f_l": np.where(has, f_l, 0.0),
        "f_m": np.where(has, f_m, 0.0),
        "slip": np.where(has, slip, 0.0),
        "dist": np.where(has, d_link, np.inf),
        "penetration": np.where(has, np.maximum(0, -d_link), 0.0),
        "point": np.where(has[..., None], point, np.nan),
        "normal": np.where(has[..., None], normal, np.nan),
        "mode": mode,
        "cone_violation": np.where(has, np.maximum(0.0, np.abs(f_l) - system.mu * f_m), 0.0),
        "force_at_distance": at_distance,
        "signorini": signorini,
    }
