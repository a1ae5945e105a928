"""The analytic hybrid simulator (issue 3): every guard and reset map on a constructed
run, the initial-mode selection, the energy balance, forward dynamics, and the
handling of grazing crossings and Zeno-like switching.

Every run here is short (≤ 1 s of simulated time, ≲ 1.5 s of computing) and fully
determined by its parameters: nothing is random.  Each constructed case says in a comment
how it was found.  Most were found by a seeded random search over tasks (c_0, c_d,
ψ_0, ψ_d drawn around the paper's workspace, μ ∈ {0.05 … 1}) on the systems of
``tests/conftest.py``, keeping short runs whose first event is the one wanted; the
task is then written out here in full.
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
import pytest

import analytic.simulate as simulate_module
from analytic import Disk, Hand, Hypothesis, Link, System
from analytic import tolerances as tol
from analytic.consistency import InitialModeError, check_consistency, select_initial_mode
from analytic.contact import Mode
from analytic.control import PDDriver, TorqueDriver
from analytic.errors import SingularConfigurationError
from analytic.geometry import check_validity, contact_geometry, object_velocity
from analytic.guards import guards
from analytic.hybrid import HybridMode, evaluate
from analytic.impacts import impact
from analytic.kinematics import finger_joint, frames
from analytic.planning import gain_search, plan, run_task
from analytic.resets import resolve
from analytic.simulate import SimOptions, simulate
from analytic.state import DPSI, DZETA, PSI, STATE, THETA, ZETA
from analytic.system import Task
from analytic.tabulate import recorded_torque, trajectory
from compare.run import scenario
from conftest import SYSTEMS

SLIP_TOL = SimOptions().slip_tol

#: Energy balance W − ΔE − D − (impact losses) = 0, relative to the sizes of its terms
#: (max |W| + |D| + impact losses + |E|, see _energy_scale).  Error source: W and D are
#: integrated along with the state at rtol = 1e-10, so each step is good to ~1e-10 of
#: these sizes; the errors of the 10–500 steps of a run partly cancel, and sampling
#: the dense output between step ends (DOP853's interpolant) adds ~rtol.  Measured:
#: 1.3e-13 J of 0.34 J on paper-disk (4e-13); at most 7e-11 on the runs below (the
#: gravity-free contact-loss run, whose stored energy is small).
ENERGY_RTOL = 1e-9

#: Forward dynamics from the recorded τ(t) against the θ-driven run.  Error source:
#: both runs integrate at rtol 1e-10; τ(t) is read from the θ-run's dense output
#: (DOP853 interpolant, error ~rtol), so 𝓜⁻¹(τ − 𝒞 − 𝒩) differs from the PD θ̈ by
#: ~1e-10 relative, integrated twice over 0.93 s.  ψ is driven by θ through the
#: contact forces and is ~10x more sensitive.  Measured 3e-10 rad (θ), 4e-9 rad (ψ),
#: 1e-10 s (event time); tolerances leave a factor ~30.
FORWARD_THETA = 1e-8  # rad
FORWARD_PSI = 1e-7  # rad
FORWARD_EVENT_TIME = 1e-6  # s


# --------------------------------------------------------------------------- helpers


def _segment_around(res, k):
    """(mode, state) just before and just after event k (segment k ends at event k)."""
    ev = res.events[k]
    before = res.segments[k]
    assert before.t1 == ev.t
    y_before = before.sol(ev.t)[STATE]
    if k + 1 < len(res.segments):
        after = res.segments[k + 1]
        return before.mode, y_before, after.mode, after.sol(ev.t)[STATE]
    return before.mode, y_before, None, None


def _guard(system, mode, name):
    return next(g for g in guards(system, mode) if g.name == name)


def _energy_scale(cols):
    """|W| + |D| + impact losses + |E| (J): the sizes of the terms of the balance."""
    return sum(np.abs(cols[k]).max() for k in ("work", "dissipation", "impact_loss", "energy"))


@functools.cache
def paper_disk():
    """The θ-driven paper-disk run of §VII: (scenario, plan, result)."""
    scn = scenario.load("paper-disk")
    p, res = run_task(scn.system, scn.task)
    return scn, p, res


@functools.cache
def contact_loss_run():
    # Paper-disk without gravity: only the object's inertia presses it onto the
    # fingers, and f_1m falls to zero soon after they start to decelerate (θ̇ peaks at
    # t = 1/6 s for k_p = 36, k_v = 12); found by trying it.
    scn = scenario.load("paper-disk")
    system = dataclasses.replace(scn.system, gravity=(0.0, 0.0))
    return (system, *run_task(system, scn.task))


@functools.cache
def surface_end_run():
    # The paper-disk run backwards (from its goal to its start) moves both contacts
    # outwards, d_2: 0.054 → 0.094 m (found by running it); a 0.09 m lower contact
    # surface ends before that.  The goal is not reachable by IK on the short surface,
    # so the θ-driven run is set up from the long-surface plan.
    scn = scenario.load("paper-disk")
    p = plan(scn.system, scn.task)
    hand = dataclasses.replace(scn.system.hand, contact_length_l=0.09)
    system = dataclasses.replace(scn.system, hand=hand)
    y0 = np.array([*p.goal.theta, 0.0, 0.0, scn.task.psid, 0.0])
    res = simulate(system, PDDriver(p.start.theta, 36.0, 12.0), y0, (0.0, 0.93), hyp=p.goal.hyp)
    return system, res


#: Straight fingers: β = 0 and ε ≈ 0 make the lower link continue the upper one, so a
#: contact can cross j_i without a jump of c.  A wide palm (0.12 m) lets a 0.05 m disk
#: sit between the fingers; θ_0 = (1.0, 1.5) was found by a grid search over θ for a
#: contact near the end of finger 1's upper link (d_1 = 0.0638 of 0.065 m) and one
#: mid-way on finger 2's lower link (d_2 = 0.029 m).
STRAIGHT_HAND = Hand(beta=0.0, epsilon=1e-9, palm_width=0.12)
STRAIGHT_THETA0 = np.array([1.0, 1.5])
STRAIGHT_HYP = Hypothesis((Link.UPPER, Link.LOWER))


@functools.cache
def straight_run(mu, dtheta, t_end, zeno_window=None):
    """Straight fingers driven from θ_0 towards θ_0 + dθ: opening them (dθ < 0) lets
    the disk sink, so contact 1 slides down over j_1 onto the lower link; closing
    them (dθ > 0) squeezes it up, so contact 2 passes j_2 onto the upper link."""
    system = System(hand=STRAIGHT_HAND, obj=Disk(radius=0.05, density=40.0), mu=mu)
    y0 = np.array([*STRAIGHT_THETA0, 0.0, 0.0, 0.0, 0.0])
    driver = PDDriver(STRAIGHT_THETA0 + np.array(dtheta), 36.0, 12.0)
    options = None if zeno_window is None else SimOptions(zeno_window=zeno_window, zeno_events=2)
    res = simulate(system, driver, y0, (0.0, t_end), hyp=STRAIGHT_HYP, options=options)
    return system, res


#: Tasks found by the seeded random search (module docstring), each with the system of
#: tests/conftest.py and the friction μ it was found on, and what its run shows.
FOUND_TASKS = {
    # Concave hexagon, μ = 0.5: a run whose only event is a vertex change at contact 2
    # (vertex 5 → 0 at t = 0.027 s), which then finishes.
    "impact": ("concave_hexagon", 0.5, Task(
        c0=(0.007748374684926035, -0.140907586446697), psi0=0.9234328294495555,
        cd=(0.02776269216292894, -0.13769976875228), psid=0.6097441132907387, duration=0.3,
    )),
    # Pentagon, μ = 0.05: at the first vertex change (0 → 4 at contact 2, t = 0.0242 s)
    # a pivot would reverse the object's rotation relative to the link and send the
    # old vertex straight back (it chattered, 8 impacts in 1e-12 s, before the model
    # had a flush edge): the edge lands flush (test_edge.py).
    "impact-chatter": ("pentagon", 0.05, Task(
        c0=(-0.024127784735332683, -0.13567539648333096), psi0=0.4848353454174099,
        cd=(-0.034088276342842755, -0.1196115350477431), psid=0.9121569952568557, duration=0.03,
    )),
    # Ellipse, μ = 0.05: with little friction contact 2's slip passes through zero at
    # t = 0.065 s and sticking would need more than μ f_m.
    "reverse": ("ellipse", 0.05, Task(
        c0=(0.028195524792967955, -0.11903588486712727), psi0=0.553366228684596,
        cd=(0.005147461541214177, -0.11162649953487724), psid=0.6663695297376364, duration=0.08,
    )),
    # Disk, μ = 0.7: starts <slide-, stick>; contact 2's force reaches the edge of its
    # cone at t = 0.469 s and it starts to slide.
    "slip": ("disk", 0.7, Task(
        c0=(-0.012442719512316264, -0.12160535641645889), psi0=0.7707897422226384,
        cd=(0.005284174397275868, -0.12932377337981965), psid=0.7813285254386562, duration=0.5,
    )),
    # Ellipse, μ = 2: three consistent initial modes
    # (test_initial_mode_several_consistent_with_large_friction).
    "several-initial-modes": ("ellipse", 2.0, Task(
        c0=(0.0038767182927164634, -0.10188671630102356), psi0=0.9621140146139375,
        cd=(0.015229406203286014, -0.12754046119916004), psid=1.019648960042078,
    )),
    # Pentagon, μ = 0.2: contact 2 sticks, then reaches its cone's edge
    # (test_slip_onset_does_not_read_the_vanishing_slip_acceleration).
    "slip-onset": ("pentagon", 0.2, Task(
        c0=(0.013517636284574329, -0.11076803933589632), psi0=0.2642702350003341,
        cd=(0.0093912412112187, -0.08872880899736438), psid=0.5745445871066331, duration=0.16,
    )),
}  # fmt: skip


def found_task(name):
    """(system, task) of ``FOUND_TASKS[name]``."""
    system_name, mu, task = FOUND_TASKS[name]
    return dataclasses.replace(SYSTEMS[system_name], mu=mu), task


@functools.cache
def found_run(name):
    """(system, plan, result) of the θ-driven run of ``FOUND_TASKS[name]``."""
    system, task = found_task(name)
    return (system, *run_task(system, task))


@functools.cache
def singular_run():
    """Lower links driven to parallel with the disk still held.

    Found by construction: on the parallel set θ_1 + θ_2 = (π − 2(α + β))/(1 + ε),
    take θ* with θ_1 − θ_2 = −0.6; the disk's diameter is the distance of the two
    parallel lower links there (0.137 m), so c stays finite as θ → θ*.  With equal
    PD gains from rest, θ(t) − θ* = (θ_0 − θ*) f(t): the approach is a straight line,
    along which c barely moves (2.6 mm).  Its direction (5.598 rad in the θ plane,
    0.1 rad off the parallel set's) was scanned so that both contacts lie on their
    (0.2 m) lower contact surfaces; gravity presses the disk into the narrow wedge
    (f_m ≈ 26 N for a 5.7 N weight) and the run starts <slide−, stick>.
    """
    hand = Hand(contact_length_l=0.2)
    S = (np.pi - 2 * (hand.alpha + hand.beta)) / (1 + hand.epsilon)
    theta_star = np.array([(S - 0.6) / 2, (S + 0.6) / 2])
    lower = Hypothesis((Link.LOWER, Link.LOWER))
    fr = frames(hand, theta_star, lower.links)
    j = finger_joint(hand, theta_star)
    radius = abs((j[1] - j[0]) @ fr.mhat[0]) / 2
    system = System(hand=hand, obj=Disk(radius=radius, density=40.0), mu=0.1)
    ang = 5.598
    theta0 = theta_star + 0.03 * np.array([np.cos(ang), np.sin(ang)])
    y0 = np.array([*theta0, 0.0, 0.0, 0.0, 0.0])
    res = simulate(system, PDDriver(theta_star, 36.0, 12.0), y0, (0.0, 1.0), hyp=lower)
    return system, theta_star, res


@functools.cache
def graze_run(kv):
    """Paper-disk with damping k_v: contact 2's slip dips towards zero near t = 0.32 s.

    Found by bisection on k_v between 12 (min slip_2 = +0.015 m/s) and 16 (contact 2
    sticks): the dip touches zero at k_v ≈ 13.60907.  At k_v = 13.6085 its minimum is
    +5e-6 m/s; at 13.615063425 it crosses zero for 12 ms, all inside one 37 ms
    integrator step — a crossing the step-end sign test alone misses.
    """
    scn = scenario.load("paper-disk")
    task = dataclasses.replace(scn.task, duration=0.45)
    return scn.system, run_task(scn.system, task, kv=kv)[1]


# -------------------------------------------------------------------- initial modes


def test_initial_mode_unique_on_paper_disk():
    """At the paper-disk start exactly one of the eight mode pairs is consistent,
    ⟨slide+, slide−⟩ (both contacts slide, §VII), and the run starts in it."""
    scn, p, res = paper_disk()
    verdicts = res.initial_verdicts
    assert len(verdicts) == 8
    assert [v.modes for v in verdicts if v.ok] == [(Mode.SLIDE_POS, Mode.SLIDE_NEG)]
    assert all(v.reasons for v in verdicts if not v.ok)
    assert res.modes[0].label == "<slide+@lower, slide-@lower>"
    mode, _ = select_initial_mode(scn.system, res.driver, p.start.hyp, 0.0, p.y0, SLIP_TOL)
    assert mode == res.modes[0]


def test_initial_mode_none_with_gravity_up():
    """Gravity pointing up pulls the disk out of the grasp: every mode pair has a
    pulling contact; simulate raises before any flow and lists all eight verdicts."""
    scn = scenario.load("paper-disk")
    system = dataclasses.replace(scn.system, gravity=(0.0, 9.81))
    p = plan(system, scn.task)
    with pytest.raises(InitialModeError) as info:
        run_task(system, scn.task)
    err = info.value
    assert "no consistent initial contact modes at t = 0 s" in str(err)
    assert len(err.verdicts) == 8 and not any(v.ok for v in err.verdicts)
    for v in err.verdicts:
        assert v.text() in str(err)
        assert any("would pull" in r for r in v.reasons)
    with pytest.raises(InitialModeError):
        select_initial_mode(system, PDDriver(p.goal.theta, 36, 12), p.start.hyp, 0, p.y0, SLIP_TOL)


def test_initial_mode_several_consistent_with_large_friction():
    """With μ = 2 three mode pairs can be consistent at rest (rigid-body contact with
    large friction need not have a unique solution); the error lists them.

    Found by a seeded random search over tasks and μ ∈ {0.2, 0.5, 1, 2} on the
    conftest systems (1 hit in 117 plans; paper-disk itself has none for μ ≥ 0.5).
    """
    system, task = found_task("several-initial-modes")
    with pytest.raises(InitialModeError) as info:
        run_task(system, task)
    err = info.value
    good = [v for v in err.verdicts if v.ok]
    assert [v.modes for v in good] == [
        (Mode.SLIDE_NEG, Mode.SLIDE_POS),
        (Mode.STICK, Mode.SLIDE_POS),
        (Mode.SLIDE_NEG, Mode.STICK),
    ]
    assert str(err).startswith("3 consistent initial contact modes")
    for v in good:
        assert f"{v.text()}" in str(err) and v.text().endswith("consistent")


# ----------------------------------------------------------------------- the events


def test_stick_event_paper_disk():
    """F1 sticks at t = 0.490 s (§VII): slip_1 → 0 with the sticking force inside the
    cone; ψ̇ is projected onto the rolling condition (29), and the slip stays zero."""
    scn, _, res = paper_disk()
    system = scn.system
    assert res.status == "finished"
    assert [(e.kind, e.guard, e.contact) for e in res.events] == [("stick", "slip1", 0)]
    ev = res.events[0]
    assert ev.t == pytest.approx(0.4900, abs=1e-4)
    assert ev.before == "<slide+@lower, slide-@lower>"
    assert ev.after == "<stick@lower, slide-@lower>"
    _, y_b, mode_a, y_a = _segment_around(res, 0)
    ins = evaluate(system, res.driver, mode_a, ev.t, y_a)
    assert abs(ins.slip[0]) <= SLIP_TOL
    fl, fm = ins.f_local[0]
    assert fm > 0 and abs(fl) < system.mu * fm
    assert abs(ev.info["dpsi_projection"]) <= 1e-9  # slip was ~0 already: tiny change
    np.testing.assert_array_equal(y_a[:5], y_b[:5])
    cols = trajectory(system, res)
    late = cols["t"] > ev.t
    assert np.all(cols["mode1"][late] == "stick")
    assert np.abs(cols["slip1"][late]).max() <= SLIP_TOL  # rolling kinematics (31)


def test_slip_event_sliding_direction_follows_the_friction_force():
    """Stick → slide at the cone's edge: the new σ is the sign of f_il, the sliding
    forces (f_il = μσ f_im) continue the sticking ones, and the contact then slips the
    way σ says (slip of sign −σ)."""
    system, _, res = found_run("slip")
    assert res.status == "finished"
    assert res.modes[0].label == "<slide-@lower, stick@lower>"
    assert [(e.kind, e.guard, e.contact) for e in res.events] == [("slip", "cone2+", 1)]
    ev = res.events[0]
    assert ev.t == pytest.approx(0.4694, abs=1e-4)
    mode_b, y_b, mode_a, y_a = _segment_around(res, 0)
    stuck = evaluate(system, res.driver, mode_b, ev.t, y_b)
    fl, fm = stuck.f_local[1]
    assert abs(system.mu * fm - fl) <= 1e-9 * fm  # at the edge of the cone
    sigma = np.sign(fl)
    assert mode_a.modes[1].sigma == sigma == 1.0
    assert ev.after == "<slide-@lower, slide+@lower>"
    sliding = evaluate(system, res.driver, mode_a, ev.t, y_a)
    fl2, fm2 = sliding.f_local[1]
    assert fl2 == pytest.approx(system.mu * sigma * fm2, rel=1e-12)
    np.testing.assert_allclose(sliding.f_local, stuck.f_local, rtol=1e-6)
    t1 = ev.t + 0.005
    slip = evaluate(system, res.driver, res.mode_at(t1), t1, res.sol(t1)).slip[1]
    assert -sigma * slip > 1e3 * SLIP_TOL


def test_slip_onset_does_not_read_the_vanishing_slip_acceleration():
    """Regression: at the cone's edge the sticking and sliding forces coincide, so the
    slide mode's slip acceleration is zero up to rounding (here 1e-14 m/s²).  Reading
    the direction from its sign made half of the cone crossings end as "no-mode"
    (96 of 201 in a random search); the onset contact's direction is that of f_il.

    Found by the same random search (pentagon, μ = 0.2): before the fix this run
    stopped at t = 0.1545 s with "would not start sliding that way (slip acceleration
    1.293e-14 m/s²)".
    """
    system, _, res = found_run("slip-onset")
    kinds = [(e.kind, e.guard) for e in res.events]
    assert kinds == [("stick", "slip2"), ("slip", "cone2+")]
    ev = res.events[1]
    mode_b, y_b, mode_a, _ = _segment_around(res, 1)
    new = mode_b.replace(1, Mode.SLIDE_POS)
    plain = check_consistency(system, res.driver, new, ev.t, y_b, SLIP_TOL)
    acc = plain.slip_accel[1]
    force = np.abs(plain.f_local).max()
    assert abs(acc) <= 1e-9 * force / system.obj.m  # zero up to rounding
    assert check_consistency(system, res.driver, new, ev.t, y_b, SLIP_TOL, onset=1).ok
    assert mode_a == new


def test_reverse_event_when_sticking_needs_more_than_mu():
    """Slide → opposite slide: slip_2 reaches zero, sticking would put the force
    outside the (narrow, μ = 0.05) cone, so the contact slides back the other way."""
    system, _, res = found_run("reverse")
    assert res.status == "finished"
    assert [(e.kind, e.guard, e.contact) for e in res.events] == [("reverse", "slip2", 1)]
    ev = res.events[0]
    assert ev.t == pytest.approx(0.0648, abs=1e-4)
    mode_b, y_b, mode_a, y_a = _segment_around(res, 0)
    assert mode_b.modes[1].sliding and mode_a.modes[1] == (
        Mode.SLIDE_NEG if mode_b.modes[1] == Mode.SLIDE_POS else Mode.SLIDE_POS
    )
    assert mode_a.modes[0] == mode_b.modes[0]
    np.testing.assert_array_equal(y_a, y_b)  # no projection for a reversal
    assert abs(evaluate(system, res.driver, mode_b, ev.t, y_b).slip[1]) <= SLIP_TOL
    # Sticking is inconsistent at that state (the candidate the reset tried first).
    stick = mode_b.replace(1, Mode.STICK)
    verdict = check_consistency(system, res.driver, stick, ev.t, y_b, SLIP_TOL)
    assert not verdict.ok and any("outside the cone" in r for r in verdict.reasons)
    # Afterwards it slips the new way, and the reversed slip guard did not re-trigger.
    t1 = ev.t + 0.005
    slip = evaluate(system, res.driver, res.mode_at(t1), t1, res.sol(t1)).slip[1]
    assert -mode_a.modes[1].sigma * slip > 1e3 * SLIP_TOL


def test_contact_loss_stops_the_run_with_the_time():
    """f_1m falling to zero ends the run (status "stopped", no mode after), with the
    time in the message; the table ends at the event."""
    system, _, res = contact_loss_run()
    assert res.status == "stopped" and not res.success
    assert [(e.kind, e.guard, e.contact, e.after) for e in res.events] == [
        ("contact-loss", "normal1", 0, None)
    ]
    ev = res.events[0]
    assert ev.t == pytest.approx(0.1917, abs=1e-4)
    assert res.message.startswith(f"t = {ev.t:.6g} s: ") and "contact lost" in res.message
    mode_b, y_b, _, _ = _segment_around(res, 0)
    f = evaluate(system, res.driver, mode_b, ev.t, y_b).f_local
    assert abs(f[0, 1]) <= 1e-9 * np.abs(f).max()  # f_1m = 0 at the event
    assert res.t[-1] == ev.t


def test_surface_end_stops_the_run_with_the_time():
    """A contact leaving its (0.09 m) contact surface ends the run: the paper's links
    are unbounded lines, ours are not."""
    system, res = surface_end_run()
    assert res.status == "stopped"
    kinds = [(e.kind, e.guard, e.contact) for e in res.events]
    assert kinds[-1] == ("surface-end", "surface2L", 1)
    assert all(k[0] != "surface-end" for k in kinds[:-1])
    ev = res.events[-1]
    assert res.message.startswith(f"t = {ev.t:.6g} s: ")
    assert "end of its contact surface (d_2 = 0.09 m) on the lower link" in res.message
    mode_b, y_b, _, _ = _segment_around(res, len(res.events) - 1)
    d = contact_geometry(system, y_b[ZETA], mode_b.hyp).d
    assert d[1] == pytest.approx(0.09, abs=tol.GEOMETRY)


@pytest.mark.parametrize(
    "dtheta, i, guard, old, new",
    [
        ((-0.1, -0.1), 0, "surface1L", Link.UPPER, Link.LOWER),
        ((0.1, 0.1), 1, "surface20", Link.LOWER, Link.UPPER),
    ],
)
def test_link_transition_over_a_straight_joint(dtheta, i, guard, old, new):
    """With collinear links a contact crosses j_i continuously: the hypothesis changes
    link, c and the state do not, and d jumps from ℓ_u (upper) to 0 (lower) or back.

    Opening the straight fingers (μ = 0.1) the disk sinks and contact 1 slides from
    the upper onto the lower link (t = 0.033 s); closing them squeezes it up and
    contact 2 — sticking by then — rolls from the lower onto the upper link (0.43 s).
    """
    system, res = straight_run(0.1, dtheta, 0.5)
    k = next(n for n, e in enumerate(res.events) if e.kind == "link-transition")
    ev = res.events[k]
    assert (ev.guard, ev.contact) == (guard, i)
    assert all(e.kind in ("stick", "slip", "reverse") for e in res.events[:k])
    mode_b, y_b, mode_a, y_a = _segment_around(res, k)
    assert (mode_b.hyp.links[i], mode_a.hyp.links[i]) == (old, new)
    assert mode_a.modes == mode_b.modes
    assert mode_a.hyp.links[1 - i] == mode_b.hyp.links[1 - i]
    np.testing.assert_array_equal(y_a, y_b)
    g_b = contact_geometry(system, y_b[ZETA], mode_b.hyp)
    g_a = contact_geometry(system, y_a[ZETA], mode_a.hyp)
    np.testing.assert_allclose(g_a.c, g_b.c, atol=tol.GEOMETRY)
    np.testing.assert_allclose(g_a.p, g_b.p, atol=tol.GEOMETRY)
    ends = {Link.UPPER: system.hand.l_u, Link.LOWER: 0.0}
    assert g_b.d[i] == pytest.approx(ends[old], abs=tol.GEOMETRY)
    assert g_a.d[i] == pytest.approx(ends[new], abs=tol.GEOMETRY)
    # The contact moves on along the new link, which is then its link in the table.
    cols = trajectory(system, res)
    later = (cols["t"] > ev.t + 0.01) & (cols["t"] < res.t[-1])
    assert later.any() and np.all(cols[f"link{i + 1}"][later] == new.label)
    assert np.all(cols[f"d{i + 1}"][later] > 0.0)


def test_link_transition_needs_collinear_links():
    """The same state and guard with a bent lower link (β = 0.05): the object would
    touch the lower link at another c, so the run ends at the joint instead."""
    system, res = straight_run(0.1, (-0.1, -0.1), 0.5)
    k = next(n for n, e in enumerate(res.events) if e.kind == "link-transition")
    mode_b, y_b, _, _ = _segment_around(res, k)
    bent = dataclasses.replace(system, hand=dataclasses.replace(system.hand, beta=0.05))
    reset = resolve(
        bent, res.driver, mode_b, _guard(bent, mode_b, "surface1L"), res.events[k].t, y_b, SLIP_TOL
    )
    assert reset.mode is None and reset.event == "surface-end"
    assert "contact 1 reached its joint" in reset.message


def _impulse_residuals(system, g_old, g_new, y_minus, y_plus, normal, tangential=None):
    """Newton and Euler across an impact, from eq. (8) velocities under the old and the
    new vertex: m Δv − Σ impulses (2,), ρ Δψ̇ − Σ (p_k − c) × impulse_k, and a scale."""
    m, rho = system.obj.m, system.obj.rho
    fr, arms = g_new.fr, g_new.gamma_w
    impulses = [normal[k] * fr.mhat[k] for k in (0, 1)]
    if tangential is not None:
        k, tau = tangential
        impulses[k] = impulses[k] + tau * fr.lhat[k]
    dv = object_velocity(g_new, y_plus[DZETA]) - object_velocity(g_old, y_minus[DZETA])
    lin = m * dv - impulses[0] - impulses[1]
    ang = rho * (y_plus[DPSI] - y_minus[DPSI]) - sum(
        arms[k, 0] * impulses[k][1] - arms[k, 1] * impulses[k][0] for k in (0, 1)
    )
    return lin, ang, max(np.abs(impulses).max(), 1e-12)


def test_impact_at_a_vertex_change():
    """An edge of the concave hexagon aligns with finger 2's link: the neighbouring hull
    vertex takes over; θ, θ̇, ψ are kept, ψ̇ jumps, and the energy lost is reported
    (event info, message, result.impact_loss) and is the energy the run loses.

    Contact 1 sticks on through the impact, so rolling (29) fixes ψ̇⁺ and contact 1
    takes a tangential impulse: Newton and Euler across the jump are checked with the
    reported impulses (a regression: the reset used to report the frictionless ψ̇⁺
    and its energy loss while continuing from the rolling ψ̇⁺ — the run's energy
    balance was off by 8.5e-5 J; it is now 2e-13 J).
    """
    system, _, res = found_run("impact")
    assert res.status == "finished"
    assert [(e.kind, e.guard, e.contact) for e in res.events] == [("impact", "vertex2+", 1)]
    ev = res.events[0]
    mode_b, y_b, mode_a, y_a = _segment_around(res, 0)
    hull = list(system.obj.hull)
    k_old, k_new = mode_b.hyp.vertices[1], mode_a.hyp.vertices[1]
    assert k_new == hull[(hull.index(k_old) + 1) % len(hull)]
    assert _guard(system, mode_b, ev.guard).data == k_new
    assert mode_a.hyp.vertices[0] == mode_b.hyp.vertices[0]
    np.testing.assert_array_equal(y_a[:5], y_b[:5])
    assert abs(y_a[DPSI] - y_b[DPSI]) > 0.1  # rad/s
    assert ev.info["psi_dot"] == (y_b[DPSI], y_a[DPSI])
    lost = ev.info["energy_lost"]
    assert np.isfinite(lost) and lost > 0
    assert f"impact loses {lost:.3g} J" in ev.message
    assert res.impact_loss[-1] == lost and res.impact_loss[0] == 0.0

    assert mode_a.modes[0] == Mode.STICK
    assert ev.info["rule"] == "plastic impact, contact 1 sticking (ψ̇⁺ by rolling (29))"
    lam, tau = np.array(ev.info["impulses"]), ev.info["tangential_impulse"]
    assert np.all(lam > 0)  # both contacts push
    assert abs(tau) <= system.mu * lam[0]  # inside the cone (a fact of this case)
    g_old = contact_geometry(system, y_b[ZETA], mode_b.hyp)
    g_new = contact_geometry(system, y_a[ZETA], mode_a.hyp)
    lin, ang, scale = _impulse_residuals(system, g_old, g_new, y_b, y_a, lam, (0, tau))
    assert np.abs(lin).max() <= tol.INDEPENDENT_SOLVE * scale
    assert abs(ang) <= tol.INDEPENDENT_SOLVE * scale * np.abs(g_new.gamma_w).max()
    # The new vertex supports the object (the edge has turned past the link) and
    # keeps doing so: no penetration of the link after the impact.
    for dt in (0.0, 1e-3, 1e-2):
        y, m = res.sol(ev.t + dt), res.mode_at(ev.t + dt)
        v = check_validity(system, contact_geometry(system, y[ZETA], m.hyp))
        assert v.ok, v.problems


def test_impact_rules_exact_and_paper():
    """Both pivot rules on the same pre-impact state, with both contacts sliding (the
    pentagon run's vertex change 0 → 4 at contact 2, taken as a pivot onto the new
    vertex; the run itself lands the edge flush, test_edge.py).

    Exact: a frictionless plastic impact, impulses λ_k m̂_k — checked against Newton
    and Euler directly — both compressive.  Paper (§IV-C): keeps v·l̂_i and applies
    the impulse at the new vertex only; it gives another ψ̇⁺ (here half the exact
    one).  Both keep θ, θ̇, ψ and report a finite energy loss.
    """
    system, _, res = found_run("impact-chatter")
    ev = res.events[0]
    mode_b, y_b, _, _ = _segment_around(res, 0)
    assert all(m.sliding for m in mode_b.modes)
    i, new_vertex = ev.contact, _guard(system, mode_b, ev.guard).data
    pivot = mode_b.replace(i, vertex=new_vertex)
    out = {}
    for variant in ("exact", "paper"):
        sv = dataclasses.replace(system, variant=variant)
        out[variant] = impact(sv, mode_b, pivot, i, y_b)
    exact, paper = out["exact"], out["paper"]
    assert exact.info["rule"] == "frictionless plastic impact"
    assert paper.info["rule"] == "paper §IV-C"
    for r in (exact, paper):
        np.testing.assert_array_equal(r.y[:5], y_b[:5])
        assert r.info["psi_dot"] == (y_b[DPSI], r.y[DPSI])
        assert np.isfinite(r.info["energy_lost"]) and r.info["energy_lost"] > 0
        assert not r.problems
    assert abs(exact.y[DPSI] - paper.y[DPSI]) > 0.05  # rad/s: the rules differ

    lam = np.array(exact.info["impulses"])
    assert np.all(lam > 0)
    g_old = contact_geometry(system, y_b[ZETA], mode_b.hyp)
    g_new = contact_geometry(system, y_b[ZETA], pivot.hyp)
    lin, ang, scale = _impulse_residuals(system, g_old, g_new, y_b, exact.y, lam)
    assert np.abs(lin).max() <= tol.INDEPENDENT_SOLVE * scale
    assert abs(ang) <= tol.INDEPENDENT_SOLVE * scale * np.abs(g_new.gamma_w).max()


def test_singular_links_end_the_run_before_the_solve_fails():
    """Driving the lower links towards parallel: the guard |l̂_1·m̂_2| = 2·SINGULAR_LINKS
    stops the run (status "stopped") before eq. (7) would raise at SINGULAR_LINKS."""
    system, theta_star, res = singular_run()
    assert res.status == "stopped"
    assert [(e.kind, e.guard, e.contact) for e in res.events] == [("singular", "singular", None)]
    ev = res.events[0]
    assert ev.t == pytest.approx(0.365, abs=1e-3)
    assert "parallel" in res.message and res.message.startswith(f"t = {ev.t:.6g} s")
    mode_b, y_b, _, _ = _segment_around(res, 0)
    g = contact_geometry(system, y_b[ZETA], mode_b.hyp)
    assert abs(g.l1m2) == pytest.approx(2 * tol.SINGULAR_LINKS, rel=1e-6)
    assert check_validity(system, g).ok  # the disk is still properly held
    with pytest.raises(SingularConfigurationError):
        contact_geometry(system, [*theta_star, 0.0], mode_b.hyp)


def test_slip_reset_with_no_consistent_mode():
    """resolve() of a slip guard where neither sticking nor the reversed slide is
    consistent (gravity pulls the disk out): no mode, event "no-mode", and the
    message lists both candidates' verdicts."""
    scn = scenario.load("paper-disk")
    system = dataclasses.replace(scn.system, gravity=(0.0, 9.81))
    p = plan(system, scn.task)
    driver = PDDriver(p.goal.theta, scn.task.kp, scn.task.kv)
    mode = HybridMode((Mode.SLIDE_POS, Mode.SLIDE_NEG), p.start.hyp)
    reset = resolve(system, driver, mode, _guard(system, mode, "slip1"), 0.0, p.y0, SLIP_TOL)
    assert reset.mode is None and reset.event == "no-mode"
    assert "slip reached zero and no mode is consistent" in reset.message
    assert "<stick,slide->: " in reset.message and "<slide-,slide->: " in reset.message
    np.testing.assert_array_equal(reset.y, p.y0)


# ------------------------------------------------------------------- energy balance


def _energy_runs():
    return {
        "paper-disk": lambda: (paper_disk()[0].system, paper_disk()[2]),
        "contact-loss": lambda: (contact_loss_run()[0], contact_loss_run()[2]),
        "surface-end": surface_end_run,
        "link-transition": lambda: straight_run(0.1, (-0.1, -0.1), 0.5),
        "impact": lambda: (found_run("impact")[0], found_run("impact")[2]),
        "impact-chatter": lambda: (found_run("impact-chatter")[0], found_run("impact-chatter")[2]),
        "reverse": lambda: (found_run("reverse")[0], found_run("reverse")[2]),
        "slip": lambda: (found_run("slip")[0], found_run("slip")[2]),
        "singular": lambda: (singular_run()[0], singular_run()[2]),
    }


@pytest.mark.parametrize("name", sorted(_energy_runs()))
def test_energy_balance(name):
    """W − ΔE − D − impact losses = 0 over the whole run (see ENERGY_RTOL)."""
    system, res = _energy_runs()[name]()
    cols = trajectory(system, res)
    scale = _energy_scale(cols)
    assert scale > 1e-6  # J: something happens
    assert np.abs(cols["energy_residual"]).max() <= ENERGY_RTOL * scale
    if name.startswith("impact"):
        assert cols["impact_loss"][-1] != 0.0  # the losses are part of the balance


# ----------------------------------------------------------------- forward dynamics


def test_forward_dynamics_reproduces_the_theta_driven_run():
    """τ(t) recorded from the θ-driven paper-disk run drives the forward dynamics (48)
    from the same y0 and initial mode: θ(t), ψ(t) and the events come back."""
    scn, p, res = paper_disk()
    system = scn.system
    fwd = simulate(
        system,
        TorqueDriver(recorded_torque(system, res)),
        p.y0,
        (0.0, scn.task.duration),
        mode=res.modes[0],
    )
    assert fwd.status == "finished"
    assert [(e.kind, e.guard, e.after) for e in fwd.events] == [
        (e.kind, e.guard, e.after) for e in res.events
    ]
    np.testing.assert_allclose(fwd.t_events, res.t_events, atol=FORWARD_EVENT_TIME)
    for t in np.linspace(0.0, scn.task.duration, 94):
        y_f, m_f = fwd.sol(t), fwd.mode_at(t)
        y_d, m_d = res.sol(t), res.mode_at(t)
        assert m_f == m_d or abs(t - res.events[0].t) < FORWARD_EVENT_TIME
        np.testing.assert_allclose(y_f[THETA], y_d[THETA], rtol=0, atol=FORWARD_THETA)
        assert abs(y_f[PSI] - y_d[PSI]) <= FORWARD_PSI
    cols = trajectory(system, fwd)
    assert np.abs(cols["energy_residual"]).max() <= ENERGY_RTOL * _energy_scale(cols)


# ------------------------------------------------------------------- Zeno, grazing


def test_two_quick_events_stop_as_zeno():
    """With SimOptions(zeno_window=0.01, zeno_events=2) two events 5 ms apart (a link
    transition, then a stick) stop the run with status "zeno"; with the default
    window (1 µs) the same run goes on."""
    _, quick = straight_run(0.2, (-0.05, -0.05), 0.06, zeno_window=0.01)
    assert quick.status == "zeno" and not quick.success
    assert [e.kind for e in quick.events] == ["link-transition", "stick"]
    dt = quick.events[1].t - quick.events[0].t
    assert 0.0 < dt < 0.01
    assert "2 events within 0.01 s before t = " in quick.message
    assert "(chattering)" in quick.message
    _, normal = straight_run(0.2, (-0.05, -0.05), 0.06)
    assert normal.status == "finished"
    assert [e.kind for e in normal.events] == ["link-transition", "stick"]


def test_slip_guards_are_direction_aware():
    """Each sliding contact's slip guard fires only when its slip, of sign −σ, returns
    to zero (direction σ).  The paper-disk run starts at rest, slip exactly 0 at both
    contacts, moving away from zero: no event until F1 sticks at 0.49 s.  With
    direction-blind guards the very same start is taken for a crossing at once."""
    scn, p, res = paper_disk()
    for mode in (res.modes[0], res.modes[-1]):
        for g in guards(scn.system, mode):
            if g.kind == "slip":
                assert g.direction == mode.modes[g.contact].sigma
    y0 = evaluate(scn.system, res.driver, res.modes[0], 0.0, p.y0)
    np.testing.assert_array_equal(y0.slip, 0.0)
    assert res.events[0].t > 0.4

    def blind(system, mode):
        return [
            dataclasses.replace(g, direction=0) if g.kind == "slip" else g
            for g in guards(system, mode)
        ]

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(simulate_module, "guards", blind)
        chatter = simulate(
            scn.system, res.driver, p.y0, (0.0, 0.1), hyp=p.start.hyp, options=SimOptions()
        )
    assert chatter.events and chatter.events[0].t < 1e-9
    assert chatter.events[0].guard in ("slip1", "slip2")


@pytest.mark.parametrize("kv", [13.6085, 13.615063425153494])
def test_grazing_slip(kv):
    """A slip dipping towards zero: touching without crossing (k_v = 13.6085, minimum
    +5e-6 m/s) is no event, the contact slides on; crossing for 12 ms inside a single
    integrator step (k_v = 13.615063425) is found at the slip's extremum and resolved
    like the slip guard, at the time a max_step = 2 ms reference run finds.

    Regression: before the extremum check the second run had no event, and contact 2
    slid for 12 ms with friction along its slip (slip_2 down to −5e-5 m/s).
    """
    system, res = graze_run(kv)
    cols = trajectory(system, res)
    sliding = (cols["t"] > 0.05) & (cols["mode2"] == "slide-")
    assert np.all(cols["slip2"][sliding] > -SLIP_TOL)  # never slides the wrong way
    scn = scenario.load("paper-disk")
    ref = run_task(
        system,
        dataclasses.replace(scn.task, duration=0.45),
        kv=kv,
        options=SimOptions(max_step=2e-3),
    )[1]
    assert [(e.kind, e.guard) for e in res.events] == [(e.kind, e.guard) for e in ref.events]
    if kv < 13.609:
        assert res.events == [] and res.status == "finished"
        assert 0.0 < cols["slip2"][cols["t"] > 0.05].min() < 1e-5
        return
    assert [(e.kind, e.guard) for e in res.events] == [("stick", "slip2"), ("slip", "cone2-")]
    assert res.events[0].info.get("grazing") is True
    # The crossing is tangential, so its time is ill-conditioned: 1e-8 s, not 1e-12 s.
    np.testing.assert_allclose(res.t_events, ref.t_events, atol=1e-8)
    assert res.nfev < ref.nfev  # found without small steps


# ----------------------------------------------------------------------- gain search


def test_gain_search_converges_on_paper_disk():
    """Bisection on λ between two bracketing gain pairs meets |ψ(T) − ψ_d| ≤ tol, and a
    rerun with the gains found gives that deviation."""
    scn = scenario.load("paper-disk")
    found = gain_search(scn.system, scn.task, tol=1e-4)
    assert found.status == "converged"
    assert abs(found.deviation) <= 1e-4 and found.iterations >= 1
    assert found.lam is not None and 0.0 < found.lam < 1.0
    assert len(found.history) >= found.iterations + 2
    devs = [h[2] for h in found.history[: len(found.history) - found.iterations]]
    assert min(devs) < 0 < max(devs)  # the bracket
    _, rerun = run_task(scn.system, scn.task, kp=found.kp, kv=found.kv)
    assert rerun.y[PSI, -1] - scn.task.psid == pytest.approx(found.deviation, abs=1e-12)


def test_gain_search_without_a_bracket():
    """Two candidates whose deviations are both negative (measured in the converging
    search: −0.031 and −0.014 rad) cannot bracket ψ_d."""
    scn = scenario.load("paper-disk")
    cands = [(36.0, 12.0), (36.6290510405579, 12.062425690817289)]
    found = gain_search(scn.system, scn.task, candidates=cands, tol=1e-4)
    assert found.status == "no-bracket" and found.lam is None and found.iterations == 0
    assert "all deviations negative over 2 candidates" in found.message
    assert [h[:2] for h in found.history] == cands
    assert all(h[2] < 0 and h[3] == "finished" for h in found.history)
    assert found.deviation == max(h[2] for h in found.history)  # the best tried


def test_impact_event_numbers_have_summary_units():
    """Every number an impact event records (energy lost, impulses, ψ̇ before and
    after) has its unit in the summary's unit map (compare.schema.SUMMARY_UNITS)."""
    from compare import schema
    from compare.run.analytic_run import event_records

    _, _, res = found_run("impact")
    (event,) = event_records(res)
    paths = []
    for key, value in event["info"].items():
        many = isinstance(value, list | tuple)
        items = value if many else [value]
        if all(isinstance(v, int | float) and not isinstance(v, bool) for v in items):
            paths.append(f"analytic.events[].info.{key}" + ("[]" if many else ""))
    assert {"energy_lost", "impulses"} <= {p.split(".")[-1].removesuffix("[]") for p in paths}
    for path in paths:
        assert schema.summary_unit(path), path


def test_distinct_modes_by_identity_in_order_of_first_appearance():
    """hybrid.distinct_modes against a plain dictionary walk over every item: the same
    distinct objects (by identity, not equality: two equal modes stay two) in order of
    first appearance and the same indices, on seeded sequences of runs that come back
    (a run that returns to an earlier mode), single items and the empty sequence."""
    from analytic.hybrid import distinct_modes

    # equal, not identical
    pool = [HybridMode((Mode.STICK, Mode.STICK), Hypothesis()) for _ in range(4)]
    rng = np.random.default_rng(53)
    cases = [[], [pool[0]], [pool[1]] * 5]
    for _ in range(30):
        runs = rng.integers(0, 4, size=rng.integers(1, 9))
        cases.append([pool[j] for j in runs for _ in range(int(rng.integers(1, 6)))])
    for modes in cases:
        first: dict = {}
        for m in modes:
            first.setdefault(id(m), len(first))
        distinct, which = distinct_modes(modes)
        assert [id(m) for m in distinct] == list(first)
        assert which.tolist() == [first[id(m)] for m in modes]
