"""The physics engines a comparison can run beside the analytic model: a registry, as
the comparison modes are (:mod:`compare.run.modes`).  Each engine is defined once
here — its name, the modes it runs, its colour, the extra that installs it — and the
CLI's ``--engine`` choices, the summary, the recording and the tests read
:data:`ENGINES`.  No heavy imports: the CLI lists the engines.

To add an engine: an entry here, its model package beside ``mujoco_model/`` and its
run in ``compare/run/`` (``run_ENGINE(ref, mode, rate, mode_source, side)`` returning
``(columns, plant, start)``; its plant has ``manifest()``, ``timestep`` and
``thresholds``).
"""

from __future__ import annotations

import dataclasses
import importlib.util

from analytic.errors import ParameterError
from compare.run.modes import MODES


@dataclasses.dataclass(frozen=True)
class Engine:
    """One engine.

    Attributes:
        name: as the CLI, the summaries and the recording's entity paths spell it.
        label: as plots and text print it.
        help: one line for ``--help``.
        modes: the comparison modes it runs.
        colour: its colour in plots and recordings (RGB), ``colour_name`` its name.
        module: the Python module it needs (None: a core dependency).
        extra: the pip extra that installs it.
        probe_stride: its agreement baselines probe every ``probe_stride``-th member of
            the probe ensemble (:func:`compare.analyse.baseline_build.probe_scenarios`), for
            an engine whose runs are too dear for all 32.
    """

    name: str
    label: str
    help: str
    modes: tuple[str, ...]
    colour: tuple[int, int, int]
    colour_name: str
    module: str | None = None
    extra: str | None = None
    probe_stride: int = 1

    def missing(self) -> str | None:
        """Why the engine cannot run here (its package absent), or None."""
        if self.module is None or importlib.util.find_spec(self.module) is not None:
            return None
        return (
            f"the {self.name} engine needs {self.module}: pip install 'twofinger[{self.extra}]' "
            "(Drake's wheels: Linux x86_64; on another platform, install Drake as its docs "
            "say)"
        )


_REGISTRY = (
    Engine(
        "mujoco",
        "MuJoCo",
        "MuJoCo: soft-constraint contact, every comparison mode",
        tuple(MODES),
        (230, 110, 30),
        "orange",
    ),
    Engine(
        "drake",
        "Drake",
        "Drake: point contact with the SAP solver, the torque-driven modes",
        tuple(n for n, m in MODES.items() if m.drake),
        (200, 40, 130),
        "magenta",
        module="pydrake",
        extra="drake",
        # A run costs 30–90 s on a 2-core machine (against MuJoCo's 1–5 s): 8 probes,
        # each of the four scales in two opposite directions.
        probe_stride=4,
    ),
)
#: The engines by name, MuJoCo first (the comparison's default and its baselines').
ENGINES: dict[str, Engine] = {e.name: e for e in _REGISTRY}
#: ``--engine`` choices: one engine, or every engine that runs the mode.
ENGINE_CHOICES = (*ENGINES, "both")


def resolve(choice: str, mode: str) -> tuple[str, ...]:
    """The engines ``--engine choice`` runs in comparison ``mode``, in registry order.

    Raises:
        ParameterError: an unknown engine, one that does not run ``mode``, or one not
            installed (naming the extra that installs it).
    """
    if choice not in ENGINE_CHOICES:
        raise ParameterError(f"engine must be one of {', '.join(ENGINE_CHOICES)}, got {choice!r}")
    names = tuple(ENGINES) if choice == "both" else (choice,)
    for name in names:
        engine = ENGINES[name]
        if mode not in engine.modes:
            raise ParameterError(
                f"the {name} engine runs the modes {', '.join(engine.modes)}, not {mode!r}"
            )
        why = engine.missing()
        if why:
            raise ParameterError(why)
    return names
