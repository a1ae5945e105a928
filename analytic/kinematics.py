"""Finger kinematics, paper §II, eqs. (1)–(3), and their θ-derivatives.

Arrays run over the finger axis first: index 0 is finger F_1 (left, at o_1), index 1
is F_2.  The paper's '±' takes its upper sign for F_1: here ``SIDE = (+1, −1)``.

Conventions (checked in tests/test_analytic/test_kinematics.py): ``m̂_i = J l̂_i`` with J the
rotation by +90°, so ``l̂ × m̂ = 1`` for both fingers; with η_i = dφ_i/dθ_i
(1 on the upper link, 1 + ε on the lower),

    ∂l̂_i/∂θ_i = ±η_i m̂_i,     ∂m̂_i/∂θ_i = ∓η_i l̂_i.

The joint (3) is ``j_i = o_i ± ℓ_u l̂_i^(u)``, so ``j_i' = ℓ_u m̂_i^(u)`` and
``j_i'' = ∓ℓ_u l̂_i^(u)``.
"""

from __future__ import annotations

import enum
import math
from typing import NamedTuple

import numpy as np

from analytic import jit
from analytic.jit import kernel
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


def link_axes(phi) -> tuple[np.ndarray, np.ndarray]:
    """Unit vectors l̂_i, m̂_i of eq. (2), as (2, 2) arrays (row i = finger i).

    ``l̂_i = (−cos φ_i, ∓sin φ_i)``, ``m̂_i = (±sin φ_i, −cos φ_i)``; m̂_i points from
    the link towards the object.
    """
    phi = np.asarray(phi, dtype=float)
    side = SIDE.reshape((2,) + (1,) * (phi.ndim - 1))  # finger axis first
    lx, ly, mx, my = axes_from.py_func(np.cos(phi), np.sin(phi), side)
    lhat = np.empty((*phi.shape, 2))
    mhat = np.empty((*phi.shape, 2))
    lhat[..., 0] = lx
    lhat[..., 1] = ly
    mhat[..., 0] = mx
    mhat[..., 1] = my
    return lhat, mhat


@kernel
def axes_from(c, s, side):
    """Eq. (2) from c = cos φ and s = sin φ: ``(l̂_x, l̂_y, m̂_x, m̂_y) =
    (−cos φ, ∓sin φ, ±sin φ, −cos φ)``, m̂ = J l̂; ``side`` is the paper's ± (+1 for
    F_1).  Compiled on floats for :func:`finger_row`; :func:`link_axes` runs the
    same source on arrays (``axes_from.py_func``)."""
    side_s = side * s
    return -c, -side_s, side_s, -c


def link_frames(hand: Hand, theta) -> tuple[np.ndarray, np.ndarray]:
    """l̂ and m̂ of both links of both fingers, (2 fingers, 2 links (upper, lower), 2);
    ``theta`` (2,) or (2, n): then (2, 2, n, 2), one per column."""
    theta = np.asarray(theta, dtype=float)
    phi = np.stack([hand.alpha + theta, hand.alpha + hand.beta + (1.0 + hand.epsilon) * theta], 1)
    return link_axes(phi)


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
    lhat_links: np.ndarray  # (2, 2, 2) l̂ of (finger, link: upper/lower)
    mhat_links: np.ndarray  # (2, 2, 2) m̂ of (finger, link: upper/lower)
    dlhat: np.ndarray  # (2, 2) ∂l̂/∂θ = ±η m̂
    dmhat: np.ndarray  # (2, 2) ∂m̂/∂θ = ∓η l̂
    ddmhat: np.ndarray  # (2, 2) ∂²m̂/∂θ² = −η² m̂
    delta: np.ndarray  # (2, 2) δ_i of eq. (4): o_i or j_i, m
    ddelta: np.ndarray  # (2, 2) δ_i', m/rad
    dddelta: np.ndarray  # (2, 2) δ_i'', m/rad²


#: Floats per finger in a row of :func:`finger_row`.
ROW = 26


def finger_rows(hand: Hand, theta, lower) -> np.ndarray:
    """(2, ROW) the rows of :func:`finger_row` of both fingers at θ (2,), on the lower
    links where ``lower`` (2,) is true."""
    out = np.empty((2, ROW))
    for i in (0, 1):
        finger_row(hand.packed, i, float(theta[i]), bool(lower[i]), out[i])
    return out


@kernel
def finger_row(P, i, th, lower, out):
    """Finger i's link frames and base point at θ_i = th (eqs. (1)–(4)), on its lower
    link if ``lower``, into ``out`` (ROW floats).  Layout: ``[φ, η, l̂(2), m̂(2),
    l̂^(u)(2), l̂^(l)(2), m̂^(u)(2), m̂^(l)(2), l̂'(2), m̂'(2), m̂''(2), δ(2), δ'(2),
    δ''(2)]``, the fields of :class:`Frames` in order.

    δ_i = o_i ± ℓ_u l̂_i^(u) on a lower link (eq. (3)), with δ_i' = ℓ_u m̂_i^(u) and
    δ_i'' = ∓ℓ_u l̂_i^(u); δ_i = o_i, δ_i' = δ_i'' = 0 on an upper link.
    """
    eps, lu_len = P[jit.P_EPS], P[jit.P_LU]
    s = 1.0 - 2.0 * i  # the paper's ±
    pu = P[jit.P_ALPHA] + th  # eq. (1), upper
    pl = pu + P[jit.P_BETA] + eps * th  # eq. (1), lower
    lux, luy, mux, muy = axes_from(math.cos(pu), math.sin(pu), s)  # eq. (2)
    llx, lly, mlx, mly = axes_from(math.cos(pl), math.sin(pl), s)
    ox = -s * P[jit.P_HALF_PALM]
    if lower:
        eta, phi, lx, ly, mx, my = 1.0 + eps, pl, llx, lly, mlx, mly
        k = s * lu_len
        out[20], out[21] = ox + k * lux, k * luy
        out[22], out[23] = lu_len * mux, lu_len * muy
        out[24], out[25] = -k * lux, -k * luy
    else:
        eta, phi, lx, ly, mx, my = 1.0, pu, lux, luy, mux, muy
        out[20], out[21] = ox, 0.0
        out[22], out[23], out[24], out[25] = 0.0, 0.0, 0.0, 0.0
    se, e2 = s * eta, eta * eta
    out[0], out[1], out[2], out[3], out[4], out[5] = phi, eta, lx, ly, mx, my
    out[6], out[7], out[8], out[9] = lux, luy, llx, lly
    out[10], out[11], out[12], out[13] = mux, muy, mlx, mly
    out[14], out[15], out[16], out[17] = se * mx, se * my, -se * lx, -se * ly
    out[18], out[19] = -e2 * mx, -e2 * my


def frames(hand: Hand, theta, lower, rows=None) -> Frames:
    """Link frames and base points for the contact links ``lower`` (eqs. (1)–(4)).

    δ_i = o_i ± ℓ_u l̂_i^(u) on a lower link (eq. (3)), with δ_i' = ℓ_u m̂_i^(u) and
    δ_i'' = ∓ℓ_u l̂_i^(u); δ_i = o_i, δ_i' = δ_i'' = 0 on an upper link.
    """
    a = rows if rows is not None else finger_rows(hand, theta, lower)
    return Frames(
        a[:, 0],
        a[:, 1],
        a[:, 2:4],
        a[:, 4:6],
        a[:, 6:10].reshape(2, 2, 2),
        a[:, 10:14].reshape(2, 2, 2),
        a[:, 14:16],
        a[:, 16:18],
        a[:, 18:20],
        a[:, 20:22],
        a[:, 22:24],
        a[:, 24:26],
    )


def view_box(hand: Hand) -> tuple[np.ndarray, float]:
    """Centre (m) and half extent (m) of a square view holding the palm, the fingers
    opened (θ = 0) and reaching straight from the palm's centre (where a held object
    is), with a 15 % margin: the frame of the exported MJCF's camera and of the
    recording's scene views."""
    reach = hand.l_u + hand.contact_lengths[1]
    o = palm_joints(hand)
    l_all, _ = link_frames(hand, [0.0, 0.0])
    j = finger_joint(hand, [0.0, 0.0])
    tips = j + SIDE[:, None] * hand.contact_lengths[1] * l_all[:, 1]
    down = np.mean(tips - o, axis=0)
    pts = np.vstack([o, j, tips, np.mean(o, axis=0) + reach * down / np.linalg.norm(down)])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    return 0.5 * (lo + hi), 0.5 * 1.15 * float(np.max(hi - lo))
