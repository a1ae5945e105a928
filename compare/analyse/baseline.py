"""Agreement baselines: what a comparison run measured, with reasoned tolerance bands.

A baseline is one JSON file per scenario × comparison mode × engine
(``compare/baselines/``: ``SCENARIO--MODE.json`` for MuJoCo, ``SCENARIO--MODE--ENGINE.json``
for another engine of :data:`compare.run.engines.ENGINES`, in the modes it runs), one
metric per line so that a change reads as a text diff:

- ``metrics``: numbers from the summary (errors per signal, onsets, mode agreement,
  final poses, goal errors, physics residuals, local one-step errors, event times),
  each ``{"value", "band", "tier"}``; ``None`` (a failed run's goal) is a value too,
  and a change to or from it is a change; an onset or failure that did not happen is
  recorded as the run's end plus one sample.
- ``labels``: names (statuses, attributed causes, the analytic event sequence), each
  ``{"value", "stable"}``; compared exactly when stable.
- ``series``: golden series — θ, ψ, c sampled at 50 Hz, the normal forces as 100 ms
  means — each with a band per point.

The bands come in named :data:`TIERS`, each with its reason.  The engine-dependent
ones are measured, not chosen: :func:`compare.analyse.baseline_build.build` reruns the
scenario with the object's start moved by :data:`PROBE_SHIFT` to 1000 times that
(rounding-level differences, as between platforms and builds) in eight directions each,
and again in fresh processes with numpy's and OpenBLAS's kernels held to older CPUs'
(:data:`compare.analyse.baseline_build.PLATFORM_VARIANTS`), and takes
:data:`PROBE_FACTOR` × the spread a metric shows over that ensemble — MuJoCo's
rattling contacts amplify such differences, and the band says how much.  An engine
whose runs are dear probes every ``Engine.probe_stride``-th member only (Drake: 8).
A label that differs within the ensemble is not stable, and is recorded but not compared.

This module holds what a baseline records (:func:`extract`) and the tiers of its
bands.  Its siblings build a baseline from its probe ensemble
(:mod:`compare.analyse.baseline_build`), check a run against one
(:mod:`compare.analyse.baseline_check`), read and write the files
(:mod:`compare.analyse.baseline_files`) and list the cases a command runs
(:mod:`compare.analyse.baseline_cases`).
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import numpy as np

from compare import io
from compare.run.engines import ENGINES
from compare.schema import ErrorSummary

if TYPE_CHECKING:
    from compare.analyse.comparison import Comparison

FORMAT = "twofinger-baseline/1"
#: The probe ensemble: the object's start c0 moved by PROBE_SHIFT × 10^j, j = 0…3 (m),
#: each in eight directions.  1e-14 m is ~360 ulps of 0.13 m: more than the rounding
#: differences between platforms (a few ulps per operation); 1e-11 m is still a
#: rounding-level change (the analytic run moves by ~1e-11 relative).  32 members:
#: MuJoCo's rattling metrics can be bimodal, and a rare mode needs many draws.
PROBE_SHIFT = 1e-14
PROBE_SCALES = 4
HOST_KEYS = io.HOST_KEYS  # left out of a baseline
#: Band = PROBE_FACTOR × the ensemble's spread (max − min), at least the tier's floor.
PROBE_FACTOR = 3.0
#: Golden series: states sampled at SERIES_RATE; normal forces as means over
#: FORCE_WINDOW (MuJoCo's contact force comes in impulses — with the disk rattling,
#: most steps carry none — so a sample, or a short window, says little).
SERIES = ("theta1", "theta2", "psi", "cx", "cy")
MEAN_SERIES = ("f1m", "f2m")
SERIES_RATE = 50.0  # Hz
FORCE_WINDOW = 0.1  # s
#: The state signals, whose final error is a metric; a rattling force's or slip's
#: final sample is not (it catches the rattle's phase), only its max, RMS and integral.
STATE_SIGNALS = ("theta1", "theta2", "psi", "c")


@dataclasses.dataclass(frozen=True)
class Tier:
    """A band rule: at least ``rel`` × |value| + ``abs`` (SI units of the metric)."""

    rel: float
    abs: float
    reason: str
    probed: bool  # widened to PROBE_FACTOR × the probe ensemble's spread

    def floor(self, value: float) -> float:
        return self.rel * abs(value) + self.abs


TIERS = {
    "exact": Tier(0.0, 0.0, "a count or a status: any change is a change", False),
    "analytic": Tier(
        1e-7,
        1e-9,
        "the analytic run alone: DOP853 at rtol 1e-10 (forward-dynamics replay agrees to "
        "3e-10 rad, event times to 1e-10 s); a platform's rounding moves it by far less",
        True,
    ),
    "mujoco": Tier(
        1e-6,
        1e-12,
        "depends on MuJoCo: its solver stops at tolerance 1e-8 (floor 100× that, "
        "relative), and its contacts amplify rounding-level differences — the band is "
        f"{PROBE_FACTOR:g}× the spread over the probe ensemble (start moved by "
        f"{PROBE_SHIFT:g} to {PROBE_SHIFT * 10 ** (PROBE_SCALES - 1):g} m, 8 directions "
        "each; and two platform variants)",
        True,
    ),
    "drake": Tier(
        1e-6,
        1e-12,
        "depends on Drake: its SAP solver stops at a relative tolerance, and a contact "
        "that glides or opens amplifies rounding-level differences — the band is "
        f"{PROBE_FACTOR:g}× the spread over its probe ensemble (every "
        f"{ENGINES['drake'].probe_stride}th member of MuJoCo's; and two platform "
        "variants), at least the floor MuJoCo's tier has",
        True,
    ),
    "onset": Tier(
        0.0,
        0.0,
        "a time on the 1 ms sample grid, set by an error crossing its tolerance: "
        f"{PROBE_FACTOR:g}× the probe ensemble's spread, at least one sample; 'never' is "
        "recorded as the run's end plus one sample",
        True,
    ),
    "penetration": Tier(
        0.0,
        1e-5,
        "penetration below 10 µm is MuJoCo's contact regularisation at the chosen "
        "solref/solimp (the settings' target, mujoco_model/README.md), not a modelling "
        "difference; its maximum is one impact's spike, which the ensemble samples "
        f"poorly; at least {PROBE_FACTOR:g}× the ensemble's spread",
        True,
    ),
}
ONSET_FLOOR = 1e-3 + 1e-9  # s: one sample of the 1 kHz grid (plus rounding)


# ---------------------------------------------------------------------------- extract
def extract(
    summary: dict, analytic: dict, other: dict | None, engine: str = "mujoco"
) -> tuple[dict, dict, dict]:
    """The baseline's quantities from one comparison of the analytic run with
    ``engine``'s (table ``other``): (metrics, labels, series).

    ``metrics`` maps a name to (value or None, tier); ``labels`` a name to a string;
    ``series`` a name to an array on the decimated grid ``series["t"]``.  The engine's
    quantities are named and tiered by the engine (``status.drake``, tier ``drake``).
    """
    m: dict[str, tuple] = {}
    lab: dict[str, str] = {}
    never = float(analytic["t"][-1]) + 1e-3  # an onset or failure that did not happen
    for part in (_runs, _divergence, _modes, _early, _landings, _outcome):
        part(summary, m, lab, never, engine)
    series = _decimate(analytic, other, engine)
    return m, lab, series


# Each part adds its metrics ``m`` (name → (value, tier)) and labels ``lab`` in the
# order the baseline file lists them; ``never`` stands for an onset that did not happen,
# ``e`` is the engine (and its tier's name).
def _when(t, never: float) -> float:
    return never if t is None else t


def _runs(summary: dict, m: dict, lab: dict, never: float, e: str) -> None:
    """Both runs' status, final states and the analytic events."""
    st = summary["status"]
    lab["status.analytic"] = st["analytic"]
    lab[f"status.{e}"] = st[e]
    m[f"status.{e}_failed_at"] = (_when(st.get(f"{e}_failed_at"), never), "onset")
    an = summary["analytic"]
    for k, v in an["final"].items():
        m[f"analytic.final.{k}"] = (v, "analytic")
    lab["analytic.events"] = (
        " ".join(f"{ev['kind']}/{ev['contact'] or '-'}" for ev in an["events"]) or "(none)"
    )
    m["analytic.events.count"] = (len(an["events"]), "exact")
    for j, ev in enumerate(an["events"]):
        m[f"analytic.events.{j}.t"] = (ev["t"], "analytic")
    for k, v in summary.get(e, {}).get("final", {}).items():
        m[f"{e}.final.{k}"] = (v, e)


def _divergence(summary: dict, m: dict, lab: dict, never: float, e: str) -> None:
    """Per signal: its summary values, onset, cause and mechanism."""
    for sig, d in summary.get("divergence", {}).get("signals", {}).items():
        for f in dataclasses.fields(ErrorSummary):  # the statistics a baseline records
            which = f.metadata["baseline"]
            if which == "all" or (which == "state" and sig in STATE_SIGNALS):
                m[f"divergence.{sig}.{f.name}"] = (d[f.name], e)
        if sig in ("p1", "p2"):  # the share of samples where the engine's contact has a point
            m[f"divergence.{sig}.coverage"] = (d["coverage"], e)
        m[f"divergence.{sig}.onset"] = (_when(d["onset"], never), "onset")
        cause = d["cause"]
        lab[f"divergence.{sig}.cause"] = (
            "(none)" if cause is None else f"{cause['kind']} ({cause['source']})"
        )
        why = d.get("mechanism")
        lab[f"divergence.{sig}.mechanism"] = "(none)" if why is None else why["mechanism"]
        if "verdict" in d:  # torque-driven: the analytic ensemble's horizon
            m[f"divergence.{sig}.horizon"] = (_when(d["horizon"], never), "onset")
            m[f"divergence.{sig}.max_predictable"] = (d["max_predictable"], e)
            lab[f"divergence.{sig}.verdict"] = d["verdict"]


def _modes(summary: dict, m: dict, lab: dict, never: float, e: str) -> None:
    """Mode alignment per contact and the engine's transitions."""
    div = summary.get("divergence", {})
    for c, d in div.get("modes", {}).items():
        m[f"modes.{c}.agreement"] = (d["agreement"], e)
        # (the summary's key says MuJoCo: it is the first engine's)
        m[f"modes.{c}.mujoco_slip_while_analytic_sticks"] = (
            d["mujoco_slip_while_analytic_sticks"],
            e,
        )
        m[f"modes.{c}.matched_transitions"] = (
            sum(bool(x["matched"]) for x in d["transitions"]),
            e,
        )
    own = [ev for ev in div.get("events", []) if ev.get("source") == e]
    m[f"{e}.transitions.count"] = (len(own), e)
    lab[f"{e}.transitions"] = (
        " ".join(f"{ev['kind']}/{ev['contact'] or '-'}" for ev in own) or "(none)"
    )


def _early(summary: dict, m: dict, lab: dict, never: float, e: str) -> None:
    """The agreement before the first analytic event, and the pre-loaded start."""
    early = summary.get("early", {})
    if early.get("samples"):
        for c in ("contact1", "contact2"):
            for key in ("no_force", "raw_mode_agreement", "max_f_m_over_analytic_peak"):
                m[f"early.{c}.{key}"] = (early[c][key], e)
        for key in ("c_m_max", "psi_rad_max", "f_m_error_N_max"):
            m[f"early.{key}"] = (early[key], e)
        m["early.penetration_max_m"] = (early["penetration_max_m"], "penetration")
    start = summary.get(e, {}).get("start")
    if start is not None and "converged" in start:  # Drake's static depth has no solve
        lab[f"{e}.start.converged"] = str(start["converged"])


def _landings(summary: dict, m: dict, lab: dict, never: float, e: str) -> None:
    """How the engine settles onto each analytic flush edge (the summary's landings)."""
    landings = summary.get("landings") or []
    if landings:  # a run without a flush edge has no such metrics
        m["landings.count"] = (len(landings), "exact")
    for j, r in enumerate(landings):
        for q, t in r["settle_s"].items():
            m[f"landings.{j}.settle_s.{q}"] = (_when(t, never), "onset")
        m[f"landings.{j}.mode_agreement"] = (r["mode_agreement"], e)
        m[f"landings.{j}.f_m_error_N_mean"] = (r["f_m_error_N_mean"], e)


def _outcome(summary: dict, m: dict, lab: dict, never: float, e: str) -> None:
    """Goal errors, physics residuals and the local one-step error."""
    for who, g in summary.get("goal", {}).items():
        for key in ("c_error", "psi_error"):
            m[f"goal.{who}.{key}"] = (None if g is None else g[key], tier_of(who))
    for who, r in summary.get("residuals", {}).items():
        for key, v in r.items():
            tier = "penetration" if key == "penetration_m" else tier_of(who)
            m[f"residuals.{who}.{key}"] = (v, tier)
    for key, v in (summary.get("local_error") or {}).items():
        if key not in ("interval_s", "seeds", "note"):
            m[f"local_error.{key}"] = (v, "mujoco")


def tier_of(who: str) -> str:
    """The tier of a model's quantities: ``analytic``, or the engine's own."""
    return who if who in TIERS else "mujoco"


def _decimate(analytic: dict, other: dict | None, engine: str = "mujoco") -> dict:
    """Golden series: states sampled on the SERIES_RATE grid ``t``, normal forces as
    means over the FORCE_WINDOW windows ending at the times ``t_force``.  A failed
    engine run is NaN after its end."""
    t = np.asarray(analytic["t"], dtype=float)

    def on(grid):
        return np.clip(np.searchsorted(t, grid - 1e-9), 0, len(t) - 1)

    k = on(np.arange(t[0], t[-1] + 1e-12, 1.0 / SERIES_RATE))
    kf = on(np.arange(t[0] + FORCE_WINDOW, t[-1] + 1e-12, FORCE_WINDOW))
    start = np.r_[0, kf[:-1] + 1]
    out = {"t": t[k], "t_force": t[kf]}
    for name, cols in (("analytic", analytic), (engine, other)):
        if cols is None:
            continue
        n = len(cols["t"])
        for sig in SERIES:
            v = np.full(k.size, np.nan)
            v[k < n] = np.asarray(cols[sig], dtype=float)[k[k < n]]
            out[f"{name}.{sig}"] = v
        for sig in MEAN_SERIES:
            x = np.asarray(cols[sig], dtype=float)
            v = np.full(kf.size, np.nan)
            for j in np.nonzero(kf < n)[0]:
                v[j] = np.mean(x[start[j] : kf[j] + 1])
            out[f"{name}.{sig}"] = v
    return out


def extract_output(out: Comparison, engine: str) -> tuple[dict, dict, dict]:
    """:func:`extract` of a comparison's output (:class:`Comparison`), for ``engine``."""
    return extract(out.summary, out.analytic, out.engines[engine], engine)
