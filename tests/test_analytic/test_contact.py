"""Contact velocities (16)–(17) and mode rules of §IV, checked against their meaning."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from analytic import tolerances as tol
from analytic.contact import Mode, contact_velocity, force_map
from analytic.geometry import rotation
from conftest import SYSTEMS, sample_states

_J = np.array([[0.0, -1.0], [1.0, 0.0]])


@pytest.mark.parametrize("name", sorted(SYSTEMS))
def test_exact_normal_velocity_vanishes_at_a_maintained_contact(name):
    """With v = c_ζ ζ̇ (eq. (8)) the contact is kept, so (v_o − v_f)·m̂ = 0 exactly (E4).

    The exact object-point velocity v + ψ̇ J(p − c) is also checked against the
    velocity of the material point c + R(ψ)γ_i (fixed γ_i) by a central difference.
    """
    system = SYSTEMS[name]
    for geom, dzeta in sample_states(system, 100, seed=51):
        cv = contact_velocity(system, geom, dzeta)
        scale = np.linalg.norm(cv.v_obj) + np.linalg.norm(cv.v_fin)
        assert np.all(np.abs(cv.normal) <= 1e3 * tol.MACHINE * scale)
        h = tol.FD_STEP
        v = geom.c_z @ dzeta
        gamma = geom.sup.gamma
        for i in range(2):
            xp = geom.c + h * v + rotation(geom.zeta[2] + h * dzeta[2]) @ gamma[i]
            xm = geom.c - h * v + rotation(geom.zeta[2] - h * dzeta[2]) @ gamma[i]
            np.testing.assert_allclose(
                cv.v_obj[i], (xp - xm) / (2 * h), atol=tol.FINITE_DIFFERENCE * (scale + 1)
            )


def test_paper_normal_velocity_differs_off_a_disk():
    """The paper's (17) drops ψ̇(γ_i·t̂_i)m̂_i: zero error for the disk, not the ellipse."""
    for name, should_differ in (("disk", False), ("ellipse", True)):
        system = dataclasses.replace(SYSTEMS[name], variant="paper")
        worst = 0.0
        for geom, dzeta in sample_states(system, 50, seed=52):
            cv = contact_velocity(system, geom, dzeta)
            expected_gap = dzeta[2] * geom.q  # the dropped term, m/s
            np.testing.assert_allclose(cv.normal, -expected_gap, atol=1e-12)
            worst = max(worst, float(np.max(np.abs(cv.normal))))
        assert (worst > 1e-4) == should_differ, f"{name}: max |normal| {worst:.3e} m/s"


def test_slip_sign_convention():
    """σ_i (§IV-A): friction opposes slip; sliding friction dissipates, f_l·slip < 0."""
    system = SYSTEMS["ellipse"]
    checked = 0
    for geom, dzeta in sample_states(system, 100, seed=53):
        slip = contact_velocity(system, geom, dzeta).slip
        modes = tuple(Mode.from_slip(s) for s in slip)
        fmap = force_map(system, geom, dzeta, modes)
        fl_fm = fmap.local(geom, np.zeros(2))
        for i in range(2):
            assert fl_fm[i, 0] == pytest.approx(system.mu * modes[i].sigma * fl_fm[i, 1])
            if fl_fm[i, 1] > 0:  # a pushing contact
                assert fl_fm[i, 0] * slip[i] < 0
                checked += 1
    assert checked > 20


def test_both_sticking_and_open_contacts_are_not_modes():
    system = SYSTEMS["disk"]
    geom, dzeta = sample_states(system, 1, seed=54)[0]
    with pytest.raises(ValueError, match="not a mode"):
        force_map(system, geom, dzeta, (Mode.STICK, Mode.STICK))
    with pytest.raises(ValueError, match="both contacts"):
        force_map(system, geom, dzeta, (Mode.NONE, Mode.SLIDE_POS))


def test_disk_variants_agree_and_c_independent_of_psi():
    """Eq. (42): for a disk ∂c/∂ψ and the ψ-second partials vanish; variants agree."""
    system = SYSTEMS["disk"]
    paper = dataclasses.replace(system, variant="paper")
    for geom, dzeta in sample_states(system, 30, seed=55):
        assert np.all(geom.c_z[:, 2] == 0.0) and np.all(geom.c_zz[:, 2, :] == 0.0)
        for modes in ((Mode.SLIDE_POS, Mode.SLIDE_NEG), (Mode.STICK, Mode.SLIDE_POS)):
            a = force_map(system, geom, dzeta, modes)
            b = force_map(paper, geom, dzeta, modes)
            np.testing.assert_allclose(a.forces([1.0, -1.0]), b.forces([1.0, -1.0]), rtol=1e-14)


def test_contacts_beyond_the_physical_links_are_reported():
    """The paper's links are unbounded: its disk start puts the contacts at d ≈ 0.084 and
    0.095 m, beyond 0.065 m links.  With contact surfaces as long as the links the
    geometry is reported invalid, naming the contact, d and the allowed range."""
    from analytic import Disk, Hand, System
    from analytic.errors import ContactValidityError
    from analytic.geometry import check_validity, contact_geometry, require_valid

    long = SYSTEMS["disk"]
    short = System(hand=Hand(), obj=Disk(radius=0.03, density=40.0), mu=0.2)
    from analytic.ik import solve

    sol = solve(long, [-0.02, -0.13], 0.0)
    geom = contact_geometry(short, [*sol.theta, 0.0], sol.hyp)
    v = check_validity(short, geom)
    assert not v.ok and len(v.problems) == 2
    assert "contact 1 lies off the lower link's contact surface" in v.problems[0]
    assert "allowed [0, 0.065] m" in v.problems[0]
    with pytest.raises(ContactValidityError, match=r"d_2 = 0\.0952"):
        require_valid(short, geom)
    assert check_validity(long, contact_geometry(long, [*sol.theta, 0.0], sol.hyp)).ok


def test_a_polygon_vertex_that_does_not_support_is_reported():
    """A hypothesis vertex that is not the supporting one: the object crosses the link."""
    from analytic.geometry import Hypothesis, check_validity, contact_geometry

    system = SYSTEMS["pentagon"]
    geom, _ = sample_states(system, 1, seed=56)[0]
    k = geom.hyp.vertices
    wrong = Hypothesis(geom.hyp.links, ((k[0] + 2) % 5, k[1]))
    v = check_validity(system, contact_geometry(system, geom.zeta, wrong))
    assert not v.ok and any("is not the supporting vertex" in p for p in v.problems)


def test_parallel_links_are_a_reported_singularity():
    """Eq. (7) divides by l̂_1·m̂_2: parallel lower links raise, carrying the value."""
    from analytic.errors import SingularConfigurationError
    from analytic.geometry import Hypothesis, contact_geometry

    system = SYSTEMS["disk"]
    hand = system.hand
    theta1 = 0.6  # φ_1 + φ_2 = π makes the lower links parallel
    theta2 = (np.pi - 2 * (hand.alpha + hand.beta)) / (1 + hand.epsilon) - theta1
    with pytest.raises(SingularConfigurationError, match=r"eq\. \(7\) is singular") as err:
        contact_geometry(system, [theta1, theta2, 0.0], Hypothesis())
    assert abs(err.value.value) < 1e-12


@pytest.mark.parametrize("name", sorted(SYSTEMS))
def test_slip_acceleration_is_the_rate_of_the_slip(name):
    """d(slip)/dt of (28) against a central difference of the slip along a trajectory
    ζ(t ± h) = ζ ± h ζ̇ + ½h² ζ̈, ζ̇(t ± h) = ζ̇ ± h ζ̈ (error O(h²) from the unknown ζ⃛)."""
    from analytic.contact import slip_acceleration
    from analytic.geometry import contact_geometry

    system = SYSTEMS[name]
    rng = np.random.default_rng(57)
    h = 1e-5
    for geom, dzeta in sample_states(system, 50, seed=58):
        dd = rng.normal(size=3) * 5.0
        acc = slip_acceleration(geom, dzeta, dd[:2], dd[2])

        def slip(sign):
            z = geom.zeta + sign * h * dzeta + 0.5 * h * h * dd
            g = contact_geometry(system, z, geom.hyp)
            return contact_velocity(system, g, dzeta + sign * h * dd).slip

        fd = (slip(+1) - slip(-1)) / (2 * h)
        scale = np.abs(acc).max() + np.abs(dzeta).max() ** 2 * system.obj.size + 1.0
        np.testing.assert_allclose(acc, fd, atol=tol.FINITE_DIFFERENCE * scale)
