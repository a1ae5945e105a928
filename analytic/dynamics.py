"""Finger and hand dynamics, paper §V, eqs. (43)–(49), corrected (docs/errata.md).

Finger i alone (Lagrange, eq. (43)–(45)):

    M(θ_i) θ̈_i + C(θ_i) θ̇_i² + N(θ_i) = τ_i − J_iᵀ f_i,

    M = ρ_u + ρ_l(1+ε)² + m_u h_u² + m_l(ℓ_u² + (1+ε)² h_l² + 2(1+ε) ℓ_u h_l cos(εθ+β))
    C = ½ dM/dθ = −ε(1+ε) m_l ℓ_u h_l sin(εθ + β)
    N = dU/dθ = −g·((m_u h_u + m_l ℓ_u) m̂^(u) + (1+ε) m_l h_l m̂^(l))

The printed M has ε where (1+ε) belongs (E1); the printed U lacks g and N carries a
wrong '∓' (E2).  N is written for any in-plane gravity; for g = (0, −g) it is the
notes' ``−(m_u h_u + m_l ℓ_u) g cos(θ+α) − (1+ε) m_l h_l g cos((1+ε)θ+α+β)`` for
both fingers.  The hand (46)–(49): with the contact forces of
:func:`analytic.contact.force_map`, ``f_k = B_k θ̈ + s_k + t_k``,

    τ = 𝓜 θ̈ + 𝒞 + 𝒩,   𝓜 = diag(M) + (J_kᵀ B_k)_k,  𝒞 = C θ̇² + (J_kᵀ s_k)_k,
                         𝒩 = N + (J_kᵀ t_k)_k,

which is (47) for two sliding contacts (F K = (J_kᵀ w_k K_k)_k) and (49) for one.
A flush edge adds η_k u_k to row k (its force acts at its centre of pressure;
:func:`analytic.contact.edge_kernel`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from analytic import jit
from analytic.contact import FMAP, ForceMap, jacobian_row
from analytic.geometry import GEOM, ROW, Geometry
from analytic.jit import kernel
from analytic.params import Hand


@kernel
def mass_k(P, th):
    """M(θ_i) of eq. (45), corrected (E1), kg m² — per finger (same function)."""
    eps = P[jit.P_EPS]
    e1 = 1.0 + eps
    lu, hl, ml = P[jit.P_LU], P[jit.P_H_L], P[jit.P_M_L]
    return (
        P[jit.P_RHO_U]
        + P[jit.P_RHO_L] * e1**2
        + P[jit.P_M_U] * P[jit.P_H_U] ** 2
        + ml * (lu**2 + e1**2 * hl**2 + 2.0 * e1 * lu * hl * math.cos(eps * th + P[jit.P_BETA]))
    )


@kernel
def coriolis_k(P, th):
    """C(θ_i) of eq. (45) = ½ dM/dθ, kg m²/rad (the printed form is right)."""
    eps = P[jit.P_EPS]
    return (
        -eps
        * (1.0 + eps)
        * P[jit.P_M_L]
        * P[jit.P_H_L]
        * P[jit.P_LU]
        * math.sin(eps * th + P[jit.P_BETA])
    )


@kernel
def gravity_torque_k(P, row, gx, gy):
    """N(θ_i) = dU_i/dθ_i (eq. (45), corrected, E2), N m, from finger i's row of
    :func:`analytic.kinematics.finger_row` (its m̂^(u), m̂^(l))."""
    mu_g = row[10] * gx + row[11] * gy  # m̂^(u)·g
    ml_g = row[12] * gx + row[13] * gy  # m̂^(l)·g
    return -(P[jit.P_M_U] * P[jit.P_H_U] + P[jit.P_M_L] * P[jit.P_LU]) * mu_g - (
        (1.0 + P[jit.P_EPS]) * P[jit.P_M_L] * P[jit.P_H_L] * ml_g
    )


def _map(hand: Hand, fn, theta) -> np.ndarray:
    """The scalar kernel fn(P, θ) at every θ of the array theta (any shape)."""
    th = np.asarray(theta, dtype=float)
    flat = np.ascontiguousarray(th.reshape(-1))
    out = np.empty(flat.size)
    for n in range(flat.size):
        out[n] = fn(hand.packed, flat[n])
    return out.reshape(th.shape)


def mass(hand: Hand, theta) -> np.ndarray:
    """M(θ_i) of eq. (45), corrected (E1), kg m², at each θ (:func:`mass_k`)."""
    return _map(hand, mass_k, theta)


def coriolis(hand: Hand, theta) -> np.ndarray:
    """C(θ_i) of eq. (45), kg m²/rad, at each θ (:func:`coriolis_k`)."""
    return _map(hand, coriolis_k, theta)


def gravity_torque(hand: Hand, theta, g) -> np.ndarray:
    """N(θ_i) (eq. (45), corrected, E2), N m, per finger (:func:`gravity_torque_k`).
    θ: (2,)."""
    rows = _rows(hand, theta)
    gx, gy = (float(x) for x in g)
    return np.array([gravity_torque_k(hand.packed, rows[i], gx, gy) for i in (0, 1)])


def link_com(hand: Hand, theta) -> tuple[np.ndarray, np.ndarray]:
    """(2, 2) centres of mass of the upper and of the lower links, m.  θ: (2,)
    (:func:`link_com_k`)."""
    rows = _rows(hand, theta)
    xs = np.array([link_com_k(hand.packed, i, rows[i]) for i in (0, 1)])
    return xs[:, 0:2], xs[:, 2:4]


def _rows(hand: Hand, theta) -> np.ndarray:
    from analytic.kinematics import finger_rows

    return finger_rows(hand, np.asarray(theta, dtype=float), (False, False))


@kernel
def link_com_k(P, i, row):
    """Finger i's link centres of mass x_u = o_i ± h_u l̂^(u), x_l = o_i ± (ℓ_u l̂^(u) +
    h_l l̂^(l)), m, from its row of :func:`analytic.kinematics.finger_row`."""
    s = 1.0 - 2.0 * i
    ox = -s * P[jit.P_HALF_PALM]
    ku, lu, kl = s * P[jit.P_H_U], P[jit.P_LU], P[jit.P_H_L]
    xu = (ox + ku * row[6], ku * row[7])
    xl = (ox + s * (lu * row[6] + kl * row[8]), s * (lu * row[7] + kl * row[9]))
    return xu[0], xu[1], xl[0], xl[1]


@kernel
def potential_k(P, i, row, gx, gy):
    """U_i = −g·(m_u x_u + m_l x_l), J (the paper's U_i with g, E2)."""
    xux, xuy, xlx, xly = link_com_k(P, i, row)
    mu, ml = P[jit.P_M_U], P[jit.P_M_L]
    return -((mu * xux + ml * xlx) * gx + (mu * xuy + ml * xly) * gy)


def potential(hand: Hand, theta, g) -> np.ndarray:
    """U_i of :func:`potential_k`, J, per finger.  θ: (2,)."""
    rows = _rows(hand, theta)
    gx, gy = (float(x) for x in g)
    return np.array([potential_k(hand.packed, i, rows[i], gx, gy) for i in (0, 1)])


def kinetic(hand: Hand, theta, dtheta) -> np.ndarray:
    """T_i = ½ M(θ_i) θ̇_i², J, per finger."""
    return 0.5 * mass(hand, theta) * np.asarray(dtheta) ** 2


@kernel
def hand_energy_k(P, G, dth0, dth1):
    """Σ_i T_i + U_i of both fingers at the geometry G's θ and θ̇ = (dth0, dth1), J."""
    gx, gy = P[jit.P_G], P[jit.P_G + 1]
    total, dths = 0.0, (dth0, dth1)
    for i in range(2):
        T = 0.5 * mass_k(P, G[_ZETA + i]) * dths[i] ** 2
        total += T + potential_k(P, i, G[_ROWS + i * ROW : _ROWS + (i + 1) * ROW], gx, gy)
    return total


class HandDynamics(NamedTuple):
    """τ = Mc θ̈ + Cc + Nc (eq. (48)) for one mode, with its finger parts.

    Attributes:
        Mc: (2, 2) 𝓜, kg m².
        Cc: (2,) 𝒞, N m.
        Nc: (2,) 𝒩, N m.
        M, C, N: (2,) per-finger M(θ_i), C(θ_i), N(θ_i) of (45).
        J: (2, 2) rows J_i, m/rad.
        buf: the compiled code's :data:`HDYN` block the arrays are views of.
    """

    Mc: np.ndarray
    Cc: np.ndarray
    Nc: np.ndarray
    M: np.ndarray
    C: np.ndarray
    N: np.ndarray
    J: np.ndarray
    buf: np.ndarray

    @classmethod
    def view(cls, buf: np.ndarray) -> HandDynamics:
        """The dynamics held in ``buf`` (a :data:`HDYN` block)."""
        return cls(*(HDYN.view(buf, k) for k in HDYN.offset), buf)

    def torque(self, ddtheta) -> np.ndarray:
        """τ for joint accelerations θ̈, eq. (48), N m."""
        return self.Mc @ np.asarray(ddtheta, dtype=float) + self.Cc + self.Nc

    def acceleration(self, tau) -> np.ndarray:
        """θ̈ = 𝓜⁻¹(τ − 𝒞 − 𝒩): the forward dynamics of (48), rad/s²."""
        return np.linalg.solve(self.Mc, np.asarray(tau, dtype=float) - self.Cc - self.Nc)


#: Hand dynamics in the compiled code: the fields of :class:`HandDynamics`.
HDYN = jit.Layout(Mc=(2, 2), Cc=2, Nc=2, M=2, C=2, N=2, J=(2, 2))
_MC, _CC, _NC, _M, _C, _N, _J = (HDYN.offset[k] for k in HDYN.offset)
_ROWS, _ZETA = GEOM.offset["rows"], GEOM.offset["zeta"]
_FB, _FS, _FT = FMAP.offset["B"], FMAP.offset["s"], FMAP.offset["t"]
_FU, _FUS, _FUT = FMAP.offset["ub"], FMAP.offset["us"], FMAP.offset["ut"]


@kernel
def hand_kernel(P, G, F, dth0, dth1, H):
    """𝓜, 𝒞, 𝒩 of eqs. (46)–(49) for the force map F (:data:`analytic.contact.FMAP`)
    at the geometry G and θ̇ = (dth0, dth1), into H (:data:`HDYN`)."""
    gx, gy = P[jit.P_G], P[jit.P_G + 1]
    dth = (dth0, dth1)
    for k in range(2):
        th = G[_ZETA + k]
        M, C = mass_k(P, th), coriolis_k(P, th)
        N = gravity_torque_k(P, G[_ROWS + k * ROW : _ROWS + (k + 1) * ROW], gx, gy)
        jx, jy = jacobian_row(G, k)
        H[_M + k], H[_C + k], H[_N + k], H[_J + 2 * k], H[_J + 2 * k + 1] = M, C, N, jx, jy
        b = _FB + 4 * k
        H[_MC + 2 * k] = jx * F[b] + jy * F[b + 2]  # row k of 𝓜: J_kᵀ B_k
        H[_MC + 2 * k + 1] = jx * F[b + 1] + jy * F[b + 3]
        H[_MC + 3 * k] += M
        H[_CC + k] = C * dth[k] ** 2 + (jx * F[_FS + 2 * k] + jy * F[_FS + 2 * k + 1])
        H[_NC + k] = N + (jx * F[_FT + 2 * k] + jy * F[_FT + 2 * k + 1])
        # A flush edge's force acts at its centre of pressure d_k + u_k/f_km, whose
        # J differs from the reference vertex's by (u_k/f_km) η_k m̂_k: + η_k u_k.
        eta = G[_ROWS + k * ROW + 1]
        H[_MC + 2 * k] += eta * F[_FU + 2 * k]
        H[_MC + 2 * k + 1] += eta * F[_FU + 2 * k + 1]
        H[_CC + k] += eta * F[_FUS + k]
        H[_NC + k] += eta * F[_FUT + k]


def hand_dynamics(hand: Hand, g, geom: Geometry, fmap: ForceMap, dtheta) -> HandDynamics:
    """𝓜, 𝒞, 𝒩 of eqs. (46)–(49) for the mode of ``fmap`` (:func:`hand_kernel`)."""
    P = hand.packed.copy()
    P[jit.P_G : jit.P_G + 2] = np.asarray(g, dtype=float)
    H = np.empty(HDYN.size)
    dth = np.asarray(dtheta, dtype=float)
    hand_kernel(P, geom.buf, fmap.buf, float(dth[0]), float(dth[1]), H)
    return HandDynamics.view(H)
