"""The hybrid system's modes and one evaluation of the model in a mode (paper §IV–V).

A *hybrid mode* is the pair of contact modes (stick / slide+ / slide−) together with
the contact hypothesis (which link each finger touches; for a polygon, which vertex).
Within a mode the state ``y = (θ_1, θ_2, θ̇_1, θ̇_2, ψ, ψ̇)`` flows under the driver's
θ̈ (:mod:`analytic.simulate`) and the object's ψ̈ from :func:`analytic.contact.force_map`.
A mode is left when one of its guards (:mod:`analytic.guards`) crosses zero in its
direction; the crossing is resolved by a reset map (:mod:`analytic.resets`).  Which
modes are consistent at an instant, and the initial mode, are in
:mod:`analytic.consistency`.

One evaluation (:func:`evaluate`, the buffer :data:`INSTANT`) is everything the model
says at a state in a mode under a :class:`Driver`: the geometry, the force map, 𝓜, 𝒞,
𝒩, θ̈, ψ̈, τ, the slips and the energy rates, in one compiled kernel
(:func:`evaluate_kernel`).
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np
from numba.core import cgutils
from numba.core import types as nbt
from numba.extending import intrinsic, overload

from analytic import geometry as gm
from analytic import jit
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
from analytic.geometry import GEOM, Geometry, Hypothesis
from analytic.jit import kernel
from analytic.kinematics import Link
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

    def law(self) -> np.ndarray | None:
        """The compiled parameters if they are the same at every (t, y) — then a run's
        whole right-hand side is compiled (:mod:`analytic.rk`) —, else None."""
        return None


#: One evaluation in the compiled code: the geometry (:data:`analytic.geometry.GEOM`),
#: force map (:data:`analytic.contact.FMAP`) and hand dynamics
#: (:data:`analytic.dynamics.HDYN`) blocks, then what the driver makes of them:
#: θ̈, ψ̈, τ, the contact forces in the link frames, the contact velocities
#: (:data:`analytic.contact.VELOCITY`), v, the slip accelerations, the actuator power
#: τ·θ̇ and the friction dissipation rate −Σ f_il slip_i; the signed length along the
#: link of a flush edge (d of its far vertex minus d_i; 0 at a point contact), the
#: centre of pressure's d and the normal force at the edge's two ends (reference
#: vertex, far vertex; (f_im, 0) at a point contact); ζ̇ = (θ̇_1, θ̇_2, ψ̇) as the stages
#: take it; then the status's trouble.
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
    dzeta=3,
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
_GZETA, _DZ = _G0 + GEOM.offset["zeta"], INSTANT.offset["dzeta"]


@jit.inline
def _dzeta(y, B):
    """ζ̇ = (θ̇_1, θ̇_2, ψ̇) of the state y into B's block, and that block (a view: no
    array is made per evaluation)."""
    B[_DZ], B[_DZ + 1], B[_DZ + 2] = y[2], y[3], y[5]
    return B[_DZ : _DZ + 3]


@kernel
def dynamics_kernel(P, y, codes, B):
    """The force map and 𝓜, 𝒞, 𝒩 at the state y (6,) in the mode ``codes``, into the
    instant buffer B whose geometry block is filled; the status."""
    G, F = B[_G0:_G1], B[_F0:_F1]
    dz = _dzeta(y, B)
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
    dz = _dzeta(y, B)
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
    B[_GZETA], B[_GZETA + 1], B[_GZETA + 2] = y[0], y[1], y[4]  # ζ, where the geometry keeps it
    status = gm.geometry_kernel(P, B[_GZETA : _GZETA + 3], codes, B[_G0 : _G1 + gm.ERR])
    if status != gm.OK:
        for k in range(gm.ERR):  # a loop: an array copy compiles a shape check's message
            B[_ERR + k] = B[_G1 + k]
        return status
    status = dynamics_kernel(P, y, codes, B)
    if status != gm.OK or int(drv[0]) == DYNAMICS_ONLY:
        return status
    return instant_kernel(P, y, drv, B)


#: evaluate_kernel's signature: status = f(P, y, codes, drv, B).
_EVALUATION = nbt.int64(nbt.float64[::1], nbt.float64[::1], nbt.int64[::1], nbt.float64[::1],
                        nbt.float64[::1])  # fmt: skip
_ADDRESS = [0]


def evaluation_address() -> int:
    """The address of the compiled :func:`evaluate_kernel` (compiled or loaded first if
    need be), for the kernels that evaluate many times: they take it as an argument
    and call the evaluation through it (:func:`evaluate_at`).

    So they compile without it.  A kernel that calls another compiles the callee's
    whole tree first, then links it into its own library and optimizes and emits it
    again (docs/architecture.md, "What a kernel costs to compile"); called through an
    address, the evaluation is compiled once, by the run's own chain, and the kernels
    that call it — :func:`evaluate_many`, the integrator's step and loop — compile
    beside it (in a second process on a first run, :mod:`compare.run.ahead`) and run
    its one copy of the code.  A caller asks for the address before the kernel it
    passes it to compiles or loads: so the evaluation compiles here while another
    process may be compiling that kernel.  The address holds for this process (the
    dispatcher keeps the code); it is an int, so passing it costs nothing (numba's
    first-class function type took ~7 µs to unbox warm, ~140 µs cold)."""
    if not hasattr(evaluate_kernel, "get_compile_result"):  # NUMBA_DISABLE_JIT=1: Python
        return 0  # (evaluate_at, as Python, calls the function itself)
    if not _ADDRESS[0]:
        cres = evaluate_kernel.get_compile_result(_EVALUATION)
        _ADDRESS[0] = cres.library.get_pointer_to_function(cres.fndesc.llvm_func_name)
    return _ADDRESS[0]


def evaluate_at(address, P, y, codes, drv, B):
    """:func:`evaluate_kernel` through its address (:func:`evaluation_address`) in
    compiled code; from Python, the kernel itself.  Each compiled call costs ~4 ns
    more than a linked one (an evaluation is ~700 ns)."""
    return evaluate_kernel(P, y, codes, drv, B)


@intrinsic
def _call_evaluation(typingctx, address, P, y, codes, drv, B):
    """A call of the function at ``address`` with evaluate_kernel's signature and numba's
    calling convention (as numba's own call of a first-class function's jit address)."""
    sig = nbt.int64(address, *_EVALUATION.args)

    def codegen(context, builder, signature, args):
        fnty = context.call_conv.get_function_type(_EVALUATION.return_type, _EVALUATION.args)
        fn = builder.inttoptr(args[0], fnty.as_pointer())
        status, res = context.call_conv.call_function(
            builder, fn, _EVALUATION.return_type, _EVALUATION.args, args[1:]
        )
        with cgutils.if_unlikely(builder, status.is_error):
            context.call_conv.return_status_propagate(builder, status)
        return res

    return sig, codegen


@overload(evaluate_at, jit_options={"cache": True})
def _evaluate_at_compiled(address, P, y, codes, drv, B):
    def impl(address, P, y, codes, drv, B):
        return _call_evaluation(address, P, y, codes, drv, B)

    return impl


@kernel
def evaluate_many(ev, P, Y, codes, drv, out):
    """The evaluation at ``ev`` (:func:`evaluation_address`) on the states Y (n, 6),
    modes codes (n, ·) and drivers drv (n, ·) into out (n, INSTANT.size): (the first
    failing row, its status), or (−1, OK)."""
    for n in range(Y.shape[0]):
        status = evaluate_at(ev, P, Y[n], codes[n], drv[n], out[n])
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


def distinct_modes(modes) -> tuple[list[HybridMode], np.ndarray]:
    """The distinct modes of a sequence (a run's samples hold a handful of mode objects,
    in runs of the same one), in order of first appearance, and each item's index among
    them (n,), both by identity: numpy finds where the runs begin, Python looks at the
    first item of each run only."""
    n = len(modes)
    if not n:
        return [], np.empty(0, dtype=np.int64)
    ids = np.fromiter(map(id, modes), dtype=np.intp, count=n)
    starts = [0, *(np.flatnonzero(ids[1:] != ids[:-1]) + 1).tolist()]
    order, firsts = {}, {}
    index = np.empty(len(starts), dtype=np.int64)
    for j, s in enumerate(starts):
        index[j] = order.setdefault(id(modes[s]), len(order))
        firsts.setdefault(id(modes[s]), modes[s])
    return list(firsts.values()), np.repeat(index, np.diff([*starts, n]))


def evaluate_batch(system: System, driver: Driver, modes, ts, Y, grouped=None) -> np.ndarray:
    """(n, INSTANT.size) :func:`evaluate` at the times ts (n,), states Y (n, 6) and
    hybrid modes ``modes`` (n,), in one compiled pass where the shape's support and the
    driver are compiled (else one :func:`evaluate` per row).  ``grouped``: the modes'
    :func:`distinct_modes`, if the caller has it.

    Raises:
        the errors of :func:`evaluate`, for the first row that has one.
    """
    Y = np.ascontiguousarray(Y, dtype=float).reshape(-1, 6)
    if not len(Y):
        return np.empty((0, INSTANT.size))
    distinct, which = grouped or distinct_modes(modes)
    for m in distinct:
        gm.check_vertices(system, m.hyp)
    law = driver.law()
    if law is not None:  # the same at every row
        drv = np.broadcast_to(law, (len(Y), law.size))
    else:
        drv = [driver.compiled(t, y) for t, y in zip(ts, Y, strict=True)]
    python = law is None and any(d is None for d in drv)
    if int(system.packed[jit.P_KIND]) == jit.GENERIC or python:
        rows = zip(ts, Y, modes, strict=True)
        return np.array([evaluate(system, driver, m, t, y).buf for t, y, m in rows])
    codes = np.array([m.codes for m in distinct]).reshape(-1, jit.CODES.size)[which]
    out = np.empty((len(Y), INSTANT.size))
    drv = np.ascontiguousarray(drv, dtype=float).reshape(len(Y), -1)
    ev = evaluation_address()  # the evaluation first (see there), then the batch
    row, status = evaluate_many(ev, system.packed, Y, codes, drv, out)
    if row >= 0:
        gm.raise_status(status, out[row], _ERR)
    return out
