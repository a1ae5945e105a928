"""What flows between the stages of a comparison, each signal defined once.

- :data:`COLUMNS`: the columns of a trajectory table — the analytic run's
  (:func:`analytic.tabulate.trajectory`) and MuJoCo's on the same time grid
  (:func:`compare.run.mujoco_run.run_mujoco`) — with unit, meaning and which model
  has them.  ``{n}`` in a name stands for the contact (finger) number, 1 or 2.
- :data:`SIGNALS`: the divergence signals (MuJoCo − analytic), their unit, the
  tolerance an onset is measured against and its reason, and the error they are.
- :data:`MODE_NAMES` / :data:`MODE_CODE`: the contact-mode vocabulary and its codes.
- :class:`Summary` and its parts: the keys of a comparison summary (the JSON the CLI
  writes, what the baselines, the report and the recording read).

A test checks both models' tables and a real summary against this module.
"""

from __future__ import annotations

import dataclasses
from typing import Any, TypedDict

import numpy as np

from analytic.contact import MODE_NAMES

#: The contact (finger) numbers a ``{n}`` in a column name stands for.
CONTACTS = (1, 2)
#: Contact-mode code (0 none, 1 stick, 2 slide−, 3 slide+), as recordings and plots show it.
MODE_CODE = {name: code for code, name in enumerate(MODE_NAMES)}


@dataclasses.dataclass(frozen=True)
class Column:
    """One column of a trajectory table (one row per sample)."""

    name: str  # "{n}" for the contact number
    unit: str
    meaning: str
    models: tuple[str, ...] = ("analytic", "mujoco")

    def names(self) -> tuple[str, ...]:
        """The concrete column names (one per contact for a per-contact column)."""
        if "{n}" not in self.name:
            return (self.name,)
        return tuple(self.name.format(n=n) for n in CONTACTS)


_A, _M = ("analytic",), ("mujoco",)
COLUMNS = (
    Column("t", "s", "sample time"),
    Column("theta1", "rad", "finger 1 upper-joint angle θ₁"),
    Column("theta2", "rad", "finger 2 upper-joint angle θ₂"),
    Column("dtheta1", "rad/s", "θ̇₁"),
    Column("dtheta2", "rad/s", "θ̇₂"),
    Column("psi", "rad", "object orientation ψ"),
    Column("dpsi", "rad/s", "ψ̇"),
    Column("cx", "m", "object centre c, x"),
    Column("cy", "m", "object centre c, y"),
    Column("vx", "m/s", "object velocity, x"),
    Column("vy", "m/s", "object velocity, y"),
    Column("mode{n}", "-", "contact mode: none / stick / slide- / slide+"),
    Column("link{n}", "-", "contacting link: upper / lower (MuJoCo: none without contact)"),
    Column("vertex{n}", "-", "polygon vertex in contact, −1 for smooth shapes", _A),
    Column("edge{n}", "-", "far vertex of a flush polygon edge, −1 for a point contact", _A),
    Column("p{n}x", "m", "contact point (a flush edge's centre of pressure), x"),
    Column("p{n}y", "m", "contact point (a flush edge's centre of pressure), y"),
    Column("d{n}", "m", "contact point's distance along the link from its joint", _A),
    Column("f{n}l", "N", "contact force on the object along the link, f_il"),
    Column("f{n}m", "N", "contact force on the object along the link normal, f_im"),
    Column("slip{n}", "m/s", "slip (v_o − v_f)·l̂ of the contact"),
    Column("tau{n}", "N m", "joint torque (MuJoCo: the one applied from that state on)"),
    Column("ddtheta{n}", "rad/s²", "θ̈", _A),
    Column("ddpsi", "rad/s²", "ψ̈", _A),
    Column("energy", "J", "hand and object energy", _A),
    Column("work", "J", "work of the joint torques since the start", _A),
    Column("dissipation", "J", "friction work dissipated since the start", _A),
    Column("impact_loss", "J", "energy lost in impacts since the start", _A),
    Column("energy_residual", "J", "work − ΔE − dissipation − impact loss", _A),
    Column("normal_speed{n}", "m/s", "object's speed away from the link face", _M),
    Column("pad{n}", "m", "pad excursion along the normal (only with pads)", _M),
    Column("penetration{n}", "m", "contact penetration", _M),
    Column("cone_violation{n}", "N", "|f_l| beyond μ f_m", _M),
    Column("force_at_distance{n}", "N", "normal force carried at a positive distance", _M),
    Column(
        "no_force_steps{n}",
        "-",
        "share of MuJoCo's steps since the previous sample whose contact carries no force",
        _M,
    ),
    Column("coupling{n}", "rad", "q_lower − ε q_upper (the coupling law's residual)", _M),
)
COLUMN = {name: col for col in COLUMNS for name in col.names()}
#: The pose a summary reports at a run's end.
POSE = ("theta1", "theta2", "cx", "cy", "psi")


def columns_of(model: str) -> tuple[str, ...]:
    """The concrete column names ``model`` ("analytic" or "mujoco") tabulates."""
    return tuple(name for col in COLUMNS if model in col.models for name in col.names())


def unit(name: str) -> str:
    """The unit of a column or of a divergence signal, by its concrete name."""
    if name in SIGNAL:
        return SIGNAL[name].unit
    return COLUMN[name].unit


# ------------------------------------------------------------------------- divergence
@dataclasses.dataclass(frozen=True)
class Tolerance:
    """The error above which a kind of signal has diverged, in its unit, and why."""

    value: float
    unit: str
    reason: str


#: Divergence tolerances per kind of signal.  An onset is the first time the error
#: exceeds its tolerance for at least compare.analyse.divergence.ONSET_HOLD.
TOLERANCES = {
    # MuJoCo's pinned fingers track to ~5e-7 rad; the coupling's softness ~1e-6 rad.
    "theta": Tolerance(1e-4, "rad", "well above the prescribed-finger tracking (5e-7 rad)"),
    # The object's orientation: the scale of the analytic run's own rotation (~0.3 rad).
    "psi": Tolerance(0.01, "rad", "1 % of a radian, ~3 % of the paper-disk rotation"),
    # The object's position, relative to its size (disk radius 0.03 m → 0.3 mm).
    "c": Tolerance(0.01, "object sizes", "1 % of the object's size"),
    # Normal forces are a few N: MuJoCo's soft contact and its rattle move them by more.
    "f_m": Tolerance(0.1, "N", "~3 % of the squeeze"),
    "f_l": Tolerance(0.1, "N", "~3 % of the squeeze"),
    # Slip: the analytic sticking slip is 0; MuJoCo's static creep is 1.6e-5 mm/s.
    "slip": Tolerance(1e-3, "m/s", "the ModeThresholds stick speed"),
    # Contact points, relative to the object's size, as c.
    "p": Tolerance(0.01, "object sizes", "1 % of the object's size, as c"),
    # Joint torques (replay and closed loop): the paper-disk's τ(0) is 0.75 N m.
    "tau": Tolerance(0.01, "N m", "~1.3 % of the paper-disk's initial torque"),
}
#: The same as (value, unit, reason), as the summary and the report state them.


@dataclasses.dataclass(frozen=True)
class Signal:
    """A divergence signal: MuJoCo's table ``b`` minus the analytic ``a`` in one column,
    or — with two columns (x, y) — the distance |Δ(x, y)| in object sizes."""

    name: str
    kind: str  # a key of TOLERANCES
    columns: tuple[str, ...]
    torque_driven_only: bool = False  # only where MuJoCo's fingers are torque-driven

    @property
    def tolerance(self) -> float:
        return TOLERANCES[self.kind].value

    @property
    def unit(self) -> str:
        return TOLERANCES[self.kind].unit

    def error(self, a: dict, b: dict, size: float) -> np.ndarray:
        """The error series; ``size``: the object's size (m)."""
        if len(self.columns) == 1:
            (x,) = self.columns
            return b[x] - a[x]
        x, y = self.columns
        return np.hypot(b[x] - a[x], b[y] - a[y]) / size


def _each(kind: str, name: str, *columns: str, **kw) -> tuple[Signal, ...]:
    """A per-contact signal, once per contact."""
    return tuple(
        Signal(name.format(n=n), kind, tuple(c.format(n=n) for c in columns), **kw)
        for n in CONTACTS
    )


#: The divergence signals, in the order summaries and baselines list them.
SIGNALS = (
    *_each("theta", "theta{n}", "theta{n}"),
    Signal("psi", "psi", ("psi",)),
    Signal("c", "c", ("cx", "cy")),
    *(
        sig
        for n in CONTACTS
        for sig in (
            Signal(f"f{n}m", "f_m", (f"f{n}m",)),
            Signal(f"f{n}l", "f_l", (f"f{n}l",)),
            Signal(f"slip{n}", "slip", (f"slip{n}",)),
        )
    ),
    *_each("p", "p{n}", "p{n}x", "p{n}y"),  # NaN where MuJoCo's contact has no force
    *_each("tau", "tau{n}", "tau{n}", torque_driven_only=True),
)
SIGNAL = {sig.name: sig for sig in SIGNALS}


# ---------------------------------------------------------------------------- summary
class Status(TypedDict, total=False):
    """Each run's status; an engine's three keys exist when it ran
    (:mod:`compare.run.engines`)."""

    analytic: str  # "finished" or why the run stopped
    analytic_message: str
    mujoco: str  # "finished" or "failed"
    mujoco_message: str
    mujoco_failed_at: float | None  # s
    drake: str
    drake_message: str
    drake_failed_at: float | None  # s


def _statistic(unit: str, baseline: str | None, doc: str):
    """A field of :class:`ErrorSummary`: its unit (as SUMMARY_UNITS states it), which
    signals' baselines record it (``"all"``, ``"state"``: the state signals' alone, or
    None), and what it is."""
    return dataclasses.field(metadata={"unit": unit, "baseline": baseline, "doc": doc})


@dataclasses.dataclass(frozen=True)
class ErrorSummary:
    """The statistics of one error series e(t) on its grid (computed by
    :func:`compare.analyse.metrics.summarize`): the one definition the divergence
    table, the summary's keys and units and the baselines read.  To add a statistic:
    a field here and its computation in ``summarize``."""

    max: float = _statistic("the signal's unit", "all", "max |e|")
    rms: float = _statistic("the signal's unit", "all", "sqrt(∫ e² dt / T) (trapezoid)")
    integral: float = _statistic("the signal's unit × s", "all", "∫ |e| dt (trapezoid)")
    final: float = _statistic("the signal's unit", "state", "e at the last sample")
    t_max: float = _statistic("s", None, "the time of max |e|")


#: The statistics' names, in order.
STATISTICS = tuple(f.name for f in dataclasses.fields(ErrorSummary))


class _SignalDivergence(TypedDict, total=False):
    unit: str  # of max, rms, final and the tolerance (the integral's is unit × s)
    coverage: float  # share of samples where the error is defined
    tolerance: float
    onset: float | None  # s
    cause: dict | None  # the event the onset follows: t, kind, contact, source
    mechanism: dict | None  # compare.analyse.explain
    # torque-driven modes (compare.analyse.horizon): the analytic model's
    # predictability horizon (s, None: the whole run), the largest error before it, and
    # agrees / disagrees (an onset before the horizon) / unpredictable (at or after it)
    horizon: float | None
    max_predictable: float | None
    verdict: str


#: One signal's divergence (``Summary["divergence"]["signals"][name]``): the
#: :class:`ErrorSummary` statistics (None where the error is undefined) and the rest.
SignalDivergence = TypedDict(
    "SignalDivergence",
    {**{name: float | None for name in STATISTICS}, **_SignalDivergence.__annotations__},
    total=False,
)


class Divergence(TypedDict):
    signals: dict[str, SignalDivergence]
    modes: dict[str, dict]  # contact1, contact2: agreement, confusion, transitions, creep
    events: list[dict]  # both models' events, time-ordered, with their source


#: The unit of every number in a summary, by its dotted path (``*`` any one key, ``[]``
#: a list's items; :func:`summary_unit`).  The resolved parameters carry their own
#: ``unit`` fields; ``mujoco.manifest`` is MuJoCo's own option set (its units are
#: MuJoCo's: s, m, kg, N) and ``versions`` has no numbers.  Every summary holds this
#: map as its ``units``.
SUMMARY_UNITS = {
    "options.control_rate": "Hz",
    "status.mujoco_failed_at": "s",
    "*.events[].t": "s",
    "*.events[].contact": "contact number",
    "*.events[].info.dpsi_projection": "rad/s",
    "*.events[].info.energy_lost": "J",
    "*.events[].info.psi_dot[]": "rad/s (before, after)",
    "*.events[].info.impulses[]": "N s",
    "*.events[].info.tangential_impulse": "N s",
    "*.final.theta1": "rad",
    "*.final.theta2": "rad",
    "*.final.cx": "m",
    "*.final.cy": "m",
    "*.final.psi": "rad",
    "mujoco.start.offset_m[]": "m",
    "mujoco.start.f_m_N[]": "N",
    "mujoco.start.target_f_m_N[]": "N",
    "mujoco.start.depth_m[]": "m",
    # the loop's plant-side perturbations as applied (mujoco_model.settings.Perturbation)
    "mujoco.loop.control_steps": "MuJoCo steps per control interval",
    "mujoco.loop.torque_delay_steps": "MuJoCo steps",
    "mujoco.loop.torque_delay_s": "s",
    "mujoco.loop.measure_delay_steps": "MuJoCo steps",
    "mujoco.loop.measure_delay_s": "s",
    **{
        f"divergence.signals.*.{f.name}": f.metadata["unit"]
        for f in dataclasses.fields(ErrorSummary)
    },
    "divergence.signals.*.tolerance": "the signal's unit",
    "divergence.signals.*.onset": "s",
    "divergence.signals.*.coverage": "share of samples (0–1)",
    "divergence.signals.*.cause.t": "s",
    "divergence.signals.*.cause.contact": "contact number",
    "divergence.signals.*.mechanism.value": "the mechanism's unit",
    "divergence.signals.*.mechanism.contact": "contact number",
    "divergence.signals.*.horizon": "s",
    "divergence.signals.*.max_predictable": "the signal's unit",
    "divergence.modes.*.agreement": "share of samples (0–1)",
    "divergence.modes.*.confusion.*.*": "samples (analytic mode, MuJoCo mode)",
    "divergence.modes.*.transitions[].t": "s",
    "divergence.modes.*.transitions[].offset": "s (MuJoCo − analytic)",
    "divergence.modes.*.mujoco_slip_while_analytic_sticks": "m/s",
    "early.window_s[]": "s",
    "early.samples": "samples",
    "early.*.no_force": "share of samples (0–1)",
    "early.*.no_force_steps": "share of MuJoCo's steps (0–1)",
    "early.*.raw_mode_agreement": "share of samples (0–1)",
    "early.*.raw_mode_window_s[]": "s",
    "early.*.separating_share": "share of sliding samples (0–1)",
    "early.*.max_f_m_over_analytic_peak": "ratio to the analytic peak f_m",
    "early.*.normal_speed_over_mu_slip_median": "ratio v_n / (μ |v_t|)",
    "early.c_m_max": "m",
    "landings[].t": "s",
    "landings[].contact": "contact number (1, 2)",
    "landings[].until_s": "s",
    "landings[].samples": "samples",
    "landings[].settle_s.*": "s",
    "landings[].mode_agreement": "share of samples (0–1)",
    "landings[].cop_max": "object sizes",
    "landings[].f_m_error_N_max": "N",
    "landings[].settled.cop_max": "object sizes",
    "landings[].settled.f_m_error_N_max": "N",
    "landings[].settled.share": "share of the hold's samples (0–1)",
    "landings[].f_m_error_N_mean": "N",
    "landings[].ring_hz": "Hz",
    "early.psi_rad_max": "rad",
    "early.theta_rad_max": "rad",
    "early.f_m_error_N_max": "N",
    "early.penetration_max_m": "m",
    "early.pad_excursion_max_m": "m",
    "goal.*.c_error": "m",
    "goal.*.psi_error": "rad",
    "residuals.*.*_J": "J",
    "residuals.*.*_N": "N",
    "residuals.*.*_m": "m",
    "residuals.*.*_rad": "rad",
    "local_error.interval_s": "s",
    "local_error.seeds": "count",
    "local_error.diverged": "count",
    "local_error.theta_max": "rad",
    "local_error.psi_max": "rad",
    "local_error.c_max": "m",
    "timings.*": "s",
    # the analytic ensemble of a torque-driven comparison (compare.analyse.horizon)
    "ensemble.settings.mu_rel": "relative (-)",
    "ensemble.settings.start_offset_m[]": "m",
    "ensemble.settings.hold_s": "s",
    "ensemble.members.*.perturbation.mu_scale": "-",
    "ensemble.members.*.perturbation.c0_offset_m[]": "m",
    "ensemble.members.*.t_end": "s",
    "ensemble.horizon_s.*": "s",
    "ensemble.goal.c_error.*": "m",
    "ensemble.goal.psi_error.*": "rad",
    "ensemble.spread_max_before_horizon.*": "the signal's unit",
}


def summary_unit(path: str) -> str | None:
    """The unit of the summary number at dotted ``path`` (``[]`` for list items), or
    None if :data:`SUMMARY_UNITS` has none."""
    from fnmatch import fnmatchcase

    for pattern, unit in SUMMARY_UNITS.items():
        if len(pattern.split(".")) == len(path.split(".")) and fnmatchcase(
            path, pattern.replace("[]", "[[][]]")
        ):
            return unit
    return None


class Summary(TypedDict, total=False):
    """A comparison summary (:func:`compare.analyse.comparison.compare`); the keys
    after ``analytic`` exist only when an engine ran."""

    scenario: str
    mode: str  # a comparison mode, compare.run.modes
    engine: str  # mujoco, drake or both (compare.run.engines); the first one's parts below
    options: dict[str, Any]  # control_rate (Hz), mode_source
    run_id: str  # content id of the inputs; every file of the run's output set has it
    status: Status
    parameters: dict[str, Any]  # resolved, with units (compare.run.analytic_run)
    analytic: dict[str, Any]  # events, final (POSE)
    mujoco: dict[str, Any]  # final (POSE), manifest, drive, start
    drake: dict[str, Any]  # the same for Drake; with both engines also its own comparison
    engines: dict[str, Any]  # both engines: reference, other, divergence of one from the other
    divergence: Divergence
    early: dict[str, Any]  # agreement before the first analytic event
    landings: list[dict[str, Any]]  # per analytic landing: MuJoCo's hold of the flush edge
    goal: dict[str, Any]  # per model: c_error (m), psi_error (rad), None if failed
    residuals: dict[str, Any]
    local_error: dict[str, Any]
    ensemble: dict[str, Any]  # torque-driven modes: the analytic ensemble's horizons
    timings: dict[str, float]  # s
    versions: dict[str, str]
    units: dict[str, str]  # SUMMARY_UNITS: the unit of every number above
