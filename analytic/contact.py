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

from analytic.geometry import Geometry, accel_bias, object_velocity
from analytic.system import System

_J = np.array([[0.0, -1.0], [1.0, 0.0]])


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
        return {Mode.SLIDE_POS: 1.0, Mode.SLIDE_NEG: -1.0}.get(self, 0.0)

    @property
    def sliding(self) -> bool:
        return self in (Mode.SLIDE_POS, Mode.SLIDE_NEG)

    @classmethod
    def from_slip(cls, slip: float) -> Mode:
        """The sliding mode for a relative slip velocity (v_o − v_f)·l̂ ≠ 0."""
        return cls.SLIDE_NEG if slip > 0.0 else cls.SLIDE_POS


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
        v_obj, v_fin, np.sum(rel * geom.fr.lhat, axis=1), np.sum(rel * geom.fr.mhat, axis=1)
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
        return np.stack(
            [np.sum(f * geom.fr.lhat, axis=1), np.sum(f * geom.fr.mhat, axis=1)], axis=1
        )


def sliding_map(system: System, geom: Geometry, dzeta, modes) -> ForceMap:
    """Both contacts sliding: eqs. (18)–(26) (exact moment arm in the exact variant).

    With w_i = m̂_i + μσ_i l̂_i (19), A = (m̂_1, m̂_2)ᵀ(w_1, w_2) (21), λ_i = k_i·w_i:

        L  = I − (m/ρ) A⁻¹ N c_ψ λᵀ                              (22)
        f_m = m L⁻¹A⁻¹N (c_θ θ̈ + a − g) = K θ̈ + k_1 + k_2         (23)–(26)

    where N = (m̂_1, m̂_2)ᵀ; the paper's λ_i = μσ_i r_i.
    """
    obj, mu, g = system.obj, system.mu, system.g
    m, rho = obj.m, obj.rho
    fr = geom.fr
    sigma = np.array([modes[0].sigma, modes[1].sigma])
    W = (fr.mhat + (mu * sigma)[:, None] * fr.lhat).T  # columns w_i, eq. (19)
    N = fr.mhat
    A = N @ W  # eq. (21)
    lam = np.sum(moment_arms(system, geom) * W.T, axis=1)
    c_th, c_psi = geom.c_z[:, :2], geom.c_z[:, 2]
    AiN = np.linalg.solve(A, N)
    L = np.eye(2) - (m / rho) * np.outer(AiN @ c_psi, lam)  # eq. (22)
    P = m * np.linalg.solve(L, AiN)
    a = accel_bias(geom, dzeta)
    K, k1, k2 = P @ c_th, P @ a, -P @ g  # eqs. (24)–(26)
    B = W.T[:, :, None] * K[:, None, :]
    e = lam @ K / rho  # ψ̈ = λ·f_m/ρ, eq. (15) generalised
    e1 = lam @ (k1 + k2) / rho
    D = c_th + np.outer(c_psi, e)
    dv = a + c_psi * e1
    return ForceMap(tuple(modes), B, W.T * k1[:, None], W.T * k2[:, None], e, e1, D, dv)


def rolling_rate(geom: Geometry, i: int) -> tuple[np.ndarray, np.ndarray, float]:
    """Slip-rate coefficients of contact i: slip_i = b_θ·θ̇ + b_ψ ψ̇ (eq. (28)).

    Returns ``(b_θ, e, b_ψ)`` with ``e = −b_θ/b_ψ`` so that rolling at i means
    ψ̇ = e·θ̇ (eq. (29); the paper's e of (31)).
    """
    lhat = geom.fr.lhat[i]
    b_th = geom.c_z[:, :2].T @ lhat
    b_th[i] -= geom.fr.ddelta[i] @ lhat
    b_psi = geom.c_z[:, 2] @ lhat + geom.r[i]
    return b_th, -b_th / b_psi, b_psi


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
    obj, mu, g = system.obj, system.mu, system.g
    m, rho = obj.m, obj.rho
    fr = geom.fr
    j = 1 - i
    dzeta = np.asarray(dzeta, dtype=float)
    th_dot, psid = dzeta[:2], dzeta[2]
    _, e, b_psi = rolling_rate(geom, i)
    a = accel_bias(geom, dzeta)
    v = object_velocity(geom, dzeta)
    r_dot = geom.r_z[i] @ dzeta
    lh, dl = fr.lhat[i], fr.dlhat[i]
    e1 = (
        -(
            a @ lh
            + (v @ dl) * th_dot[i]
            + r_dot * psid
            - (fr.dddelta[i] @ lh + fr.ddelta[i] @ dl) * th_dot[i] ** 2
        )
        / b_psi
    )  # eq. (31), corrected
    c_th, c_psi = geom.c_z[:, :2], geom.c_z[:, 2]
    D = c_th + np.outer(c_psi, e)  # eq. (32)
    dv = a + e1 * c_psi
    w_j = fr.mhat[j] + mu * sigma_j * fr.lhat[j]  # eq. (33)
    k = moment_arms(system, geom)
    den = k[i] @ w_j - k[j] @ w_j
    b = (m * D.T @ k[i] - rho * e) / den  # eq. (38), corrected denominator
    b1 = (m * k[i] @ dv - rho * e1) / den  # eq. (39)
    b2 = -m * (k[i] @ g) / den  # eq. (40)
    B = np.empty((2, 2, 2))
    s = np.empty((2, 2))
    t = np.empty((2, 2))
    B[j], s[j], t[j] = np.outer(w_j, b), b1 * w_j, b2 * w_j  # eq. (41)
    B[i], s[i], t[i] = m * D - B[j], m * dv - s[j], -m * g - t[j]
    modes = [None, None]
    modes[i] = Mode.STICK
    modes[j] = Mode.SLIDE_POS if sigma_j > 0 else Mode.SLIDE_NEG
    return ForceMap(tuple(modes), B, s, t, e, e1, D, dv)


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
