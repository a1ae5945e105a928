"""Finger kinematics, paper §II, eqs. (1)–(3), and their θ-derivatives.

Arrays run over the finger axis first: index 0 is finger F_1 (left, at o_1), index 1
is F_2.  The paper's '±' takes its upper sign for F_1: here ``SIDE = (+1, −1)``.

Conventions (checked in tests/test_kinematics.py): ``m̂_i = J l̂_i`` with J the
rotation by +90°, so ``l̂ × m̂ = 1`` for both fingers; with η_i = dφ_i/dθ_i
(1 on the upper link, 1 + ε on the lower),

    ∂l̂_i/∂θ_i = ±η_i m̂_i,     ∂m̂_i/∂θ_i = ∓η_i l̂_i.

The joint (3) is ``j_i = o_i ± ℓ_u l̂_i^(u)``, so ``j_i' = ℓ_u m̂_i^(u)`` and
``j_i'' = ∓ℓ_u l̂_i^(u)``.
"""

from __future__ import annotations

import enum
from typing import NamedTuple

import numpy as np

from analytic.params import Hand

#: The paper's '±': +1 for finger F_1, −1 for F_2.
SIDE = np.array([1.0, -1.0])


class Link(enum.IntEnum):
    """Which link of a finger carries the contact (paper eq. (4))."""

    UPPER = 0
    LOWER = 1

    @property
    def label(self) -> str:
        return self.name.lower()


def palm_joints(hand: Hand) -> np.ndarray:
    """(2, 2) palm joints o_1 = (−w/2, 0), o_2 = (w/2, 0): world frame at their midpoint."""
    w = 0.5 * hand.palm_width
    return np.array([[-w, 0.0], [w, 0.0]])


def link_angle(hand: Hand, theta, lower) -> tuple[np.ndarray, np.ndarray]:
    """φ_i of eq. (1) and η_i = dφ_i/dθ_i.

    Args:
        theta: (2,) joint parameters θ_i, rad.
        lower: (2,) bool, True where the link is the lower link L_i.

    Returns:
        phi (2,) rad and eta (2,) (1 on U_i, 1 + ε on L_i).
    """
    theta = np.asarray(theta, dtype=float)
    lower = np.asarray(lower, dtype=bool)
    eps = hand.epsilon
    phi = hand.alpha + theta + np.where(lower, hand.beta + eps * theta, 0.0)
    eta = np.where(lower, 1.0 + eps, 1.0)
    return phi, eta


def link_axes(phi) -> tuple[np.ndarray, np.ndarray]:
    """Unit vectors l̂_i, m̂_i of eq. (2), as (2, 2) arrays (row i = finger i).

    ``l̂_i = (−cos φ_i, ∓sin φ_i)``, ``m̂_i = (±sin φ_i, −cos φ_i)``; m̂_i points from
    the link towards the object.
    """
    c, s = np.cos(phi), np.sin(phi)
    lhat = np.stack([-c, -SIDE * s], axis=-1)
    mhat = np.stack([SIDE * s, -c], axis=-1)
    return lhat, mhat


def finger_joint(hand: Hand, theta) -> np.ndarray:
    """(2, 2) joints j_i of eq. (3): ``o_i + ℓ_u (∓cos(α+θ_i), −sin(α+θ_i))``."""
    a = hand.alpha + np.asarray(theta, dtype=float)
    return palm_joints(hand) + hand.l_u * np.stack([-SIDE * np.cos(a), -np.sin(a)], axis=-1)


class Frames(NamedTuple):
    """Link frames of the contact links and of the base points δ_i, with θ-derivatives.

    All arrays have the finger as first axis; derivatives are with respect to the
    finger's own θ_i (the prime of the paper).
    """

    phi: np.ndarray  # (2,) eq. (1), rad
    eta: np.ndarray  # (2,) dφ/dθ
    lhat: np.ndarray  # (2, 2) eq. (2)
    mhat: np.ndarray  # (2, 2) eq. (2)
    dlhat: np.ndarray  # (2, 2) ∂l̂/∂θ = ±η m̂
    dmhat: np.ndarray  # (2, 2) ∂m̂/∂θ = ∓η l̂
    ddmhat: np.ndarray  # (2, 2) ∂²m̂/∂θ² = −η² m̂
    delta: np.ndarray  # (2, 2) δ_i of eq. (4): o_i or j_i, m
    ddelta: np.ndarray  # (2, 2) δ_i', m/rad
    dddelta: np.ndarray  # (2, 2) δ_i'', m/rad²


def frames(hand: Hand, theta, lower) -> Frames:
    """Link frames and base points for the contact links ``lower`` (eqs. (1)–(4))."""
    theta = np.asarray(theta, dtype=float)
    lower = np.asarray(lower, dtype=bool)
    phi, eta = link_angle(hand, theta, lower)
    lhat, mhat = link_axes(phi)
    lu, mu = link_axes(hand.alpha + theta)  # the upper links
    sel = lower[:, None]
    o = palm_joints(hand)
    delta = np.where(sel, o + SIDE[:, None] * hand.l_u * lu, o)
    ddelta = np.where(sel, hand.l_u * mu, 0.0)
    dddelta = np.where(sel, -SIDE[:, None] * hand.l_u * lu, 0.0)
    s_eta = (SIDE * eta)[:, None]
    return Frames(
        phi,
        eta,
        lhat,
        mhat,
        dlhat=s_eta * mhat,
        dmhat=-s_eta * lhat,
        ddmhat=-(eta**2)[:, None] * mhat,
        delta=delta,
        ddelta=ddelta,
        dddelta=dddelta,
    )
