"""Build the MuJoCo model of the hand and the object from the analytic parameters.

The one place that knows MJCF: everything is generated with ``mujoco.MjSpec`` from a
:class:`analytic.System` and :class:`MujocoSettings` (mujoco_model/README.md gives
the derivation step by step).  Public names users can script against:

- joints ``f1_upper, f1_lower, f2_upper, f2_lower`` (hinges whose angles *are* the
  paper's θ_i and εθ_i) and ``object_x, object_y, object_rot`` (c and ψ);
- actuators ``f1_motor, f2_motor`` (the paper's τ_i, on the upper joints);
- link contact geoms ``f1_upper_link, f1_lower_link, f2_upper_link, f2_lower_link``;
  object geoms whose names start with ``object`` (a polygon's contact spheres
  ``object_vertex_{k}`` at its hull vertices k, its prisms then drawn only).

The world frame is the paper's (x from o_1 to o_2, y up, z out of the plane), the
bodies are world-aligned at qpos = 0, which is θ = 0.

For viewing (no effect on the physics): camera ``grasp`` looking along −z at the hand's
workspace (:func:`analytic.kinematics.view_box`), the free camera on the same view, a
headlight and a directional light, a 1280×960 offscreen buffer, a skybox and a 1 cm
grid behind the plane, and an orientation bar on the object; :func:`to_xml` adds
keyframes (``twofinger export-mjcf`` the IK start as ``start``).
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np

from analytic.kinematics import SIDE, link_frames, palm_joints, view_box
from analytic.shapes import Disk, Polygon, SmoothCurve
from analytic.system import System
from mujoco_model.polygon import convex_pieces
from mujoco_model.settings import MujocoSettings

JOINTS = ("f1_upper", "f1_lower", "f2_upper", "f2_lower", "object_x", "object_y", "object_rot")
ACTUATORS = ("f1_motor", "f2_motor")
#: The kinematic drive's pad joints (slides along m̂), present only in a model built
#: with ``pads=True``.
PAD_JOINTS = ("f1_upper_pad", "f1_lower_pad", "f2_upper_pad", "f2_lower_pad")
LINK_GEOMS = (("f1_upper_link", "f1_lower_link"), ("f2_upper_link", "f2_lower_link"))
#: The name prefix of a polygon's vertex spheres (:func:`vertex_spheres`).
VERTEX_GEOM = "object_vertex_"

# Collision filtering: links (contype 0, conaffinity 1) touch only the object
# (contype 1, conaffinity 0) — no finger–palm or link–link contacts.
_LINK_BITS = (0, 1)
_OBJECT_BITS = (1, 0)

#: Two contact sensors per link (body1 = link, body2 = object, so normals point from
#: the link into the object):
#: - "{finger}_{link}_force": reduce "netforce", data "found force pos" — the net
#:   force of all the link's contacts, in the world frame, at their force-weighted
#:   centroid (7 numbers);
#: - "{finger}_{link}_near": reduce "mindist", data "found dist normal tangent linvel"
#:   — the closest contact's distance, frame and relative velocity (11 numbers).
SENSOR_NET = {"found": 0, "force": slice(1, 4), "pos": slice(4, 7)}
SENSOR_NEAR = {
    "found": 0,
    "dist": 1,
    "normal": slice(2, 5),
    "tangent": slice(5, 8),
    "linvel": slice(8, 11),
}
SENSOR_BLOCK = 18  # per link: 7 + 11
_NET, _NEAR = (19, 3, 1), (233, 1, 1)  # (data bitfield, reduce, num)

_INTEGRATOR = {
    "Euler": mujoco.mjtIntegrator.mjINT_EULER,
    "RK4": mujoco.mjtIntegrator.mjINT_RK4,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
}
_CONE = {"pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL, "elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC}


def _zquat(direction) -> list[float]:
    """Quaternion of the rotation about z taking x to ``direction`` (planar)."""
    a = math.atan2(direction[1], direction[0])
    return [math.cos(a / 2), 0.0, 0.0, math.sin(a / 2)]


def _inertial(body, mass: float, com, izz: float) -> None:
    """Explicit inertial: ``izz`` about the COM's z axis.  The in-plane axes never act in
    a planar model; they get izz too, so A + B ≥ C holds with a wide margin even after
    the 6-digit rounding of MuJoCo's XML writer."""
    body.explicitinertial = True
    body.mass = mass
    body.ipos = [com[0], com[1], 0.0]
    body.inertia = [izz, izz, izz]


def _contact(geom, system: System, settings: MujocoSettings, bits) -> None:
    geom.contype, geom.conaffinity = bits
    geom.condim = 3
    geom.friction = [system.mu, 0.0, 0.0]
    geom.solref = list(settings.solref_contact)
    geom.solimp = list(settings.solimp_contact)
    geom.margin = 0.0  # the surface is where the analytic one is: no inflation
    geom.gap = settings.contact_gap  # reported while within the gap, forces only at contact
    geom.mass = 0.0  # inertia comes from the explicit inertials


def _visual(body, kind, size, pos=(0, 0, 0), quat=(1, 0, 0, 0), rgba=(0.3, 0.3, 0.35, 1)):
    g = body.add_geom(type=kind, size=list(size), pos=list(pos), quat=list(quat))
    g.contype = g.conaffinity = 0
    g.group = 1
    g.mass = 0.0
    g.rgba = list(rgba)
    return g


@dataclasses.dataclass(frozen=True)
class _Link:
    """One link of a finger, as the builder needs it (lengths m, mass kg, inertia about
    the COM kg m²)."""

    name: str  # the contact geom's name
    u: np.ndarray  # unit direction from the joint along the link
    mhat: np.ndarray  # the link normal m̂ towards the object
    length_contact: float
    length_link: float
    mass: float
    h: float  # joint → COM along the link
    rho: float


def _add_link(body, link: _Link, system: System, settings: MujocoSettings, pad: bool) -> None:
    """A link along ``link.u`` from the body origin: inertial, contact box, visual capsule.

    The box's contact face lies exactly on the analytic link line (the box extends to
    the far side, −m̂), from the joint to the contact-surface length; ``face_offset``
    moves it along m̂, and a polygon's vertex spheres (:func:`vertex_spheres`) move it
    back by their radius.  With ``pad`` the box sits on a child body ``{body}_pad`` of
    mass ``settings.pad_mass`` that slides along m̂ (joint ``{body}_pad``, at 0 the
    face is on the line): the kinematic drive's normal-only compliance
    (mujoco_model/README.md, "Kinematic drives"); the link's own inertia is unchanged.
    """
    _inertial(body, link.mass, link.h * link.u, link.rho)
    t, hz = settings.link_thickness, settings.half_height
    holder = body
    if pad:
        holder = body.add_body(name=f"{body.name}_pad")
        holder.add_joint(
            name=f"{body.name}_pad",
            type=mujoco.mjtJoint.mjJNT_SLIDE,
            axis=[link.mhat[0], link.mhat[1], 0.0],
        )
        # A point mass along m̂; the tiny rotational inertia never acts (no hinge).
        _inertial(holder, settings.pad_mass, (0.0, 0.0), 1e-12)
    offset = settings.face_offset - vertex_spheres(system, settings)
    centre = 0.5 * link.length_contact * link.u + (offset - 0.5 * t) * link.mhat
    g = holder.add_geom(
        name=link.name,
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[0.5 * link.length_contact, 0.5 * t, hz],
        pos=[centre[0], centre[1], 0.0],
        quat=_zquat(link.u),
    )
    _contact(g, system, settings, _LINK_BITS)
    g.rgba = [0.55, 0.55, 0.6, 0.5]
    mid = 0.5 * link.length_link * link.u - 0.5 * t * link.mhat
    _visual(
        body,
        mujoco.mjtGeom.mjGEOM_CAPSULE,
        (0.5 * t, 0.5 * link.length_link, 0),
        pos=(mid[0], mid[1], 0),
        quat=_zrot_capsule(link.u),
    )


def _zrot_capsule(u) -> list[float]:
    """Capsules lie along their z axis: rotate z onto the in-plane direction u."""
    # First turn z onto x (about y by +90°), then x onto u (about z).
    qy = np.array([math.cos(math.pi / 4), 0.0, math.sin(math.pi / 4), 0.0])
    qz = np.array(_zquat(u))
    out = np.zeros(4)
    mujoco.mju_mulQuat(out, qz, qy)
    return out.tolist()


def object_prisms(system: System, settings: MujocoSettings) -> list[np.ndarray]:
    """The object as convex polygons (body frame, m), each to become a prism mesh.

    Smooth curves are sampled at equal steps of the outward-normal angle ϑ, with the
    step set so that the chord error R(1 − cos(Δϑ/2)) stays below
    ``settings.curve_error`` for the largest radius of curvature R on the curve.
    Concave polygons are split into convex pieces (MuJoCo collides a mesh's convex
    hull).
    """
    obj = system.obj
    if isinstance(obj, Polygon):
        return convex_pieces(np.asarray(obj.z))
    if isinstance(obj, SmoothCurve):
        n = prism_samples(system, settings)
        sup = obj.support(np.linspace(0.0, 2 * math.pi, n, endpoint=False))
        return [np.asarray(sup.gamma)]
    raise TypeError(f"no MuJoCo geometry for {type(obj).__name__}")


def prism_samples(system: System, settings: MujocoSettings) -> int:
    """Vertices of a smooth object's prism: equal steps Δϑ = 2π/n of the outward
    normal with R_max (1 − cos(Δϑ/2)) ≤ ``curve_error`` (R_max: the largest radius of
    curvature, 1/κ = h + h'').  The prism's facet normals then lie within Δϑ/2 of the
    curve's, and its vertices within R_max·Δϑ/2 of the support point."""
    probe = system.obj.support(np.linspace(0.0, 2 * math.pi, 4096, endpoint=False))
    r_max = float(np.max(probe.h + probe.h2))
    dtheta = 2.0 * math.acos(max(-1.0, 1.0 - settings.curve_error / r_max))
    return max(16, math.ceil(2 * math.pi / dtheta))


def curve_chord_error(system: System, settings: MujocoSettings) -> float:
    """Largest distance between a smooth object's boundary and its prism (m), measured
    on a dense sampling of the true curve (0 for disks and polygons)."""
    obj = system.obj
    if isinstance(obj, Disk | Polygon):
        return 0.0
    (pts,) = object_prisms(system, settings)
    vt = np.linspace(0.0, 2 * math.pi, 20000, endpoint=False)
    e = np.stack([np.cos(vt), np.sin(vt)], axis=1)
    h_true = obj.support(vt).h
    h_poly = np.max(e @ pts.T, axis=1)
    return float(np.max(h_true - h_poly))


def vertex_spheres(system: System, settings: MujocoSettings) -> float:
    """The radius of the object's vertex spheres (m), 0 where it has none.

    A polygon with ``settings.vertex_radius`` > 0 collides through one sphere at each
    hull vertex, and the link faces move back by the radius, so that a sphere touches
    a face exactly where its vertex reaches the analytic link line (sphere–box is
    MuJoCo's closed-form test: the distance is the vertex's to the line, to rounding).
    An edge lying on a link then touches at both ends, and MuJoCo's force-weighted
    centroid of the two is the edge's centre of pressure.  The convex mesh gives one
    point per face instead, which jumps between the edge's ends
    (docs/edge-contact.md, "MuJoCo's side of a flush face")."""
    return settings.vertex_radius if isinstance(system.obj, Polygon) else 0.0


def _add_object(spec, system: System, settings: MujocoSettings) -> None:
    body = spec.worldbody.add_body(name="object")
    # The body is never rotated: slide axes live in its frame (docs/mujoco-and-rerun.md).
    body.add_joint(name="object_x", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1, 0, 0])
    body.add_joint(name="object_y", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 1, 0])
    body.add_joint(name="object_rot", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 0, 1])
    _inertial(body, system.obj.m, (0.0, 0.0), system.obj.rho)
    hz = settings.half_height
    rgba = [0.2, 0.45, 0.8, 0.8]
    # Orientation mark (visual only): a bar from c to the shape's mark q, so that ψ
    # shows in a render, as in the figures and the recording.
    q = system.obj.mark()
    r = float(np.hypot(*q))
    _visual(
        body,
        mujoco.mjtGeom.mjGEOM_BOX,
        (0.5 * r, 0.05 * system.obj.size, 1.05 * hz),
        pos=(0.5 * q[0], 0.5 * q[1], 0.0),
        quat=_zquat(q),
        rgba=(0.1, 0.15, 0.3, 1),
    )
    obj_r = getattr(system.obj, "radius", 0.0)
    if isinstance(system.obj, Disk):
        # Collides as a sphere of the disk's radius: its section by the plane z = 0 is
        # the disk and every face it meets spans z = 0, so contact point, normal and
        # distance are the cylinder's, from MuJoCo's closed-form sphere–box test
        # instead of the general convex search a cylinder needs (a third of a step's
        # time; the search's own tolerance moved |Δc| by 0.03 µm).  It is drawn as
        # the cylinder (group 3 is hidden in renders and viewers by default).
        g = body.add_geom(name="object", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[obj_r, 0, 0])
        _contact(g, system, settings, _OBJECT_BITS)
        g.group, g.rgba = 3, [0, 0, 0, 0]
        _visual(body, mujoco.mjtGeom.mjGEOM_CYLINDER, (obj_r, hz, 0), rgba=rgba)
        return
    radius = vertex_spheres(system, settings)
    for k, piece in enumerate(object_prisms(system, settings)):
        name = "object" if k == 0 else f"object_{k}"
        verts = np.concatenate(
            [np.c_[piece, np.full(len(piece), -hz)], np.c_[piece, np.full(len(piece), hz)]]
        )
        spec.add_mesh(name=f"{name}_mesh", uservert=verts.ravel().tolist())
        g = body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_MESH, meshname=f"{name}_mesh")
        _contact(g, system, settings, (0, 0) if radius > 0.0 else _OBJECT_BITS)
        g.rgba = rgba
    if radius > 0.0:
        # The contacts: a sphere at every hull vertex, in the plane z = 0 (the links'
        # faces sit ``radius`` behind the analytic lines, :func:`_add_link`).
        for k in system.obj.hull:
            x, y = system.obj.z[k]
            g = body.add_geom(
                name=f"{VERTEX_GEOM}{k}",
                type=mujoco.mjtGeom.mjGEOM_SPHERE,
                size=[radius, 0, 0],
                pos=[float(x), float(y), 0.0],
            )
            _contact(g, system, settings, _OBJECT_BITS)
            g.group, g.rgba = 3, [0, 0, 0, 0]


def _set_options(spec, system: System, settings: MujocoSettings) -> None:
    spec.modelname = "twofinger"
    spec.compiler.degree = False  # radians everywhere (MuJoCo 4 defaults to degrees)
    opt = spec.option
    opt.timestep = settings.timestep
    opt.integrator = _INTEGRATOR[settings.integrator]
    opt.cone = _CONE[settings.cone]
    opt.impratio = settings.impratio
    opt.noslip_iterations = settings.noslip_iterations
    opt.gravity = [system.gravity[0], system.gravity[1], 0.0]
    if not settings.multiccd:
        opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_MULTICCD
    opt.ccd_tolerance = settings.ccd_tolerance


def _finger_links(hand, i: int) -> tuple[_Link, _Link]:
    """Finger i's (upper, lower) links at θ = 0, i.e. qpos = 0."""
    l_all, m_all = link_frames(hand, [0.0, 0.0])
    upper = {"length_link": hand.l_u, "mass": hand.m_u, "h": hand.h_u, "rho": hand.rho_u}
    lower = {"length_link": hand.l_l, "mass": hand.m_l, "h": hand.h_l, "rho": hand.rho_l}
    return tuple(
        _Link(
            name=LINK_GEOMS[i][k],
            u=SIDE[i] * l_all[i, k],  # from the joint along the link
            mhat=m_all[i, k],
            length_contact=hand.contact_lengths[k],
            **inertial,
        )
        for k, inertial in enumerate((upper, lower))
    )


def _add_finger(spec, system: System, settings: MujocoSettings, i: int, pads: bool) -> None:
    """Finger i: body ``f{i}_upper`` at o_i and its child ``f{i}_lower`` at j_i(0)
    (eq. (3)), each with a hinge about (0, 0, ±1) whose angle is θ_i resp. εθ_i, and
    its link (:func:`_add_link`); then the finger's equalities and motor
    (:func:`_add_drive`)."""
    hand, f = system.hand, f"f{i + 1}"
    parent, pos = spec.worldbody, palm_joints(hand)[i]
    for part, link in zip(("upper", "lower"), _finger_links(hand, i), strict=True):
        body = parent.add_body(name=f"{f}_{part}", pos=[pos[0], pos[1], 0.0])
        j = body.add_joint(
            name=f"{f}_{part}", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 0, SIDE[i]]
        )
        j.armature = settings.armature
        j.frictionloss = settings.joint_frictionloss
        # Dry friction as stiff as the contacts (MuJoCo's default, a 20 ms time
        # constant, lets a finger creep at 13 % of its free speed under half the
        # friction torque within 10 ms: measured).
        j.solref_friction = list(settings.solref_contact)
        j.damping = [settings.joint_damping, 0.0, 0.0]  # linear (MuJoCo 4: a, b, c)
        _add_link(body, link, system, settings, pads)
        parent, pos = body, hand.l_u * link.u  # the lower body sits at j_i
    _add_drive(spec, hand, settings, f)


def _add_drive(spec, hand, settings: MujocoSettings, f: str) -> None:
    """Finger ``f``'s ε coupling, its motor on the upper joint, and its (inactive)
    prescribed-finger pin."""
    eq = spec.add_equality(type=mujoco.mjtEq.mjEQ_JOINT, name1=f"{f}_lower", name2=f"{f}_upper")
    eq.name = f"{f}_coupling"
    eq.data[0:5] = [0.0, hand.epsilon, 0.0, 0.0, 0.0]  # lower = ε · upper
    eq.solref = list(settings.solref_coupling)
    eq.solimp = list(settings.solimp_coupling)
    act = spec.add_actuator(
        name=f"{f}_motor", target=f"{f}_upper", trntype=mujoco.mjtTrn.mjTRN_JOINT
    )
    act.gear[0] = 1.0  # generalized force along θ_i: τ_i δθ_i is its virtual work
    # Prescribed-finger mode (off unless switched on, mujoco_model.plant): a one-joint
    # equality pins the upper joint to eq_data[0]; the contact solve then sees a rigid
    # finger moving with its true velocity.
    pin = spec.add_equality(type=mujoco.mjtEq.mjEQ_JOINT, name1=f"{f}_upper")
    pin.name = f"{f}_prescribe"
    pin.data[0:5] = [0.0, 0.0, 0.0, 0.0, 0.0]
    pin.solref = list(settings.solref_coupling)
    pin.solimp = list(settings.solimp_coupling)
    pin.active = False


def _add_sensors(spec, pads: bool) -> None:
    """The two contact sensors of every link (:data:`SENSOR_NET`, :data:`SENSOR_NEAR`),
    on the link's body, or its pad's with ``pads``."""
    for i in (0, 1):
        for link in ("upper", "lower"):
            for tag, prm in (("force", _NET), ("near", _NEAR)):
                sen = spec.add_sensor(
                    name=f"f{i + 1}_{link}_{tag}",
                    type=mujoco.mjtSensor.mjSENS_CONTACT,
                    objtype=mujoco.mjtObj.mjOBJ_BODY,
                    objname=f"f{i + 1}_{link}" + ("_pad" if pads else ""),
                    reftype=mujoco.mjtObj.mjOBJ_BODY,
                    refname="object",
                )
                sen.intprm[0:3] = list(prm)


#: Offscreen framebuffer of every model, px: large enough for a 1280×960 render.
OFFSCREEN = (1280, 960)
#: The fixed camera on the grasp, looking along −z with x right and y up (the paper's
#: view of the plane); the free camera starts from the same view.
CAMERA = "grasp"
CAMERA_FOVY = 45.0  # degrees (MuJoCo's default)


def _add_view(spec, centre, half_extent: float, half_height: float, sky: bool = True) -> None:
    """What a viewer needs, after Menagerie's models: an offscreen buffer of
    :data:`OFFSCREEN`, a headlight, a directional light from the viewer's side, the
    :data:`CAMERA` framing a square of ``half_extent`` (m) about ``centre`` and the
    free camera's start on the same view (``statistic`` and the global azimuth and
    elevation), a skybox (``sky``) and a 1 cm grid behind the plane
    (:func:`_add_backdrop`).  None of it acts on the physics."""
    vis = spec.visual
    vis.global_.offwidth, vis.global_.offheight = OFFSCREEN
    vis.global_.azimuth, vis.global_.elevation = 90.0, -90.0  # look along −z, y up
    vis.headlight.ambient = [0.3, 0.3, 0.3]
    vis.headlight.diffuse = [0.4, 0.4, 0.4]
    vis.headlight.specular = [0.0, 0.0, 0.0]
    distance = half_extent / math.tan(math.radians(0.5 * CAMERA_FOVY))
    spec.stat.center = [centre[0], centre[1], 0.0]
    spec.stat.extent = 2.0 * half_extent
    _add_backdrop(spec, centre, 4.0 * half_extent, -2.0 * half_height, sky)
    light = spec.worldbody.add_light(name="key", pos=[centre[0], centre[1], 2 * distance])
    light.dir = [0.0, 0.0, -1.0]
    light.type = mujoco.mjtLightType.mjLIGHT_DIRECTIONAL
    light.diffuse = [0.4, 0.4, 0.4]
    cam = spec.worldbody.add_camera(name=CAMERA, pos=[centre[0], centre[1], distance])
    cam.fovy = CAMERA_FOVY  # a camera looks along its own −z: identity quat, world −z


GRID = 0.01  # m, the backdrop's grid spacing


def _add_backdrop(spec, centre, half: float, z: float, sky: bool = True) -> None:
    """Menagerie's gradient skybox (``sky``), and a visual-only plane at depth ``z`` (m)
    behind the model's plane with a :data:`GRID` grid, so that a render shows the scale.

    MuJoCo makes the 512×3072 skybox at every compile: 13.7 of the model's 14.3 ms, and
    4.7 MB.  A plant that only steps (a comparison's) goes without it: a texture acts on
    no physics (its records are the same bit for bit, tested)."""
    if sky:
        box = spec.add_texture(name="skybox", type=mujoco.mjtTexture.mjTEXTURE_SKYBOX)
        box.builtin = mujoco.mjtBuiltin.mjBUILTIN_GRADIENT
        box.rgb1, box.rgb2, box.width, box.height = [0.3, 0.5, 0.7], [0.0] * 3, 512, 3072
    grid = spec.add_texture(name="grid", type=mujoco.mjtTexture.mjTEXTURE_2D)
    grid.builtin, grid.mark = mujoco.mjtBuiltin.mjBUILTIN_CHECKER, mujoco.mjtMark.mjMARK_EDGE
    grid.rgb1 = grid.rgb2 = [0.62, 0.62, 0.6]
    grid.markrgb, grid.width, grid.height = [0.4, 0.4, 0.4], 256, 256
    mat = spec.add_material(name="grid", texrepeat=[1.0 / GRID, 1.0 / GRID], texuniform=True)
    mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "grid"
    g = _visual(spec.worldbody, mujoco.mjtGeom.mjGEOM_PLANE, (half, half, GRID), rgba=(1, 1, 1, 1))
    g.name, g.pos, g.material, g.group = "backdrop", [centre[0], centre[1], z], "grid", 0


def build_spec(
    system: System, settings: MujocoSettings | None = None, pads: bool = False, sky: bool = True
) -> mujoco.MjSpec:
    """The MjSpec of the hand and object of ``system`` (MJCF via ``spec.to_xml()``).

    ``pads``: put each link's contact box on a normal-only pad (:func:`_add_link`), for
    the compliant kinematic drive; the torque-driven comparisons use the plain model.
    ``sky``: with the viewer's skybox (:func:`_add_backdrop`; a plant that only steps
    goes without).
    """
    settings = settings or MujocoSettings()
    spec = mujoco.MjSpec()
    _set_options(spec, system, settings)
    _add_view(spec, *view_box(system.hand), settings.half_height, sky)
    _visual(
        spec.worldbody,
        mujoco.mjtGeom.mjGEOM_BOX,
        (0.5 * system.hand.palm_width, 0.004, 0.004),
        pos=(0, 0.004, 0),
    )
    for i in (0, 1):
        _add_finger(spec, system, settings, i, pads)
    _add_object(spec, system, settings)
    _add_sensors(spec, pads)
    return spec


def build_model(
    system: System, settings: MujocoSettings | None = None, pads: bool = False, sky: bool = True
) -> mujoco.MjModel:
    """Compile :func:`build_spec`."""
    return build_spec(system, settings, pads, sky).compile()


def to_xml(
    system: System,
    settings: MujocoSettings | None = None,
    pads: bool = False,
    keyframes: dict[str, np.ndarray] | None = None,
) -> str:
    """Standalone MJCF text (meshes inline) that MuJoCo loads on its own.

    ``keyframes``: name → qpos (in the model's joint order, :data:`JOINTS`), e.g. the
    scenario's IK start as ``start`` (:func:`mujoco_model.state.start_qpos`).
    """
    spec = build_spec(system, settings, pads)
    for name, qpos in (keyframes or {}).items():
        spec.add_key(name=name, qpos=[float(q) for q in qpos])
    spec.compile()
    return spec.to_xml()
