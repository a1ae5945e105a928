"""The kinematic conventions of analytic.kinematics (§II, eqs. (1)–(3)), checked by
oracles that do not share their derivation: the cross product, finite differences of
the frames, and the joint from the link geometry."""

from __future__ import annotations

import numpy as np
import pytest

from analytic import tolerances as tol
from analytic.kinematics import finger_joint, frames, link_frames, palm_joints
from analytic.params import Hand

#: Central differences at step H: truncation ~H² (1e-10), rounding ~1e-16/H (1e-11).
H = 1e-5
FD = 1e-8  # rad⁻¹-scaled: both errors above, with margin

RNG = np.random.default_rng(7)
THETAS = RNG.uniform(-0.6, 0.9, size=(20, 2))


@pytest.mark.parametrize("theta", THETAS)
def test_mhat_is_lhat_turned_by_plus_90_degrees(theta):
    lhat, mhat = link_frames(Hand(), theta)
    cross = lhat[..., 0] * mhat[..., 1] - lhat[..., 1] * mhat[..., 0]
    np.testing.assert_allclose(cross, 1.0, atol=tol.MACHINE * 10)
    np.testing.assert_allclose(np.linalg.norm(lhat, axis=-1), 1.0, atol=tol.MACHINE * 10)
    np.testing.assert_allclose(np.sum(lhat * mhat, axis=-1), 0.0, atol=tol.MACHINE * 10)


@pytest.mark.parametrize("lower", [(False, False), (True, True), (False, True)])
@pytest.mark.parametrize("theta", THETAS[:6])
def test_frame_derivatives_match_finite_differences(theta, lower):
    hand = Hand()
    f = frames(hand, theta, lower)
    for i in (0, 1):
        step = np.zeros(2)
        step[i] = H
        up, dn = frames(hand, theta + step, lower), frames(hand, theta - step, lower)
        for name, dname in (
            ("lhat", "dlhat"),
            ("mhat", "dmhat"),
            ("dmhat", "ddmhat"),
            ("delta", "ddelta"),
            ("ddelta", "dddelta"),
            ("phi", "eta"),
        ):
            fd = (getattr(up, name)[i] - getattr(dn, name)[i]) / (2 * H)
            np.testing.assert_allclose(getattr(f, dname)[i], fd, atol=FD, err_msg=f"{dname}[{i}]")


@pytest.mark.parametrize("theta", THETAS[:6])
def test_joint_is_the_end_of_the_upper_link(theta):
    hand = Hand()
    lhat, _ = link_frames(hand, theta)
    side = np.array([1.0, -1.0])[:, None]
    expected = palm_joints(hand) + side * hand.l_u * lhat[:, 0]
    np.testing.assert_allclose(finger_joint(hand, theta), expected, atol=tol.MACHINE * 10)
    # the lower-link base point δ of eq. (4) is that joint
    f = frames(hand, theta, (True, True))
    np.testing.assert_allclose(f.delta, expected, atol=tol.MACHINE * 10)
