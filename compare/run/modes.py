"""The comparison modes: how MuJoCo's fingers are driven against the analytic run.

A registry in the manner of dm_control's suite: each mode is defined once here, and
the CLI's choices, the report's sections, the baselines and the tests read
:data:`MODES`.  Its MuJoCo drive is the function :func:`compare.run.mujoco_run.drive`
registers under the same name (a test checks the two agree).  No heavy imports: the
CLI lists the modes.

To add a mode: an entry here and its drive in ``compare/run/mujoco_run.py``.
"""

from __future__ import annotations

import dataclasses

from analytic.errors import ParameterError


@dataclasses.dataclass(frozen=True)
class ComparisonMode:
    """One comparison mode.

    Attributes:
        name: as the CLI, the summaries and the baseline files spell it.
        help: one line for ``--help`` and the report.
        drive: what drives MuJoCo's fingers, for a mode that follows the analytic
            θ(t) (recorded in the summary as ``mujoco.drive``); None for torque-driven.
        pads: MuJoCo's contact faces on normal-only pads (``build_spec(pads=True)``).
        study: run by the convergence study (``twofinger converge``) by default.
        feedback: MuJoCo's fingers are torque-driven by a feedback law on its own
            state (their contact's softest setting differs, mujoco_model/compliance.py).
    """

    name: str
    help: str
    drive: str | None = None
    pads: bool = False
    study: bool = False
    feedback: bool = False

    @property
    def kinematic(self) -> bool:
        """MuJoCo's fingers follow the analytic θ(t)."""
        return self.drive is not None


_REGISTRY = (
    ComparisonMode(
        "kinematic",
        "MuJoCo's fingers follow the analytic θ(t), contact faces on normal-only pads",
        drive="upper joints pinned to the analytic θ(t); each link's contact face on a "
        "normal-only pad (of the pad mass the settings give) put back on the face before every "
        "step: MuJoCo's sliding contact may move it along the normal within a step; the "
        "link geoms' margins carry the depth MuJoCo's contact needs for the analytic force; "
        "while a flush edge locks the grasp, each contact has a normal damper critical for "
        "the object's own mass",
        pads=True,
        study=True,
    ),
    ComparisonMode(
        "kinematic-rigid",
        "MuJoCo's fingers follow the analytic θ(t), contact faces fixed to the links",
        drive="upper joints pinned to the analytic θ(t); contact faces fixed to the links",
        study=True,
    ),
    ComparisonMode(
        "replay",
        "the analytic joint torques τ(t) applied open loop to MuJoCo",
        study=True,
    ),
    ComparisonMode(
        "closed-loop",
        "the PD law (50) on MuJoCo's measured state at the control rate",
        study=True,
        feedback=True,
    ),
)
#: The comparison modes by name, in the order the CLI and the report list them.
MODES: dict[str, ComparisonMode] = {m.name: m for m in _REGISTRY}
#: The modes the convergence study runs by default (compare.analyse.converge).
STUDY_MODES = tuple(name for name, m in MODES.items() if m.study)
#: Closed loop: the default control rate (Hz) and where its contact mode comes from.
CONTROL_RATE = 1000.0
MODE_SOURCES = ("analytic", "mujoco")


def get(name: str) -> ComparisonMode:
    """The mode called ``name``; ParameterError (a ValueError) naming the choices
    otherwise."""
    if name not in MODES:
        raise ParameterError(f"comparison mode must be one of {', '.join(MODES)}, got {name!r}")
    return MODES[name]


def check_source(mode_source: str) -> str:
    """``mode_source`` if it is one of :data:`MODE_SOURCES`; ParameterError otherwise."""
    if mode_source not in MODE_SOURCES:
        raise ParameterError(
            f"mode_source must be one of {', '.join(MODE_SOURCES)}, got {mode_source!r}"
        )
    return mode_source
