"""Build Drake's model of the hand and the object from the analytic parameters.

The one place that knows pydrake's MultibodyPlant API.  Everything is generated from
an :class:`analytic.System` and :class:`~drake_model.settings.DrakeSettings`, with the
same geometry as the MuJoCo model (:mod:`mujoco_model.build`: the link boxes' contact
faces on the analytic link lines, the object's prisms), not parsed from the exported
MJCF: that rounds ε to 6 digits, and Drake's MJCF parser ignores the equality
coupling, the actuators and the contact filters.

- Bodies ``f1_upper, f1_lower, f2_upper, f2_lower`` on revolute joints of the same
  names (their angles are θ_i and εθ_i), world-aligned at θ = 0 with their origins at
  the joints, as in MuJoCo; the object on the planar joint ``object`` (x, y, ψ).
- The ε coupling: Drake's coupler constraint q_lower = ε q_upper (SAP's constraint
  machinery, which both offered approximations use).
- Actuators ``f1_motor, f2_motor`` on the upper joints (τ_i).
- Point contact: each link's box and the object's shape, with stiffness 2k each (Drake
  combines two in series to k) and the scenario's μ; links touch only the object.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from analytic.kinematics import palm_joints
from analytic.shapes import Disk
from analytic.system import System
from drake_model.settings import DrakeSettings
from mujoco_model.build import LINK_GEOMS, _finger_links, object_prisms

FINGER_JOINTS = (("f1_upper", "f1_lower"), ("f2_upper", "f2_lower"))
ACTUATORS = ("f1_motor", "f2_motor")


@dataclasses.dataclass
class DrakeModel:
    """The built diagram and what a run needs of it.

    Attributes:
        diagram: the Diagram (plant, scene graph and the torque source's input).
        plant: its MultibodyPlant; ``scene_graph``: its SceneGraph.
        link_geometry: GeometryId → (finger, link) of every link contact geometry.
        object_geometries: the object's GeometryIds.
        joints: name → Joint; ``object_joint``: the PlanarJoint.
    """

    diagram: object
    plant: object
    scene_graph: object
    link_geometry: dict
    object_geometries: tuple
    joints: dict
    object_joint: object


def _pydrake():
    try:
        import pydrake.all as pd
    except ImportError:  # an optional engine
        from analytic.errors import ParameterError

        raise ParameterError(
            "the Drake engine needs Drake: pip install 'twofinger[drake]'"
        ) from None
    return pd


def _material(pd, system: System, settings: DrakeSettings):
    props = pd.ProximityProperties()
    friction = pd.CoulombFriction(system.mu, system.mu)
    pd.AddContactMaterial(
        dissipation=settings.dissipation,
        point_stiffness=2.0 * settings.stiffness,
        friction=friction,
        properties=props,
    )
    props.AddProperty("material", "relaxation_time", settings.relaxation_time)
    return props


def build(
    system: System, settings: DrakeSettings | None = None, torque=None, noise=None
) -> DrakeModel:
    """The Drake diagram of ``system`` (see the module docstring).

    ``torque``: ``(t, tau)`` samples (s; (n, 2) N m) of an open-loop τ(t), linearly
    interpolated in between (a first-order hold: the discrete plant samples it at each
    step's start, as the MuJoCo replay interpolates its table to the steps) and held
    beyond; None exports the actuation input as the diagram's input port ``tau``.
    ``noise``: with ``torque``, ``(edges, draws)`` — (m + 1,) s and (m, 2) N m — an
    actuator noise added to it, draw j held over [edges[j], edges[j + 1])."""
    pd = _pydrake()
    settings = settings or DrakeSettings()
    builder = pd.DiagramBuilder()
    config = pd.MultibodyPlantConfig(
        time_step=settings.timestep,
        contact_model="point",
        discrete_contact_approximation=settings.approximation,
        adjacent_bodies_collision_filters=True,
        use_sampled_output_ports=False,
    )
    plant, scene_graph = pd.AddMultibodyPlant(config, builder)
    plant.mutable_gravity_field().set_gravity_vector([system.gravity[0], system.gravity[1], 0.0])
    props = _material(pd, system, settings)
    hand, t, hz = system.hand, settings.link_thickness, settings.half_height
    joints, link_geometry = {}, {}
    for i in (0, 1):
        parent = plant.world_body()
        pos = palm_joints(hand)[i]
        for k, link in enumerate(_finger_links(hand, i)):
            name = FINGER_JOINTS[i][k]
            body = plant.AddRigidBody(
                name,
                pd.SpatialInertia.MakeFromCentralInertia(
                    link.mass,
                    [link.h * link.u[0], link.h * link.u[1], 0.0],
                    pd.RotationalInertia(link.rho, link.rho, link.rho),
                ),
            )
            frame = plant.AddFrame(
                pd.FixedOffsetFrame(
                    f"{name}_joint_frame",
                    parent.body_frame(),
                    pd.RigidTransform([pos[0], pos[1], 0.0]),
                )
            )
            side = 1.0 if i == 0 else -1.0
            joints[name] = plant.AddJoint(
                pd.RevoluteJoint(name, frame, body.body_frame(), [0.0, 0.0, side])
            )
            # The contact box: its face on the analytic link line, extending to −m̂.
            centre = 0.5 * link.length_contact * link.u - 0.5 * t * link.mhat
            angle = float(np.arctan2(link.u[1], link.u[0]))
            pose = pd.RigidTransform(pd.RotationMatrix.MakeZRotation(angle), [*centre, 0.0])
            gid = plant.RegisterCollisionGeometry(
                body, pose, pd.Box(link.length_contact, t, 2.0 * hz), LINK_GEOMS[i][k], props
            )
            link_geometry[gid] = (i, k)
            parent, pos = body, hand.l_u * link.u
        upper, lower = FINGER_JOINTS[i]
        plant.AddCouplerConstraint(joints[lower], joints[upper], hand.epsilon, 0.0)
        plant.AddJointActuator(ACTUATORS[i], joints[upper])
    obj = plant.AddRigidBody(
        "object",
        pd.SpatialInertia.MakeFromCentralInertia(
            system.obj.m, [0.0, 0.0, 0.0], pd.RotationalInertia(*(3 * [system.obj.rho]))
        ),
    )
    object_joint = plant.AddJoint(pd.PlanarJoint("object", plant.world_frame(), obj.body_frame()))
    object_geometries = tuple(_object_geometry(pd, plant, obj, system, settings, props))
    plant.Finalize()
    # Links touch only the object: no link–link or finger–finger contact.
    manager = scene_graph.collision_filter_manager()
    manager.Apply(
        pd.CollisionFilterDeclaration().ExcludeWithin(pd.GeometrySet(list(link_geometry)))
    )
    if torque is None:
        builder.ExportInput(plant.get_actuation_input_port(), "tau")
    else:
        t, tau = (np.asarray(a, dtype=float) for a in torque)
        source = builder.AddSystem(
            pd.TrajectorySource(pd.PiecewisePolynomial.FirstOrderHold(t, tau.T))
        )
        out = source.get_output_port()
        if noise is not None:  # τ(t) + the actuator noise, each draw held over its interval
            edges, draws = (np.asarray(a, dtype=float) for a in noise)
            held = pd.PiecewisePolynomial.ZeroOrderHold(edges, np.vstack([draws, draws[-1:]]).T)
            adder = builder.AddSystem(pd.Adder(2, 2))
            builder.Connect(out, adder.get_input_port(0))
            builder.Connect(
                builder.AddSystem(pd.TrajectorySource(held)).get_output_port(),
                adder.get_input_port(1),
            )
            out = adder.get_output_port()
        builder.Connect(out, plant.get_actuation_input_port())
    diagram = builder.Build()
    return DrakeModel(
        diagram=diagram,
        plant=plant,
        scene_graph=scene_graph,
        link_geometry=link_geometry,
        object_geometries=object_geometries,
        joints=joints,
        object_joint=object_joint,
    )


def _object_geometry(pd, plant, body, system: System, settings: DrakeSettings, props):
    """The object's collision geometry: a disk as a sphere of its radius (its section
    by z = 0 is the disk, as in MuJoCo), any other shape as convex prisms."""
    if isinstance(system.obj, Disk):
        yield plant.RegisterCollisionGeometry(
            body, pd.RigidTransform(), pd.Sphere(system.obj.radius), "object", props
        )
        return
    hz = settings.half_height
    for k, piece in enumerate(object_prisms(system, settings)):
        lines = [f"v {x:.17g} {y:.17g} {z:.17g}" for z in (-hz, hz) for x, y in piece]
        n = len(piece)
        # Convex hulls need vertices only; a face list keeps the file a valid mesh.
        lines.append("f " + " ".join(str(j + 1) for j in range(n)))
        lines.append("f " + " ".join(str(2 * n - j) for j in range(n)))
        text = "\n".join(lines) + "\n"
        mesh = pd.InMemoryMesh(mesh_file=pd.MemoryFile(text, ".obj", f"object_{k}.obj"))
        name = "object" if k == 0 else f"object_{k}"
        yield plant.RegisterCollisionGeometry(
            body, pd.RigidTransform(), pd.Convex(mesh), name, props
        )
