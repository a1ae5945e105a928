"""The comparison modes: how MuJoCo's fingers are driven against the analytic run.

A registry in the manner of dm_control's suite: each mode is defined once here, and
the CLI's choices, the report's sections, the baselines and the tests read
:data:`MODES`.  Its MuJoCo drive is the function :func:`compare.run.mujoco_run.drive`
registers under the same name (a test checks the two agree).  No heavy imports: the
CLI lists the modes.

To add a mode: an entry here and its drive in ``compare/run/mujoco_run.py`` (a
registered mode without a drive, or a drive of no registered mode, is an error when
that module is imported).  Everything else reads the entry's properties.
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
        colour: the mode's colour in the report's figures (a matplotlib name).
        drake: Drake has a drive for it (compare/run/drake_run.py); the Drake engine
            runs the modes that have.
    """

    name: str
    help: str
    drive: str | None = None
    pads: bool = False
    study: bool = False
    feedback: bool = False
    colour: str = "k"
    drake: bool = False

    @property
    def kinematic(self) -> bool:
        """MuJoCo's fingers follow the analytic θ(t)."""
        return self.drive is not None

    @property
    def torque_driven(self) -> bool:
        """MuJoCo's fingers are driven by joint torques (so torque-side perturbations and
        joint friction act)."""
        return not self.kinematic

    @property
    def open_loop(self) -> bool:
        """Torque-driven by the analytic τ(t) as a table, without feedback."""
        return self.torque_driven and not self.feedback

    @property
    def torque_modes(self) -> tuple[str, ...]:
        """The registered torque-driven modes (for an error naming them)."""
        return tuple(n for n, m in MODES.items() if m.torque_driven)

    @property
    def feedback_modes(self) -> tuple[str, ...]:
        """The registered feedback modes (for an error naming them)."""
        return tuple(n for n, m in MODES.items() if m.feedback)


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
        colour="tab:purple",
    ),
    ComparisonMode(
        "kinematic-rigid",
        "MuJoCo's fingers follow the analytic θ(t), contact faces fixed to the links",
        drive="upper joints pinned to the analytic θ(t); contact faces fixed to the links",
        study=True,
        colour="tab:red",
    ),
    ComparisonMode(
        "replay",
        "the analytic joint torques τ(t) applied open loop to MuJoCo",
        study=True,
        colour="tab:green",
        drake=True,
    ),
    ComparisonMode(
        "closed-loop",
        "the PD law (50) on MuJoCo's measured state at the control rate",
        study=True,
        feedback=True,
        colour="tab:brown",
        drake=True,
    ),
)


def _by_name(registry) -> dict[str, ComparisonMode]:
    """The registry by name; a name registered twice is an error at import."""
    out: dict[str, ComparisonMode] = {}
    for m in registry:
        if m.name in out:
            raise ValueError(f"comparison mode {m.name!r} is registered twice")
        out[m.name] = m
    return out


#: The comparison modes by name, in the order the CLI and the report list them.
MODES: dict[str, ComparisonMode] = _by_name(_REGISTRY)
#: The default mode (the first registered): the CLI's and a sweep's.
DEFAULT = _REGISTRY[0].name
#: The pad drive's mode, whose settings the convergence study fits.
PAD_MODE = next(m.name for m in _REGISTRY if m.pads)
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
