"""The hybrid system of paper §IV–V as data: modes, guards, reset maps, initial modes.

A *hybrid mode* is the pair of contact modes (stick / slide+ / slide−) together with
the contact hypothesis (which link each finger touches; for a polygon, which vertex).
Within a mode the state ``y = (θ_1, θ_2, θ̇_1, θ̇_2, ψ, ψ̇)`` flows under the driver's
θ̈ (:mod:`analytic.simulate`) and the object's ψ̈ from :func:`analytic.contact.force_map`.
A mode is left when one of its :class:`Guard` functions crosses zero in its direction;
the crossing is resolved by a *reset map* — a pure function of (mode, state) returning
the next mode and state, or ``None`` to end the run with a status:

=================  ===============================  ==============================
guard              crossing                          reset
=================  ===============================  ==============================
slip_i             slip of a sliding contact → 0     stick if consistent, else
                                                      reversed sliding if consistent
cone_i±            μ f_im ∓ f_il → 0 (sticking)      slide in the direction of f_il
normal_i           f_im → 0                          contact loss: end (status)
surface_i0/_iL     d_i → 0 or → contact length       link transition if the contact
                                                      continues on the other link,
                                                      else end (status)
vertex_i±          a neighbouring polygon vertex     impact at the new vertex
                   becomes supporting (an edge        (paper §IV-C), energy loss
                   aligns with the link)              reported
singular           |l̂_1·m̂_2| → SINGULAR_LINKS        end (status)
=================  ===============================  ==============================

Consistency of a mode at an instant (used by the resets and by the initial-mode
selection of §V-B): every normal force pushes (f_im > 0); a sticking contact's force
lies inside the friction cone (|f_il| ≤ μ f_im); a sliding contact slides the way
its σ says — its slip is of sign −σ_i, or, when the slip is zero, its slip
*acceleration* is.  The exception is the onset of sliding at the cone's edge (the
cone reset): there the sticking and the sliding forces coincide, so the slip
acceleration vanishes (its sign is rounding) and the direction is that of f_il.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from analytic import geometry as gm
from analytic import jit
from analytic import tolerances as tol
from analytic.contact import (
    CODE,
    FMAP,
    VELOCITY,
    ForceMap,
    Mode,
    check_modes,
    force_map_kernel,
    slip_acceleration_k,
    velocity_kernel,
)
from analytic.dynamics import HDYN, HandDynamics, hand_energy_k, hand_kernel
from analytic.errors import SingularConfigurationError, TwofingerError
from analytic.geometry import GEOM, Geometry, Hypothesis, contact_geometry, object_velocity
from analytic.jit import kernel
from analytic.kinematics import Link
from analytic.shapes import Polygon
from analytic.state import DPSI, DTHETA, DZETA, ZETA
from analytic.system import System

#: The mode pairs of §V-B: both sliding (each sign pair) or exactly one sticking.
MODE_PAIRS = (
    (Mode.SLIDE_POS, Mode.SLIDE_POS),
    (Mode.SLIDE_POS, Mode.SLIDE_NEG),
    (Mode.SLIDE_NEG, Mode.SLIDE_POS),
    (Mode.SLIDE_NEG, Mode.SLIDE_NEG),
    (Mode.STICK, Mode.SLIDE_POS),
    (Mode.STICK, Mode.SLIDE_NEG),
    (Mode.SLIDE_POS, Mode.STICK),
    (Mode.SLIDE_NEG, Mode.STICK),
)


class InitialModeError(TwofingerError):
    """No, or more than one, contact-mode hypothesis is consistent at the start."""

    def __init__(self, message: str, verdicts=()):
        super().__init__(message)
        self.verdicts = tuple(verdicts)


_KEEP = object()  # HybridMode.replace: leave the edge as it is


@dataclasses.dataclass(frozen=True)
class HybridMode:
    """Contact modes and hypothesis: the discrete state of the hybrid system."""

    modes: tuple[Mode, Mode]
    hyp: Hypothesis

    def replace(
        self, i: int, mode: Mode | None = None, link=None, vertex=None, edge=_KEEP
    ) -> HybridMode:
        """This mode with contact i's mode, link, vertex or flush edge (its far vertex,
        or None for a point contact) changed."""
        modes, links, verts = list(self.modes), list(self.hyp.links), list(self.hyp.vertices)
        edges = list(self.hyp.edges)
        if mode is not None:
            modes[i] = mode
        if link is not None:
            links[i] = Link(link)
        if vertex is not None:
            verts[i] = int(vertex)
        if edge is not _KEEP:
            edges[i] = edge
        return HybridMode(tuple(modes), Hypothesis(tuple(links), tuple(verts), tuple(edges)))

    @property
    def label(self) -> str:
        def one(i):
            v, e = self.hyp.vertices[i], self.hyp.edges[i]
            at = "" if v is None else (f"#{v}" if e is None else f"#{v}-{e}")
            return f"{self.modes[i].value}@{self.hyp.links[i].label}{at}"

        return f"<{one(0)}, {one(1)}>"

    @functools.cached_property
    def codes(self) -> np.ndarray:
        """The mode as the compiled code's codes (:data:`analytic.jit.CODES`).

        Raises:
            ValueError: a mode pair without a force map (:func:`contact.check_modes`).
        """
        check_modes(self.modes, self.hyp.flush)
        out = self.hyp.codes.copy()
        out[jit.C_MODES : jit.C_MODES + 2] = [CODE[m] for m in self.modes]
        return out


#: A driver as the compiled code takes it: its kind, then its parameters.
#: PD: θ_d (2), K_p (2×2), K_v (2×2); TORQUE: τ (2); GIVEN: θ̈ (2), τ (2);
#: DYNAMICS_ONLY: stop after 𝓜, 𝒞, 𝒩 (a Python driver decides θ̈ and τ from them).
PD, TORQUE, GIVEN, DYNAMICS_ONLY = 0, 1, 2, 3
DRIVER_SIZE = 11


class Driver:
    """What moves the fingers: gives θ̈ (rad/s²) and τ (N m) at an instant."""

    def accelerations(self, t: float, y: np.ndarray, dyn: HandDynamics) -> np.ndarray:
        raise NotImplementedError

    def torques(self, t: float, y: np.ndarray, dyn: HandDynamics, ddtheta) -> np.ndarray:
        return dyn.torque(ddtheta)  # eq. (48)

    def compiled(self, t: float, y: np.ndarray) -> np.ndarray | None:
        """The driver at (t, y) as the compiled code's (DRIVER_SIZE,) parameters, or
        None if only its Python methods can say (then they are called on 𝓜, 𝒞, 𝒩)."""
        return None


#: One evaluation in the compiled code: the geometry (:data:`analytic.geometry.GEOM`),
#: force map (:data:`analytic.contact.FMAP`) and hand dynamics
#: (:data:`analytic.dynamics.HDYN`) blocks, then what the driver makes of them:
#: θ̈, ψ̈, τ, the contact forces in the link frames, the contact velocities
#: (:data:`analytic.contact.VELOCITY`), v, the slip accelerations, the actuator power
#: τ·θ̇ and the friction dissipation rate −Σ f_il slip_i; the signed length along the
#: link of a flush edge (d of its far vertex minus d_i; 0 at a point contact), the
#: centre of pressure's d and the normal force at the edge's two ends (reference
#: vertex, far vertex; (f_im, 0) at a point contact); then the status's trouble.
INSTANT = jit.Layout(
    geom=GEOM.size,
    fmap=FMAP.size,
    dyn=HDYN.size,
    ddtheta=2,
    ddpsi=1,
    tau=2,
    f_local=(2, 2),
    vel=VELOCITY.size,
    v=2,
    slip_accel=2,
    power=1,
    friction=1,
    energy=1,
    edge=2,
    cop=2,
    ends=(2, 2),
    err=gm.ERR,
)
_G0, _F0, _H0 = (INSTANT.offset[k] for k in ("geom", "fmap", "dyn"))
_G1, _F1, _H1 = _G0 + GEOM.size, _F0 + FMAP.size, _H0 + HDYN.size
_DDT, _DDPSI, _TAU, _FL = (INSTANT.offset[k] for k in ("ddtheta", "ddpsi", "tau", "f_local"))
_VEL, _V, _SA = INSTANT.offset["vel"], INSTANT.offset["v"], INSTANT.offset["slip_accel"]
_POW, _FRIC, _ERR = INSTANT.offset["power"], INSTANT.offset["friction"], INSTANT.offset["err"]
_ENERGY = INSTANT.offset["energy"]
_EDGE, _COP, _ENDS = INSTANT.offset["edge"], INSTANT.offset["cop"], INSTANT.offset["ends"]
_FU = _F0 + FMAP.offset["ub"]
_FUS, _FUT = _F0 + FMAP.offset["us"], _F0 + FMAP.offset["ut"]
_SLIP = _VEL + VELOCITY.offset["slip"]
_MC, _CC, _NC = (_H0 + HDYN.offset[k] for k in ("Mc", "Cc", "Nc"))
_FB, _FS, _FT = (_F0 + FMAP.offset[k] for k in ("B", "s", "t"))
_FE, _FE1 = _F0 + FMAP.offset["e"], _F0 + FMAP.offset["e1"]
_ROWS = _G0 + GEOM.offset["rows"]
_GD, _GVT = _G0 + GEOM.offset["d"], _G0 + GEOM.offset["vartheta"]
_GL1M2 = _G0 + GEOM.offset["l1m2"]
_ROW, _NVEL = gm.ROW, VELOCITY.size
_GPSI, _GROWS = GEOM.offset["zeta"] + 2, GEOM.offset["rows"]  # within a geometry block


@kernel
def dynamics_kernel(P, y, codes, B):
    """The force map and 𝓜, 𝒞, 𝒩 at the state y (6,) in the mode ``codes``, into the
    instant buffer B whose geometry block is filled; the status."""
    G, F = B[_G0:_G1], B[_F0:_F1]
    dz = np.empty(3)
    dz[0], dz[1], dz[2] = y[2], y[3], y[5]
    x0, x1 = codes[jit.C_EDGES], codes[jit.C_EDGES + 1]
    status = force_map_kernel(
        P, G, dz, codes[jit.C_MODES], codes[jit.C_MODES + 1], x0, x1, F,
        B[_ERR : _ERR + gm.ERR],
    )  # fmt: skip
    if status != gm.OK:
        return status
    for k in range(2):  # a flush edge's signed length along its link (0: a point)
        far, ref = codes[jit.C_EDGES + k], codes[jit.C_VERTICES + k]
        B[_EDGE + k] = edge_length_k(P, G, ref, far, k) if far >= 0 else 0.0
    hand_kernel(P, G, F, y[2], y[3], B[_H0:_H1])
    return gm.OK


@kernel
def edge_length_k(P, G, ref, far, k):
    """The signed length along link k of the edge from vertex ``ref`` to ``far`` at the
    geometry G: d(far) − d(ref) = ±(R(ψ)(z_far − z_ref))·l̂_k, m (d grows along ±l̂_k,
    + for finger 1)."""
    psi = G[_GPSI]
    cs, sn = math.cos(psi), math.sin(psi)
    zx = P[jit.P_VERTICES + 2 * far] - P[jit.P_VERTICES + 2 * ref]
    zy = P[jit.P_VERTICES + 2 * far + 1] - P[jit.P_VERTICES + 2 * ref + 1]
    o = _GROWS + k * _ROW
    along = (cs * zx - sn * zy) * G[o + 2] + (sn * zx + cs * zy) * G[o + 3]
    return (1.0 - 2.0 * k) * along


@kernel
def instant_kernel(P, y, drv, B):
    """θ̈ and τ by the driver ``drv``, then ψ̈, the forces, velocities, slip
    accelerations and energy rates, into B whose dynamics are filled; the status."""
    kind = int(drv[0])
    if kind == PD:  # θ̈ of (51)/(52), τ of (50)
        e0, e1 = y[0] - drv[1], y[1] - drv[2]
        for k in range(2):
            kp, kv = 3 + 2 * k, 7 + 2 * k
            damping = -drv[kv] * y[2] + -drv[kv + 1] * y[3]
            B[_DDT + k] = damping - (drv[kp] * e0 + drv[kp + 1] * e1)
    elif kind == TORQUE:  # θ̈ = 𝓜⁻¹(τ − 𝒞 − 𝒩), (48), by LU with partial pivoting
        a00, a01, a10, a11 = B[_MC], B[_MC + 1], B[_MC + 2], B[_MC + 3]
        b0 = drv[1] - B[_CC] - B[_NC]
        b1 = drv[2] - B[_CC + 1] - B[_NC + 1]
        swap = abs(a10) > abs(a00)
        if swap:
            a00, a01, a10, a11, b0, b1 = a10, a11, a00, a01, b1, b0
        if a00 == 0.0 or a11 - a10 * (1.0 / a00) * a01 == 0.0:  # a zero pivot
            scale = max(abs(a00), abs(a01), abs(a10), abs(a11)) ** 2
            return gm.fail(B, _ERR, gm.SINGULAR_MASS, a00 * a11 - a01 * a10, scale, 0)
        el = a10 * (1.0 / a00)
        u11 = a11 - el * a01
        x1 = (b1 - el * b0) / u11
        B[_DDT], B[_DDT + 1] = (b0 - a01 * x1) / a00, x1
    else:  # GIVEN
        B[_DDT], B[_DDT + 1] = drv[1], drv[2]
    dd0, dd1 = B[_DDT], B[_DDT + 1]
    for k in range(2):
        if kind == PD:  # eq. (48)
            mc = B[_MC + 2 * k] * dd0 + B[_MC + 2 * k + 1] * dd1
            B[_TAU + k] = mc + B[_CC + k] + B[_NC + k]
        elif kind == TORQUE:
            B[_TAU + k] = drv[1 + k]
        else:
            B[_TAU + k] = drv[3 + k]
    ddpsi = (B[_FE] * dd0 + B[_FE + 1] * dd1) + B[_FE1]
    B[_DDPSI] = ddpsi
    G = B[_G0:_G1]
    for k in range(2):  # f_k = B_k θ̈ + s_k + t_k, in the link frame (l̂_k, m̂_k)
        b, o = _FB + 4 * k, _ROWS + k * _ROW
        fx = (B[b] * dd0 + B[b + 1] * dd1) + B[_FS + 2 * k] + B[_FT + 2 * k]
        fy = (B[b + 2] * dd0 + B[b + 3] * dd1) + B[_FS + 2 * k + 1] + B[_FT + 2 * k + 1]
        B[_FL + 2 * k] = fx * B[o + 2] + fy * B[o + 3]
        fm = fx * B[o + 4] + fy * B[o + 5]
        B[_FL + 2 * k + 1] = fm
        # centre of pressure and end forces: u_k = (d_cop − d_k) f_km
        u = (B[_FU + 2 * k] * dd0 + B[_FU + 2 * k + 1] * dd1) + B[_FUS + k] + B[_FUT + k]
        length = B[_EDGE + k]
        far = u / length if length != 0.0 else 0.0
        B[_ENDS + 2 * k], B[_ENDS + 2 * k + 1] = fm - far, far
        B[_COP + k] = B[_GD + k] + (u / fm if fm != 0.0 else 0.0)
    dz = np.empty(3)
    dz[0], dz[1], dz[2] = y[2], y[3], y[5]
    velocity_kernel(P, G, dz, B[_VEL : _VEL + _NVEL])
    B[_V], B[_V + 1] = gm.object_velocity_k(G, dz)
    for k in range(2):
        B[_SA + k] = slip_acceleration_k(G, dz, dd0, dd1, ddpsi, k)
    B[_POW] = B[_TAU] * y[2] + B[_TAU + 1] * y[3]
    B[_FRIC] = -(B[_FL] * B[_SLIP] + B[_FL + 2] * B[_SLIP + 1])
    B[_ENERGY] = hand_energy_k(P, G, y[2], y[3]) + gm.object_energy_k(P, G, dz)
    return gm.OK


@kernel
def evaluate_kernel(P, y, codes, drv, B):
    """One full evaluation at the state y (6,) in the mode ``codes`` under the driver
    ``drv`` into the instant buffer B (:data:`INSTANT`), for a shape with a compiled
    support; the status."""
    zeta = np.empty(3)
    zeta[0], zeta[1], zeta[2] = y[0], y[1], y[4]
    status = gm.geometry_kernel(P, zeta, codes, B[_G0 : _G1 + gm.ERR])
    if status != gm.OK:
        B[_ERR : _ERR + gm.ERR] = B[_G1 : _G1 + gm.ERR]
        return status
    status = dynamics_kernel(P, y, codes, B)
    if status != gm.OK or int(drv[0]) == DYNAMICS_ONLY:
        return status
    return instant_kernel(P, y, drv, B)


@kernel
def evaluate_many(P, Y, codes, drv, out):
    """:func:`evaluate_kernel` on the states Y (n, 6), modes codes (n, ·) and drivers
    drv (n, ·) into out (n, INSTANT.size): (the first failing row, its status), or
    (−1, OK)."""
    for n in range(Y.shape[0]):
        status = evaluate_kernel(P, Y[n], codes[n], drv[n], out[n])
        if status != gm.OK:
            return n, status
    return -1, gm.OK


class Instant:
    """Everything the model says at (t, y) in one hybrid mode: views of one
    :data:`INSTANT` buffer, the geometry, force map and dynamics made on first use.

    Attributes:
        t: s.  y: (6,) (θ_1, θ_2, θ̇_1, θ̇_2, ψ, ψ̇), see analytic.state.
        mode: the hybrid mode.  buf: the :data:`INSTANT` buffer.
        geom, fmap, dyn: :class:`Geometry`, :class:`ForceMap`, :class:`HandDynamics`.
        ddtheta: (2,) rad/s².  ddpsi: rad/s².  tau: (2,) N m.
        f_local: (2, 2) rows (f_il, f_im), N.  slip: (2,) (v_o − v_f)·l̂_i, m/s.
        v: (2,) object velocity, m/s.  slip_accel: (2,) d(slip_i)/dt, m/s².
    """

    __slots__ = ("_dyn", "_fmap", "_geom", "buf", "mode", "t", "y")

    def __init__(self, t: float, y: np.ndarray, mode: HybridMode, buf: np.ndarray):
        self.t, self.y, self.mode, self.buf = t, y, mode, buf
        self._geom = self._fmap = self._dyn = None

    @property
    def geom(self) -> Geometry:
        if self._geom is None:
            self._geom = Geometry.view(self.buf[_G0:_G1], self.mode.hyp)
        return self._geom

    @property
    def fmap(self) -> ForceMap:
        if self._fmap is None:
            self._fmap = ForceMap.view(self.buf[_F0:_F1], self.mode.modes)
        return self._fmap

    @property
    def dyn(self) -> HandDynamics:
        if self._dyn is None:
            self._dyn = HandDynamics.view(self.buf[_H0:_H1])
        return self._dyn

    ddtheta = property(lambda self: self.buf[_DDT : _DDT + 2])
    ddpsi = property(lambda self: float(self.buf[_DDPSI]))
    tau = property(lambda self: self.buf[_TAU : _TAU + 2])
    f_local = property(lambda self: self.buf[_FL : _FL + 4].reshape(2, 2))
    slip = property(lambda self: self.buf[_SLIP : _SLIP + 2])
    v = property(lambda self: self.buf[_V : _V + 2])
    slip_accel = property(lambda self: self.buf[_SA : _SA + 2])
    #: d_i, ϑ_i and l̂_1·m̂_2 straight from the buffer (the guards read them).
    d = property(lambda self: self.buf[_GD : _GD + 2])
    vartheta = property(lambda self: self.buf[_GVT : _GVT + 2])
    l1m2 = property(lambda self: float(self.buf[_GL1M2]))
    #: (2,) a flush edge's signed length along its link (0: a point contact), m;
    #: (2,) the centre of pressure's distance along the link, m; (2, 2) the normal
    #: force at each edge's reference and far vertex, N (docs/edge-contact.md).
    edge = property(lambda self: self.buf[_EDGE : _EDGE + 2])
    cop = property(lambda self: self.buf[_COP : _COP + 2])
    ends = property(lambda self: self.buf[_ENDS : _ENDS + 4].reshape(2, 2))


def evaluate(system: System, driver: Driver, mode: HybridMode, t: float, y) -> Instant:
    """Geometry, forces, 𝓜𝒞𝒩, θ̈, ψ̈, τ and slips at (t, y) in ``mode``: one compiled
    evaluation (:func:`evaluate_kernel`), in stages where the shape's support or the
    driver is Python's."""
    y = np.asarray(y, dtype=float)
    P, codes = system.packed, mode.codes
    gm.check_vertices(system, mode.hyp)
    drv = driver.compiled(t, y)
    B = np.empty(INSTANT.size)
    if system.obj.kind != jit.GENERIC:
        status = evaluate_kernel(P, y, codes, _DYNAMICS_ONLY if drv is None else drv, B)
    else:
        G = B[_G0 : _G1 + gm.ERR]
        status = gm.frames_stage(P, y[[0, 1, 4]], codes, G)
        if status == gm.OK:
            gm.supported(system, mode.hyp, G)
            gm.partials_stage(P, G)
            status = dynamics_kernel(P, y, codes, B)
            if status == gm.OK and drv is not None:
                status = instant_kernel(P, y, drv, B)
        else:
            B[_ERR : _ERR + gm.ERR] = B[_G1 : _G1 + gm.ERR]
    gm.raise_status(status, B, _ERR)
    if drv is None:  # a Python driver: θ̈ and τ from its methods, then the rest
        dyn = HandDynamics.view(B[_H0:_H1])
        ddtheta = np.asarray(driver.accelerations(t, y, dyn), dtype=float)
        tau = np.asarray(driver.torques(t, y, dyn, ddtheta), dtype=float)
        given = np.zeros(DRIVER_SIZE)
        given[0], given[1:3], given[3:5] = GIVEN, ddtheta, tau
        gm.raise_status(instant_kernel(P, y, given, B), B, _ERR)
    return Instant(t, y, mode, B)


_DYNAMICS_ONLY = np.zeros(DRIVER_SIZE)
_DYNAMICS_ONLY[0] = DYNAMICS_ONLY


def evaluate_batch(system: System, driver: Driver, modes, ts, Y) -> np.ndarray:
    """(n, INSTANT.size) :func:`evaluate` at the times ts (n,), states Y (n, 6) and
    hybrid modes ``modes`` (n,), in one compiled pass where the shape's support and the
    driver are compiled (else one :func:`evaluate` per row).

    Raises:
        the errors of :func:`evaluate`, for the first row that has one.
    """
    Y = np.ascontiguousarray(Y, dtype=float).reshape(-1, 6)
    if not len(Y):
        return np.empty((0, INSTANT.size))
    for m in {id(m): m for m in modes}.values():
        gm.check_vertices(system, m.hyp)
    drv = [driver.compiled(t, y) for t, y in zip(ts, Y, strict=True)]
    if int(system.packed[jit.P_KIND]) == jit.GENERIC or any(d is None for d in drv):
        rows = zip(ts, Y, modes, strict=True)
        return np.array([evaluate(system, driver, m, t, y).buf for t, y, m in rows])
    codes = np.array([m.codes for m in modes]).reshape(len(Y), jit.CODES.size)
    out = np.empty((len(Y), INSTANT.size))
    row, status = evaluate_many(system.packed, Y, codes, np.array(drv).reshape(len(Y), -1), out)
    if row >= 0:
        gm.raise_status(status, out[row], _ERR)
    return out


# ----------------------------------------------------------------------- consistency


@dataclasses.dataclass(frozen=True)
class Verdict:
    """Whether a mode pair is consistent at an instant, and why not."""

    modes: tuple[Mode, Mode]
    ok: bool
    reasons: tuple[str, ...]
    f_local: np.ndarray | None = None
    slip_accel: np.ndarray | None = None

    def text(self) -> str:
        names = ",".join(m.value for m in self.modes)
        return f"<{names}>: " + ("consistent" if self.ok else "; ".join(self.reasons))


def check_consistency(
    system: System,
    driver: Driver,
    mode: HybridMode,
    t: float,
    y,
    slip_tol: float,
    onset: int | None = None,
) -> Verdict:
    """Is ``mode`` consistent at (t, y)?  See the module docstring for the rules.

    ``slip_tol`` (m/s) is the slip speed below which a contact counts as not slipping,
    so that its sliding direction is read from the slip acceleration.  ``onset``: a
    contact that starts sliding at its friction cone's edge; its slip acceleration is
    zero up to rounding there, so its direction is not read from it.
    """
    try:
        ins = evaluate(system, driver, mode, t, y)
    except SingularConfigurationError as err:
        return Verdict(mode.modes, False, (str(err),))
    reasons = []
    mu = system.mu
    acc = ins.slip_accel
    scale = tol.CONSISTENCY * (np.abs(ins.f_local).max() + system.obj.m * np.linalg.norm(system.g))
    for i, m in enumerate(mode.modes):
        fl, fm = ins.f_local[i]
        if not fm > scale:
            reasons.append(f"contact {i + 1} would pull (f_{i + 1}m = {fm:.4g} N)")
        if mode.hyp.edges[i] is not None:
            ends = ins.ends[i]
            for end, v in zip(ends, (mode.hyp.vertices[i], mode.hyp.edges[i]), strict=True):
                if not end >= -scale:
                    reasons.append(
                        f"contact {i + 1}'s edge would pull at vertex {v} ({end:.4g} N): "
                        f"its centre of pressure lies off the edge"
                    )
        if m == Mode.STICK:
            if abs(fl) > mu * fm + scale:
                reasons.append(
                    f"contact {i + 1} sticks outside the cone (|f_l| = {abs(fl):.4g} N > "
                    f"μ f_m = {mu * fm:.4g} N)"
                )
        else:
            direction = -m.sigma  # σ = +1: the object point moves against l̂
            if abs(ins.slip[i]) > slip_tol:
                if np.sign(ins.slip[i]) != direction:
                    reasons.append(f"contact {i + 1} slips the other way ({ins.slip[i]:.3g} m/s)")
            elif i != onset and not acc[i] * direction > 0.0:
                reasons.append(
                    f"contact {i + 1} would not start sliding that way (slip acceleration "
                    f"{acc[i]:.4g} m/s²)"
                )
    return Verdict(mode.modes, not reasons, tuple(reasons), ins.f_local, acc)


def select_initial_mode(
    system: System, driver: Driver, hyp: Hypothesis, t: float, y, slip_tol: float
) -> tuple[HybridMode, list[Verdict]]:
    """The unique consistent mode pair at (t, y) (paper §V-B: "hypothesize three
    possibilities"; with both sliding directions there are eight).

    Raises:
        InitialModeError: none or several are consistent; lists every verdict.
    """
    verdicts = [
        check_consistency(system, driver, HybridMode(mp, hyp), t, y, slip_tol) for mp in MODE_PAIRS
    ]
    good = [v for v in verdicts if v.ok]
    listing = "\n  ".join(v.text() for v in verdicts)
    if len(good) != 1:
        what = "no" if not good else f"{len(good)}"
        raise InitialModeError(
            f"{what} consistent initial contact modes at t = {t:g} s:\n  {listing}", verdicts
        )
    return HybridMode(good[0].modes, hyp), verdicts


# ------------------------------------------------------------------------------ guards


@dataclasses.dataclass(frozen=True)
class Guard:
    """A witness function of an Instant; the mode is left where it crosses zero.

    ``direction`` follows scipy's events: +1 rising, −1 falling, 0 either.
    """

    name: str
    kind: str  # "slip", "cone", "normal", "surface", "vertex", "singular"
    contact: int | None
    direction: int
    fn: Callable[[Instant], float]
    data: object = None  # kind-specific (new σ, surface end, new vertex)


def guards(system: System, mode: HybridMode) -> list[Guard]:
    """Every guard of ``mode``."""
    out = []
    mu = system.mu
    lengths = system.hand.contact_lengths
    for i, m in enumerate(mode.modes):
        if mode.hyp.edges[i] is not None:
            out.extend(_edge_guards(system, mode, i))
            continue
        if m == Mode.STICK:
            out.append(
                Guard(
                    f"cone{i + 1}+",
                    "cone",
                    i,
                    -1,
                    lambda s, i=i: mu * s.f_local[i, 1] - s.f_local[i, 0],
                    1.0,
                )
            )
            out.append(
                Guard(
                    f"cone{i + 1}-",
                    "cone",
                    i,
                    -1,
                    lambda s, i=i: mu * s.f_local[i, 1] + s.f_local[i, 0],
                    -1.0,
                )
            )
        else:  # slip of sign −σ returns to zero
            out.append(Guard(f"slip{i + 1}", "slip", i, int(m.sigma), lambda s, i=i: s.slip[i]))
        out.append(Guard(f"normal{i + 1}", "normal", i, -1, lambda s, i=i: s.f_local[i, 1]))
        L = lengths[mode.hyp.links[i]]
        out.append(Guard(f"surface{i + 1}0", "surface", i, -1, lambda s, i=i: s.d[i], 0))
        out.append(Guard(f"surface{i + 1}L", "surface", i, +1, lambda s, i=i, L=L: s.d[i] - L, 1))
        if isinstance(system.obj, Polygon):
            out.extend(_vertex_guards(system.obj, mode, i))
    out.append(
        Guard("singular", "singular", None, -1, lambda s: abs(s.l1m2) - 2.0 * tol.SINGULAR_LINKS)
    )
    return out


def _edge_guards(system: System, mode: HybridMode, i: int) -> list[Guard]:
    """The guards of a flush edge at contact i (docs/edge-contact.md): its slip
    returning to zero (a reversal), the normal force at either end falling to zero
    (the centre of pressure reaching the other end: the object tips onto it), and
    either end leaving the link's contact surface."""
    m, L = mode.modes[i], system.hand.contact_lengths[mode.hyp.links[i]]
    ref, far = mode.hyp.vertices[i], mode.hyp.edges[i]
    n = i + 1
    return [
        Guard(f"slip{n}", "slip", i, int(m.sigma), lambda s, i=i: s.slip[i]),
        Guard(f"tip{n}>{far}", "tip", i, -1, lambda s, i=i: s.ends[i, 0], far),
        Guard(f"tip{n}>{ref}", "tip", i, -1, lambda s, i=i: s.ends[i, 1], ref),
        Guard(f"surface{n}0", "surface", i, -1, lambda s, i=i: min(s.d[i], s.d[i] + s.edge[i]), 0),
        Guard(
            f"surface{n}L",
            "surface",
            i,
            +1,
            lambda s, i=i, L=L: max(s.d[i], s.d[i] + s.edge[i]) - L,
            1,
        ),
    ]


def _vertex_guards(poly: Polygon, mode: HybridMode, i: int) -> list[Guard]:
    """A hull neighbour k' of the contact vertex k becomes supporting when
    (z_k' − z_k)·e(ϑ_i) rises through zero (through tolerances.VERTEX_SLACK): the
    edge k–k' lies along the link."""
    hull = list(poly.hull)
    k = mode.hyp.vertices[i]
    pos = hull.index(k)
    out = []
    for step, tag in ((1, "+"), (-1, "-")):
        nb = int(hull[(pos + step) % len(hull)])
        dz = poly.z[nb] - poly.z[k]

        def fn(s, i=i, dz=dz):
            th = s.vartheta[i]
            return dz[0] * math.cos(th) + dz[1] * math.sin(th) - tol.VERTEX_SLACK

        out.append(Guard(f"vertex{i + 1}{tag}", "vertex", i, +1, fn, nb))
    return out


# -------------------------------------------------------------------------- resets


class Reset(NamedTuple):
    """Outcome of a guard crossing: the next mode and state, or an end of the run."""

    mode: HybridMode | None  # None: the run ends
    y: np.ndarray
    event: str  # what happened, e.g. "stick", "reverse", "slip", "impact", "contact-loss"
    message: str
    info: dict


def resolve(
    system: System,
    driver: Driver,
    mode: HybridMode,
    guard: Guard,
    t: float,
    y,
    slip_tol: float,
    bounce_window: float = 0.0,
) -> Reset:
    """The reset map of ``guard``'s crossing at (t, y) (pure: returns a new state).

    ``bounce_window`` (s): a vertex change whose old vertex would fall back onto the
    link within it is taken to its limit, the edge flush (:func:`_reset_vertex`)."""
    y = np.array(y, dtype=float)
    i = guard.contact
    if guard.kind == "slip":
        return _reset_slip(system, driver, mode, i, t, y, slip_tol)
    if guard.kind == "cone":
        new = mode.replace(i, Mode.SLIDE_POS if guard.data > 0 else Mode.SLIDE_NEG)
        v = check_consistency(system, driver, new, t, y, slip_tol, onset=i)
        if not v.ok:
            return Reset(
                None,
                y,
                "no-mode",
                f"contact {i + 1} reached the friction cone's "
                f"edge but sliding is inconsistent: {v.text()}",
                {},
            )
        return Reset(new, y, "slip", f"contact {i + 1} starts to slide ({new.modes[i].value})", {})
    if guard.kind == "normal":
        return Reset(
            None,
            y,
            "contact-loss",
            f"contact {i + 1} would pull (f_{i + 1}m → 0): contact lost",
            {},
        )
    if guard.kind == "surface":
        return _reset_surface(system, driver, mode, i, guard.data, t, y, slip_tol)
    if guard.kind == "vertex":
        return _reset_vertex(system, driver, mode, i, guard.data, t, y, slip_tol, bounce_window)
    if guard.kind == "tip":
        return _reset_tip(system, driver, mode, i, guard.data, t, y, slip_tol)
    if guard.kind == "singular":
        return Reset(None, y, "singular", "the contact links became parallel (eq. (7))", {})
    raise ValueError(f"unknown guard kind {guard.kind!r}")


def _project_stick(system: System, mode: HybridMode, i: int, y: np.ndarray) -> np.ndarray:
    """Set ψ̇ so that contact i's slip is exactly zero (eq. (29))."""
    from analytic.contact import rolling_rate

    geom = contact_geometry(system, y[ZETA], mode.hyp)
    y = y.copy()
    y[DPSI] = float(rolling_rate(geom, i)[1] @ y[DTHETA])
    return y


def _reset_slip(system, driver, mode, i, t, y, slip_tol) -> Reset:
    j = 1 - i
    candidates = []
    if mode.modes[j] != Mode.STICK and not any(mode.hyp.flush):
        # both sticking is not a mode, nor is sticking beside a flush edge
        candidates.append(mode.replace(i, Mode.STICK))
    flipped = Mode.SLIDE_NEG if mode.modes[i] == Mode.SLIDE_POS else Mode.SLIDE_POS
    candidates.append(mode.replace(i, flipped))
    verdicts = []
    for new in candidates:
        y_new = _project_stick(system, new, i, y) if new.modes[i] == Mode.STICK else y
        v = check_consistency(system, driver, new, t, y_new, slip_tol)
        verdicts.append(v)
        if v.ok:
            event = "stick" if new.modes[i] == Mode.STICK else "reverse"
            return _slip_reset(i, new, y, y_new, event)
    # Both slips at zero at once (beside a flush edge both are θ̇'s, which a PD law
    # can bring to rest): any consistent pair, a contact sticking only where it does
    # not slip.
    cand, y_new = _choose_modes(system, driver, mode.hyp, mode.modes, t, y, slip_tol, slip_tol)
    if cand is not None:
        event = "stick" if Mode.STICK in cand.modes else "reverse"
        return _slip_reset(i, cand, y, y_new, event, f", with contact {j + 1}")
    listing = "; ".join(v.text() for v in verdicts)
    return Reset(
        None,
        y,
        "no-mode",
        f"contact {i + 1}'s slip reached zero and no mode is consistent: {listing}",
        {},
    )


def _slip_reset(i, new: HybridMode, y, y_new, event: str, also: str = "") -> Reset:
    """The Reset of contact i's slip reaching zero, into ``new`` at the state y_new."""
    return Reset(
        new,
        y_new,
        event,
        f"contact {i + 1}: {event}{also} ({new.label})",
        {"dpsi_projection": float(y_new[DPSI] - y[DPSI])},
    )


def _reset_surface(system, driver, mode, i, end, t, y, slip_tol) -> Reset:
    """At d_i = 0 on a lower link or d_i = ℓ_u on an upper one the contact is at the
    joint j_i; it continues on the other link only if the object then touches that
    link at the same configuration (same c, so the state is continuous)."""
    hyp = mode.hyp
    link = hyp.links[i]
    L = system.hand.contact_lengths[link]
    if hyp.edges[i] is not None:
        return Reset(
            None,
            y,
            "surface-end",
            f"contact {i + 1}'s flush edge reached the {'joint' if end == 0 else 'end'} of "
            f"the {link.label} link's contact surface (a clipped edge contact is not modelled)",
            {},
        )
    at_joint = (link == Link.LOWER and end == 0) or (
        link == Link.UPPER and end == 1 and L >= system.hand.l_u
    )
    where = "its joint" if at_joint else "the end of its contact surface"
    if at_joint:
        other = mode.replace(i, link=Link.UPPER if link == Link.LOWER else Link.LOWER)
        try:
            g_old = contact_geometry(system, y[ZETA], hyp)
            g_new = contact_geometry(system, y[ZETA], other.hyp)
        except SingularConfigurationError as err:
            return Reset(None, y, "surface-end", f"contact {i + 1} reached {where}: {err}", {})
        if np.linalg.norm(g_new.c - g_old.c) <= 1e3 * tol.GEOMETRY:
            v = check_consistency(system, driver, other, t, y, slip_tol)
            if v.ok:
                return Reset(
                    other,
                    y,
                    "link-transition",
                    f"contact {i + 1} crosses j_{i + 1} to the {other.hyp.links[i].label} link",
                    {},
                )
    return Reset(
        None,
        y,
        "surface-end",
        f"contact {i + 1} reached {where} (d_{i + 1} = {'0' if end == 0 else L} m) on "
        f"the {link.label} link; the paper's links are unbounded lines",
        {},
    )


def object_energy(system: System, geom: Geometry, dzeta) -> float:
    """Kinetic + potential energy of the object, J (:func:`geometry.object_energy_k`)."""
    return gm.object_energy_k(system.packed, geom.buf, np.asarray(dzeta, dtype=float))


def _reset_vertex(system, driver, mode, i, new_vertex, t, y, slip_tol, bounce_window=0.0) -> Reset:
    """An edge of contact i comes flush with its link (the hull neighbour ``new_vertex``
    of its vertex becomes supporting): an impact, paper §IV-C, on the edge's two ends
    (docs/edge-contact.md).

    The hand is taken to be much heavier than the object, so θ and θ̇ do not jump;
    only ψ̇ does.  The impact is the plastic one on the contacts after it, whose
    outcome is one of (tried in order; the first consistent one is kept — a
    frictionless plastic impact on a rigid body has one):

    1. **landing**: the edge lands flush, ψ̇⁺ = ±η_i θ̇_i (locked to link i); it
       is consistent if the impulses at both ends of the edge push and a mode of the
       flush edge (both sliding) is consistent after it;
    2. **landing, then tipping at once** onto either end, from the same impact: if at
       zero relative rotation the other end accelerates away from the link;
    3. **pivot**: the object turns onto the new vertex, ψ̇⁺ by the variant's rule —
       ``paper``: v·l̂_i kept, v·m̂_i by its (27) with the new vertex, P = mΔv at the
       new vertex, Δψ̇ = (R z_new) × P / ρ; ``exact``: frictionless plastic, impulses
       λ_i m̂_i and λ_j m̂_j, v⁺ = ∂c/∂ζ ζ̇⁺ under the new vertex (one 3×3 solve) —
       consistent if the old vertex then leaves the link.

    Beside a flush edge at the other contact j the run stops (two flush edges would
    lock the object to both links; which gives way is not modelled).

    A pivot whose old vertex would fall back onto the link within ``bounce_window``
    (from its lift-off speed and the acceleration pulling it back) starts a rocking
    sequence whose impacts accumulate (Zeno, like a bouncing ball coming to rest): the
    reset takes its limit at once — the edge flush, ψ̇⁺ = ±η_i θ̇_i, with the energy
    lost from the state difference (``info["rule"]`` says so; the end impulses of a
    single flush impact are then not both pushing, as finite forces act during the
    bounces).

    If a contact sticks after a pivot, rolling (29) fixes ψ̇⁺ instead: the impact
    then has a tangential impulse at that contact too, and the exact variant reports
    the impulses (normal ones, and ``tangential_impulse``) of that solve.  The energy
    lost and ``psi_dot`` are those of the state the run continues from.
    """
    hyp, j = mode.hyp, 1 - i
    k, n = hyp.vertices[i], new_vertex
    lands = mode.replace(i, vertex=k, edge=n).hyp
    pivots = mode.replace(i, vertex=n, edge=None).hyp
    if hyp.edges[j] is not None:
        return Reset(
            None,
            y,
            "no-mode",
            f"contact {i + 1}'s edge {k}–{n} lands while contact {j + 1}'s edge is flush: "
            "two flush edges would lock the object to both links, and which one gives way "
            "is not modelled",
            {},
        )
    # (hypothesis of the impact, hypothesis after it, watched vertices: (contact,
    # vertex it rests on, vertex that must leave the link))
    cands = [
        (lands, lands, []),
        (lands, pivots, [(i, n, k)]),  # lands, and tips onto n at once
        (lands, hyp, [(i, k, n)]),  # … or back onto k
        (pivots, pivots, [(i, n, k)]),
    ]
    tried, impacts, rocking = [], {}, None
    passes = [cands, [c for c in cands if c[0].edges[i] is not None]]
    for limit, pass_ in enumerate(passes):
        if limit and rocking is None:
            break
        for at, after, watch in pass_:
            if at not in impacts:
                impacts[at] = _impact(system, mode, HybridMode(mode.modes, at), i, y)
            imp = impacts[at]
            if imp.problems and not limit:
                tried.append(f"{_hyp_text(after)}: " + "; ".join(imp.problems))
                continue
            # After a flush impact the state is set by the links (ψ̇ locked): a contact
            # may only stick where it does not slip, rolling may not move ψ̇ again.
            below = slip_tol if at.edges[i] is not None else None
            cand, yy = _choose_modes(system, driver, after, mode.modes, t, imp.y, slip_tol, below)
            if cand is None:
                tried.append(f"{_hyp_text(after)}: no contact mode is consistent after it")
                continue
            staying = [w for w in watch if _approaches(system, driver, cand, t, yy, *w)]
            pivot = not limit and at.edges[i] is None
            if staying:
                c, _, w = staying[0]
                tried.append(f"{_hyp_text(after)}: contact {c + 1}'s vertex {w} would not leave")
                if pivot and bounce_window > 0.0:  # it falls straight back: a rocking limit
                    rocking = 0.0
                    break
                continue
            if pivot:
                back = _return_time(system, driver, cand, t, yy, i, n, k)
                if back < bounce_window:
                    rocking = back
                    tried.append(f"{_hyp_text(after)}: vertex {k} falls back in {back:.3g} s")
                    break
            return _vertex_reset(system, cand, yy, imp, i, k, n, at, after, rocking)
    return Reset(
        None,
        y,
        "no-mode",
        f"contact {i + 1}: at vertex {new_vertex} no impact outcome is consistent: "
        + " | ".join(tried),
        {},
    )


def _return_time(system, driver, mode: HybridMode, t, y, i: int, vertex: int, other: int) -> float:
    """After a pivot onto ``vertex`` at contact i: the time until ``other``, lifting off
    at the witness rate g' < 0 and pulled back at g'' > 0 (:func:`_witness`), would
    land again (2|g'|/g'', s); inf if it is not pulled back."""
    rate, accel, _, _ = _witness(system, driver, mode, t, y, i, vertex, other)
    return 2.0 * -rate / accel if accel > 0.0 and rate < 0.0 else math.inf


def _vertex_reset(system, cand, yy, imp, i, k, n, at, after, rocking) -> Reset:
    """The Reset of a vertex change's chosen outcome (:func:`_reset_vertex`)."""
    if yy[DPSI] != imp.y[DPSI]:
        _note_rolling_impact(system, cand, imp, yy)
    info = imp.info
    if rocking is not None:
        info = {
            **info,
            "rule": f"limit of the rocking impacts (the pivot's vertex {k} would fall back "
            f"within {rocking:.3g} s): the edge flush",
        }
    if at.edges[i] is None:
        kind, what = "impact", f"vertex {k} → {n}"
    else:
        kind, what = "landing", f"edge {k}–{n} lands flush"
        if after.edges[i] is None:
            what += f" and tips onto vertex {after.vertices[i]}"
    return Reset(
        cand,
        yy,
        kind,
        f"contact {i + 1}: {what}, impact loses {info['energy_lost']:.3g} J ({cand.label})",
        info,
    )


def _hyp_text(hyp: Hypothesis) -> str:
    return ", ".join(
        f"contact {i + 1} " + (f"edge {v}–{e}" if e is not None else f"vertex {v}")
        for i, (v, e) in enumerate(zip(hyp.vertices, hyp.edges, strict=True))
    )


def _choose_modes(system, driver, hyp, first, t, y, slip_tol, stick_below=None):
    """The first consistent contact-mode pair for ``hyp`` at (t, y) — ``first``, then
    the others of MODE_PAIRS (both sliding only beside a flush edge) — and the state
    (a sticking contact's ψ̇ projected by rolling (29)); (None, None) if none is.

    ``stick_below``: if given (m/s), a contact may only stick where its slip is below
    it (a reset without an impulse cannot stop a slipping contact)."""
    pairs = [tuple(first)] + [mp for mp in MODE_PAIRS if mp != tuple(first)]
    if any(hyp.flush):
        pairs = [mp for mp in pairs if Mode.STICK not in mp]
    pairs = [mp for mp in pairs if mp != (Mode.STICK, Mode.STICK)]
    slips = None
    for mp in pairs:
        cand, yy = HybridMode(mp, hyp), y
        if stick_below is not None and Mode.STICK in mp:
            if slips is None:
                slips = evaluate(system, driver, HybridMode(first, hyp), t, y).slip
            if any(mk == Mode.STICK and abs(slips[k]) > stick_below for k, mk in enumerate(mp)):
                continue
        for k, mk in enumerate(mp):
            if mk == Mode.STICK:
                yy = _project_stick(system, cand, k, y)
        if check_consistency(system, driver, cand, t, yy, slip_tol).ok:
            return cand, yy
    return None, None


def _witness(system, driver, mode: HybridMode, t, y, i: int, vertex: int, other: int):
    """At contact i resting on ``vertex``: the rate and acceleration of the vertex
    guard's witness g = (z_other − z_vertex)·e(ϑ_i) of ``other`` (0 while the edge
    between them is flush; rising when ``other`` moves towards link i), m/s and
    m/s², from ϑ_i = ±φ_i + π/2 − ψ (g' = ∂g/∂ϑ ϑ̇; g'' = ∂g/∂ϑ ϑ̈ where ϑ̇ = 0), and
    the rate's scale |η_i θ̇_i| + |ψ̇| (rad/s)."""
    ins = evaluate(system, driver, mode, t, y)
    dz = system.obj.z[other] - system.obj.z[vertex]
    th, eta, side = ins.vartheta[i], ins.geom.fr.eta[i], 1.0 - 2.0 * i
    lever = -dz[0] * math.sin(th) + dz[1] * math.cos(th)  # ∂g/∂ϑ
    rate = side * eta * y[DTHETA][i] - y[DPSI]  # ϑ̇_i
    accel = side * eta * ins.ddtheta[i] - ins.ddpsi  # ϑ̈_i
    return lever * rate, lever * accel, abs(eta * y[DTHETA][i]) + abs(y[DPSI]), lever


def _approaches(system, driver, mode: HybridMode, t, y, i: int, vertex: int, other: int) -> bool:
    """Whether, at contact i resting on ``vertex``, the vertex ``other`` moves towards
    link i (:func:`_witness` rising), or, at rest relative to the link, accelerates
    towards it."""
    rate, accel, scale, lever = _witness(system, driver, mode, t, y, i, vertex, other)
    if abs(rate) > tol.CONSISTENCY * scale * abs(lever):
        return rate > 0.0
    return accel > 0.0


def _reset_tip(system, driver, mode, i, pivot, t, y, slip_tol) -> Reset:
    """The normal force at one end of contact i's flush edge falls to zero: its centre
    of pressure has reached the other end, ``pivot``, and the object tips onto that
    vertex — a point contact there, the state continuous (no impulse: the edge's
    relative rotation starts from rest)."""
    after = mode.replace(i, vertex=pivot, edge=None).hyp
    cand, yy = _choose_modes(
        system, driver, after, mode.modes, t, y, slip_tol, stick_below=slip_tol
    )
    if cand is None:
        return Reset(
            None,
            y,
            "no-mode",
            f"contact {i + 1}'s flush edge tips onto vertex {pivot} and no contact mode is "
            "consistent there",
            {},
        )
    return Reset(cand, yy, "tip", f"contact {i + 1} tips onto vertex {pivot} ({cand.label})", {})


class _Impact(NamedTuple):
    """A vertex change's impact, before the contact modes after it are chosen."""

    geom: Geometry  # after the vertex change
    v_minus: np.ndarray  # (2,) object velocity before, m/s
    dzeta: np.ndarray  # (3,) ζ̇ before
    e_minus: float  # object energy before, J
    y: np.ndarray  # (6,) the state after, ψ̇⁺ by the impact's rule
    info: dict  # rule, impulses (exact variant, flush edges), energy_lost, psi_dot
    problems: tuple[str, ...]  # why the outcome is inconsistent (an end would pull)


def _impact(system, mode: HybridMode, new: HybridMode, i: int, y) -> _Impact:
    """The impact (see :func:`_reset_vertex`) at contact i from ``mode`` to ``new``:
    onto a flush edge of ``new`` by :func:`_impact_flush`, else by the variant's rule."""
    zeta, dzeta = y[ZETA], y[DZETA]
    g_old = contact_geometry(system, zeta, mode.hyp)
    g_new = contact_geometry(system, zeta, new.hyp)
    v_minus = object_velocity(g_old, dzeta)
    flush = [k for k in (0, 1) if new.hyp.edges[k] is not None]
    problems = ()
    if flush:
        psid_plus, info, problems = _impact_flush(system, g_new, v_minus, dzeta, flush[0])
    else:
        rule = _impact_paper if system.variant == "paper" else _impact_plastic
        psid_plus, info = rule(system, g_new, v_minus, dzeta, i)
    y_new = y.copy()
    y_new[DPSI] = psid_plus
    e_minus = object_energy(system, g_old, dzeta)
    e_plus = object_energy(system, g_new, y_new[DZETA])
    info["energy_lost"] = e_minus - e_plus
    info["psi_dot"] = (float(dzeta[2]), float(psid_plus))
    return _Impact(g_new, v_minus, dzeta, e_minus, y_new, info, problems)


def _impact_flush(system, g_new: Geometry, v_minus, dzeta, k: int) -> tuple[float, dict, tuple]:
    """ψ̇⁺ and the impulses of a frictionless plastic impact that leaves contact k's
    edge flush (both variants: the paper has no edge).  The edge locks ψ̇⁺ = ±η_k θ̇_k;
    the normal impulses λ_q m̂_q at the contacts' reference points take the object to
    v⁺ = ∂c/∂ζ ζ̇⁺ (Newton, a 2×2 solve), and the edge's first impulse moment υ_k
    along the link closes Euler: ρ Δψ̇ = Σ (p_q − c) × λ_q m̂_q + κ_k υ_k.  The ends'
    impulses (λ_k − υ_k/ℓ_k, υ_k/ℓ_k), ℓ_k the edge's signed length along the link,
    must both push."""
    m, rho = system.obj.m, system.obj.rho
    fr, arms, hyp = g_new.fr, g_new.gamma_w, g_new.hyp
    psid_plus = (1.0 - 2.0 * k) * fr.eta[k] * dzeta[k]
    dz_plus = np.array([dzeta[0], dzeta[1], psid_plus])
    dv = object_velocity(g_new, dz_plus) - v_minus
    lam = np.linalg.solve(np.column_stack([fr.mhat[0], fr.mhat[1]]), m * dv)
    mom = [arms[q, 0] * fr.mhat[q, 1] - arms[q, 1] * fr.mhat[q, 0] for q in (0, 1)]
    kappa = (1.0 - 2.0 * k) * (fr.lhat[k, 0] * fr.mhat[k, 1] - fr.lhat[k, 1] * fr.mhat[k, 0])
    upsilon = (rho * (psid_plus - dzeta[2]) - lam[0] * mom[0] - lam[1] * mom[1]) / kappa
    length = edge_length_k(system.packed, g_new.buf, hyp.vertices[k], hyp.edges[k], k)
    ends = (float(lam[k] - upsilon / length), float(upsilon / length))
    scale = tol.CONSISTENCY * max(np.abs(lam).max(), abs(upsilon / length))
    problems = tuple(
        f"the impulse at contact {k + 1}'s vertex {v} would pull ({x:.3g} N s)"
        for v, x in zip((hyp.vertices[k], hyp.edges[k]), ends, strict=True)
        if not x >= -scale
    )
    info = {
        "rule": f"frictionless plastic impact, contact {k + 1}'s edge flush",
        "impulses": lam.tolist(),
        "edge_impulses": list(ends),
    }
    return float(psid_plus), info, problems


def _impact_paper(system, g_new: Geometry, v_minus, dzeta, i: int) -> tuple[float, dict]:
    """ψ̇⁺ by the paper's rule (§IV-C): v·l̂_i kept, v·m̂_i by its (27) with the new
    vertex, P = mΔv at the new vertex, Δψ̇ = (R z_new) × P / ρ."""
    m, rho = system.obj.m, system.obj.rho
    fr = g_new.fr
    lh, mh = fr.lhat[i], fr.mhat[i]
    vm = (fr.ddelta[i] @ mh + g_new.d[i] * fr.eta[i]) * dzeta[i]  # (27) as printed
    v_plus_paper = (v_minus @ lh) * lh + vm * mh
    P = m * (v_plus_paper - v_minus)
    arm = g_new.gamma_w[i]
    psid_plus = dzeta[2] + (arm[0] * P[1] - arm[1] * P[0]) / rho
    return psid_plus, {"rule": "paper §IV-C"}


def _impact_plastic(system, g_new: Geometry, v_minus, dzeta, i: int) -> tuple[float, dict]:
    """ψ̇⁺ of a frictionless plastic impact keeping both contacts (exact variant)."""
    m, rho = system.obj.m, system.obj.rho
    fr = g_new.fr
    # Unknowns (λ_i, λ_j, ψ̇⁺): m(v⁺ − v⁻) = λ_i m̂_i + λ_j m̂_j, ρ(ψ̇⁺ − ψ̇⁻) =
    # Σ (p_k − c) × λ_k m̂_k, with v⁺ = c_θ θ̇ + c_ψ ψ̇⁺ (new vertex).
    c_th, c_psi = g_new.c_z[:, :2], g_new.c_z[:, 2]
    arms = g_new.gamma_w
    mom = [arms[k, 0] * fr.mhat[k, 1] - arms[k, 1] * fr.mhat[k, 0] for k in (0, 1)]
    A = np.zeros((3, 3))
    b = np.zeros(3)
    A[:2, 0], A[:2, 1], A[:2, 2] = -fr.mhat[0], -fr.mhat[1], m * c_psi
    b[:2] = m * (v_minus - c_th @ dzeta[:2])
    A[2] = [-mom[0], -mom[1], rho]
    b[2] = rho * dzeta[2]
    sol = np.linalg.solve(A, b)
    return sol[2], {"rule": "frictionless plastic impact", "impulses": sol[:2].tolist()}


def _note_rolling_impact(system, cand: HybridMode, imp: _Impact, yy) -> None:
    """Update ``imp.info`` when a sticking contact's rolling (29) fixed ψ̇⁺ (state yy)."""
    info = imp.info
    k = cand.modes.index(Mode.STICK)
    sticking = f"contact {k + 1} sticking (ψ̇⁺ by rolling (29))"
    if system.variant == "paper":
        info["rule"] += f", {sticking}"
    else:
        lam = _sticking_impulses(system, imp.geom, imp.v_minus, imp.dzeta, yy[DZETA], k)
        info["rule"] = f"plastic impact, {sticking}"
        info["impulses"], info["tangential_impulse"] = lam[:2].tolist(), float(lam[2])
        info.pop("edge_impulses", None)
    info["energy_lost"] = imp.e_minus - object_energy(system, imp.geom, yy[DZETA])
    info["psi_dot"] = (float(imp.dzeta[2]), float(yy[DPSI]))


def _sticking_impulses(system, g_new, v_minus, dzeta_minus, dzeta_plus, k) -> np.ndarray:
    """(λ_1, λ_2, τ_k): normal impulses λ_j m̂_j and the tangential impulse τ_k l̂_k
    at the sticking contact k that take the object from v⁻, ψ̇⁻ to the state ζ̇⁺:
    m(v⁺ − v⁻) = Σ λ_j m̂_j + τ_k l̂_k, ρ(ψ̇⁺ − ψ̇⁻) = Σ (p_j − c) × (λ_j m̂_j) +
    (p_k − c) × τ_k l̂_k."""
    fr, arms = g_new.fr, g_new.gamma_w

    def cross(a, u):
        return a[0] * u[1] - a[1] * u[0]

    A = np.zeros((3, 3))
    A[:2, 0], A[:2, 1], A[:2, 2] = fr.mhat[0], fr.mhat[1], fr.lhat[k]
    A[2] = [cross(arms[0], fr.mhat[0]), cross(arms[1], fr.mhat[1]), cross(arms[k], fr.lhat[k])]
    b = np.zeros(3)
    b[:2] = system.obj.m * (object_velocity(g_new, dzeta_plus) - v_minus)
    b[2] = system.obj.rho * (dzeta_plus[2] - dzeta_minus[2])
    return np.linalg.solve(A, b)
