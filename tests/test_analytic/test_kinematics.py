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


@pytest.mark.parametrize("name", ["paper-disk", "paper-hexagon", "pentagon", "ellipse"])
def test_view_box_holds_the_hand_and_the_object_at_the_start_and_the_goal(name):
    """The recording's and the MJCF camera's frame holds the palm, both fingers and the
    whole object at the scenario's IK start and goal."""
    from analytic.geometry import rotation
    from analytic.ik import solve
    from analytic.kinematics import SIDE, view_box
    from compare.run import scenario

    scn = scenario.load(name)
    hand, obj = scn.system.hand, scn.system.obj
    centre, half = view_box(hand)
    for c, psi in ((scn.task.c0, scn.task.psi0), (scn.task.cd, scn.task.psid)):
        theta = solve(scn.system, c, psi).theta
        j = finger_joint(hand, theta)
        l_all, _ = link_frames(hand, theta)
        tips = j + SIDE[:, None] * hand.contact_lengths[1] * l_all[:, 1]
        outline = obj.outline(256) @ rotation(psi).T + np.asarray(c)
        pts = np.vstack([palm_joints(hand), j, tips, outline])
        assert np.all(np.abs(pts - centre) < half), name


def test_shape_mark_is_the_boundary_point_at_45_degrees():
    """The orientation mark q (figures, recording, MJCF): on a disk r(cos π/4, sin π/4);
    on a polygon a point of its outline at polar angle π/4 to the 0.5° sampling."""
    from analytic.shapes import Disk, Polygon

    r = 0.03
    np.testing.assert_allclose(
        Disk(radius=r, mass=0.1).mark(), r * np.array([1, 1]) / np.sqrt(2), atol=1e-15
    )
    square = Polygon(
        vertices=[(0.02, -0.02), (0.02, 0.02), (-0.02, 0.02), (-0.02, -0.02)], mass=0.1
    )
    q = square.mark()
    assert abs(np.arctan2(q[1], q[0]) - np.pi / 4) <= np.radians(0.5)
    assert np.max(np.abs(q)) == pytest.approx(0.02, abs=1e-12)  # on the boundary
