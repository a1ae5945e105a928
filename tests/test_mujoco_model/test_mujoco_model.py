"""The MuJoCo model against the analytic one at sampled states, before any trajectory.

Oracles: MuJoCo's own inertia matrix (``mj_fullM``) and bias forces (``qfrc_bias``)
reduced along the coupling direction w = [1, ε] must equal the corrected M(θ), C(θ)θ̇²
and N(θ) of eq. (45); contact geometry reported by MuJoCo at the analytic IK start
must be the analytic one.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from analytic import dynamics, ik
from analytic.tolerances import GEOMETRY
from compare.run import scenario
from mujoco_model.build import build_model, build_spec, prism_samples, to_xml
from mujoco_model.contacts import finger_contacts
from mujoco_model.settings import MujocoSettings
from mujoco_model.state import Indices, set_state

#: MuJoCo's composite-rigid-body algorithm and our closed forms agree to rounding; the
#: relative error seen is ≤ 2e-14.  1e-9 is the issue's bar.
DYNAMICS_RTOL = 1e-9

#: A touching contact's distance as MuJoCo computes it: 0 up to its collision
#: routines' rounding (seen ≤ 2.3e-7 m for the ellipse's 1e-7 m prism), within a µm.
CONTACT_DIST = 1e-6

#: A polygon's vertex spheres (mujoco_model.build.vertex_spheres) collide by MuJoCo's
#: closed-form sphere–box test: the contact point (moved back by the radius) and the
#: normal agree to float64 rounding (measured ≤ 8.4e-17 m and ≤ 3.3e-16 rad on the
#: built-in polygons).  The mesh's one-point collision (EPA, multiccd off,
#: ccd_tolerance 1e-10 m) put the witness within ~4e-8 m of the vertex.
SPHERE_POINT = 1e-12
SPHERE_ANGLE = 1e-12

NAMES = scenario.builtin_names()
DATA = Path(__file__).resolve().parents[1] / "data"


def _reduced(model, data, ix, f, eps):
    w = np.zeros(model.nv)
    w[ix.dof[f"{f}_upper"]], w[ix.dof[f"{f}_lower"]] = 1.0, eps
    return w


@pytest.mark.parametrize("name", NAMES)
def test_reduced_inertia_bias_and_coriolis_equal_the_analytic(name):
    """[1, ε] M_mj [1, ε]ᵀ = M(θ); [1, ε]·qfrc_bias(θ̇ = 0) = N(θ); and with θ̇,
    [1, ε]·(qfrc_bias(θ̇) − qfrc_bias(0)) = C(θ) θ̇² — at 100 seeded configurations."""
    scn = scenario.load(name)
    hand, eps = scn.system.hand, scn.system.hand.epsilon
    model = build_model(scn.system, scn.mujoco)
    data = mujoco.MjData(model)
    ix = Indices.of(model)
    rng = np.random.default_rng(71)
    M = np.zeros((model.nv, model.nv))
    for _ in range(100):
        theta = rng.uniform(*hand.theta_range, size=2)
        dtheta = rng.normal(size=2) * 3.0
        set_state(model, data, eps, theta, (0.0, 0.0), (0.0, -0.5), 0.0)  # object far away
        mujoco.mj_forward(model, data)
        mujoco.mj_fullM(model, M, data.qM) if hasattr(data, "qM") else mujoco.mj_fullM(
            model, data, M
        )
        bias0 = data.qfrc_bias.copy()
        set_state(model, data, eps, theta, dtheta, (0.0, -0.5), 0.0)
        mujoco.mj_forward(model, data)
        bias = data.qfrc_bias.copy()
        Ma = dynamics.mass(hand, theta)
        Na = dynamics.gravity_torque(hand, theta, scn.system.g)
        Ca = dynamics.coriolis(hand, theta) * dtheta**2
        for i, f in enumerate(("f1", "f2")):
            w = _reduced(model, data, ix, f, eps)
            assert w @ M @ w == pytest.approx(Ma[i], rel=DYNAMICS_RTOL)
            scale = abs(Na[i]) + Ma[i] * 9.81
            assert abs(w @ bias0 - Na[i]) <= DYNAMICS_RTOL * scale
            assert abs(w @ (bias - bias0) - Ca[i]) <= DYNAMICS_RTOL * (abs(Ca[i]) + scale)


@pytest.mark.parametrize("name", NAMES)
def test_object_mass_and_inertia_are_the_analytic(name):
    scn = scenario.load(name)
    model = build_model(scn.system, scn.mujoco)
    body = model.body("object")
    assert body.mass[0] == pytest.approx(scn.system.obj.m, rel=1e-15)
    assert body.inertia[2] == pytest.approx(scn.system.obj.rho, rel=1e-15)
    np.testing.assert_allclose(body.ipos, 0.0, atol=1e-15)


@pytest.mark.parametrize("pads", [False, True], ids=["faces", "pads"])
@pytest.mark.parametrize("name", NAMES)
def test_contacts_at_the_analytic_start(name, pads):
    """Object placed by IK at (c_0, ψ_0): MuJoCo reports the analytic link, a distance
    within a µm of zero, the contact point p_i and a normal along m̂_i — with the link
    faces on the links or on the kinematic drive's pads (at rest, on the same lines).

    Smooth shapes are prisms whose facet normals lie within Δϑ/2 of the curve's
    (mujoco_model.build.prism_samples): the normal may be off by that angle and the
    point by R_max Δϑ/2.  At a polygon vertex the normal is the link's, also where a
    neighbouring edge is nearly flush with the link (paper-hexagon's finger 2 at its
    start, 0.6°): a polygon collides through spheres at its vertices, whose normal is
    the face's (MuJoCo's multi-point mesh collision would report that edge's normal
    within its 5.13° face tolerance): points agree to SPHERE_POINT, normals to
    SPHERE_ANGLE.
    """
    scn = scenario.load(name)
    system = scn.system
    model = build_model(system, scn.mujoco, pads)
    data = mujoco.MjData(model)
    sol = ik.solve(system, scn.task.c0, scn.task.psi0)
    geom = sol.geometry
    set_state(model, data, system.hand.epsilon, sol.theta, (0, 0), scn.task.c0, scn.task.psi0)
    mujoco.mj_forward(model, data)
    fc = finger_contacts(model, data)
    obj = system.obj
    if hasattr(obj, "z"):  # the vertex spheres: closed-form sphere–box contacts
        angle_tol, point_tol = SPHERE_ANGLE, SPHERE_POINT
    elif type(obj).__name__ == "Disk":
        angle_tol, point_tol = 1e-9, 1e-8
    else:
        dth = 2 * math.pi / prism_samples(system, scn.mujoco)
        r_max = float(
            np.max(
                obj.support(np.linspace(0, 2 * np.pi, 4096)).h
                + obj.support(np.linspace(0, 2 * np.pi, 4096)).h2
            )
        )
        angle_tol, point_tol = 0.5 * dth, r_max * 0.5 * dth
    for i in (0, 1):
        assert fc[i].link == int(sol.hyp.links[i]), f"finger {i + 1}: wrong link"
        assert abs(fc[i].dist) <= CONTACT_DIST
        assert np.linalg.norm(fc[i].point - geom.p[i]) <= point_tol
        normals = [geom.fr.mhat[i]]
        if hasattr(obj, "z"):
            z, k = obj.z, sol.hyp.vertices[i]
            c, s = math.cos(scn.task.psi0), math.sin(scn.task.psi0)
            for nb in ((k - 1) % len(z), (k + 1) % len(z)):
                e = z[nb] - z[k]
                e = np.array([c * e[0] - s * e[1], s * e[0] + c * e[1]])
                n = np.array([-e[1], e[0]]) / np.linalg.norm(e)
                normals.append(n if n @ geom.fr.mhat[i] > 0 else -n)
        # atan2 of |n × m̂| and |n · m̂|: acos resolves no angle below 1.5e-8 rad.
        angles = [
            math.atan2(abs(fc[i].normal[0] * n[1] - fc[i].normal[1] * n[0]), abs(fc[i].normal @ n))
            for n in normals
        ]
        assert angles[0] <= angle_tol, angles


def test_the_disk_touches_a_face_at_one_point_at_the_analytic_distance():
    """The disk collides as a sphere of its radius (mujoco_model/build.py): one contact
    per touching face, as the analytic model has, in the plane z = 0, at the analytic
    gap (a cylinder gave two, at z = ±half_height, each carrying half the force).
    The sphere–box distance is closed-form: it equals the gap to rounding (1e-15 m)."""
    scn = scenario.load("paper-disk")
    system = scn.system
    model = build_model(system, scn.mujoco)
    data = mujoco.MjData(model)
    sol = ik.solve(system, scn.task.c0, scn.task.psi0)
    obj = model.geom("object").id
    for gap in (-2e-5, -1e-6, 0.0, 1e-6):
        c = np.asarray(scn.task.c0) + gap * sol.geometry.fr.mhat[0]
        set_state(model, data, system.hand.epsilon, sol.theta, (0, 0), c, scn.task.psi0)
        mujoco.mj_forward(model, data)
        pairs = [
            (model.geom(int(k.geom2 if k.geom1 == obj else k.geom1)).name, k)
            for k in data.contact[: data.ncon]
            if obj in (k.geom1, k.geom2)
        ]
        names = [n for n, _ in pairs]
        assert len(names) == len(set(names)), names  # one contact per face
        f1 = [k for n, k in pairs if n.startswith("f1")]
        assert len(f1) == 1
        assert abs(f1[0].pos[2]) <= 1e-15
        assert abs(f1[0].dist - gap) <= 1e-15


@pytest.mark.parametrize("radius", [0.0, MujocoSettings().vertex_radius])
def test_concave_object_does_not_collide_with_its_hull(radius):
    """A probe sphere in the 6-gon's notch (inside the hull, outside the polygon)
    touches nothing.  With the prisms colliding (vertex_radius 0), the same probe inside
    the polygon penetrates (control); with the vertex spheres (the default) only a hull
    vertex collides: the probe inside touches nothing, one at a hull vertex does."""
    scn = scenario.load("paper-hexagon")
    settings = dataclasses.replace(scn.mujoco, vertex_radius=radius)
    z = np.asarray(scn.system.obj.z)
    from scipy.spatial import ConvexHull

    hull = ConvexHull(z)
    reflex = next(k for k in range(len(z)) if k not in hull.vertices)
    inward = np.mean(z[hull.vertices], axis=0) - z[reflex]
    notch = z[reflex] - 2e-3 * inward / np.linalg.norm(inward)  # just outside, in the notch
    inside = z[reflex] + 3e-3 * inward / np.linalg.norm(inward)
    cases = [(notch, False), (inside, radius == 0.0), (z[hull.vertices[0]], True)]
    for where, expect_contact in cases:
        spec = build_spec(scn.system, settings)
        probe = spec.worldbody.add_body(name="probe", pos=[where[0], where[1], 0.0])
        g = probe.add_geom(name="probe", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[5e-4, 0, 0])
        g.contype, g.conaffinity = 0, 1
        model = spec.compile()
        data = mujoco.MjData(model)
        set_state(model, data, scn.system.hand.epsilon, (1.5, 1.5), (0, 0), (0, 0), 0.0)
        mujoco.mj_forward(model, data)
        pid = model.geom("probe").id
        dists = [c.dist for c in data.contact[: data.ncon] if pid in (c.geom1, c.geom2)]
        assert (min(dists, default=1.0) < 0) == expect_contact, (where, dists)


#: A flush edge's ends against MuJoCo's face: the analytic run keeps the far vertex on
#: the link line to its geometric slack (analytic.tolerances.GEOMETRY, seen 1.0e-12 m:
#: the vertex witness's VERTEX_SLACK), and MuJoCo's closed-form sphere–box distance
#: adds float64 rounding (~1e-17 m).
SPHERE_DIST = GEOMETRY


def test_a_flush_edge_touches_its_link_at_both_ends():
    """At a state of the analytic run where an edge lies on link 1 (the drawn square
    of tests/data/edge, after its landing), MuJoCo reports exactly two contacts on that
    link, one per end of the edge (the vertex spheres, mujoco_model.build), each at
    the analytic distance 0 and, moved back by the sphere radius, at the analytic
    vertex position; the convex mesh (vertex_radius 0) gives one point instead."""
    from compare.run.analytic_run import run_analytic

    scn = scenario.load(str(DATA / "edge" / "edge-square-flush.toml"))
    ref = run_analytic(scn)
    cols = ref.columns
    k = int(np.argmax(np.asarray(cols["edge1"]) >= 0)) + 100  # 0.1 s after the landing
    assert cols["edge1"][k] >= 0
    y = ref.result.sol(float(cols["t"][k]))
    c, psi = np.array([cols["cx"][k], cols["cy"][k]]), float(y[4])
    rot = np.array([[math.cos(psi), -math.sin(psi)], [math.sin(psi), math.cos(psi)]])
    ends = [int(cols["vertex1"][k]), int(cols["edge1"][k])]
    for radius, expect in ((scn.mujoco.vertex_radius, 2), (0.0, 1)):
        settings = dataclasses.replace(scn.mujoco, vertex_radius=radius)
        model = build_model(scn.system, settings)
        data = mujoco.MjData(model)
        set_state(model, data, scn.system.hand.epsilon, y[:2], (0, 0), c, psi)
        mujoco.mj_forward(model, data)
        ix = Indices.of(model)
        link = ix.link_geoms[0][0 if cols["link1"][k] == "upper" else 1]
        rows = [con for con in data.contact[: data.ncon] if link in (con.geom1, con.geom2)]
        touching = [con for con in rows if con.dist <= SPHERE_DIST]
        assert len(touching) == expect, [(model.geom(int(r.geom2)).name, r.dist) for r in rows]
        if radius == 0.0:
            continue
        got = sorted(
            model.geom(int(r.geom2 if r.geom1 == link else r.geom1)).name for r in touching
        )
        assert got == sorted(f"object_vertex_{e}" for e in ends)
        for con in touching:
            obj = int(con.geom2 if con.geom1 == link else con.geom1)
            e = int(model.geom(obj).name.rsplit("_", 1)[1])
            sign = 1.0 if con.geom1 == link else -1.0
            point = np.array(con.pos[:2]) + radius * sign * np.array(con.frame[:2])
            assert abs(con.dist) <= SPHERE_DIST
            assert np.linalg.norm(point - (c + rot @ scn.system.obj.z[e])) <= SPHERE_DIST


@pytest.mark.parametrize("name", NAMES)
def test_one_second_under_random_torques_without_warnings(name):
    scn = scenario.load(name)
    system = scn.system
    model = build_model(system, scn.mujoco)
    data = mujoco.MjData(model)
    sol = ik.solve(system, scn.task.c0, scn.task.psi0)
    set_state(model, data, system.hand.epsilon, sol.theta, (0, 0), scn.task.c0, scn.task.psi0)
    rng = np.random.default_rng(72)
    amp, freq, phase = rng.uniform(0.1, 0.5, 2), rng.uniform(0.5, 3, 2), rng.uniform(0, 6, 2)
    steps = round(1.0 / model.opt.timestep)
    for k in range(steps):
        t = k * model.opt.timestep
        data.ctrl[:] = amp * np.sin(2 * np.pi * freq * t + phase)
        mujoco.mj_step(model, data)
    warnings = {
        mujoco.mjtWarning(w).name: data.warning[w].number
        for w in range(len(data.warning))
        if data.warning[w].number
    }
    assert not warnings, warnings
    assert np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))


@pytest.mark.parametrize("name", NAMES)
def test_exported_mjcf_loads_on_its_own(name, tmp_path):
    """The standalone MJCF reloads; MuJoCo's writer keeps 6 significant digits, so the
    reloaded inertia matches the built one to ~1e-6, not to rounding."""
    scn = scenario.load(name)
    path = tmp_path / "m.xml"
    path.write_text(to_xml(scn.system, scn.mujoco))
    loaded = mujoco.MjModel.from_xml_path(str(path))
    built = build_model(scn.system, scn.mujoco)
    assert loaded.nq == built.nq == 7 and loaded.nu == 2 and loaded.neq == 4  # 2 couplings, 2 pins
    for n in ("f1_upper", "f1_lower", "object"):
        assert loaded.body(n).mass[0] == pytest.approx(built.body(n).mass[0], rel=1e-5)
    assert loaded.opt.timestep == built.opt.timestep == scn.mujoco.timestep


def test_settings_reject_a_solref_below_the_safe_limit():
    from analytic.errors import ParameterError

    with pytest.raises(ParameterError, match="safe limit"):
        MujocoSettings(timestep=1e-4, solref_contact=(1e-4, 1.0))
    with pytest.raises(ParameterError, match="integrator"):
        MujocoSettings(integrator="leapfrog")


def test_plant_state_round_trip_and_readings():
    """set_state → state() returns the paper's state; a squeezed disk sticks with the
    forces pushing, inside the elliptic cone, and no force at positive distance."""
    from mujoco_model.plant import Plant

    scn = scenario.load("paper-disk")
    plant = Plant(scn.system, scn.mujoco)
    sol = ik.solve(scn.system, scn.task.c0, scn.task.psi0)
    plant.set_state(sol.theta, (0.1, -0.2), scn.task.c0, 0.3, v=(0.01, 0.02), dpsi=0.5)
    st = plant.state()
    np.testing.assert_allclose(st.theta, sol.theta, rtol=0, atol=1e-15)
    np.testing.assert_allclose(st.dtheta, (0.1, -0.2), rtol=0, atol=1e-15)
    np.testing.assert_allclose(st.c, scn.task.c0, rtol=0, atol=1e-15)
    assert (st.psi, st.dpsi) == (0.3, 0.5)
    np.testing.assert_allclose(st.coupling, 0.0, atol=1e-15)
    plant.set_state(sol.theta, (0, 0), scn.task.c0, scn.task.psi0)
    plant.step([0.35, 0.37], n=2000)  # 0.2 s of a squeeze
    for r in plant.contacts():
        assert r.link == 1 and r.mode == "stick"
        assert r.f_m > 1.0 and r.cone_violation == 0.0 and r.force_at_distance == 0.0
        assert r.penetration < 1e-6
    assert np.all(np.abs(plant.state().coupling) < 1e-6)
    man = plant.manifest()
    assert man["option"]["cone"] == "mjCONE_ELLIPTIC" and "f1_lower_link" in man["geoms"]
    assert man["equalities"]["f1_coupling"]["polycoef"][1] == scn.system.hand.epsilon


def test_plant_reports_a_mujoco_warning_with_its_time():
    from mujoco_model.plant import Plant, PlantError

    scn = scenario.load("paper-disk")
    plant = Plant(scn.system, scn.mujoco)
    sol = ik.solve(scn.system, scn.task.c0, scn.task.psi0)
    plant.set_state(sol.theta, (0, 0), scn.task.c0, scn.task.psi0)
    plant.step([0.3, 0.3], n=10)
    plant.data.qvel[0] = np.nan  # a diverging state
    t = 10 * plant.model.opt.timestep  # after the ten steps above
    with pytest.raises(PlantError, match=rf"mjWARN_BADQVEL at t = {t:.6g} s"):
        plant.step([0.3, 0.3])


@pytest.mark.parametrize("pads", [False, True], ids=["faces", "pads"])
def test_sensor_readings_equal_the_contact_arrays(pads):
    """The contact sensors' decoding (forces in the link frame, slip, normal speed)
    equals the same quantities computed from mjData.contact with mj_contactForce and
    mj_jac — also with the faces on the kinematic drive's pads, whose bodies the
    sensors then read."""
    from analytic.kinematics import link_frames
    from mujoco_model.plant import Plant

    scn = scenario.load("paper-hexagon")
    plant = Plant(scn.system, scn.mujoco, pads=pads)
    sol = ik.solve(scn.system, scn.task.c0, scn.task.psi0)
    plant.set_state(sol.theta, (0.0, 0.0), scn.task.c0, scn.task.psi0)
    m, d, ix = plant.model, plant.data, plant.ix
    f6, jac_o, jac_l = np.zeros(6), np.zeros((3, m.nv)), np.zeros((3, m.nv))
    for k in range(300):
        plant.step([0.5 * np.sin(0.01 * k), 0.4])
        if k % 50:
            continue
        mujoco.mj_forward(m, d)  # contacts, forces, sensors and qvel of one state
        readings = plant.contacts()
        theta = plant.state().theta
        l_all, m_all = link_frames(scn.system.hand, theta)
        for i in (0, 1):
            r = readings[i]
            if r.link is None:
                continue
            gid = ix.link_geoms[i][r.link]
            force, fsum, vel = np.zeros(2), 0.0, 0.0
            nearest = (np.inf, 0.0)  # (dist, normal relative velocity) of the nearest
            for c_id in range(d.ncon):
                c = d.contact[c_id]
                if gid not in (c.geom1, c.geom2):
                    continue
                mujoco.mj_jac(m, d, jac_o, None, c.pos, ix.object_body)
                mujoco.mj_jac(m, d, jac_l, None, c.pos, ix.link_bodies[i][r.link])
                v_rel = ((jac_o - jac_l) @ d.qvel)[:2]
                sign = 1.0 if c.geom1 == gid else -1.0
                if c.dist < nearest[0]:
                    nearest = (c.dist, float(v_rel @ (sign * np.array(c.frame[:2]))))
                if c.efc_address < 0:
                    continue
                mujoco.mj_contactForce(m, d, c_id, f6)
                force += sign * (np.array(c.frame).reshape(3, 3).T @ f6[:3])[:2]
                vel += f6[0] * float(v_rel @ l_all[i, r.link])
                fsum += f6[0]
            assert r.normal_speed == pytest.approx(nearest[1], abs=1e-9)
            scale = np.linalg.norm(force) + 1e-9
            assert r.f_l == pytest.approx(force @ l_all[i, r.link], abs=1e-9 * scale)
            assert r.f_m == pytest.approx(force @ m_all[i, r.link], abs=1e-9 * scale)
            if fsum > 0:
                assert r.slip == pytest.approx(vel / fsum, abs=1e-9)


def test_prescribed_fingers_track_the_analytic_run():
    """Kinematic mode: the fingers follow the analytic θ(t) of paper-disk through the
    pinned-joint equalities (tracking measured 5e-7 rad; bound 1e-5 rad, from the
    equality's softness at solref 2·dt); the coupling stays exact to 1e-5 rad, and
    torque-driven stepping is unaffected once released."""
    from analytic.planning import run_task
    from mujoco_model.plant import Plant

    scn = scenario.load("paper-disk")
    plan, res = run_task(scn.system, scn.task)
    plant = Plant(scn.system, scn.mujoco)
    plant.set_state(plan.start.theta, (0, 0), scn.task.c0, scn.task.psi0)
    kp, kv, th_d = scn.task.kp, scn.task.kv, plan.goal.theta
    y = res.sol(plant.model.opt.timestep * np.arange(2000)).T  # 0.2 s of steps
    dd = -kv * y[:, 2:4] - kp * (y[:, :2] - th_d)  # eq. (51)
    out = plant.run_prescribed(y[:, :2], y[:, 2:4], dd)
    ups = [plant.ix.qpos["f1_upper"], plant.ix.qpos["f2_upper"]]
    y_next = res.sol(out["t"]).T  # the reference at the end of each step
    worst = float(np.max(np.abs(out["qpos"][:, ups] - y_next[:, :2])))
    assert worst < 1e-5, worst
    assert np.all(np.abs(plant.state().coupling) < 1e-5)
    plant.release()
    assert not plant.data.eq_active[plant.pins[0]]


def _contact_free_error(solimp_d: float) -> float:
    scn = scenario.load("paper-disk")
    hand, eps = scn.system.hand, scn.system.hand.epsilon
    settings = dataclasses.replace(
        scn.mujoco, solimp_coupling=(solimp_d, solimp_d, 0.001, 0.5, 2.0)
    )
    model = build_model(scn.system, settings)
    data = mujoco.MjData(model)
    ix = Indices.of(model)
    rng = np.random.default_rng(73)
    worst = 0.0
    for _ in range(100):
        theta = rng.uniform(*hand.theta_range, size=2)
        dtheta = rng.normal(size=2)
        tau = rng.normal(size=2) * 0.2
        set_state(model, data, eps, theta, dtheta, (0.0, -0.5), 0.0)
        data.ctrl[:] = tau
        mujoco.mj_forward(model, data)
        acc = np.array([data.qacc[ix.dof["f1_upper"]], data.qacc[ix.dof["f2_upper"]]])
        M = dynamics.mass(hand, theta)
        expect = (
            tau
            - dynamics.coriolis(hand, theta) * dtheta**2
            - dynamics.gravity_torque(hand, theta, scn.system.g)
        ) / M
        rel = np.abs(acc - expect) / (np.abs(expect) + np.abs(tau) / M)
        worst = max(worst, float(rel.max()))
    return worst


def test_contact_free_acceleration_equals_the_analytic_forward_dynamics():
    """Object far away, random τ and θ̇: MuJoCo's upper-joint acceleration equals
    θ̈ = (τ − C θ̇² − N)/M of eq. (45) up to the coupling's softness.

    Derivation of the tolerance: at an exactly coupled state (r = v = 0, so the
    reference acceleration is 0) MuJoCo's soft equality leaves a fraction (1 − d) of the
    unconstrained constraint acceleration a_0, d the impedance (solimp).  θ̈ is therefore
    off by O((1 − d)·a_0/θ̈) relative; a_0/θ̈ is the light lower link's tendency to
    swing freely, ≲ 50 here.  d cannot exceed 0.9999 (MuJoCo clamps the impedance to
    mjMAXIMP), so the error cannot be made smaller; the test checks the bound
    50 (1 − d) at the default d = 0.9999 and that the error grows in proportion to
    1 − d (d = 0.999: ten times larger, within a factor 2).
    """
    e4, e3 = _contact_free_error(0.9999), _contact_free_error(0.999)
    print(f"contact-free θ̈ relative error: {e4:.2e} at d = 0.9999, {e3:.2e} at d = 0.999")
    assert e4 <= 50 * 1e-4
    assert 5 * e4 <= e3 <= 20 * e4


def test_smooth_modes_removes_single_step_flicker():
    from mujoco_model.contacts import smooth_modes

    raw = np.array(["slide+"] * 10 + ["none"] + ["slide+"] * 5 + ["stick"] * 20)
    out = smooth_modes(raw, window=5)
    assert out[10] == "slide+"  # a one-step loss is not a mode change
    assert list(out[20:]) == ["stick"] * 16  # a real change survives
    two = smooth_modes(np.stack([raw, raw[::-1]], axis=1), window=5)
    assert two.shape == (36, 2) and two[10, 0] == "slide+"
    with pytest.raises(ValueError, match="odd"):
        smooth_modes(raw, window=4)


def test_plant_place_uses_the_analytic_ik_and_refuses_unreachable_poses():
    from analytic.errors import InverseKinematicsError
    from mujoco_model.plant import Plant

    scn = scenario.load("ellipse")
    plant = Plant(scn.system, scn.mujoco)
    sol = plant.place(scn.task.c0, scn.task.psi0)
    np.testing.assert_allclose(plant.state().theta, sol.theta, atol=1e-15)
    assert all(abs(fc.dist) <= CONTACT_DIST for fc in finger_contacts(plant.model, plant.data))
    with pytest.raises(InverseKinematicsError, match="no IK solution"):
        plant.place((0.0, -1.0), 0.0)


def test_smooth_prism_stays_within_its_chord_error():
    """The ellipse's prism is within ``curve_error`` of the true curve (measured on a
    dense sampling of its support function; 1.0e-7 m for 1658 vertices)."""
    from mujoco_model.build import curve_chord_error

    scn = scenario.load("ellipse")
    err = curve_chord_error(scn.system, scn.mujoco)
    assert 0.0 < err <= scn.mujoco.curve_error * (1 + 1e-6)
    assert curve_chord_error(scenario.load("paper-disk").system, scn.mujoco) == 0.0


def test_feedback_in_rollout_chunks_equals_the_python_stepping_loop():
    """run_feedback steps with MuJoCo's rollout between policy calls; it must give the
    very numbers of the plain loop (mj_step, then state and sensors, a policy call every
    ``every`` steps) — same state, warm start and controls, so equality is exact, not
    within a tolerance.  400 steps of paper-disk, a torque that changes every 40."""
    from compare.run import scenario
    from mujoco_model.plant import Plant

    scn = scenario.load("paper-disk")

    def plant():
        p = Plant(scn.system, scn.mujoco)
        p.place(scn.task.c0, scn.task.psi0)
        return p

    def policy(p, measured):
        return np.array([0.35 + 0.5 * p.data.qvel[0], 0.37])

    fast = plant().run_feedback(policy, 400, 40)
    ref_plant = plant()
    ctrl = np.empty((400, 2))

    def control(k):
        ref_plant.data.ctrl[:] = policy(ref_plant, ref_plant.state())
        ctrl[k : k + 40] = ref_plant.data.ctrl

    ref = ref_plant.record(400, control, 40, ctrl)
    for key in ("t", "qpos", "qvel", "ctrl", "f_m", "slip"):
        np.testing.assert_array_equal(fast[key], ref[key], err_msg=key)


def _damper(plant, nstep: int):
    """A damper of 50 N s/m at each finger's lower link, at the disk's contact points."""
    from mujoco_model.prescribe import Damper

    mujoco.mj_forward(plant.model, plant.data)
    fc = finger_contacts(plant.model, plant.data)
    body = np.array([[plant.ix.link_bodies[i][1] for i in (0, 1)]])
    point = np.array([[[*fc[i].point, 0.0] for i in (0, 1)]])
    mhat = np.array([[[*fc[i].normal, 0.0] for i in (0, 1)]])  # a unit vector
    return Damper(
        plant.ix.object_body,
        np.repeat(body, nstep, 0),
        np.repeat(point, nstep, 0),
        np.repeat(mhat, nstep, 0),
        np.full((nstep, 2), 50.0),
    )


@pytest.mark.parametrize("pads", [False, True], ids=["faces", "pads"])
def test_the_compiled_kinematic_loop_equals_the_python_loop(pads):
    """run_prescribed's compiled loop (mujoco_model.stepping: mj_step called from numba)
    against the Python loop it replaces (prescribe's pin before every mj_step): the
    same record, bit for bit — the same calls in the same order.  300 steps of
    paper-disk's analytic θ(t), with the pads put back every step or without pads, the
    link geoms' margins changing every step (the depth compensation's writes) and a
    contact damper at both contacts (the locked grasp's, mujoco_model.prescribe.Damper);
    the model's margins and applied forces are back afterwards."""
    from compare.run import scenario
    from compare.run.analytic_run import run_analytic
    from mujoco_model.plant import Plant
    from mujoco_model.prescribe import prescribe

    scn = scenario.load("paper-disk")
    res = run_analytic(scn).result

    def plant():
        p = Plant(scn.system, scn.mujoco, pads=pads)
        p.place(scn.task.c0, scn.task.psi0)
        return p

    tk = plant().model.opt.timestep * np.arange(300)
    y = res.sol(tk).T
    refs = (y[:, :2], y[:, 2:4], res.driver.accelerations(tk, y.T, None).T)
    margin = 1e-6 * np.linspace(0.0, 5.0, 1200).reshape(300, 4)  # m, a few µm
    fast_plant = plant()
    before = fast_plant.model.geom_margin.copy()
    damper = _damper(fast_plant, 300)
    fast = fast_plant.run_prescribed(*refs, margin, damper)
    np.testing.assert_array_equal(fast_plant.model.geom_margin, before)
    assert not fast_plant.data.qfrc_applied.any()
    slow_plant = plant()
    pin = prescribe(slow_plant, *refs, margin, damper)
    slow = slow_plant.record(300, pin, 1, np.full((300, 2), np.nan), margin)
    assert set(fast) == set(slow)
    for key in fast:
        np.testing.assert_array_equal(fast[key], slow[key], err_msg=key)
    assert np.ptp(fast["qpos"][:, 0]) > 0  # the fingers moved
    np.testing.assert_array_equal(fast["margin"].reshape(300, 4), margin)
    plain = plant().run_prescribed(*refs, margin)  # the damper acted
    assert not np.array_equal(plain["qvel"], fast["qvel"])


def test_batch_runs_do_not_depend_on_the_threads_or_the_order():
    """run_batch (the local-error pass) gives each run a zero warm start: the same end
    states, exactly, on one thread or two and with the batch reversed."""
    from compare.run import scenario
    from mujoco_model.plant import Plant

    scn = scenario.load("paper-disk")
    p = Plant(scn.system, scn.mujoco)
    p.place(scn.task.c0, scn.task.psi0)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    x = np.empty(mujoco.mj_stateSize(p.model, spec))
    mujoco.mj_getState(p.model, p.data, x, spec)
    x0 = np.repeat(x[None], 4, axis=0)
    ctrl = np.stack([np.full((200, 2), 0.3 + 0.05 * b) for b in range(4)])
    one = p.run_batch(x0, ctrl, nthread=1)
    two = p.run_batch(x0, ctrl, nthread=2)
    rev = p.run_batch(x0[::-1], ctrl[::-1], nthread=2)[::-1]
    assert np.all(np.isfinite(one)) and not np.array_equal(one[0], one[3])
    np.testing.assert_array_equal(one, two)
    np.testing.assert_array_equal(one, rev)


def test_feedback_reports_a_warning_with_its_time_and_the_record_before_it():
    """A NaN torque from the policy (MuJoCo's BADCTRL warning) in the third control
    interval of a rollout-stepped feedback run: a PlantError naming the warning, at a
    time inside that interval, carrying the steps before it (rollout clears the warning
    counters and stops the chunk there; the plant must not call it a reset)."""
    from compare.run import scenario
    from mujoco_model.plant import Plant, PlantError

    scn = scenario.load("paper-disk")
    p = Plant(scn.system, scn.mujoco)
    p.place(scn.task.c0, scn.task.psi0)
    calls = []

    def policy(plant, measured):
        calls.append(1)
        return np.array([np.nan, 0.37]) if len(calls) == 3 else np.array([0.35, 0.37])

    dt = p.model.opt.timestep
    with pytest.raises(PlantError, match="mjWARN_BADCTRL") as err:
        p.run_feedback(policy, 400, 40)
    assert 80 * dt - 1e-12 <= err.value.t <= 120 * dt + 1e-12
    assert 80 <= len(err.value.partial["t"]) < 120


def test_feedback_refuses_pins_that_rollout_would_drop():
    """rollout resets eq_active to the model's defaults: with the pins on, run_feedback
    refuses to run rather than silently dropping them."""
    from compare.run import scenario
    from mujoco_model.plant import Plant

    scn = scenario.load("paper-disk")
    p = Plant(scn.system, scn.mujoco)
    p.place(scn.task.c0, scn.task.psi0)
    p.data.eq_active[:] = 1
    with pytest.raises(ValueError, match="release"):
        p.run_feedback(lambda plant, measured: np.zeros(2), 40, 40)


@pytest.mark.parametrize("name", ["paper-disk", "square"])
def test_a_plant_without_the_skybox_steps_the_same_bit_for_bit(name):
    """The comparisons' plants go without the viewer's skybox (MuJoCo generates it at
    every build: ~14 ms); a texture acts on no physics, so the records of a pinned
    drive and of a torque-driven run are the same, bit for bit."""
    from mujoco_model.plant import Plant

    scn = scenario.load(name)
    records = []
    for sky in (True, False):
        plant = Plant(scn.system, scn.mujoco, pads=True, sky=sky)
        plant.place(scn.task.c0, scn.task.psi0)
        theta = np.tile(plant.state().theta, (200, 1)) + np.linspace(0.0, 0.02, 200)[:, None]
        pinned = plant.run_prescribed(theta, np.zeros_like(theta), np.zeros_like(theta))
        free = Plant(scn.system, scn.mujoco, sky=sky)
        free.place(scn.task.c0, scn.task.psi0)
        torque = free.run(np.full((300, 2), 0.3))
        records.append((pinned, torque, plant.model.ntex))
    (p1, t1, n1), (p2, t2, n2) = records
    assert n1 == n2 + 1  # the skybox is the one texture less
    for a, b in ((p1, p2), (t1, t2)):
        assert a.keys() == b.keys()
        for k in a:
            if isinstance(a[k], np.ndarray):
                nan = a[k].dtype.kind == "f"  # NaN where no reading: equal as NaN
                assert np.array_equal(a[k], b[k], equal_nan=nan), k
