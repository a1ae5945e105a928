"""Contact force, paper §IV: contact velocities (16)–(17), sliding (18)–(26) and
rolling (27)–(41), in the paper's variant and in the exact general form.

The object (mass m, inertia ρ about c) is pushed by f_i = f_il l̂_i + f_im m̂_i.  Newton
(13): ``m v̇ = f_1 + f_2 + m g``.  Euler, exact: ``ρ ψ̈ = Σ (p_i − c) × f_i
= Σ k_i·f_i`` with the moment-arm vector ``k_i = r_i l̂_i + q_i m̂_i`` and
q_i = γ_i·t̂_i; the paper's (14)–(15) keep ``k_i = r_i l̂_i`` (exact for a disk only;
docs/errata.md, E3).  ``System.variant`` chooses.

The forces are affine in the joint accelerations θ̈ at a given (ζ, ζ̇):

    f_k = B_k θ̈ + s_k + t_k,   k = 1, 2            (eq. (41); (19)+(23) when sliding)

with s_k the velocity-dependent and t_k the gravity part.  :func:`force_map` returns
B, s, t and the affine map of ψ̈ for any mode pair; both-sticking is rejected
(the paper's argument after (28): it has no solution over an interval).
"""

from __future__ import annotations

import enum
from typing import NamedTuple

import numpy as np

from analytic import geometry as gm
from analytic import jit
from analytic import tolerances as tol
from analytic.geometry import GEOM, ROW, Geometry, raise_status
from analytic.jit import kernel
from analytic.system import System


class Mode(enum.Enum):
    """Contact mode.  ``sigma`` is the paper's σ_i of §IV-A (f_il = μ σ_i f_im).

    σ_i = −1 when p_i moves (relative to the link) along l̂_i, +1 when against it.
    """

    STICK = "stick"
    SLIDE_POS = "slide+"
    SLIDE_NEG = "slide-"
    NONE = "none"

    @property
    def sigma(self) -> float:
        return _SIGMA[self]

    @property
    def sliding(self) -> bool:
        return self in (Mode.SLIDE_POS, Mode.SLIDE_NEG)

    @classmethod
    def from_slip(cls, slip: float) -> Mode:
        """The sliding mode for a relative slip velocity (v_o − v_f)·l̂ ≠ 0."""
        return cls.SLIDE_NEG if slip > 0.0 else cls.SLIDE_POS


_SIGMA = {Mode.STICK: 0.0, Mode.SLIDE_POS: 1.0, Mode.SLIDE_NEG: -1.0, Mode.NONE: 0.0}

#: The contact modes in the order of their integer code (0 none, 1 stick, 2 slide−,
#: 3 slide+): the one vocabulary MuJoCo's mode reading, the recordings and the report
#: plots share (a code orders the modes from "no contact" through "held" to "sliding").
MODE_NAMES: tuple[str, ...] = tuple(
    m.value for m in (Mode.NONE, Mode.STICK, Mode.SLIDE_NEG, Mode.SLIDE_POS)
)
#: The integer code of each mode (its MODE_NAMES index), as the compiled code takes it.
CODE = {Mode(name): k for k, name in enumerate(MODE_NAMES)}
_STICK = CODE[Mode.STICK]


@kernel
def sigma_of(code):
    """σ of a mode code: +1 slide+, −1 slide−, 0 stick or none."""
    return 1.0 if code == 3 else (-1.0 if code == 2 else 0.0)


# Offsets into the geometry buffer (analytic.geometry.GEOM) read below.
_ROWS, _SUP, _NSUP = GEOM.offset["rows"], GEOM.offset["sup"], GEOM.shape["sup"][1]
_CZ, _CZZ, _RZ, _GW, _D = (GEOM.offset[k] for k in ("c_z", "c_zz", "r_z", "gamma_w", "d"))


class ContactVelocity(NamedTuple):
    """Velocities of the coinciding points p_i^(o) (object) and p_i^(f) (finger).

    Attributes:
        v_obj: (2, 2) object point velocity; exact ``v + ψ̇ J(p_i − c)``, or the
            paper's (17) ``v − ψ̇ (γ_i·n̂_i) l̂_i`` (its m̂ part is missing, E4).
        v_fin: (2, 2) finger point velocity, eq. (16).
        slip: (2,) ``(v_obj − v_fin)·l̂_i``, m/s (identical in both variants).
        normal: (2,) ``(v_obj − v_fin)·m̂_i``, m/s (0 at a maintained contact, exact).
    """

    v_obj: np.ndarray
    v_fin: np.ndarray
    slip: np.ndarray
    normal: np.ndarray


#: A contact velocity in the compiled code: v_obj, v_fin, slip, normal.
VELOCITY = jit.Layout(v_obj=(2, 2), v_fin=(2, 2), slip=2, normal=2)


@kernel
def _dot(ux, uy, vx, vy):
    return ux * vx + uy * vy


@kernel
def jacobian_row(G, i):
    """Row J_i = δ_i' + d_i η_i m̂_i (eq. (44) with its '±' removed, E8), m/rad: the
    velocity of the link point at p_i (d_i held fixed) is J_i θ̇_i, eq. (16)."""
    o = _ROWS + i * ROW
    k = G[_D + i] * G[o + 1]
    return G[o + 22] + k * G[o + 4], G[o + 23] + k * G[o + 5]


def finger_jacobian(geom: Geometry) -> np.ndarray:
    """(2, 2) rows J_i of :func:`jacobian_row`, m/rad."""
    return np.array([jacobian_row(geom.buf, i) for i in (0, 1)])


@kernel
def velocity_kernel(P, G, dz, out):
    """Eqs. (16)–(17) at ζ̇ = dz into ``out`` (:data:`VELOCITY`)."""
    for i in range(2):
        o = _ROWS + i * ROW
        lx, ly, mx, my = G[o + 2], G[o + 3], G[o + 4], G[o + 5]
        vx, vy = gm.object_velocity_k(G, dz)
        if P[jit.P_EXACT] != 0.0:  # v + ψ̇ J(p_i − c)
            ox, oy = vx + dz[2] * -G[_GW + 2 * i + 1], vy + dz[2] * G[_GW + 2 * i]
        else:  # (17): −(γ·n̂) = r_i
            k = dz[2] * G[_SUP + i * _NSUP + 2]
            ox, oy = vx + k * lx, vy + k * ly
        jx, jy = jacobian_row(G, i)
        fx, fy = jx * dz[i], jy * dz[i]
        out[2 * i], out[2 * i + 1], out[4 + 2 * i], out[5 + 2 * i] = ox, oy, fx, fy
        rx, ry = ox - fx, oy - fy
        out[8 + i], out[10 + i] = rx * lx + ry * ly, rx * mx + ry * my


def contact_velocity(system: System, geom: Geometry, dzeta) -> ContactVelocity:
    """Eqs. (16)–(17) at ζ̇ = (θ̇_1, θ̇_2, ψ̇)."""
    out = np.empty(VELOCITY.size)
    velocity_kernel(system.packed, geom.buf, np.asarray(dzeta, dtype=float), out)
    return ContactVelocity(*(VELOCITY.view(out, k) for k in VELOCITY.offset))


@kernel
def moment_arm(P, G, i):
    """k_i with (p_i − c) × f_i = k_i · f_i: ``r_i l̂_i + q_i m̂_i`` (exact), or the
    paper's ``r_i l̂_i`` (14)."""
    if P[jit.P_EXACT] != 0.0:
        return exact_arm(G, i)
    o, r = _ROWS + i * ROW, G[_SUP + i * _NSUP + 2]
    return r * G[o + 2], r * G[o + 3]


@kernel
def exact_arm(G, i):
    """k_i = r_i l̂_i + q_i m̂_i, the exact moment arm of :func:`moment_arm`."""
    o, so = _ROWS + i * ROW, _SUP + i * _NSUP
    r, q = G[so + 2], G[so + 3]
    return r * G[o + 2] + q * G[o + 4], r * G[o + 3] + q * G[o + 5]


class ForceMap(NamedTuple):
    """Contact forces and object accelerations, affine in θ̈ (eq. (41)).

    ``f_k = B[k] θ̈ + s[k] + t[k]``; ``ψ̈ = e·θ̈ + e1``; ``v̇ = D θ̈ + dv``; and at a
    flush edge k the first moment of its normal force along the link about the edge's
    reference vertex, ``u_k = ub[k]·θ̈ + us[k] + ut[k]`` (N m; 0 at a point contact):
    the centre of pressure lies at d_k + u_k/f_km (:func:`edge_kernel`).

    Attributes:
        modes: the mode pair this map holds for.
        B: (2, 2, 2) B[k] maps θ̈ (rad/s²) to f_k (N).
        s: (2, 2) velocity-dependent part of f_k, N.
        t: (2, 2) gravity part of f_k, N.
        e: (2,) and e1: float: ψ̈ = e·θ̈ + e1 (rad/s²).
        D: (2, 2) and dv: (2,): v̇ = D θ̈ + dv (m/s²).
        ub: (2, 2), us: (2,), ut: (2,): u_k = ub[k]·θ̈ + us[k] + ut[k] (N m).
        buf: the compiled code's :data:`FMAP` block the arrays are views of.
    """

    modes: tuple[Mode, Mode]
    B: np.ndarray
    s: np.ndarray
    t: np.ndarray
    e: np.ndarray
    e1: float
    D: np.ndarray
    dv: np.ndarray
    ub: np.ndarray
    us: np.ndarray
    ut: np.ndarray
    buf: np.ndarray

    @classmethod
    def view(cls, buf: np.ndarray, modes) -> ForceMap:
        """The map held in ``buf`` (a :data:`FMAP` block) for the mode pair ``modes``."""
        v = FMAP.view
        return cls(
            tuple(modes), v(buf, "B"), v(buf, "s"), v(buf, "t"), v(buf, "e"),
            float(buf[_E1]), v(buf, "D"), v(buf, "dv"), v(buf, "ub"), v(buf, "us"),
            v(buf, "ut"), buf,
        )  # fmt: skip

    def forces(self, ddtheta) -> np.ndarray:
        """(2, 2) contact forces f_k on the object (world frame), N."""
        return self.B @ np.asarray(ddtheta, dtype=float) + self.s + self.t

    def local(self, geom: Geometry, ddtheta) -> np.ndarray:
        """(2, 2) rows (f_kl, f_km): forces in each link's (l̂, m̂) frame, N."""
        f = self.forces(ddtheta)
        return np.stack([(f * geom.fr.lhat).sum(axis=1), (f * geom.fr.mhat).sum(axis=1)], axis=1)


#: A force map in the compiled code: the fields of :class:`ForceMap`.
FMAP = jit.Layout(B=(2, 2, 2), s=(2, 2), t=(2, 2), e=2, e1=1, D=(2, 2), dv=2, ub=(2, 2), us=2, ut=2)
_B, _S, _T, _E, _E1, _DM, _DV = (FMAP.offset[k] for k in ("B", "s", "t", "e", "e1", "D", "dv"))
_UB, _US, _UT = (FMAP.offset[k] for k in ("ub", "us", "ut"))


@kernel
def _invertible(a, b, c, d):
    """det of the 2×2 matrix ((a, b), (c, d)), its scale max|·|², and whether
    |det| > SINGULAR_MATRIX · scale."""
    det = a * d - b * c
    scale = max(abs(a), abs(b), abs(c), abs(d)) ** 2
    return det, scale, abs(det) > tol.SINGULAR_MATRIX * scale


@kernel
def sliding_kernel(P, G, dz, s1, s2, F, E):
    """Both contacts sliding with σ = (s1, s2): eqs. (18)–(26) (exact moment arm in
    the exact variant) into F (:data:`FMAP`); the status (trouble recorded at E).

    With w_i = m̂_i + μσ_i l̂_i (19), A = (m̂_1, m̂_2)ᵀ(w_1, w_2) (21), λ_i = k_i·w_i:

        L  = I − (m/ρ) A⁻¹ N c_ψ λᵀ                              (22)
        f_m = m L⁻¹A⁻¹N (c_θ θ̈ + a − g) = K θ̈ + k_1 + k_2         (23)–(26)

    where N = (m̂_1, m̂_2)ᵀ; the paper's λ_i = μσ_i r_i.
    """
    mu, m, rho = P[jit.P_MU], P[jit.P_M], P[jit.P_RHO]
    o1, o2 = _ROWS, _ROWS + ROW
    l1x, l1y, m1x, m1y = G[o1 + 2], G[o1 + 3], G[o1 + 4], G[o1 + 5]
    l2x, l2y, m2x, m2y = G[o2 + 2], G[o2 + 3], G[o2 + 4], G[o2 + 5]
    k1x, k1y = moment_arm(P, G, 0)
    k2x, k2y = moment_arm(P, G, 1)
    s1, s2 = mu * s1, mu * s2
    w1x, w1y = m1x + s1 * l1x, m1y + s1 * l1y  # eq. (19)
    w2x, w2y = m2x + s2 * l2x, m2y + s2 * l2y
    lam0, lam1 = _dot(k1x, k1y, w1x, w1y), _dot(k2x, k2y, w2x, w2y)  # λ_i = k_i·w_i
    a01, a10 = _dot(m1x, m1y, w2x, w2y), _dot(m2x, m2y, w1x, w1y)  # A of (21), m̂_i·w_i = 1
    det, scale, ok = _invertible(1.0, a01, a10, 1.0)
    if not ok:
        return gm.fail(E, 0, gm.SINGULAR_A, det, scale, 0)
    i00, i01, i10, i11 = 1.0 / det, -a01 / det, -a10 / det, 1.0 / det
    # A⁻¹N, N = (m̂_1, m̂_2)ᵀ
    n00, n01 = i00 * m1x + i01 * m2x, i00 * m1y + i01 * m2y
    n10, n11 = i10 * m1x + i11 * m2x, i10 * m1y + i11 * m2y
    cpx, cpy = G[_CZ + 2], G[_CZ + 5]
    u0, u1 = n00 * cpx + n01 * cpy, n10 * cpx + n11 * cpy  # A⁻¹ N c_ψ
    q = m / rho
    L00, L01 = 1.0 - q * u0 * lam0, -q * u0 * lam1  # eq. (22)
    L10, L11 = -q * u1 * lam0, 1.0 - q * u1 * lam1
    det, scale, ok = _invertible(L00, L01, L10, L11)
    if not ok:
        return gm.fail(E, 0, gm.SINGULAR_L, det, scale, 0)
    j00, j01, j10, j11 = m * (L11 / det), m * (-L01 / det), m * (-L10 / det), m * (L00 / det)
    p00, p01 = j00 * n00 + j01 * n10, j00 * n01 + j01 * n11  # P = m L⁻¹A⁻¹N
    p10, p11 = j10 * n00 + j11 * n10, j10 * n01 + j11 * n11
    ax, ay = gm.accel_bias_k(G, dz)
    gx, gy = P[jit.P_G], P[jit.P_G + 1]
    cx0, cx1, cx2 = G[_CZ], G[_CZ + 1], G[_CZ + 2]
    cy0, cy1, cy2 = G[_CZ + 3], G[_CZ + 4], G[_CZ + 5]
    K00, K01 = p00 * cx0 + p01 * cy0, p00 * cx1 + p01 * cy1  # eq. (24)
    K10, K11 = p10 * cx0 + p11 * cy0, p10 * cx1 + p11 * cy1
    kv0, kv1 = p00 * ax + p01 * ay, p10 * ax + p11 * ay  # eq. (25)
    kg0, kg1 = p00 * -gx + p01 * -gy, p10 * -gx + p11 * -gy  # eq. (26)
    # ψ̈ = λ·f_m/ρ, eq. (15) generalised
    e0, e1 = (lam0 * K00 + lam1 * K10) / rho, (lam0 * K01 + lam1 * K11) / rho
    e1s = (_dot(lam0, lam1, kv0, kv1) + _dot(lam0, lam1, kg0, kg1)) / rho
    W = ((w1x, w1y), (w2x, w2y))
    Ks, kvs, kgs = ((K00, K01), (K10, K11)), (kv0, kv1), (kg0, kg1)
    for k in range(2):
        wx, wy = W[k]
        b = _B + 4 * k
        F[b], F[b + 1] = wx * Ks[k][0], wx * Ks[k][1]
        F[b + 2], F[b + 3] = wy * Ks[k][0], wy * Ks[k][1]
        F[_S + 2 * k], F[_S + 2 * k + 1] = wx * kvs[k], wy * kvs[k]
        F[_T + 2 * k], F[_T + 2 * k + 1] = wx * kgs[k], wy * kgs[k]
    F[_E], F[_E + 1], F[_E1] = e0, e1, e1s
    F[_DM], F[_DM + 1] = cx0 + cx2 * e0, cx1 + cx2 * e1
    F[_DM + 2], F[_DM + 3] = cy0 + cy2 * e0, cy1 + cy2 * e1
    F[_DV], F[_DV + 1] = ax + cx2 * e1s, ay + cy2 * e1s
    return gm.OK


@kernel
def slip_terms(G, dz, i):
    """The slip of contact i and its rate, without any division.

    slip_i = b_θ·θ̇ + b_ψ ψ̇ (eq. (28)) and d(slip_i)/dt = b_θ·θ̈ + b_ψ ψ̈ + q, where
    ``q = ḃ·ζ̇ = a·l̂_i + (v·l̂_i')θ̇_i + ṙ_i ψ̇ − (δ_i''·l̂_i + δ_i'·l̂_i')θ̇_i²`` — the
    bracket of the paper's e_1 in (31), with its δ_i·l̂_i' corrected (E6).

    Returns (b_θ1, b_θ2, b_ψ, b_ψ's scale, q, a_x, a_y).
    """
    o = _ROWS + i * ROW
    th_i, psid = dz[i], dz[2]
    lx, ly, dlx, dly = G[o + 2], G[o + 3], G[o + 14], G[o + 15]
    d1x, d1y, d2x, d2y = G[o + 22], G[o + 23], G[o + 24], G[o + 25]
    cx0, cx1, cx2 = G[_CZ], G[_CZ + 1], G[_CZ + 2]
    cy0, cy1, cy2 = G[_CZ + 3], G[_CZ + 4], G[_CZ + 5]
    b0, b1 = cx0 * lx + cy0 * ly, cx1 * lx + cy1 * ly
    if i == 0:  # −(δ_i'·l̂_i) θ̇_i, eq. (28)
        b0 -= _dot(d1x, d1y, lx, ly)
    else:
        b1 -= _dot(d1x, d1y, lx, ly)
    r = G[_SUP + i * _NSUP + 2]
    b_psi = cx2 * lx + cy2 * ly + r
    ax, ay = gm.accel_bias_k(G, dz)
    vx, vy = gm.object_velocity_k(G, dz)  # eq. (8)
    z = _RZ + 3 * i
    r_dot = G[z] * dz[0] + G[z + 1] * dz[1] + G[z + 2] * dz[2]
    q = (
        _dot(ax, ay, lx, ly)
        + _dot(vx, vy, dlx, dly) * th_i
        + r_dot * psid
        - (_dot(d2x, d2y, lx, ly) + _dot(d1x, d1y, dlx, dly)) * th_i**2
    )
    return b0, b1, b_psi, abs(cx2) + abs(cy2) + abs(r), q, ax, ay


@kernel
def _rolling_ok(b_psi, scale):
    return abs(b_psi) > tol.SINGULAR_MATRIX * scale


def rolling_rate(geom: Geometry, i: int) -> tuple[np.ndarray, np.ndarray, float]:
    """Slip-rate coefficients of contact i: slip_i = b_θ·θ̇ + b_ψ ψ̇ (eq. (28)).

    Returns ``(b_θ, e, b_ψ)`` with ``e = −b_θ/b_ψ`` so that rolling at i means
    ψ̇ = e·θ̇ (eq. (29); the paper's e of (31)).
    """
    b0, b1, b_psi, scale, *_ = slip_terms(geom.buf, np.zeros(3), i)
    if not _rolling_ok(b_psi, scale):
        raise_status(gm.ROLLING_PSI, np.array([b_psi, scale, i]), 0)
    return np.array([b0, b1]), np.array([-b0 / b_psi, -b1 / b_psi]), b_psi


@kernel
def slip_acceleration_k(G, dz, dd0, dd1, ddpsi, i):
    """d/dt of contact i's slip velocity (v_o − v_f)·l̂_i, m/s²: b_θ·θ̈ + b_ψ ψ̈ + ḃ·ζ̇
    (the derivative of (28)); defined even where b_ψ vanishes."""
    b0, b1, b_psi, _, q, _, _ = slip_terms(G, dz, i)
    return b0 * dd0 + b1 * dd1 + b_psi * ddpsi + q


def slip_acceleration(geom: Geometry, dzeta, ddtheta, ddpsi: float) -> np.ndarray:
    """(2,) :func:`slip_acceleration_k` of both contacts, m/s²."""
    dz, dd = np.asarray(dzeta, dtype=float), np.asarray(ddtheta, dtype=float)
    return np.array(
        [slip_acceleration_k(geom.buf, dz, dd[0], dd[1], float(ddpsi), i) for i in (0, 1)]
    )


@kernel
def rolling_kernel(P, G, dz, i, sigma_j, F, E):
    """Rolling (sticking) at contact i, sliding with σ_j at j: eqs. (27)–(41), corrected,
    into F (:data:`FMAP`); the status (trouble recorded at E).

    Kinematics: differentiating the rolling condition (28) once more,

        ψ̈ = e·θ̈ + e_1,
        e_1 = −[a·l̂_i + (v·l̂_i')θ̇_i + ṙ_i ψ̇ − (δ_i''·l̂_i + δ_i'·l̂_i')θ̇_i²]/b_ψ   (31)

    (the paper prints δ_i·l̂_i' for δ_i'·l̂_i', E6), ``v̇ = D θ̈ + d`` (32).  Forces:
    Euler ``k_i·f_i + λ_j f_jm = ρψ̈`` with Newton ``f_i = m(v̇ − g) − f_jm w_j`` give

        f_jm = [m k_i·(v̇ − g) − ρψ̈] / (k_i·w_j − λ_j)                (37)–(40)

    which for k_i = r_i l̂_i is the paper's b, b_1, b_2 with the denominator of (39)
    (the printed (38) has r_i l̂_i·w_i − r_iμσ_i, E5); then (41): f_j = w_j f_jm and
    f_i = m(v̇ − g) − f_j.
    """
    j = 1 - i
    m, rho, gx, gy = P[jit.P_M], P[jit.P_RHO], P[jit.P_G], P[jit.P_G + 1]
    b0, b1, b_psi, scale, q, ax, ay = slip_terms(G, dz, i)
    if not _rolling_ok(b_psi, scale):
        return gm.fail(E, 0, gm.ROLLING_PSI, b_psi, scale, i)
    e0, e1 = -b0 / b_psi, -b1 / b_psi  # eq. (31): ψ̇ = e·θ̇
    e1s = -q / b_psi  # eq. (31), corrected (E6)
    cx0, cx1, cx2 = G[_CZ], G[_CZ + 1], G[_CZ + 2]
    cy0, cy1, cy2 = G[_CZ + 3], G[_CZ + 4], G[_CZ + 5]
    D00, D01 = cx0 + cx2 * e0, cx1 + cx2 * e1  # eq. (32)
    D10, D11 = cy0 + cy2 * e0, cy1 + cy2 * e1
    dvx, dvy = ax + e1s * cx2, ay + e1s * cy2
    oj = _ROWS + j * ROW
    mus = P[jit.P_MU] * sigma_j
    wx, wy = G[oj + 4] + mus * G[oj + 2], G[oj + 5] + mus * G[oj + 3]  # eq. (33)
    # (b, b_1, b_2) of (38)–(40): the sliding contact j's f_jm = b·θ̈ + b_1 + b_2.
    kix, kiy = moment_arm(P, G, i)
    kjx, kjy = moment_arm(P, G, j)
    scale = (abs(kix) + abs(kiy) + abs(kjx) + abs(kjy)) * (abs(wx) + abs(wy))
    den = _dot(kix, kiy, wx, wy) - _dot(kjx, kjy, wx, wy)
    if not abs(den) > tol.SINGULAR_MATRIX * scale:
        return gm.fail(E, 0, gm.ROLLING_DEN, den, scale, i)
    bb0 = (m * (D00 * kix + D10 * kiy) - rho * e0) / den  # (38)
    bb1 = (m * (D01 * kix + D11 * kiy) - rho * e1) / den
    c1 = (m * _dot(kix, kiy, dvx, dvy) - rho * e1s) / den  # eq. (39)
    c2 = -m * _dot(kix, kiy, gx, gy) / den  # eq. (40)
    # Eq. (41): B, s, t of the sliding contact j and of the rolling contact i.
    bj, bi = _B + 4 * j, _B + 4 * i
    F[bj], F[bj + 1], F[bj + 2], F[bj + 3] = wx * bb0, wx * bb1, wy * bb0, wy * bb1
    F[bi], F[bi + 1] = m * D00 - F[bj], m * D01 - F[bj + 1]
    F[bi + 2], F[bi + 3] = m * D10 - F[bj + 2], m * D11 - F[bj + 3]
    sjx, sjy, tjx, tjy = c1 * wx, c1 * wy, c2 * wx, c2 * wy
    F[_S + 2 * j], F[_S + 2 * j + 1], F[_T + 2 * j], F[_T + 2 * j + 1] = sjx, sjy, tjx, tjy
    F[_S + 2 * i], F[_S + 2 * i + 1] = m * dvx - sjx, m * dvy - sjy
    F[_T + 2 * i], F[_T + 2 * i + 1] = -m * gx - tjx, -m * gy - tjy
    F[_E], F[_E + 1], F[_E1] = e0, e1, e1s
    F[_DM], F[_DM + 1], F[_DM + 2], F[_DM + 3] = D00, D01, D10, D11
    F[_DV], F[_DV + 1] = dvx, dvy
    return gm.OK


@kernel
def _along(F, k, wx, wy, b0, b1, sv, tv):
    """f_k = w_k f_km with f_km = (b0, b1)·θ̈ + sv + tv: B_k, s_k, t_k into F."""
    b = _B + 4 * k
    F[b], F[b + 1], F[b + 2], F[b + 3] = wx * b0, wx * b1, wy * b0, wy * b1
    F[_S + 2 * k], F[_S + 2 * k + 1] = wx * sv, wy * sv
    F[_T + 2 * k], F[_T + 2 * k + 1] = wx * tv, wy * tv


@kernel
def edge_kernel(P, G, dz, i, sigma_i, sigma_j, F, E):
    """A flush edge at contact i sliding with σ_i, a point contact j sliding with σ_j
    (docs/edge-contact.md; the paper has no edge contact) into F (:data:`FMAP`); the
    status (trouble recorded at E).

    The edge locks the object's angle to link i (its body-frame normal angle ϑ_i is
    fixed), so ψ̇ = ±η_i θ̇_i and ψ̈ = e·θ̈ with e_i = ±η_i (+ for finger 1, as
    ϑ_i = ±φ_i + π/2 − ψ), e_j = 0, e_1 = 0 (η_i is constant); v̇ = D θ̈ + a with
    D = c_θ + c_ψ eᵀ.  The unknowns are the edge's total normal force N_i, its first
    moment u_i = (d_cop − d_i) N_i along the link about the reference vertex, and
    f_jm; friction is μσ f_m at both (w = m̂ + μσ l̂, (19)).  Newton

        N_i w_i + f_jm w_j = m (D θ̈ + a − g)        (a 2×2 solve: (N_i, f_jm))

    and Euler about c, with the exact arms k (the edge's force at the reference vertex
    plus the couple of its spread along the link, κ_i = ±(l̂_i × m̂_i) = ±1),

        ρ e·θ̈ = λ_i N_i + κ_i u_i + λ_j f_jm,  λ = k·w   (u_i).

    Both are affine in θ̈: f_k = B_k θ̈ + s_k + t_k and u_i = ub_i·θ̈ + us_i + ut_i.
    The exact arms are used in both variants: the paper's (14) has no edge.
    """
    j = 1 - i
    mu, m, rho = P[jit.P_MU], P[jit.P_M], P[jit.P_RHO]
    gx, gy = P[jit.P_G], P[jit.P_G + 1]
    oi, oj = _ROWS + i * ROW, _ROWS + j * ROW
    sgn = 1.0 - 2.0 * i
    ei = sgn * G[oi + 1]  # ψ̇ = ±η_i θ̇_i
    e0, e1 = (ei, 0.0) if i == 0 else (0.0, ei)
    cx0, cx1, cx2 = G[_CZ], G[_CZ + 1], G[_CZ + 2]
    cy0, cy1, cy2 = G[_CZ + 3], G[_CZ + 4], G[_CZ + 5]
    D00, D01 = cx0 + cx2 * e0, cx1 + cx2 * e1
    D10, D11 = cy0 + cy2 * e0, cy1 + cy2 * e1
    ax, ay = gm.accel_bias_k(G, dz)
    si, sj = mu * sigma_i, mu * sigma_j
    wix, wiy = G[oi + 4] + si * G[oi + 2], G[oi + 5] + si * G[oi + 3]
    wjx, wjy = G[oj + 4] + sj * G[oj + 2], G[oj + 5] + sj * G[oj + 3]
    det, scale, ok = _invertible(wix, wjx, wiy, wjy)
    if not ok:
        return gm.fail(E, 0, gm.SINGULAR_A, det, scale, 0)
    i00, i01, i10, i11 = wjy / det, -wjx / det, -wiy / det, wix / det
    # (N_i, f_jm) = m W⁻¹ (D θ̈ + a − g): their θ̈, velocity and gravity parts
    nB0, nB1 = m * (i00 * D00 + i01 * D10), m * (i00 * D01 + i01 * D11)
    jB0, jB1 = m * (i10 * D00 + i11 * D10), m * (i10 * D01 + i11 * D11)
    ns, js = m * (i00 * ax + i01 * ay), m * (i10 * ax + i11 * ay)
    nt, jt = -m * (i00 * gx + i01 * gy), -m * (i10 * gx + i11 * gy)
    kix, kiy = exact_arm(G, i)
    kjx, kjy = exact_arm(G, j)
    lam_i, lam_j = _dot(kix, kiy, wix, wiy), _dot(kjx, kjy, wjx, wjy)
    kappa = sgn * (G[oi + 2] * G[oi + 5] - G[oi + 3] * G[oi + 4])
    _along(F, i, wix, wiy, nB0, nB1, ns, nt)
    _along(F, j, wjx, wjy, jB0, jB1, js, jt)
    F[_UB + 2 * i] = (rho * e0 - lam_i * nB0 - lam_j * jB0) / kappa
    F[_UB + 2 * i + 1] = (rho * e1 - lam_i * nB1 - lam_j * jB1) / kappa
    F[_US + i] = -(lam_i * ns + lam_j * js) / kappa
    F[_UT + i] = -(lam_i * nt + lam_j * jt) / kappa
    F[_E], F[_E + 1], F[_E1] = e0, e1, 0.0
    F[_DM], F[_DM + 1], F[_DM + 2], F[_DM + 3] = D00, D01, D10, D11
    F[_DV], F[_DV + 1] = ax, ay
    return gm.OK


@kernel
def force_map_kernel(P, G, dz, m0, m1, x0, x1, F, E):
    """The affine force map (:data:`FMAP`) of the mode pair with codes (m0, m1) and the
    flush-edge codes (x0, x1) (−1: a point contact): a flush edge at one contact with
    both sliding (:func:`edge_kernel`), else both sliding or one sticking (never both,
    never none, never two edges: the caller checks)."""
    for k in range(8):  # ub, us, ut: zero but at a flush edge
        F[_UB + k] = 0.0
    if x0 >= 0:
        return edge_kernel(P, G, dz, 0, sigma_of(m0), sigma_of(m1), F, E)
    if x1 >= 0:
        return edge_kernel(P, G, dz, 1, sigma_of(m1), sigma_of(m0), F, E)
    if m0 == _STICK:
        return rolling_kernel(P, G, dz, 0, sigma_of(m1), F, E)
    if m1 == _STICK:
        return rolling_kernel(P, G, dz, 1, sigma_of(m0), F, E)
    return sliding_kernel(P, G, dz, sigma_of(m0), sigma_of(m1), F, E)


def check_modes(modes, flush=(False, False)) -> tuple[Mode, Mode]:
    """The mode pair as Modes, checked: force maps exist for sliding contacts and for
    exactly one sticking one; with a flush edge (``flush[i]``), for both sliding.

    Raises:
        ValueError: for two sticking contacts (not a mode, paper after (28)), a
            contact without a mode (NONE: both contacts are needed by eq. (7)), a
            sticking contact beside a flush edge or two flush edges (each locks the
            object to a driven link: docs/edge-contact.md).
    """
    modes = tuple(Mode(m) for m in modes)
    if Mode.NONE in modes:
        raise ValueError(f"force_map needs both contacts closed, got modes {modes}")
    if modes == (Mode.STICK, Mode.STICK):
        raise ValueError(
            "rolling at both contacts is not a mode: (27)–(28) at both contacts "
            "admit no motion over an interval (paper §IV-B)"
        )
    if all(flush):
        raise ValueError("two flush edges lock the object to both links: not a mode")
    if any(flush) and Mode.STICK in modes:
        raise ValueError(
            f"a flush edge fixes the object to its link, so with θ driven both slips are "
            f"kinematic: a sticking contact beside it is not a mode, got {modes}"
        )
    return modes


def force_map(system: System, geom: Geometry, dzeta, modes) -> ForceMap:
    """The affine force map for a mode pair (sliding, or one contact sticking; both
    sliding beside a flush edge of ``geom.hyp``): :func:`sliding_kernel`,
    :func:`rolling_kernel` or :func:`edge_kernel`.

    Raises:
        ValueError: for a mode pair without a force map (:func:`check_modes`).
        SingularConfigurationError: a singular A, L or rolling condition.
    """
    modes = check_modes(modes, geom.hyp.flush)
    F = np.empty(FMAP.size + gm.ERR)
    dz = np.asarray(dzeta, dtype=float)
    x = [-1 if e is None else e for e in geom.hyp.edges]
    status = force_map_kernel(
        system.packed, geom.buf, dz, CODE[modes[0]], CODE[modes[1]], x[0], x[1], F,
        F[FMAP.size :],
    )  # fmt: skip
    raise_status(status, F, FMAP.size)
    return ForceMap.view(F[: FMAP.size], modes)
