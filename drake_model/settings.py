"""Drake's contact and solver settings of a scenario: part of the experiment, recorded
with every output.  Plain data (no pydrake import), validated like the parameters.

Why each default is what it is: docs/engines.md ("Drake's settings")."""

from __future__ import annotations

import dataclasses

from analytic.errors import ParameterError
from analytic.params import spec, validate_fields

#: Drake's discrete contact approximations that the engine offers: SAP (a convex
#: problem; its sliding contact "glides" by O(δt)) and Lagged (no glide; friction bounded
#: by the previous step's normal force).
APPROXIMATIONS = ("sap", "lagged")


@dataclasses.dataclass(frozen=True)
class DrakeSettings:
    """Solver and contact settings of the Drake model.

    Attributes:
        timestep: the discrete plant's step, s.
        approximation: Drake's discrete contact approximation, ``"sap"`` or ``"lagged"``.
        stiffness: the point contact's normal stiffness k between a link and the object,
            N/m (each geometry gets 2k: Drake combines two in series).
        dissipation: the contact's Hunt–Crossley dissipation d, s/m (Lagged), and
            ``relaxation_time``: SAP's linear dissipation time constant, s.
        link_thickness: thickness of the link boxes behind their contact faces, m.
        half_height: half of the prisms' extent along z, m (the model is planar).
        curve_error: largest distance between a smooth object and its prism, m.
    """

    timestep: float = spec(
        1e-5,
        unit="s",
        lo=0.0,
        hi=1e-3,
        lo_open=True,
        source="measured: paper-disk replay holds both contacts at 1e-5 s with SAP "
        "(docs/engines.md)",
    )
    approximation: str = "sap"
    stiffness: float = spec(
        1e7, unit="N/m", lo=1e2, hi=1e12, source="measured: paper-disk (docs/engines.md)"
    )
    dissipation: float = spec(
        10.0, unit="s/m", lo=0.0, hi=1e4, source="model choice: Drake's default scale"
    )
    relaxation_time: float = spec(
        0.0, unit="s", lo=0.0, hi=0.1, source="model choice: no linear dissipation"
    )
    link_thickness: float = spec(
        0.004, unit="m", lo=1e-4, hi=0.1, source="model choice, as MuJoCo's link boxes"
    )
    half_height: float = spec(
        0.01, unit="m", lo=1e-4, hi=1.0, source="model choice; the planar prisms' half extent"
    )
    curve_error: float = spec(1e-8, unit="m", lo=1e-9, hi=1e-3, source="model choice")

    def __post_init__(self):
        validate_fields(self)
        if self.approximation not in APPROXIMATIONS:
            raise ParameterError(
                f"DrakeSettings.approximation must be one of {', '.join(APPROXIMATIONS)}, "
                f"got {self.approximation!r}"
            )
