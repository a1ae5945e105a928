"""MuJoCo contact and solver settings of a scenario: part of the experiment, recorded
with every output.  Plain data (no MuJoCo import), validated like the parameters.

The defaults are what the torque-driven and rigid comparisons run and what a
scenario's ``[mujoco]`` table starts from; the kinematic comparison chooses its
timestep, contact time constant and pad mass from the task instead
(mujoco_model/compliance.py, docs/mujoco-settings.md).  Why each default is what it
is: docs/mujoco-settings.md and mujoco_model/README.md ("Settings, measured").
"""

from __future__ import annotations

import dataclasses

from analytic.errors import ParameterError
from analytic.params import check_vector, owned, spec, validate_fields

INTEGRATORS = ("Euler", "RK4", "implicit", "implicitfast")
CONES = ("pyramidal", "elliptic")
#: How the kinematic drive treats the depth MuJoCo's soft contact needs for its force:
#: carried by the link geoms' contact margins, step by step, at the analytic force and
#: slip (mujoco_model/compliance.py), or left to the bodies' overlap.
DEPTH_COMPENSATIONS = ("margin", "none")


#: The softest contact time constant a setting may ask for, s (the default is 5e-5 s;
#: at 0.1 s a 5 N squeeze sinks the disk by centimetres).
SOLREF_TC_MAX = 0.1
#: A solref damping ratio's range: below 0.01 the contact rings for hundreds of periods
#: (and the automatic choice's laws, which take ζ ≈ 1, do not hold), above 100 it is a
#: dashpot with no spring left.
DAMPING_RATIO = (0.01, 100.0)
#: solimp's dmin and dmax: MuJoCo clamps the impedance to [mjMINIMP, mjMAXIMP].
IMPEDANCE = (1e-4, 0.9999)


@dataclasses.dataclass(frozen=True)
class MujocoSettings:
    """Solver and contact settings of the MuJoCo model.

    Attributes:
        timestep: s.
        integrator: one of Euler, RK4, implicit, implicitfast.
        cone: friction cone, pyramidal or elliptic.
        impratio: ratio of frictional to normal constraint impedance (elliptic cones).
        noslip_iterations: post-solve iterations that remove slip where sticking.
        solref_contact, solimp_contact: contact softness (MuJoCo's solref/solimp).
        solref_coupling, solimp_coupling: softness of the ε joint equalities.
        link_thickness: thickness of the link boxes behind their contact faces, m.
        face_offset: the contact faces' offset from the analytic link lines along m̂
            (towards the object), m; 0 puts them on the lines.  Nonzero only to probe
            how agreement depends on the link geometry.
        half_height: half of the prisms' extent along z, m (the model is planar).
        curve_error: largest distance between a smooth object and its prism, m.
        armature: joint armature on the finger joints, kg m² (0 keeps M exact).
        joint_frictionloss, joint_damping: Coulomb friction (N m) and viscous damping
            (N m s/rad) on the finger joints, which the analytic model has not (0).
        contact_gap: detection distance beyond touching (MuJoCo 4's ``gap``), m.
        pad_mass: mass of each link's normal-only pad in the compliant kinematic drive,
            kg (mujoco_model/README.md, "Kinematic drives": MuJoCo's sliding contact
            needs normal mobility; a pad of mass m_p carries a force F at a penetration
            of about F·t_c²/m_p, t_c the contact time constant).
        multiccd: MuJoCo's multi-point convex collision.  Off: with it, a polygon's
            edge within 5.13° of a link (MuJoCo's face tolerance, dot < −0.996) makes
            its vertex contact a face contact with the edge's normal, a normal the
            analytic vertex contact has not (mujoco_model/README.md, "Vertex contacts").
        vertex_radius: a polygon collides through one sphere of this radius at each
            vertex of its convex hull, with the link faces moved back by the radius,
            so that a vertex touches where the analytic one does and an edge lying
            flat on a link touches at both ends (its centre of pressure readable);
            0 collides the convex mesh prism instead (one point per face).  The
            friction force then acts the radius behind the vertex: an error of
            radius × friction in the object's torque.
        ccd_tolerance: the convex collision's tolerance, m; one point per contact takes
            its depth from it, so it must sit far below the µm depths of the contacts.
        depth_compensation: the kinematic drive's treatment of the depth MuJoCo's soft
            contact needs for its force: ``"margin"`` (each link geom's contact margin
            carries the depth of MuJoCo's law at the analytic force and slip of the
            step, :mod:`mujoco_model.compliance`: the object sits where the rigid
            analytic contact puts it, and the contact point on its surface) or
            ``"none"`` (the object sinks that deep between the fingers).
        object_damping: the kinematic drive's contact damper on the object's normal
            velocity relative to each contacting link, as a share of the damping that
            is critical for the object's own effective normal mass
            (:func:`mujoco_model.compliance.object_damper`); 0: none.  The pads' reset
            leaves MuJoCo's contact damped for the pad's mass alone, so a grasp locked
            by a flush edge rings at damping ratios ~0.003 without it.
    """

    timestep: float = spec(
        2.5e-5,
        unit="s",
        lo=0.0,
        hi=0.01,
        lo_open=True,
        source="measured: twofinger converge (reports/converge-paper-disk.md)",
    )
    integrator: str = "Euler"
    cone: str = "elliptic"
    impratio: float = spec(
        100.0,
        unit="-",
        lo=1.0,
        hi=1e3,
        source="measured: creep 1.6e-5 mm/s at 100, 1.6e-4 at 10; at most a decade above "
        "(MuJoCo warns of instability at 1e300)",
    )
    noslip_iterations: int = spec(
        0, unit="-", lo=0, hi=1000, integer=True, source="measured: no effect in this planar model"
    )
    # MuJoCo's solref (time constant, damping ratio) and solimp (dmin, dmax, width,
    # midpoint, power), checked in __post_init__.
    solref_contact: tuple[float, float] = owned(
        (5e-5, 1.0), unit="(s, -)", source="measured: twofinger converge"
    )
    solimp_contact: tuple[float, ...] = owned(
        (0.99, 0.999, 0.001, 0.5, 2.0), unit="(-, -, m, -, -)", source="model choice"
    )
    solref_coupling: tuple[float, float] = owned(
        (5e-5, 1.0), unit="(s, -)", source="measured: coupling error 4e-9 rad"
    )
    solimp_coupling: tuple[float, ...] = owned(
        (0.9999, 0.9999, 0.001, 0.5, 2.0), unit="(-, -, m, -, -)", source="model choice"
    )
    link_thickness: float = spec(
        0.004,
        unit="m",
        lo=1e-4,
        hi=0.1,
        source="model choice; at most 10 cm: a box thicker than the links are long is no link",
    )
    face_offset: float = spec(
        0.0, unit="m", lo=-0.01, hi=0.01, source="model choice: on the analytic line"
    )
    half_height: float = spec(
        0.01, unit="m", lo=1e-4, hi=1.0, source="model choice; the planar prisms' half extent"
    )
    curve_error: float = spec(1e-7, unit="m", lo=1e-9, hi=1e-3, source="model choice")
    armature: float = spec(
        0.0,
        unit="kg m^2",
        lo=0.0,
        hi=1.0,
        source="model choice; at most 1 kg m², ~1e4 × the finger links' inertias",
    )
    # Joint friction the analytic model does not have (a plant perturbation, paper
    # §VIII): MuJoCo's frictionloss (Coulomb, a constraint row per joint) and damping
    # on all four finger joints.  0 keeps the plant the analytic model.
    joint_frictionloss: float = spec(0.0, unit="N m", lo=0.0, hi=10.0, source="model choice")
    joint_damping: float = spec(0.0, unit="N m s/rad", lo=0.0, hi=100.0, source="model choice")
    contact_gap: float = spec(
        1e-3,
        unit="m",
        lo=0.0,
        hi=0.01,
        source="model choice: contacts are reported (inactive, no force) up to this "
        "distance, so a touching contact is always in mjData.contact (MuJoCo 4 gap)",
    )

    pad_mass: float = spec(
        0.0025,
        unit="kg",
        lo=1e-9,  # 1 µg: MuJoCo refuses a body below 1e-15 kg; the choice took 0.66 mg
        hi=10.0,
        source="measured: twofinger converge (reports/converge-paper-disk.md)",
    )
    multiccd: bool = False
    vertex_radius: float = spec(
        1e-6,
        unit="m",
        lo=0.0,
        hi=1e-3,
        source="measured: at 1 µm the early windows are the mesh's, at 10 µm the "
        "friction's moment arm shows (docs/edge-contact.md, 'MuJoCo's polygon')",
    )
    ccd_tolerance: float = spec(
        1e-10, unit="m", lo=1e-15, hi=1e-3, source="measured: quad-03 (mujoco_model/README.md)"
    )
    depth_compensation: str = "margin"
    object_damping: float = spec(
        1.0,
        unit="-",
        lo=0.0,
        hi=10.0,
        source="model choice: critical for the object's own normal mass "
        "(docs/edge-contact.md, 'The drive's ring')",
    )

    def __post_init__(self):
        validate_fields(self)
        if self.integrator not in INTEGRATORS:
            raise ParameterError(
                f"MujocoSettings.integrator must be one of {', '.join(INTEGRATORS)}, "
                f"got {self.integrator!r}"
            )
        if not isinstance(self.multiccd, bool):
            raise ParameterError(
                f"MujocoSettings.multiccd must be true or false, got {self.multiccd!r}"
            )
        if self.depth_compensation not in DEPTH_COMPENSATIONS:
            raise ParameterError(
                f"MujocoSettings.depth_compensation must be one of "
                f"{', '.join(DEPTH_COMPENSATIONS)}, got {self.depth_compensation!r}"
            )
        if self.cone not in CONES:
            raise ParameterError(
                f"MujocoSettings.cone must be one of {', '.join(CONES)}, got {self.cone!r}"
            )
        for name, n in (
            ("solref_contact", 2),
            ("solref_coupling", 2),
            ("solimp_contact", 5),
            ("solimp_coupling", 5),
        ):
            # MuJoCo's positive (time constant s, damping ratio) solref and its
            # (dmin, dmax, width m, midpoint, power) solimp: no element negative or huge.
            value = check_vector("MujocoSettings", name, getattr(self, name), n, "-", 0.0, 100.0)
            object.__setattr__(self, name, tuple(float(x) for x in value))
        for name in ("solref_contact", "solref_coupling"):
            tc, damp = getattr(self, name)
            # MuJoCo clamps a time constant below 2·dt (refsafe); a stiffer request would
            # silently not be what the user asked for.
            if not tc > 0:
                raise ParameterError(
                    f"MujocoSettings.{name}[0] (time constant) must be > 0 s, got {tc:g}"
                )
            if tc > SOLREF_TC_MAX:
                raise ParameterError(
                    f"MujocoSettings.{name}[0] = {tc:g} s: a contact time constant above "
                    f"{SOLREF_TC_MAX:g} s is not a contact (it would let the object sink through)"
                )
            if tc > 0 and tc < 2.0 * self.timestep * (1 - 1e-12):
                raise ParameterError(
                    f"MujocoSettings.{name}[0] = {tc:g} s is below MuJoCo's safe limit "
                    f"2·timestep = {2 * self.timestep:g} s (it would be clamped)"
                )
            if not DAMPING_RATIO[0] <= damp <= DAMPING_RATIO[1]:
                raise ParameterError(
                    f"MujocoSettings.{name}[1] (damping ratio) must be in "
                    f"[{DAMPING_RATIO[0]:g}, {DAMPING_RATIO[1]:g}], got {damp:g}"
                )
        for name in ("solimp_contact", "solimp_coupling"):
            d0, d1, width, mid, power = getattr(self, name)
            lo, hi = IMPEDANCE
            if not (lo <= d0 <= hi and lo <= d1 <= hi):
                raise ParameterError(
                    f"MujocoSettings.{name}: dmin and dmax must be in [{lo:g}, {hi:g}] "
                    f"(MuJoCo clamps to that), got {d0:g}, {d1:g}"
                )
            if d0 > d1:
                raise ParameterError(
                    f"MujocoSettings.{name}: dmin ({d0:g}) must not exceed dmax ({d1:g}): "
                    "an impedance that falls with depth made MuJoCo's step unstable"
                )
            if not (width > 0 and 0 < mid < 1 and power >= 1):
                raise ParameterError(
                    f"MujocoSettings.{name}: width must be > 0 m, midpoint in (0, 1) and "
                    f"power ≥ 1, got {width:g}, {mid:g}, {power:g}"
                )


@dataclasses.dataclass(frozen=True)
class Perturbation:
    """What the MuJoCo plant and its loop have that the controller's model has not
    (paper §VIII names torque delay, joint friction and an uncertain μ): applied to the
    MuJoCo side of a comparison alone, the analytic run is the unperturbed prediction.
    The defaults perturb nothing.  Joint friction is a property of the MuJoCo model:
    ``MujocoSettings.joint_frictionloss`` and ``joint_damping``.

    Attributes:
        mu_scale: the plant's friction coefficient over the model's μ (a μ mismatch
            between the controller's model and the plant), -.
        torque_delay: the motors apply the torque commanded this long before, s
            (before the start: the first command, which the pre-loaded start holds).
        actuator_noise: standard deviation of zero-mean Gaussian noise on each motor's
            torque, drawn anew every control interval (1/control_rate) and held, N m.
        measure_delay: closed loop: the PD law sees the state of this long before, s.
        noise_angle: closed loop: standard deviation of the noise on the measured θ_1,
            θ_2 and ψ, rad.
        noise_rate: closed loop: the same on θ̇_1, θ̇_2 and ψ̇, rad/s.
        seed: of the noise draws (numpy's seeded generator).

    Delays are whole MuJoCo steps (rounded to the nearest; the run records them).
    """

    mu_scale: float = spec(1.0, unit="-", lo=0.0, hi=10.0, source="perturbation")
    torque_delay: float = spec(0.0, unit="s", lo=0.0, hi=0.1, source="perturbation")
    actuator_noise: float = spec(0.0, unit="N m", lo=0.0, hi=10.0, source="perturbation")
    measure_delay: float = spec(0.0, unit="s", lo=0.0, hi=0.1, source="perturbation")
    noise_angle: float = spec(0.0, unit="rad", lo=0.0, hi=1.0, source="perturbation")
    noise_rate: float = spec(0.0, unit="rad/s", lo=0.0, hi=100.0, source="perturbation")
    seed: int = spec(0, unit="-", lo=0, hi=2**32 - 1, integer=True, source="perturbation")

    def __post_init__(self):
        validate_fields(self)

    @property
    def torque_side(self) -> tuple[str, ...]:
        """The fields set that act on the motor torques."""
        return tuple(k for k in ("torque_delay", "actuator_noise") if getattr(self, k) > 0)

    @property
    def measurement(self) -> tuple[str, ...]:
        """The fields set that act on the closed loop's measured state."""
        names = ("measure_delay", "noise_angle", "noise_rate")
        return tuple(k for k in names if getattr(self, k) > 0)

    def check_mode(self, mode, settings: MujocoSettings) -> None:
        """ParameterError naming the first field set that comparison ``mode`` cannot
        apply: torque-side ones and joint friction need a torque-driven mode, the
        measured state's a feedback loop.  ``mode``: a comparison mode
        (:class:`compare.run.modes.ComparisonMode`: its ``name``, ``torque_driven``,
        ``feedback``, and the modes that can apply each, ``torque_modes`` and
        ``feedback_modes``)."""
        torque = [f"[perturb].{k}" for k in self.torque_side]
        torque += [
            f"[mujoco].{k}" for k in ("joint_frictionloss", "joint_damping") if getattr(settings, k)
        ]
        if torque and not mode.torque_driven:
            raise ParameterError(
                f"{torque[0]} acts on the motor torques: mode {mode.name!r} pins the fingers "
                f"to the analytic θ(t); use one of {', '.join(mode.torque_modes)}"
            )
        if self.measurement and not mode.feedback:
            raise ParameterError(
                f"[perturb].{self.measurement[0]} acts on the closed loop's measured state: "
                f"mode {mode.name!r} has none; use {', '.join(mode.feedback_modes)}"
            )
