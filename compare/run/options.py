"""How one comparison drives its engines: the options, checked once.

:class:`RunOptions` is what :func:`compare.analyse.comparison.compare`,
:func:`compare.run.mujoco_run.run_mujoco` and :func:`compare.run.drake_run.run_drake`
take: the comparison mode, the closed loop's rate and mode source, and the scenario
the engines' models are built from.  It is checked when it is made (each bad field a
:class:`~analytic.errors.ParameterError` naming it and its range), and against the
plant's scenario by :meth:`RunOptions.plant_side` (the rate against the step, the
perturbations against the mode), before anything runs.
"""

from __future__ import annotations

import dataclasses
import math

from analytic.errors import ParameterError
from analytic.params import short
from compare.run import modes
from compare.run.modes import CONTROL_RATE, ComparisonMode
from compare.run.scenario import Scenario


def check_control_rate(rate, timestep: float | None = None) -> float:
    """The closed loop's rate: a number in (0, 1/timestep] Hz (at most one update an
    engine step; without ``timestep``, any positive finite number, the step unknown).

    Raises:
        ParameterError: naming control_rate, the value and the range.
    """
    top = math.inf if timestep is None else 1.0 / timestep
    ok = isinstance(rate, int | float) and not isinstance(rate, bool) and 0 < rate <= top
    if not ok or not math.isfinite(rate):  # NaN fails the comparison too
        bound = "1/timestep]" if timestep is None else f"1/timestep = {top:g}]"
        raise ParameterError(f"control_rate must be a number in (0, {bound} Hz, got {short(rate)}")
    return float(rate)


@dataclasses.dataclass(frozen=True, kw_only=True)
class RunOptions:
    """The options of one comparison's engine runs.

    Attributes:
        mode: the comparison mode's name (:data:`compare.run.modes.MODES`).
        control_rate: the closed loop's update rate, Hz, in (0, 1/timestep].
        mode_source: where the closed loop's contact mode comes from
            (:data:`compare.run.modes.MODE_SOURCES`).
        side: the scenario the engines' models are built from (system, settings and
            perturbations) when it is not the analytic run's — a model-mismatch study;
            None: the analytic run's with the plant's μ of its ``[perturb]`` table
            (``Scenario.plant_side``).
    """

    mode: str = modes.DEFAULT
    control_rate: float = CONTROL_RATE
    mode_source: str = "analytic"
    side: Scenario | None = None

    def __post_init__(self):
        modes.get(self.mode)
        modes.check_source(self.mode_source)
        # a float either way: 1000 and 1000.0 are one run (its content id)
        object.__setattr__(self, "control_rate", check_control_rate(self.control_rate))
        if self.side is not None and not isinstance(self.side, Scenario):
            raise ParameterError(f"side must be a Scenario or None, got {short(self.side)}")

    @classmethod
    def of(cls, options: RunOptions | str) -> RunOptions:
        """``options`` as they are, or a mode's name with the default options."""
        return options if isinstance(options, RunOptions) else cls(mode=options)

    @property
    def entry(self) -> ComparisonMode:
        """The comparison mode's registry entry."""
        return modes.MODES[self.mode]

    def plant_side(self, scn: Scenario) -> Scenario:
        """The scenario the engines' models are built from for the analytic run of
        ``scn``, checked against these options (:meth:`check`)."""
        return self.check(self.side or scn.plant_side())

    def check(self, side: Scenario) -> Scenario:
        """``side`` if these options can run on it: the control rate within its step,
        its perturbations ones the mode can apply; ParameterError naming the field
        otherwise."""
        check_control_rate(self.control_rate, side.mujoco.timestep)
        side.perturb.check_mode(self.entry, side.mujoco)
        return side
