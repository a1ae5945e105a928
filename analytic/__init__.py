"""The analytic hybrid model of the paper "Dexterous Manipulation by Two Fingers with
Coupled Joints", one module per stage of the paper:

- :mod:`analytic.params`, :mod:`analytic.shapes`, :mod:`analytic.system` — parameters;
- :mod:`analytic.kinematics` — §II, eqs. (1)–(3);
- :mod:`analytic.geometry` — §III, eqs. (4)–(12) and every partial of c;
- :mod:`analytic.ik` — inverse kinematics (§VI);
- :mod:`analytic.contact` — §IV, eqs. (13)–(41);
- :mod:`analytic.dynamics` — §V, eqs. (43)–(49);
- :mod:`analytic.control` — §VI, eq. (50);
- :mod:`analytic.hybrid`, :mod:`analytic.simulate` — the hybrid system of §IV–V and its
  runs (§VII), on the state vector of :mod:`analytic.state`;
- :mod:`analytic.planning` — the task of §VI: IK, the θ-driven run, the gain search.

Pure numpy/scipy: no MuJoCo, no file or console I/O.  Deviations from the printed
paper are listed in docs/errata.md.
"""

from analytic.contact import ContactVelocity, ForceMap, Mode, contact_velocity, force_map
from analytic.control import pd_torque
from analytic.dynamics import HandDynamics, hand_dynamics
from analytic.errors import (
    ContactValidityError,
    InverseKinematicsError,
    ParameterError,
    SingularConfigurationError,
    TwofingerError,
)
from analytic.geometry import Geometry, Hypothesis, check_validity, contact_geometry
from analytic.ik import IKSolution
from analytic.ik import solve as inverse_kinematics
from analytic.kinematics import Link
from analytic.params import Hand
from analytic.shapes import Disk, Ellipse, Polygon, Shape, SmoothCurve
from analytic.system import System

__all__ = [
    "ContactValidityError",
    "ContactVelocity",
    "Disk",
    "Ellipse",
    "ForceMap",
    "Geometry",
    "Hand",
    "HandDynamics",
    "Hypothesis",
    "IKSolution",
    "InverseKinematicsError",
    "Link",
    "Mode",
    "ParameterError",
    "Polygon",
    "Shape",
    "SingularConfigurationError",
    "SmoothCurve",
    "System",
    "TwofingerError",
    "check_validity",
    "contact_geometry",
    "contact_velocity",
    "force_map",
    "hand_dynamics",
    "inverse_kinematics",
    "pd_torque",
]
