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

from analytic import tolerances as tol
from analytic.errors import SingularConfigurationError
from analytic.geometry import Geometry, accel_bias, object_velocity
from analytic.system import System

_J = np.array([[0.0, -1.0], [1.0, 0.0]])
_EYE = np.eye(2)


def _inv2(A, what: str):
    """Inverse of a 2×2 matrix (nested tuples); :class:`SingularConfigurationError` if
    it is singular."""
    (a, b), (c, d) = A
    det = a * d - b * c
    scale = max(abs(a), abs(b), abs(c), abs(d)) ** 2
    if not abs(det) > tol.SINGULAR_MATRIX * scale:
        raise SingularConfigurationError(
            f"{what} is singular: det = {det:.3e} (scale {scale:.3e})", det
        )
    return ((d / det, -b / det), (-c / det, a / det))


def _nonzero(x: float, scale: float, what: str) -> float:
    """A denominator; :class:`SingularConfigurationError` if it vanishes."""
    if not abs(x) > tol.SINGULAR_MATRIX * scale:
        raise SingularConfigurationError(f"{what} vanishes: {x:.3e} (scale {scale:.3e})", x)
    return x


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


def finger_jacobian(geom: Geometry) -> np.ndarray:
    """(2, 2) rows J_i = δ_i' + d_i η_i m̂_i (eq. (44) with its '±' removed, E8), m/rad.

    The velocity of the link point at p_i (d_i held fixed) is J_i θ̇_i, eq. (16).
    """
    fr = geom.fr
    return fr.ddelta + (geom.d * fr.eta)[:, None] * fr.mhat


def contact_velocity(system: System, geom: Geometry, dzeta) -> ContactVelocity:
    """Eqs. (16)–(17) at ζ̇ = (θ̇_1, θ̇_2, ψ̇)."""
    dzeta = np.asarray(dzeta, dtype=float)
    v = object_velocity(geom, dzeta)
    psid = dzeta[2]
    if system.variant == "exact":
        v_obj = v + psid * geom.gamma_w @ _J.T
    else:  # (17): −(γ·n̂) = r_i
        v_obj = v + psid * geom.r[:, None] * geom.fr.lhat
    v_fin = finger_jacobian(geom) * dzeta[:2, None]
    rel = v_obj - v_fin
    return ContactVelocity(
        v_obj, v_fin, (rel * geom.fr.lhat).sum(axis=1), (rel * geom.fr.mhat).sum(axis=1)
    )


def moment_arms(system: System, geom: Geometry) -> np.ndarray:
    """(2, 2) rows k_i with (p_i − c) × f_i = k_i · f_i (exact), or r_i l̂_i (paper (14))."""
    k = geom.r[:, None] * geom.fr.lhat
    if system.variant == "exact":
        k = k + geom.q[:, None] * geom.fr.mhat
    return k


class ForceMap(NamedTuple):
    """Contact forces and object accelerations, affine in θ̈ (eq. (41)).

    ``f_k = B[k] θ̈ + s[k] + t[k]``; ``ψ̈ = e·θ̈ + e1``; ``v̇ = D θ̈ + dv``.

    Attributes:
        modes: the mode pair this map holds for.
        B: (2, 2, 2) B[k] maps θ̈ (rad/s²) to f_k (N).
        s: (2, 2) velocity-dependent part of f_k, N.
        t: (2, 2) gravity part of f_k, N.
        e: (2,) and e1: float: ψ̈ = e·θ̈ + e1 (rad/s²).
        D: (2, 2) and dv: (2,): v̇ = D θ̈ + dv (m/s²).
    """

    modes: tuple[Mode, Mode]
    B: np.ndarray
    s: np.ndarray
    t: np.ndarray
    e: np.ndarray
    e1: float
    D: np.ndarray
    dv: np.ndarray

    def forces(self, ddtheta) -> np.ndarray:
        """(2, 2) contact forces f_k on the object (world frame), N."""
        return self.B @ np.asarray(ddtheta, dtype=float) + self.s + self.t

    def local(self, geom: Geometry, ddtheta) -> np.ndarray:
        """(2, 2) rows (f_kl, f_km): forces in each link's (l̂, m̂) frame, N."""
        f = self.forces(ddtheta)
        return np.stack([(f * geom.fr.lhat).sum(axis=1), (f * geom.fr.mhat).sum(axis=1)], axis=1)


def sliding_map(system: System, geom: Geometry, dzeta, modes) -> ForceMap:
    """Both contacts sliding: eqs. (18)–(26) (exact moment arm in the exact variant).

    With w_i = m̂_i + μσ_i l̂_i (19), A = (m̂_1, m̂_2)ᵀ(w_1, w_2) (21), λ_i = k_i·w_i:

        L  = I − (m/ρ) A⁻¹ N c_ψ λᵀ                              (22)
        f_m = m L⁻¹A⁻¹N (c_θ θ̈ + a − g) = K θ̈ + k_1 + k_2         (23)–(26)

    where N = (m̂_1, m̂_2)ᵀ; the paper's λ_i = μσ_i r_i.
    """
    rho = system.obj.rho
    (cx, cy) = geom.c_z.tolist()
    W, lam, P = _sliding_normal_map(system, geom, modes, cx[2], cy[2])
    acc = accel_bias(geom, dzeta).tolist()
    g = system.gravity
    K = _mul2(P, ((cx[0], cx[1]), (cy[0], cy[1])))  # eq. (24)
    kv = _vec2(P, acc)  # eq. (25)
    kg = _vec2(P, (-g[0], -g[1]))  # eq. (26)
    e = (lam[0] * K[0][0] + lam[1] * K[1][0], lam[0] * K[0][1] + lam[1] * K[1][1])
    e1 = (_dot(lam, kv) + _dot(lam, kg)) / rho  # ψ̈ = λ·f_m/ρ, eq. (15) generalised
    e = (e[0] / rho, e[1] / rho)
    B = np.array(
        [
            [[w[0] * K[k][0], w[0] * K[k][1]], [w[1] * K[k][0], w[1] * K[k][1]]]
            for k, w in enumerate(W)
        ]
    )
    D = np.array(
        [[cx[0] + cx[2] * e[0], cx[1] + cx[2] * e[1]], [cy[0] + cy[2] * e[0], cy[1] + cy[2] * e[1]]]
    )
    dv = np.array([acc[0] + cx[2] * e1, acc[1] + cy[2] * e1])
    sv = np.array([[w[0] * kv[k], w[1] * kv[k]] for k, w in enumerate(W)])
    tg = np.array([[w[0] * kg[k], w[1] * kg[k]] for k, w in enumerate(W)])
    return ForceMap(tuple(modes), B, sv, tg, np.array(e), e1, D, dv)


def _sliding_normal_map(system: System, geom: Geometry, modes, cx_psi: float, cy_psi: float):
    """The friction-cone edges W = (w_1, w_2) of (19), λ (λ_i = k_i·w_i) and the map
    P = m L⁻¹A⁻¹N of (21)–(23) that gives f_m = P (c_θ θ̈ + a − g); c_ψ = (cx_psi, cy_psi)."""
    mu = system.mu
    m, rho = system.obj.m, system.obj.rho
    # Plain floats: 2×2 algebra costs less than the numpy calls it would take.
    (l1, l2), (m1, m2) = geom.fr.lhat.tolist(), geom.fr.mhat.tolist()
    (k1_, k2_) = moment_arms(system, geom).tolist()
    s1, s2 = mu * modes[0].sigma, mu * modes[1].sigma
    w1 = (m1[0] + s1 * l1[0], m1[1] + s1 * l1[1])  # eq. (19)
    w2 = (m2[0] + s2 * l2[0], m2[1] + s2 * l2[1])
    lam = (_dot(k1_, w1), _dot(k2_, w2))  # λ_i = k_i·w_i (the paper: μσ_i r_i)
    A = ((1.0, _dot(m1, w2)), (_dot(m2, w1), 1.0))  # eq. (21), m̂_i·w_i = 1
    AiN = _mul2(_inv2(A, "A of eq. (21) (the friction-cone edges w_1, w_2 are parallel)"), (m1, m2))
    u = _vec2(AiN, (cx_psi, cy_psi))  # A⁻¹ N c_ψ
    q = m / rho
    L = (
        (1.0 - q * u[0] * lam[0], -q * u[0] * lam[1]),
        (-q * u[1] * lam[0], 1.0 - q * u[1] * lam[1]),
    )  # eq. (22)
    Li = _inv2(L, "L of eq. (22)")
    P = _mul2(((m * Li[0][0], m * Li[0][1]), (m * Li[1][0], m * Li[1][1])), AiN)
    return (w1, w2), lam, P


def _dot(u, v) -> float:
    return u[0] * v[0] + u[1] * v[1]


def _dot3(u, v) -> float:
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]


def _mul2(X, Y):
    """Product of two 2×2 matrices given as nested tuples/lists."""
    return (
        (X[0][0] * Y[0][0] + X[0][1] * Y[1][0], X[0][0] * Y[0][1] + X[0][1] * Y[1][1]),
        (X[1][0] * Y[0][0] + X[1][1] * Y[1][0], X[1][0] * Y[0][1] + X[1][1] * Y[1][1]),
    )


def _vec2(X, v):
    """A 2×2 matrix (nested tuples) times a 2-vector."""
    return (X[0][0] * v[0] + X[0][1] * v[1], X[1][0] * v[0] + X[1][1] * v[1])


def rolling_rate(geom: Geometry, i: int) -> tuple[np.ndarray, np.ndarray, float]:
    """Slip-rate coefficients of contact i: slip_i = b_θ·θ̇ + b_ψ ψ̇ (eq. (28)).

    Returns ``(b_θ, e, b_ψ)`` with ``e = −b_θ/b_ψ`` so that rolling at i means
    ψ̇ = e·θ̇ (eq. (29); the paper's e of (31)).
    """
    b_th, b_psi = _rolling_coefficients(geom, i)
    return np.array(b_th), np.array([-b_th[0] / b_psi, -b_th[1] / b_psi]), b_psi


def _slip_terms(geom: Geometry, dzeta, i: int):
    """The slip of contact i and its rate as plain floats, without any division.

    slip_i = b_θ·θ̇ + b_ψ ψ̇ (eq. (28)) and d(slip_i)/dt = b_θ·θ̈ + b_ψ ψ̈ + q, where
    ``q = ḃ·ζ̇ = a·l̂_i + (v·l̂_i')θ̇_i + ṙ_i ψ̇ − (δ_i''·l̂_i + δ_i'·l̂_i')θ̇_i²`` — the
    bracket of the paper's e_1 in (31), with its δ_i·l̂_i' corrected (E6).

    Returns (b_θ, b_ψ, b_ψ's scale, q, a).
    """
    fr = geom.fr
    dz = [float(x) for x in dzeta]
    th_i, psid = dz[i], dz[2]
    lh, dl = fr.lhat[i].tolist(), fr.dlhat[i].tolist()
    d1, d2 = fr.ddelta[i].tolist(), fr.dddelta[i].tolist()
    cx, cy = geom.c_z.tolist()
    b_th = [cx[0] * lh[0] + cy[0] * lh[1], cx[1] * lh[0] + cy[1] * lh[1]]
    b_th[i] -= _dot(d1, lh)  # −(δ_i'·l̂_i) θ̇_i, eq. (28)
    r = float(geom.r[i])
    b_psi = cx[2] * lh[0] + cy[2] * lh[1] + r
    a = accel_bias(geom, dz).tolist()
    v = (_dot3(cx, dz), _dot3(cy, dz))  # eq. (8)
    r_dot = _dot3(geom.r_z[i].tolist(), dz)
    q = _dot(a, lh) + _dot(v, dl) * th_i + r_dot * psid - (_dot(d2, lh) + _dot(d1, dl)) * th_i**2
    return (b_th[0], b_th[1]), b_psi, abs(cx[2]) + abs(cy[2]) + abs(r), q, a


def _rolling_coefficients(geom: Geometry, i: int) -> tuple[tuple[float, float], float]:
    """(b_θ, b_ψ) of :func:`rolling_rate` as floats; b_ψ must not vanish."""
    b_th, b_psi, scale, _, _ = _slip_terms(geom, np.zeros(3), i)
    _nonzero(
        b_psi, scale, f"the ψ̇ coefficient of the rolling condition (28)–(29) at contact {i + 1}"
    )
    return b_th, b_psi


def _rolling_kinematics(geom: Geometry, dzeta, i: int):
    """(e, e_1, b_ψ, a) of eq. (31) for rolling at contact i, as floats (see rolling_map).

    ψ̈ = e·θ̈ + e_1 is the angular acceleration that keeps the slip at i zero; e_1 is
    evaluated at the given ζ̇ (its ψ̇ need not satisfy (29)).
    """
    b_th, b_psi, scale, q, a = _slip_terms(geom, dzeta, i)
    _nonzero(
        b_psi, scale, f"the ψ̇ coefficient of the rolling condition (28)–(29) at contact {i + 1}"
    )
    e = (-b_th[0] / b_psi, -b_th[1] / b_psi)  # eq. (31): ψ̇ = e·θ̇
    return e, -q / b_psi, b_psi, a  # eq. (31), corrected (E6)


def slip_acceleration(geom: Geometry, dzeta, ddtheta, ddpsi: float) -> np.ndarray:
    """(2,) d/dt of the slip velocities (v_o − v_f)·l̂_i, m/s²: b_θ·θ̈ + b_ψ ψ̈ + ḃ·ζ̇
    (the derivative of (28)); defined even where b_ψ vanishes."""
    out = np.empty(2)
    for i in (0, 1):
        b_th, b_psi, _, q, _ = _slip_terms(geom, dzeta, i)
        out[i] = b_th[0] * ddtheta[0] + b_th[1] * ddtheta[1] + b_psi * ddpsi + q
    return out


def rolling_map(system: System, geom: Geometry, dzeta, i: int, sigma_j: float) -> ForceMap:
    """Rolling (sticking) at contact i, sliding with σ_j at j: eqs. (27)–(41), corrected.

    Kinematics: differentiating the rolling condition (28) once more,

        ψ̈ = e·θ̈ + e_1,
        e_1 = −[a·l̂_i + (v·l̂_i')θ̇_i + ṙ_i ψ̇ − (δ_i''·l̂_i + δ_i'·l̂_i')θ̇_i²]/b_ψ   (31)

    (the paper prints δ_i·l̂_i' for δ_i'·l̂_i', E6), ``v̇ = D θ̈ + d`` (32).  Forces:
    Euler ``k_i·f_i + λ_j f_jm = ρψ̈`` with Newton ``f_i = m(v̇ − g) − f_jm w_j`` give

        f_jm = [m k_i·(v̇ − g) − ρψ̈] / (k_i·w_j − λ_j)                (37)–(40)

    which for k_i = r_i l̂_i is the paper's b, b_1, b_2 with the denominator of (39)
    (the printed (38) has r_i l̂_i·w_i − r_iμσ_i, E5); then (41).
    """
    j = 1 - i
    e, e1, _, a = _rolling_kinematics(geom, dzeta, i)
    cx, cy = geom.c_z.tolist()
    D = (
        (cx[0] + cx[2] * e[0], cx[1] + cx[2] * e[1]),
        (cy[0] + cy[2] * e[0], cy[1] + cy[2] * e[1]),
    )  # eq. (32)
    dv = (a[0] + e1 * cx[2], a[1] + e1 * cy[2])
    lj, mj = geom.fr.lhat[j].tolist(), geom.fr.mhat[j].tolist()
    w = (mj[0] + system.mu * sigma_j * lj[0], mj[1] + system.mu * sigma_j * lj[1])  # eq. (33)
    b, b1, b2 = _rolling_normal_force(system, geom, i, w, D, dv, e, e1)
    (Bi, si, ti), (Bj, sj, tj) = _rolling_forces(system, w, b, b1, b2, D, dv)
    pair = (lambda x, y: (x, y)) if i == 0 else (lambda x, y: (y, x))
    modes = pair(Mode.STICK, Mode.SLIDE_POS if sigma_j > 0 else Mode.SLIDE_NEG)
    return ForceMap(
        modes,
        np.array(pair(Bi, Bj)),
        np.array(pair(si, sj)),
        np.array(pair(ti, tj)),
        np.array(e),
        e1,
        np.array(D),
        np.array(dv),
    )


def _rolling_normal_force(system: System, geom: Geometry, i: int, w, D, dv, e, e1):
    """(b, b_1, b_2) of eqs. (38)–(40): the sliding contact j's normal force
    f_jm = b·θ̈ + b_1 + b_2 (its friction-cone edge w_j of (33))."""
    m, rho, g = system.obj.m, system.obj.rho, system.gravity
    j = 1 - i
    k = moment_arms(system, geom).tolist()
    ki = k[i]
    scale = (abs(ki[0]) + abs(ki[1]) + abs(k[j][0]) + abs(k[j][1])) * (abs(w[0]) + abs(w[1]))
    den = _nonzero(
        _dot(ki, w) - _dot(k[j], w),
        scale,
        f"the denominator of eqs. (38)–(40) (rolling at contact {i + 1})",
    )
    b = (
        (m * (D[0][0] * ki[0] + D[1][0] * ki[1]) - rho * e[0]) / den,
        (m * (D[0][1] * ki[0] + D[1][1] * ki[1]) - rho * e[1]) / den,
    )  # (38)
    b1 = (m * _dot(ki, dv) - rho * e1) / den  # eq. (39)
    b2 = -m * _dot(ki, g) / den  # eq. (40)
    return b, b1, b2


def _rolling_forces(system: System, w, b, b1, b2, D, dv):
    """Eq. (41): the affine maps (B, s, t) of the rolling contact i's force and of the
    sliding contact j's, f_j = w_j f_jm and f_i = m(v̇ − g) − f_j."""
    m, g = system.obj.m, system.gravity
    Bj = ((w[0] * b[0], w[0] * b[1]), (w[1] * b[0], w[1] * b[1]))  # eq. (41)
    Bi = tuple(tuple(m * D[r][c] - Bj[r][c] for c in (0, 1)) for r in (0, 1))
    sj, tj = (b1 * w[0], b1 * w[1]), (b2 * w[0], b2 * w[1])
    si, ti = (m * dv[0] - sj[0], m * dv[1] - sj[1]), (-m * g[0] - tj[0], -m * g[1] - tj[1])
    return (Bi, si, ti), (Bj, sj, tj)


def force_map(system: System, geom: Geometry, dzeta, modes) -> ForceMap:
    """The affine force map for a mode pair (sliding, or one contact sticking).

    Raises:
        ValueError: for two sticking contacts (not a mode, paper after (28)) or a
            contact without a mode (NONE: both contacts are needed by eq. (7)).
    """
    modes = tuple(Mode(m) for m in modes)
    if Mode.NONE in modes:
        raise ValueError(f"force_map needs both contacts closed, got modes {modes}")
    if modes == (Mode.STICK, Mode.STICK):
        raise ValueError(
            "rolling at both contacts is not a mode: (27)–(28) at both contacts "
            "admit no motion over an interval (paper §IV-B)"
        )
    if modes[0] == Mode.STICK:
        return rolling_map(system, geom, dzeta, 0, modes[1].sigma)
    if modes[1] == Mode.STICK:
        return rolling_map(system, geom, dzeta, 1, modes[0].sigma)
    return sliding_map(system, geom, dzeta, modes)
