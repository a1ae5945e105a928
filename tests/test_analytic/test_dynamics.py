"""Finger and hand dynamics (paper §V) against checks that do not share their derivation.

- M(θ) against the kinetic energy summed over the links from their centre-of-mass
  velocities (finite differences of the COM positions) and angular rates (E1).
- A contact-free finger with τ = 0 conserves T + U (integrated with DOP853); the
  paper's printed M, which has ε where (1+ε) belongs, does not — the check can fail.
- M > 0 over the whole joint range.
- The instantaneous power balance of fingers + object with the contact forces of
  eqs. (23)/(41): τ·θ̇ = d(T+U)/dt of everything + the friction dissipation.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from analytic import dynamics
from analytic import tolerances as tol
from analytic.contact import Mode, contact_velocity, force_map, rolling_rate
from analytic.dynamics import hand_dynamics
from conftest import HAND, SYSTEMS, sample_states

#: Relative energy drift allowed over 1 s of contact-free motion.  Error source:
#: DOP853 at rtol = atol = 1e-12 accumulates ~1e-11 over the ~20 oscillation-free
#: seconds-scale steps; 1e-9 leaves a margin and is 6 orders below the drift of the
#: paper's printed M (measured ~1e-2, see test_printed_mass_does_not_conserve_energy).
ENERGY_DRIFT = 1e-9


def _energy_scale(hand):
    return (hand.m_u + hand.m_l) * 9.81 * (hand.l_u + hand.l_l)


def _link_kinetic_energy(hand, theta, dtheta, h=tol.FD_STEP):
    """½ Σ (m |ẋ_com|² + ρ ω²) with ẋ_com by central differences of link_com."""
    xu_p, xl_p = dynamics.link_com(hand, theta + h * dtheta)
    xu_m, xl_m = dynamics.link_com(hand, theta - h * dtheta)
    vu, vl = (xu_p - xu_m) / (2 * h), (xl_p - xl_m) / (2 * h)
    return 0.5 * (
        hand.m_u * np.sum(vu**2, axis=1)
        + hand.m_l * np.sum(vl**2, axis=1)
        + hand.rho_u * dtheta**2
        + hand.rho_l * ((1 + hand.epsilon) * dtheta) ** 2
    )


@pytest.mark.parametrize("epsilon", [9 / 28, 1 / 3, 1.0])
def test_mass_equals_link_kinetic_energy(epsilon):
    """½ M θ̇² (corrected (45)) = Σ_links ½(m v² + ρ ω²); FD tier relative."""
    hand = dataclasses.replace(HAND, epsilon=epsilon)
    rng = np.random.default_rng(21)
    for _ in range(100):
        theta = rng.uniform(*hand.theta_range, size=2)
        dtheta = rng.normal(size=2)
        T = dynamics.kinetic(hand, theta, dtheta)
        np.testing.assert_allclose(
            T, _link_kinetic_energy(hand, theta, dtheta), rtol=tol.FINITE_DIFFERENCE
        )


def _printed_mass(hand, theta):
    """M(θ) exactly as printed in (45): ε where (1+ε) belongs (erratum E1)."""
    eps = hand.epsilon
    return (
        hand.rho_u
        + hand.rho_l * (1 + eps) ** 2
        + hand.m_u * hand.h_u**2
        + hand.m_l
        * (
            hand.l_u**2
            + eps**2 * hand.h_l**2
            + 2 * eps * hand.h_l * hand.l_u * np.cos(eps * theta + hand.beta)
        )
    )


def _free_finger_drift(hand, mass, g=(0.0, -9.81)):
    """Max |E(t) − E(0)| / scale over 1 s of τ = 0, no contact, both fingers."""
    g = np.array(g)

    def rhs(_, y):
        th, om = y[:2], y[2:]
        acc = -(dynamics.coriolis(hand, th) * om**2 + dynamics.gravity_torque(hand, th, g))
        return np.concatenate([om, acc / mass(hand, th)])

    y0 = np.array([0.4, 0.9, 2.0, -1.5])
    sol = solve_ivp(rhs, (0.0, 1.0), y0, method="DOP853", rtol=1e-12, atol=1e-12, dense_output=True)
    assert sol.success
    t = np.linspace(0.0, 1.0, 401)
    y = sol.sol(t)
    E = np.array(
        [
            np.sum(
                0.5 * mass(hand, y[:2, k]) * y[2:, k] ** 2 + dynamics.potential(hand, y[:2, k], g)
            )
            for k in range(t.size)
        ]
    )
    return np.max(np.abs(E - E[0])) / _energy_scale(hand)


def test_contact_free_finger_conserves_energy():
    """τ = 0, no contact: T + U constant to ENERGY_DRIFT over 1 s (eq. (45))."""
    drift = _free_finger_drift(HAND, dynamics.mass)
    print(f"contact-free energy drift over 1 s: {drift:.2e} (relative to (m_u+m_l) g ℓ)")
    assert drift < ENERGY_DRIFT


def test_printed_mass_does_not_conserve_energy():
    """With the printed M of (45) and the (right) C, energy drifts: the check can fail."""
    drift = _free_finger_drift(HAND, _printed_mass)
    print(f"energy drift with the printed M: {drift:.2e}")
    assert drift > 1e3 * ENERGY_DRIFT


def test_mass_positive_over_joint_range():
    """M(θ) > 0 on the whole joint range, and above its analytic lower bound."""
    theta = np.linspace(*HAND.theta_range, 10001)
    M = dynamics.mass(HAND, theta)
    e1 = 1 + HAND.epsilon
    bound = (
        HAND.rho_u
        + HAND.rho_l * e1**2
        + HAND.m_u * HAND.h_u**2
        + HAND.m_l * (HAND.l_u - e1 * HAND.h_l) ** 2
    )  # cos = −1
    assert np.all(M >= bound * (1 - tol.MACHINE)) and bound > 0


MODE_PAIRS = [
    (Mode.SLIDE_POS, Mode.SLIDE_POS),
    (Mode.SLIDE_NEG, Mode.SLIDE_POS),
    (Mode.STICK, Mode.SLIDE_NEG),
    (Mode.SLIDE_POS, Mode.STICK),
]


@pytest.mark.parametrize("name", sorted(SYSTEMS))
@pytest.mark.parametrize("modes", MODE_PAIRS, ids=lambda m: f"{m[0].value},{m[1].value}")
def test_instantaneous_power_balance(name, modes):
    """τ·θ̇ = d/dt(T+U)_fingers + d/dt(T+U)_object − Σ f_il · slip_i (exact variant).

    The fingers' energy rate uses M, C, N; the object's uses v̇ and ψ̈ from the force
    map; the dissipation uses the slip of (16)–(17).  None of these is derived from
    the others, so the balance checks the contact forces, the moment arm and the
    assembly of 𝓜, 𝒞, 𝒩 together.  Relative to τ·θ̇'s scale; INDEPENDENT_SOLVE tier.
    """
    system = SYSTEMS[name]
    m, rho, g = system.obj.m, system.obj.rho, system.g
    rng = np.random.default_rng(31)
    for geom, dzeta in sample_states(system, 50, seed=32):
        dzeta = dzeta.copy()
        for i, mode in enumerate(modes):
            if mode == Mode.STICK:
                dzeta[2] = rolling_rate(geom, i)[1] @ dzeta[:2]  # eq. (29)
        ddtheta = rng.normal(size=2) * 10
        fmap = force_map(system, geom, dzeta, modes)
        dyn = hand_dynamics(system.hand, g, geom, fmap, dzeta[:2])
        tau = dyn.torque(ddtheta)
        th_dot = dzeta[:2]
        fingers = np.sum(th_dot * (dyn.M * ddtheta + dyn.C * th_dot**2 + dyn.N))
        v = geom.c_z @ dzeta
        vdot, psidd = fmap.D @ ddtheta + fmap.dv, fmap.e @ ddtheta + fmap.e1
        obj = m * v @ vdot + rho * dzeta[2] * psidd - m * g @ v
        f_l = fmap.local(geom, ddtheta)[:, 0]
        slip = contact_velocity(system, geom, dzeta).slip
        dissipation = -np.sum(f_l * slip)
        residual = tau @ th_dot - fingers - obj - dissipation
        scale = np.sum(np.abs(tau * th_dot)) + abs(fingers) + abs(obj) + abs(dissipation)
        assert abs(residual) <= tol.INDEPENDENT_SOLVE * scale, (
            f"power residual {residual:.3e} W (scale {scale:.3e})"
        )
        for i, mode in enumerate(modes):
            if mode == Mode.STICK:
                assert abs(slip[i]) <= tol.MACHINE * 1e3 * np.linalg.norm(v)


def test_hand_dynamics_assembles_finger_equations():
    """τ_i from (47)/(49) equals (45) with the contact force f_i of the same θ̈."""
    system = SYSTEMS["pentagon"]
    for geom, dzeta in sample_states(system, 20, seed=41):
        for modes in MODE_PAIRS:
            fmap = force_map(system, geom, dzeta, modes)
            dyn = hand_dynamics(system.hand, system.g, geom, fmap, dzeta[:2])
            ddtheta = np.array([3.0, -2.0])
            f = fmap.forces(ddtheta)
            expected = dyn.M * ddtheta + dyn.C * dzeta[:2] ** 2 + dyn.N + np.sum(dyn.J * f, 1)
            np.testing.assert_allclose(dyn.torque(ddtheta), expected, rtol=tol.MACHINE * 100)
            np.testing.assert_allclose(dyn.acceleration(dyn.torque(ddtheta)), ddtheta, rtol=1e-9)


@pytest.mark.parametrize("modes", MODE_PAIRS, ids=lambda m: f"{m[0].value},{m[1].value}")
def test_pd_law_gives_the_error_dynamics(modes):
    """τ of (50) fed to the forward dynamics of (48) leaves θ̈_e + K_v θ̇_e + K_p θ_e = 0
    ((51)/(52)); and with (2, 2) gain matrices the same law holds componentwise."""
    from analytic.control import pd_torque

    system = SYSTEMS["ellipse"]
    rng = np.random.default_rng(61)
    for geom, dzeta in sample_states(system, 30, seed=62):
        dzeta = dzeta.copy()
        for i, mode in enumerate(modes):
            if mode == Mode.STICK:
                dzeta[2] = rolling_rate(geom, i)[1] @ dzeta[:2]
        fmap = force_map(system, geom, dzeta, modes)
        dyn = hand_dynamics(system.hand, system.g, geom, fmap, dzeta[:2])
        theta, dtheta = geom.zeta[:2], dzeta[:2]
        theta_d = theta + rng.normal(size=2) * 0.1
        Kp, Kv = np.diag(rng.uniform(10, 100, 2)), np.diag(rng.uniform(5, 20, 2))
        for kp, kv in ((36.0, 12.0), (Kp, Kv)):
            tau = pd_torque(dyn, theta, dtheta, theta_d, kp, kv)
            ddtheta = dyn.acceleration(tau)
            kp_m = kp * np.eye(2) if np.ndim(kp) == 0 else kp
            kv_m = kv * np.eye(2) if np.ndim(kv) == 0 else kv
            residual = ddtheta + kv_m @ dtheta + kp_m @ (theta - theta_d)
            scale = np.abs(ddtheta).max() + np.abs(kp_m @ (theta - theta_d)).max()
            assert np.abs(residual).max() <= 1e3 * tol.MACHINE * scale
