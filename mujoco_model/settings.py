"""MuJoCo contact and solver settings of a scenario: part of the experiment, recorded
with every output.  Plain data (no MuJoCo import), validated like the parameters.

The defaults are measured.  The timestep, the contact's time constant and the pad mass
come from the convergence study (``twofinger converge paper-disk``,
reports/converge-paper-disk.md): dt = 2.5e-5 s with the stiffest safe contact (solref
time constant 2·dt = 5e-5 s) and a 2.5 g pad is the cheapest point of the study at
which the kinematic drive holds the analytic contact state and reaches |Δc| ≤ 20 µm and
|Δψ| ≤ 5 mrad before the first mode change (errors fall linearly with the time
constant; a static hold penetrates ~7 nm already at 2e-4 s,
tests/benchmarks/bench_settings.py); an elliptic cone with impratio 100
cuts sticking creep to ~2e-5 mm/s (10× less than impratio 10, at no cost per step);
noslip iterations change nothing in this planar model (MuJoCo's 2D noslip block is
degenerate when the out-of-plane friction direction has no DOF to act on), so they
are off; a near-exact ε coupling (equality solref 2·dt, solimp 0.9999: 4e-9 rad at the default
step, 5e-8 at 1e-4 s);
the Euler integrator, with which a force on one of two coupled joints keeps the
coupling error smallest (docs/mujoco-and-rerun.md).
"""

from __future__ import annotations

import dataclasses

from analytic.errors import ParameterError
from analytic.params import check_vector, owned, spec, validate_fields

INTEGRATORS = ("Euler", "RK4", "implicit", "implicitfast")
CONES = ("pyramidal", "elliptic")


#: The softest contact time constant a setting may ask for, s (the default is 5e-5 s;
#: at 0.1 s a 5 N squeeze sinks the disk by centimetres).
SOLREF_TC_MAX = 0.1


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
        contact_gap: detection distance beyond touching (MuJoCo 4's ``gap``), m.
        pad_mass: mass of each link's normal-only pad in the compliant kinematic drive,
            kg (mujoco_model/README.md, "Kinematic drives": MuJoCo's sliding contact
            needs normal mobility; a pad of mass m_p carries a force F at a penetration
            of about F·t_c²/m_p, t_c the contact time constant).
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
        100.0, unit="-", lo=1.0, source="measured: creep 1.6e-5 mm/s at 100, 1.6e-4 at 10"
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
    link_thickness: float = spec(0.004, unit="m", lo=0.0, lo_open=True, source="model choice")
    face_offset: float = spec(
        0.0, unit="m", lo=-0.01, hi=0.01, source="model choice: on the analytic line"
    )
    half_height: float = spec(0.01, unit="m", lo=0.0, lo_open=True, source="model choice")
    curve_error: float = spec(1e-7, unit="m", lo=1e-9, hi=1e-3, source="model choice")
    armature: float = spec(0.0, unit="kg m^2", lo=0.0, source="model choice")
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
        lo=0.0,
        hi=10.0,
        lo_open=True,
        source="measured: twofinger converge (reports/converge-paper-disk.md)",
    )

    def __post_init__(self):
        validate_fields(self)
        object.__setattr__(self, "noslip_iterations", int(self.noslip_iterations))
        if self.integrator not in INTEGRATORS:
            raise ParameterError(
                f"MujocoSettings.integrator must be one of {', '.join(INTEGRATORS)}, "
                f"got {self.integrator!r}"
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
            if not damp > 0:
                raise ParameterError(f"MujocoSettings.{name}[1] (damping ratio) must be > 0")
        for name in ("solimp_contact", "solimp_coupling"):
            d0, d1 = getattr(self, name)[:2]
            if not (0 < d0 < 1 and 0 < d1 < 1):
                raise ParameterError(
                    f"MujocoSettings.{name}: dmin and dmax must be in (0, 1), got {d0}, {d1}"
                )
