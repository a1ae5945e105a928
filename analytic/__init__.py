"""The analytic hybrid model of the paper "Dexterous Manipulation by Two Fingers with
Coupled Joints", one module per stage of the paper:

- :mod:`analytic.params`, :mod:`analytic.shapes`, :mod:`analytic.system` — parameters;
- :mod:`analytic.kinematics` — §II, eqs. (1)–(3);
- :mod:`analytic.geometry` — §III, eqs. (4)–(12) and every partial of c;
- :mod:`analytic.ik` — inverse kinematics (§VI);
- :mod:`analytic.contact` — §IV, eqs. (13)–(41);
- :mod:`analytic.dynamics` — §V, eqs. (43)–(49);
- :mod:`analytic.control` — §VI, eq. (50), and the drivers of a run;
- :mod:`analytic.hybrid` (modes, one evaluation), :mod:`analytic.consistency`,
  :mod:`analytic.guards`, :mod:`analytic.resets`, :mod:`analytic.impacts` — the hybrid
  system of §IV–V;
- :mod:`analytic.simulate`, :mod:`analytic.result`, :mod:`analytic.tabulate` — its runs
  (§VII), on the state vector of :mod:`analytic.state`, with the settings of
  :mod:`analytic.options`;
- :mod:`analytic.planning` — the task of §VI: IK, the θ-driven run, the gain search;
- :mod:`analytic.jit` — the compiled equations' buffers and their cache.

numpy/scipy, every equation compiled with numba (each stage's kernels, one source:
docs/architecture.md): no MuJoCo, no file or console I/O but numba's compiler cache.
Deviations from the printed paper are listed in docs/errata.md.
"""

import importlib

#: The package's names, each from the module that defines it.  Loaded on first use
#: (PEP 562), so that ``import analytic.errors`` — what the CLI needs to start — does
#: not load the model and scipy.
_EXPORTS = {
    "ContactVelocity": "contact",
    "ForceMap": "contact",
    "Mode": "contact",
    "contact_velocity": "contact",
    "force_map": "contact",
    "pd_torque": "control",
    "HandDynamics": "dynamics",
    "hand_dynamics": "dynamics",
    "ContactValidityError": "errors",
    "InverseKinematicsError": "errors",
    "ParameterError": "errors",
    "SingularConfigurationError": "errors",
    "TwofingerError": "errors",
    "Geometry": "geometry",
    "Hypothesis": "geometry",
    "check_validity": "geometry",
    "contact_geometry": "geometry",
    "IKSolution": "ik",
    "inverse_kinematics": "ik",  # analytic.ik.solve
    "Link": "kinematics",
    "Hand": "params",
    "Disk": "shapes",
    "Ellipse": "shapes",
    "Polygon": "shapes",
    "Shape": "shapes",
    "SmoothCurve": "shapes",
    "System": "system",
}
_RENAMED = {"inverse_kinematics": "solve"}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name not in _EXPORTS:
        raise AttributeError(f"module 'analytic' has no attribute {name!r}")
    module = importlib.import_module(f"analytic.{_EXPORTS[name]}")
    value = getattr(module, _RENAMED.get(name, name))
    globals()[name] = value  # once loaded, a plain attribute
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_EXPORTS})
