"""The whole manipulation problem: hand, object, friction, gravity and model variant."""

from __future__ import annotations

import dataclasses
import functools

import numpy as np

from analytic import jit
from analytic.errors import ParameterError
from analytic.params import (
    LENGTH,
    VARIANTS,
    Hand,
    positive,
    spec,
    validate_fields,
)
from analytic.shapes import Shape

#: |gravity| per component, m/s²: 100 g, far beyond any hand's test.
GRAVITY_MAX = 1000.0


@dataclasses.dataclass(frozen=True)
class System:
    """Everything the analytic model needs besides the state.

    Attributes:
        hand: the hand's parameters.
        obj: the manipulated object (a :class:`~analytic.shapes.Shape`).
        mu: Coulomb friction coefficient at both contacts, [0, inf).
        gravity: (2,) gravitational acceleration in the hand's plane, m/s².  The paper
            does not state it; (0, −9.81) is consistent with its gravity terms N_i and
            with the disk's reported rotation (docs/errata.md).
        variant: ``"exact"`` (default): the full moment arm (p_i − c) × f_i and the
            full object-point velocity; ``"paper"``: the paper's disk-only torque arm
            of (14)–(15), (22), (34) and normal velocity (17)/(27), with only its
            evident typos fixed (docs/errata.md).
    """

    hand: Hand = dataclasses.field(default_factory=Hand)
    obj: Shape | None = None
    mu: float = spec(0.2, unit="-", lo=0.0, hi=10.0, source="paper §VII (disk: 0.2, 6-gon: 0.7)")
    gravity: tuple[float, float] = spec(
        (0.0, -9.81),
        unit="m/s^2",
        lo=-GRAVITY_MAX,
        hi=GRAVITY_MAX,
        length=2,
        source="consistent with the paper's gravity terms N_i (the paper does not state g)",
    )
    variant: str = "exact"

    def __post_init__(self):
        validate_fields(self)
        if not isinstance(self.hand, Hand):
            raise ParameterError(f"System.hand must be a Hand, got {type(self.hand).__name__}")
        if not isinstance(self.obj, Shape):
            raise ParameterError(
                f"System.obj must be a Disk, Ellipse, Polygon or other Shape, got {self.obj!r}"
            )
        if self.variant not in VARIANTS:
            raise ParameterError(
                f"System.variant must be one of {', '.join(VARIANTS)}, got {self.variant!r}"
            )

    @property
    def g(self) -> np.ndarray:
        """Gravity as an array, m/s²."""
        return np.array(self.gravity)

    @functools.cached_property
    def packed(self) -> np.ndarray:
        """The system as the compiled code reads it (:data:`analytic.jit.PARAMS`)."""
        P = self.obj.packed.copy()
        P[: jit.P_MU] = self.hand.packed[: jit.P_MU]  # the hand's block comes first
        P[jit.P_MU] = self.mu
        P[jit.P_G : jit.P_G + 2] = self.gravity
        P[jit.P_M], P[jit.P_RHO] = self.obj.m, self.obj.rho
        P[jit.P_EXACT] = 1.0 if self.variant == "exact" else 0.0
        return P


@dataclasses.dataclass(frozen=True)
class Task:
    """The manipulation task of paper §VI: move the object from (c_0, ψ_0) to (c_d, ψ_d).

    Attributes:
        c0, cd: (2,) initial and goal centre of mass, m.
        psi0, psid: initial and goal orientation, rad.
        kp, kv: PD gains of (50), K_p = k_p I (1/s²), K_v = k_v I (1/s).
        duration: length of the manipulation, s.
    """

    c0: tuple[float, float] = spec(
        (-0.02, -0.13), unit="m", lo=-LENGTH["hi"], hi=LENGTH["hi"], length=2, source="scenario"
    )
    psi0: float = spec(0.0, unit="rad", lo=-10.0, hi=10.0, source="scenario")
    cd: tuple[float, float] = spec(
        (0.025, -0.1), unit="m", lo=-LENGTH["hi"], hi=LENGTH["hi"], length=2, source="scenario"
    )
    psid: float = spec(-0.151, unit="rad", lo=-10.0, hi=10.0, source="scenario")
    kp: float = positive(36.0, unit="1/s^2", hi=1e8, source="scenario")
    kv: float = positive(12.0, unit="1/s", hi=1e4, source="scenario")
    duration: float = positive(0.93, unit="s", hi=3600.0, source="scenario")

    def __post_init__(self):
        validate_fields(self)
