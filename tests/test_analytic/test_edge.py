"""The flush-edge contact mode (docs/edge-contact.md): a polygon edge lying on a link.

Each formula is checked by something that does not share its derivation:

- the edge's force map (:func:`analytic.contact.edge_kernel`, solved with moment arms
  and the couple κ u) against Newton and Euler written in world coordinates, with the
  object's acceleration from a finite difference of c(ζ(t)) and the edge's force
  applied at its centre of pressure;
- the hand torques (the η u term of :func:`analytic.dynamics.hand_kernel`) against
  the virtual work of the force at the centre of pressure, its Jacobian by finite
  differences of the link point;
- the landing impact against momentum and angular momentum with the reported
  impulses applied at the edge's two end vertices;
- whole runs against the energy balance W − ΔE − D − impact losses = 0, friction's
  dissipation, the edge staying flush, and one event per landing and per tip.

The runs: a convex pentagon with μ = 0.05 whose edge landing chattered (8 impacts in
1e-12 s, status zeno) before the edge mode existed; a square that lands on an edge,
tips onto a vertex and lands again (tests/data/edge/edge-square-tip.toml); and every
drawn case of tests/data/edge/ for the whole-run checks.
"""

from __future__ import annotations

import dataclasses
import functools
from pathlib import Path

import numpy as np
import pytest

from analytic import Hypothesis, Link
from analytic import tolerances as tol
from analytic.contact import Mode, check_modes
from analytic.dynamics import coriolis, gravity_torque, mass
from analytic.geometry import contact_geometry, object_velocity, rotation
from analytic.guards import guards
from analytic.hybrid import HybridMode, evaluate
from analytic.kinematics import frames
from analytic.planning import gain_search, run_task
from analytic.resets import resolve
from analytic.simulate import SimOptions
from analytic.state import DPSI, DTHETA, DZETA, STATE, ZETA
from analytic.system import Task
from analytic.tabulate import trajectory
from compare.run import scenario
from conftest import SYSTEMS

#: Energy balance, relative to the sizes of its terms: the tier of test_hybrid.py
#: (ENERGY_RTOL there: W and D integrated with the state at rtol 1e-10).  Measured on
#: the runs below: 1.8e-12 (pentagon) and 3e-11 (square).
ENERGY_RTOL = 1e-9

SLIP = SimOptions().slip_tol  # m/s

#: ψ̇ ∓ η_i θ̇_i along a flush segment, relative to ψ̇: RK methods keep a linear
#: invariant exactly, so only the rounding of the 10–500 steps of a segment adds up
#: (measured ≤ 1e-12); an absolute floor of 1e-12 rad/s where ψ̇ passes zero.
INVARIANT = 1e-9

#: N m: a floor of the torque scale, so that a finger at near-zero torque is compared
#: absolutely (the fingers' torques here are 0.01–1 N m).
TORQUE_FLOOR = 1e-3

#: J: a floor of the energy comparison for landings that lose almost nothing (a
#: rocking sequence's limit loses ~1e-8 J; rounding of energies ~0.1 J is ~1e-17 J).
ENERGY_FLOOR = 1e-15

#: Step of the finite differences in time, s.  The second difference of c(ζ(t)) has
#: truncation error h² c''''/12 ≈ 1e-8 · 1e2 m/s⁴ and rounding eps·|c|/h² ≈ 2e-9 m/s²
#: against accelerations of ~0.1–10 m/s²: FINITE_DIFFERENCE (1e-7) of the scale.
H = 1e-4

#: Drawn polygons that land on an edge (tests/data/edge/make_cases.py: the first draw
#: of each kind, nothing tuned).
CASES = sorted((Path(__file__).resolve().parents[1] / "data" / "edge").glob("*.toml"))

#: Pentagon, μ = 0.05: the first vertex change (contact 2, t = 0.0242 s) lays an edge
#: flat on finger 2's lower link (test_hybrid.py's "impact-chatter" task).
PENTAGON_TASK = Task(
    c0=(-0.024127784735332683, -0.13567539648333096), psi0=0.4848353454174099,
    cd=(-0.034088276342842755, -0.1196115350477431), psid=0.9121569952568557, duration=0.03,
)  # fmt: skip


CASES_BY_NAME = {p.stem: p for p in CASES}


@functools.cache
def runs():
    pent = dataclasses.replace(SYSTEMS["pentagon"], mu=0.05)
    square = scenario.load(str(CASES_BY_NAME["edge-square-tip"]))
    return {
        "pentagon": (pent, run_task(pent, PENTAGON_TASK)[1]),
        "square": (square.system, run_task(square.system, square.task)[1]),
    }


def edge_instants(name, n=5):
    """(system, result, [(t, y, mode)]) at n times inside each flush-edge segment."""
    system, res = runs()[name]
    out = []
    for seg in res.segments:
        if any(seg.mode.hyp.flush) and seg.t1 - seg.t0 > 4 * H:
            for t in np.linspace(seg.t0 + 2 * H, seg.t1 - 2 * H, n):
                out.append((float(t), seg.sol(t)[STATE], seg.mode))
    assert out, f"{name}: no flush-edge segment"
    return system, res, out


def cross(a, b):
    return a[0] * b[1] - a[1] * b[0]


def test_each_landing_and_tip_is_one_event():
    """The pentagon lands once and finishes (it used to chatter to 'zeno'); the square
    lands, tips onto a vertex and lands again, one event each, and finishes."""
    _, pent = runs()["pentagon"]
    assert pent.status == "finished"
    assert [(e.kind, e.contact) for e in pent.events] == [("landing", 1)]
    assert pent.events[0].after == "<slide+@lower#3, slide-@lower#0-4>"
    _, sq = runs()["square"]
    assert sq.status == "finished"
    kinds = [e.kind for e in sq.events]
    assert kinds == ["reverse", "landing", "tip", "stick", "landing"]
    times = sq.t_events
    assert np.all(np.diff(times) > 1e-3)  # s: no two events at one instant
    tip = sq.events[2]
    assert tip.before == "<slide+@lower#3-2, slide+@lower#0>"
    assert tip.after == "<slide+@lower#2, slide+@lower#0>"


@pytest.mark.parametrize("name", ["pentagon", "square"])
def test_edge_forces_satisfy_newton_and_euler(name):
    """At instants inside each flush-edge segment: m c̈ = f_1 + f_2 + m g and
    ρ ψ̈ = Σ (x_k − c) × f_k, with c̈ the second difference of c(ζ(t)) along the
    path ζ(t) = ζ + ζ̇ t + ½ ζ̈ t², the edge's force at its centre of pressure
    x = p_ref + (d_cop − d_ref) (±l̂) in world coordinates; sliding friction μ f_m
    against each slip; the centre of pressure within the edge; ϑ_i constant."""
    system, res, instants = edge_instants(name)
    m, rho, mu, g = system.obj.m, system.obj.rho, system.mu, np.asarray(system.g)
    for t, y, mode in instants:
        ins = evaluate(system, res.driver, mode, t, y)
        i = mode.hyp.flush.index(True)
        zeta, dz = y[ZETA], y[DZETA]
        dd = np.array([*ins.ddtheta, ins.ddpsi])
        assert ins.ddpsi == pytest.approx((1 - 2 * i) * ins.geom.fr.eta[i] * ins.ddtheta[i])

        def geom_at(h, zeta=zeta, dz=dz, dd=dd, mode=mode):
            return contact_geometry(system, zeta + dz * h + 0.5 * dd * h * h, mode.hyp)

        gp, g0, gm_ = geom_at(H), geom_at(0.0), geom_at(-H)
        c_dd = (gp.c - 2 * g0.c + gm_.c) / H**2
        # locked: along the path ψ moves with ±η θ_i, so ϑ_i changes by rounding only
        assert abs(gp.vartheta[i] - g0.vartheta[i]) <= tol.MACHINE
        fr = g0.fr
        f_world = np.array(
            [ins.f_local[k, 0] * fr.lhat[k] + ins.f_local[k, 1] * fr.mhat[k] for k in (0, 1)]
        )
        x = g0.p.copy()
        x[i] = g0.p[i] + (ins.cop[i] - g0.d[i]) * (1 - 2 * i) * fr.lhat[i]
        scale = m * np.abs(c_dd).max() + np.abs(f_world).max() + m * np.linalg.norm(g)
        newton = m * c_dd - f_world.sum(axis=0) - m * g
        assert np.abs(newton).max() <= tol.FINITE_DIFFERENCE * scale
        arm = np.abs(x - g0.c).max()
        euler = rho * ins.ddpsi - sum(cross(x[k] - g0.c, f_world[k]) for k in (0, 1))
        assert abs(euler) <= tol.FINITE_DIFFERENCE * scale * arm
        for k in (0, 1):  # Coulomb sliding: |f_l| = μ f_m, against the slip
            fl, fm = ins.f_local[k]
            assert fm > 0 and abs(abs(fl) - mu * fm) <= tol.MACHINE * fm
            assert fl * ins.slip[k] < 0 or abs(ins.slip[k]) < SLIP
        ends, length = ins.ends[i], ins.edge[i]
        assert np.all(ends >= 0)
        assert ends.sum() == pytest.approx(ins.f_local[i, 1], rel=tol.MACHINE)  # its two parts
        d_far = g0.d[i] + length
        assert min(g0.d[i], d_far) <= ins.cop[i] <= max(g0.d[i], d_far)
        far_world = g0.c + rotation(zeta[2]) @ system.obj.z[mode.hyp.edges[i]]
        assert abs((far_world - g0.p[i]) @ fr.lhat[i] * (1 - 2 * i) - length) <= tol.MACHINE


@pytest.mark.parametrize("name", ["pentagon", "square"])
def test_hand_torques_are_the_virtual_work_of_the_forces_at_their_points(name):
    """τ = M θ̈ + C θ̇² + N + J_k(x_k)·f_k per finger (eq. (43)), the edge's force at
    its centre of pressure: J_k(x) = ∂x/∂θ_k of the link point at fixed distance d
    along the link, by central differences of the link frame — not the η u term."""
    system, res, instants = edge_instants(name)
    hand = system.hand
    for t, y, mode in instants:
        ins = evaluate(system, res.driver, mode, t, y)
        theta, dth = y[:2], y[DTHETA]
        links = mode.hyp.links
        fr = ins.geom.fr
        expect = mass(hand, theta) * ins.ddtheta + coriolis(hand, theta) * dth**2
        expect = expect + gravity_torque(hand, theta, system.g)
        for k in (0, 1):
            d = ins.cop[k]
            f = ins.f_local[k, 0] * fr.lhat[k] + ins.f_local[k, 1] * fr.mhat[k]

            def point(th, k=k, d=d):
                tt = theta.copy()
                tt[k] = th
                fk = frames(hand, tt, links)
                return fk.delta[k] + (1 - 2 * k) * d * fk.lhat[k]

            h = tol.FD_STEP
            J = (point(theta[k] + h) - point(theta[k] - h)) / (2 * h)
            expect[k] += J @ f
        scale = np.abs(ins.tau).max() + TORQUE_FLOOR
        np.testing.assert_allclose(ins.tau, expect, rtol=0, atol=tol.FINITE_DIFFERENCE * scale)


def landings():
    """(system, event, mode before, y before, mode after, y after) of every landing
    that ends flush."""
    out = []
    for system, res in runs().values():
        for k, ev in enumerate(res.events):
            if ev.kind == "landing" and "tips" not in ev.message:
                before, after = res.segments[k], res.segments[k + 1]
                y_b, y_a = before.sol(ev.t)[STATE], after.sol(ev.t)[STATE]
                out.append((system, ev, before.mode, y_b, after.mode, y_a))
    assert len(out) == 3
    return out


def test_a_flush_landing_balances_momentum_with_its_impulses():
    """Across each flush landing: θ, θ̇, ψ kept; the edge's relative rotation
    stopped (ψ̇⁺ = ±η θ̇_i); m Δv = Σ λ_q m̂_q and ρ Δψ̇ = Σ (x − c) × impulse with the
    edge's impulse split onto its two end vertices (reported), both pushing; the
    energy lost equals the object's energy before minus after, computed here."""
    for system, ev, mode_b, y_b, mode_a, y_a in landings():
        i = mode_a.hyp.flush.index(True)
        np.testing.assert_array_equal(y_a[:5], y_b[:5])
        g_old = contact_geometry(system, y_b[ZETA], mode_b.hyp)
        g_new = contact_geometry(system, y_a[ZETA], mode_a.hyp)
        fr = g_new.fr
        locked = (1 - 2 * i) * fr.eta[i] * y_a[DTHETA][i]
        assert y_a[DPSI] == pytest.approx(locked, rel=tol.MACHINE)  # the reset's own product
        lam = np.array(ev.info["impulses"])
        ends = np.array(ev.info["edge_impulses"])
        assert np.all(ends >= 0) and np.all(lam > 0)
        assert ends.sum() == pytest.approx(lam[i], rel=tol.MACHINE)  # its two parts
        m, rho = system.obj.m, system.obj.rho
        v_b = object_velocity(g_old, y_b[DZETA])
        v_a = object_velocity(g_new, y_a[DZETA])
        lin = m * (v_a - v_b) - lam[0] * fr.mhat[0] - lam[1] * fr.mhat[1]
        R, c = rotation(y_a[4]), g_new.c
        ref = c + R @ system.obj.z[mode_a.hyp.vertices[i]]
        far = c + R @ system.obj.z[mode_a.hyp.edges[i]]
        j = 1 - i
        ang = rho * (y_a[DPSI] - y_b[DPSI]) - (
            cross(ref - c, ends[0] * fr.mhat[i])
            + cross(far - c, ends[1] * fr.mhat[i])
            + cross(g_new.p[j] - c, lam[j] * fr.mhat[j])
        )
        scale = np.abs(lam).max()
        assert np.abs(lin).max() <= tol.INDEPENDENT_SOLVE * scale
        assert abs(ang) <= tol.INDEPENDENT_SOLVE * scale * np.abs(g_new.gamma_w).max()

        def energy(v, psid, c):
            return 0.5 * m * v @ v + 0.5 * rho * psid**2 - m * np.asarray(system.g) @ c

        lost = energy(v_b, y_b[DPSI], g_old.c) - energy(v_a, y_a[DPSI], g_new.c)
        # the same energies from another route (v of eq. (8) under each hypothesis)
        expect = pytest.approx(lost, rel=tol.INDEPENDENT_SOLVE, abs=ENERGY_FLOOR)
        assert ev.info["energy_lost"] == expect


@pytest.mark.parametrize("name", ["pentagon", "square"])
def test_energy_balance_and_friction_dissipate(name):
    """W − ΔE − D − impact losses = 0 over the run (ENERGY_RTOL), and friction's
    dissipation never decreases (it opposes each slip, on the edge too)."""
    system, res = runs()[name]
    cols = trajectory(system, res)
    scale = sum(np.abs(cols[k]).max() for k in ("work", "dissipation", "impact_loss", "energy"))
    assert np.abs(cols["energy_residual"]).max() <= ENERGY_RTOL * scale
    assert np.all(np.diff(cols["dissipation"]) >= -ENERGY_RTOL * scale)
    assert cols["impact_loss"][-1] != 0.0


@pytest.mark.parametrize("name", ["pentagon", "square"])
def test_the_edge_stays_flush(name):
    """Along every flush segment the far vertex lies on the link line as the
    reference vertex does (within tolerances.GEOMETRY), and the object's angle
    relative to the link does not drift (RK methods keep the linear invariant
    ψ̇ ∓ η θ̇_i)."""
    system, _, instants = edge_instants(name, n=20)
    for _, y, mode in instants:
        g = contact_geometry(system, y[ZETA], mode.hyp)
        i = mode.hyp.flush.index(True)
        far = g.c + rotation(y[4]) @ system.obj.z[mode.hyp.edges[i]]
        assert abs((far - g.p[i]) @ g.fr.mhat[i]) <= tol.GEOMETRY
        assert y[DPSI] == pytest.approx(
            (1 - 2 * i) * g.fr.eta[i] * y[DTHETA][i], rel=INVARIANT, abs=INVARIANT * 1e-3
        )


def test_a_tip_starts_where_the_end_force_vanishes_and_keeps_the_state():
    """The square's tip: just before it, the normal force at the leaving vertex is
    zero to the force map's rounding; the state is continuous; after it the object
    rests on the pivot vertex, the leaving one turning away from the link."""
    system, res = runs()["square"]
    k = next(n for n, e in enumerate(res.events) if e.kind == "tip")
    ev, before, after = res.events[k], res.segments[k], res.segments[k + 1]
    y_b, y_a = before.sol(ev.t)[STATE], after.sol(ev.t)[STATE]
    np.testing.assert_array_equal(y_a, y_b)
    ins = evaluate(system, res.driver, before.mode, ev.t, y_b)
    i = ev.contact
    leaving = 0 if before.mode.hyp.edges[i] == after.mode.hyp.vertices[i] else 1
    assert abs(ins.ends[i, leaving]) <= tol.CONSISTENCY * ins.f_local[i, 1]
    pivot = after.mode.hyp.vertices[i]
    gone = before.mode.hyp.vertices[i] if leaving == 0 else before.mode.hyp.edges[i]
    assert pivot != gone and after.mode.hyp.edges[i] is None
    for dt in (1e-4, 1e-3):
        y = res.sol(ev.t + dt)
        g = contact_geometry(system, y[ZETA], after.mode.hyp)
        x = g.c + rotation(y[4]) @ system.obj.z[gone]
        assert (x - g.p[i]) @ g.fr.mhat[i] > 0.0  # the leaving vertex has lifted off


def test_bad_edge_hypotheses_are_refused_by_name():
    with pytest.raises(ValueError, match=r"Hypothesis.edges\[0\]"):
        Hypothesis((Link.LOWER, Link.LOWER), (None, None), (2, None))
    with pytest.raises(ValueError, match=r"Hypothesis.edges\[1\]"):
        Hypothesis((Link.LOWER, Link.LOWER), (0, 1), (None, 1))
    with pytest.raises(ValueError, match="sticking contact beside it"):
        check_modes((Mode.STICK, Mode.SLIDE_POS), (False, True))
    with pytest.raises(ValueError, match="two flush edges"):
        check_modes((Mode.SLIDE_POS, Mode.SLIDE_POS), (True, True))
    system, res = runs()["pentagon"]
    mode = HybridMode(
        (Mode.SLIDE_POS, Mode.SLIDE_NEG), Hypothesis((Link.LOWER,) * 2, (3, 0), (None, 99))
    )
    with pytest.raises(IndexError, match="the object has 5 vertices"):
        evaluate(system, res.driver, mode, 0.0, res.y[:, 0])
    disk = SYSTEMS["disk"]
    with pytest.raises(ValueError, match="only a polygon has edges"):
        contact_geometry(disk, res.y[ZETA, 0], Hypothesis((Link.LOWER,) * 2, (0, 1), (None, 2)))


def test_the_tables_contact_point_of_a_flush_edge_is_its_centre_of_pressure():
    """trajectory()'s p{n}, d{n} at a flush edge: the centre of pressure (the point
    the comparison reads against MuJoCo's force-weighted contact centroid), on the
    link line between the edge's two vertices; edge{n} names the far vertex."""
    system, res = runs()["square"]
    cols = trajectory(system, res)
    flush = cols["edge1"] >= 0
    assert flush.any() and (cols["edge2"] == -1).all()
    for k in np.nonzero(flush)[0][::50]:
        t, y, mode = cols["t"][k], res.y[:, k], res.modes[k]
        ins = evaluate(system, res.driver, mode, t, y)
        g = ins.geom
        ref = g.p[0]
        far = g.c + rotation(y[4]) @ system.obj.z[mode.hyp.edges[0]]
        x = np.array([cols["p1x"][k], cols["p1y"][k]])
        assert cols["d1"][k] == ins.cop[0]
        s = (x - ref) @ (far - ref) / ((far - ref) @ (far - ref))
        assert 0.0 <= s <= 1.0
        np.testing.assert_allclose(x, ref + s * (far - ref), rtol=0, atol=tol.GEOMETRY)


def _case_run(path):
    scn = scenario.load(str(path))
    return scn.system, run_task(scn.system, scn.task)[1]


@pytest.mark.parametrize("path", CASES, ids=lambda p: p.stem)
def test_drawn_polygons_run_to_the_end_without_chattering(path):
    """Each drawn case (a square that stays flush, one that tips, a quadrilateral that
    stays flush, one that rocks before it lands) runs to its end: no two events closer
    than SimOptions.zeno_window (each landing, tip and resolved rocking bounce is one
    event), the energy balance within ENERGY_RTOL, and every flush edge flush."""
    system, res = _case_run(path)
    assert res.status == "finished", res.message
    assert "landing" in [e.kind for e in res.events]
    assert np.all(np.diff(res.t_events) > res.options.zeno_window)
    cols = trajectory(system, res)
    scale = sum(np.abs(cols[k]).max() for k in ("work", "dissipation", "impact_loss", "energy"))
    assert np.abs(cols["energy_residual"]).max() <= ENERGY_RTOL * scale
    for seg in res.segments:
        if not any(seg.mode.hyp.flush):
            continue
        i = seg.mode.hyp.flush.index(True)
        for t in np.linspace(seg.t0, seg.t1, 7):
            y = seg.sol(t)[STATE]
            g = contact_geometry(system, y[ZETA], seg.mode.hyp)
            far = g.c + rotation(y[4]) @ system.obj.z[seg.mode.hyp.edges[i]]
            assert abs((far - g.p[i]) @ g.fr.mhat[i]) <= tol.GEOMETRY


def test_the_gain_search_works_through_a_landing():
    """§VI's gain search on a square that lands on an edge: every trial run finishes
    (through its landing, instead of stopping as 'zeno'), the search converges, and
    the run at the gains found does reach ψ_d within the search's tolerance."""
    scn = scenario.load(str(CASES_BY_NAME["edge-square-flush"]))
    found = gain_search(scn.system, scn.task)
    assert found.status == "converged", found.message
    assert len(found.history) >= 2
    assert all(status == "finished" for *_, status in found.history)
    task = dataclasses.replace(scn.task, kp=found.kp, kv=found.kv)
    _, res = run_task(scn.system, task)
    assert "landing" in [e.kind for e in res.events]
    assert abs(res.y[4, -1] - scn.task.psid) <= 1e-4  # rad: the search's tol


def test_a_second_flush_edge_ends_the_run_by_name():
    """A vertex guard of the point contact while the other contact's edge is flush:
    two flush edges would lock the object to both links, so the reset ends the run
    and says why (none of the drawn polygons reaches it; docs/edge-contact.md)."""
    system, res, instants = edge_instants("square", n=1)
    t, y, mode = instants[0]
    j = mode.hyp.flush.index(False)
    guard = next(g for g in guards(system, mode) if g.kind == "vertex" and g.contact == j)
    reset = resolve(system, res.driver, mode, guard, t, y, SLIP)
    assert reset.mode is None and reset.event == "no-mode"
    assert "two flush edges would lock the object to both links" in reset.message
