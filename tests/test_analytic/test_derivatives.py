"""Every analytic derivative of the equations against central finite differences.

Oracle: a central difference ``(f(x + h) − f(x − h)) / 2h`` of the function itself,
which shares nothing with the analytic derivative but the function.  Its error is
truncation ``h² f'''/6`` plus rounding ``eps |f| / h``; with h = FD_STEP = 1e-5 rad
both are ~1e-10 of the function's scale, and the FINITE_DIFFERENCE tier (1e-7)
leaves a margin for the growth of f''' near singular configurations, where it is
further scaled by the condition number 1/|l̂_1·m̂_2| (to the power of the
derivative order plus one: c ∝ 1/(l̂_1·m̂_2), each derivative adds a power).

States: 100 seeded valid states per shape (tests/conftest.py) and 20 near the
singular configuration of eq. (7), |l̂_1·m̂_2| ∈ [1e-3, 0.05].
"""

from __future__ import annotations

import numpy as np
import pytest

from analytic import dynamics
from analytic import tolerances as tol
from analytic.geometry import contact_geometry
from analytic.kinematics import SIDE, finger_joint, frames
from analytic.shapes import SmoothCurve
from conftest import HAND, SYSTEMS, sample_states

H = tol.FD_STEP


def central(f, x, k, h=H):
    """Central difference of f along coordinate k of x."""
    xp, xm = np.array(x, dtype=float), np.array(x, dtype=float)
    xp[k] += h
    xm[k] -= h
    return (f(xp) - f(xm)) / (2 * h)


#: Worst relative error seen per quantity, printed at the end (pytest -s).
WORST: dict[str, float] = {}


@pytest.fixture(scope="module", autouse=True)
def _report_worst():
    yield
    for what, rel in sorted(WORST.items()):
        print(f"FD worst |analytic − FD| / (cond·(|analytic| + scale)): {what:28s} {rel:.2e}")


def assert_fd(analytic, numeric, scale, what, cond=1.0):
    """|analytic − numeric| ≤ FINITE_DIFFERENCE · cond · (|analytic| + scale)."""
    err = np.max(np.abs(analytic - numeric))
    bound = tol.FINITE_DIFFERENCE * cond * (np.max(np.abs(analytic)) + scale)
    key = what.split("_")[0].split(" of")[0]
    WORST[key] = max(WORST.get(key, 0.0), err / (bound / tol.FINITE_DIFFERENCE))
    assert err <= bound, f"{what}: |analytic − FD| = {err:.3e} > {bound:.3e}"


def _states(name):
    system = SYSTEMS[name]
    return [(system, g, dz, 1.0) for g, dz in sample_states(system, 100, seed=11)] + [
        (system, g, dz, 1.0 / abs(g.l1m2)) for g, dz in sample_states(system, 20, 12, True)
    ]


@pytest.mark.parametrize("name", sorted(SYSTEMS))
def test_partials_of_c_r_and_s(name):
    """∂c/∂ζ, ∂²c/∂ζ² (eqs. (8)–(10)), ∂r/∂ζ, ∂²r/∂ζ² and ∂s/∂ζ (after eq. (12))."""
    checked = 0
    for system, geom, _, cond in _states(name):
        hyp = geom.hyp

        def g_at(z):
            return contact_geometry(system, z, hyp)

        scale = system.obj.size
        for k in range(3):
            assert_fd(
                geom.c_z[:, k],
                central(lambda z: g_at(z).c, geom.zeta, k),
                scale,
                f"∂c/∂ζ_{k}",
                cond**2,
            )
            assert_fd(
                geom.c_zz[:, :, k],
                central(lambda z: g_at(z).c_z, geom.zeta, k),
                scale,
                f"∂²c/∂ζ∂ζ_{k}",
                cond**3,
            )
            assert_fd(
                geom.r_z[:, k], central(lambda z: g_at(z).r, geom.zeta, k), scale, f"∂r/∂ζ_{k}"
            )
            assert_fd(
                geom.r_zz[:, :, k],
                central(lambda z: g_at(z).r_z, geom.zeta, k),
                scale,
                f"∂²r/∂ζ∂ζ_{k}",
            )
            if isinstance(system.obj, SmoothCurve):
                period = system.obj.period

                def s_at(z):
                    return g_at(z).sup.s

                sp, sm = np.array(geom.zeta), np.array(geom.zeta)
                sp[k] += H
                sm[k] -= H
                ds = (s_at(sp) - s_at(sm) + 0.5 * period) % period - 0.5 * period
                assert_fd(geom.s_z[:, k], ds / (2 * H), 1.0, f"∂s/∂ζ_{k}")
        checked += 1
    assert checked == 120


@pytest.mark.parametrize("lower", [(False, False), (True, True), (True, False)])
def test_link_frame_derivatives(lower):
    """l̂', m̂', m̂'' and δ', δ'' (eqs. (1)–(4)) against differences in θ."""
    rng = np.random.default_rng(3)
    for _ in range(100):
        theta = rng.uniform(*HAND.theta_range, size=2)
        fr = frames(HAND, theta, lower)
        for i in range(2):  # each finger depends on its own θ_i only

            def f(th, attr, i=i):
                return getattr(frames(HAND, th, lower), attr)[i]

            for attr, dattr, scale in [
                ("lhat", "dlhat", 1.0),
                ("mhat", "dmhat", 1.0),
                ("dmhat", "ddmhat", 1.0),
                ("delta", "ddelta", HAND.l_u),
                ("ddelta", "dddelta", HAND.l_u),
            ]:
                assert_fd(
                    getattr(fr, dattr)[i],
                    central(lambda t: f(t, attr), theta, i),
                    scale,
                    f"{dattr} of finger {i + 1}",
                )


def test_joint_matches_eq3():
    """δ_i of a lower link equals j_i of eq. (3) as printed (∓cos, −sin form)."""
    rng = np.random.default_rng(4)
    for _ in range(100):
        theta = rng.uniform(*HAND.theta_range, size=2)
        fr = frames(HAND, theta, (True, True))
        np.testing.assert_allclose(fr.delta, finger_joint(HAND, theta), rtol=0, atol=1e-15)


def test_finger_jacobian_is_link_point_velocity():
    """J_i (eq. (44)) = ∂/∂θ_i of the link's material point δ_i ± d_i l̂_i, d_i fixed."""
    from analytic.contact import finger_jacobian

    for system, geom, _, _ in _states("ellipse")[:100]:
        lower = geom.hyp.lower
        d = geom.d
        J = finger_jacobian(geom)
        for i in range(2):

            def point(th, i=i):
                fr = frames(system.hand, th, lower)
                return fr.delta[i] + SIDE[i] * d[i] * fr.lhat[i]

            assert_fd(J[i], central(point, geom.zeta[:2], i), system.hand.l_u, f"J_{i + 1}")


def test_dM_dtheta_is_2C_and_N_is_dU_dtheta():
    """C = ½ dM/dθ and N = dU/dθ (eq. (45)); U from the link COM heights, any g."""
    rng = np.random.default_rng(5)
    for _ in range(100):
        theta = rng.uniform(*HAND.theta_range, size=2)
        g = rng.normal(size=2) * 9.81
        M_scale = dynamics.mass(HAND, 0.0)
        assert_fd(
            2 * dynamics.coriolis(HAND, theta),
            np.array([central(lambda t: dynamics.mass(HAND, t), theta, i)[i] for i in range(2)]),
            M_scale,
            "dM/dθ = 2C",
        )
        dU = np.array(
            [central(lambda t: dynamics.potential(HAND, t, g), theta, i)[i] for i in range(2)]
        )
        assert_fd(dynamics.gravity_torque(HAND, theta, g), dU, 0.01, "N = dU/dθ")


def test_the_check_rejects_a_wrong_derivative():
    """The finite-difference oracle is able to fail: drop one term of ∂²c/∂ψ²."""
    system = SYSTEMS["ellipse"]
    geom, _ = sample_states(system, 1, seed=13)[0]
    wrong = geom.c_zz.copy()
    wrong[:, 2, 2] = 0.0  # as if r_ψψ = h'' were forgotten
    fd = central(lambda z: contact_geometry(system, z, geom.hyp).c_z, geom.zeta, 2)
    with pytest.raises(AssertionError, match="∂²c"):
        assert_fd(wrong[:, :, 2], fd, system.obj.size, "∂²c wrong")
