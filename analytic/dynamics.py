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
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from analytic.contact import ForceMap, finger_jacobian
from analytic.geometry import Geometry
from analytic.kinematics import SIDE, link_frames, palm_joints
from analytic.params import Hand


def mass(hand: Hand, theta) -> np.ndarray:
    """M(θ_i) of eq. (45), corrected (E1), kg m² — per finger (same function)."""
    e1 = 1.0 + hand.epsilon
    return (
        hand.rho_u
        + hand.rho_l * e1**2
        + hand.m_u * hand.h_u**2
        + hand.m_l
        * (
            hand.l_u**2
            + e1**2 * hand.h_l**2
            + 2.0 * e1 * hand.l_u * hand.h_l * np.cos(hand.epsilon * np.asarray(theta) + hand.beta)
        )
    )


def coriolis(hand: Hand, theta) -> np.ndarray:
    """C(θ_i) of eq. (45) = ½ dM/dθ, kg m²/rad (the printed form is right)."""
    eps = hand.epsilon
    return (
        -eps
        * (1.0 + eps)
        * hand.m_l
        * hand.h_l
        * hand.l_u
        * np.sin(eps * np.asarray(theta) + hand.beta)
    )


def gravity_torque(hand: Hand, theta, g, mhat_links=None) -> np.ndarray:
    """N(θ_i) = dU_i/dθ_i (eq. (45), corrected, E2), N m, per finger.  θ: (2,).

    ``mhat_links`` (from :func:`analytic.kinematics.link_frames`) saves recomputing them.
    """
    if mhat_links is None:
        mhat_links = link_frames(hand, theta)[1]
    mg = mhat_links @ np.asarray(g, dtype=float)  # (finger, link)
    return -(hand.m_u * hand.h_u + hand.m_l * hand.l_u) * mg[:, 0] - (
        (1.0 + hand.epsilon) * hand.m_l * hand.h_l * mg[:, 1]
    )


def link_com(hand: Hand, theta) -> tuple[np.ndarray, np.ndarray]:
    """(2, 2) centres of mass of the upper and of the lower links, m.  θ: (2,)."""
    l_all, _ = link_frames(hand, theta)
    lu, ll = l_all[:, 0], l_all[:, 1]
    o = palm_joints(hand)
    s = SIDE[:, None]
    return o + s * hand.h_u * lu, o + s * (hand.l_u * lu + hand.h_l * ll)


def potential(hand: Hand, theta, g) -> np.ndarray:
    """U_i = −g·(m_u x_u + m_l x_l), J, per finger (the paper's U_i with g, E2)."""
    xu, xl = link_com(hand, theta)
    g = np.asarray(g, dtype=float)
    return -(hand.m_u * xu + hand.m_l * xl) @ g


def kinetic(hand: Hand, theta, dtheta) -> np.ndarray:
    """T_i = ½ M(θ_i) θ̇_i², J, per finger."""
    return 0.5 * mass(hand, theta) * np.asarray(dtheta) ** 2


class HandDynamics(NamedTuple):
    """τ = Mc θ̈ + Cc + Nc (eq. (48)) for one mode, with its finger parts.

    Attributes:
        Mc: (2, 2) 𝓜, kg m².
        Cc: (2,) 𝒞, N m.
        Nc: (2,) 𝒩, N m.
        M, C, N: (2,) per-finger M(θ_i), C(θ_i), N(θ_i) of (45).
        J: (2, 2) rows J_i, m/rad.
    """

    Mc: np.ndarray
    Cc: np.ndarray
    Nc: np.ndarray
    M: np.ndarray
    C: np.ndarray
    N: np.ndarray
    J: np.ndarray

    def torque(self, ddtheta) -> np.ndarray:
        """τ for joint accelerations θ̈, eq. (48), N m."""
        return self.Mc @ np.asarray(ddtheta, dtype=float) + self.Cc + self.Nc

    def acceleration(self, tau) -> np.ndarray:
        """θ̈ = 𝓜⁻¹(τ − 𝒞 − 𝒩): the forward dynamics of (48), rad/s²."""
        return np.linalg.solve(self.Mc, np.asarray(tau, dtype=float) - self.Cc - self.Nc)


def hand_dynamics(hand: Hand, g, geom: Geometry, fmap: ForceMap, dtheta) -> HandDynamics:
    """𝓜, 𝒞, 𝒩 of eqs. (46)–(49) for the mode of ``fmap``."""
    theta = geom.zeta[:2]
    dtheta = np.asarray(dtheta, dtype=float)
    M, C = mass(hand, theta), coriolis(hand, theta)
    N = gravity_torque(hand, theta, g, geom.fr.mhat_links)
    J = finger_jacobian(geom)
    Mc = np.einsum("ki,kij->kj", J, fmap.B)  # rows J_kᵀ B_k
    Mc[(0, 1), (0, 1)] += M
    Cc = C * dtheta**2 + np.einsum("ki,ki->k", J, fmap.s)
    Nc = N + np.einsum("ki,ki->k", J, fmap.t)
    return HandDynamics(Mc, Cc, Nc, M, C, N, J)
