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
ones are measured, not chosen: :func:`build` reruns the scenario with the object's
start moved by :data:`PROBE_SHIFT` to 1000 times that (rounding-level differences, as
between platforms and builds) in eight directions each, and again in fresh processes
with numpy's and OpenBLAS's kernels held to older CPUs' (:data:`PLATFORM_VARIANTS`),
and takes :data:`PROBE_FACTOR` × the
spread a metric shows over that ensemble — MuJoCo's rattling contacts amplify such
differences, and the band says how much.  An engine whose runs are dear probes every
``Engine.probe_stride``-th member only (Drake: 8).  A label that differs
within the ensemble is not stable, and is recorded but not compared.
"""

from __future__ import annotations

import dataclasses
import difflib
import json
import math
import os
import stat
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from analytic.errors import ParameterError
from analytic.params import short
from compare import io
from compare.analyse.comparison import compare
from compare.run.engines import ENGINES
from compare.run.scenario import Scenario, builtin_names
from compare.run.scenario import load as load_scenario
from compare.schema import ErrorSummary

FORMAT = "twofinger-baseline/1"
#: The probe ensemble: the object's start c0 moved by PROBE_SHIFT × 10^j, j = 0…3 (m),
#: each in eight directions.  1e-14 m is ~360 ulps of 0.13 m: more than the rounding
#: differences between platforms (a few ulps per operation); 1e-11 m is still a
#: rounding-level change (the analytic run moves by ~1e-11 relative).  32 members:
#: MuJoCo's rattling metrics can be bimodal, and a rare mode needs many draws.
PROBE_SHIFT = 1e-14
PROBE_SCALES = 4
#: Platform variants, also in the ensemble: the nominal run again in a fresh process
#: with numpy's SIMD dispatch and OpenBLAS's kernels held to older CPUs' (AVX2 and
#: Haswell; SSE4 and Sandybridge) — a real platform-level rounding change on one
#: machine (it moves the analytic ψ by ~5e-14 rad and the kinematic disk's MuJoCo ψ
#: by ~0.02 rad).  Names a machine lacks are ignored.
PLATFORM_VARIANTS = (
    {"NPY_DISABLE_CPU_FEATURES": "AVX512_SPR AVX512_ICL X86_V4", "OPENBLAS_CORETYPE": "Haswell"},
    {
        "NPY_DISABLE_CPU_FEATURES": "AVX512_SPR AVX512_ICL X86_V4 X86_V3",
        "OPENBLAS_CORETYPE": "Sandybridge",
    },
)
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
            m[f"goal.{who}.{key}"] = (None if g is None else g[key], _tier_of(who))
    for who, r in summary.get("residuals", {}).items():
        for key, v in r.items():
            tier = "penetration" if key == "penetration_m" else _tier_of(who)
            m[f"residuals.{who}.{key}"] = (v, tier)
    for key, v in (summary.get("local_error") or {}).items():
        if key not in ("interval_s", "seeds", "note"):
            m[f"local_error.{key}"] = (v, "mujoco")


def _tier_of(who: str) -> str:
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


# ---------------------------------------------------------------------------- build
def probe_scenarios(
    scn: Scenario, shift: float = PROBE_SHIFT, scales: int = PROBE_SCALES, turn: float = 0.0
) -> list[Scenario]:
    """``scn`` with c0 moved by ``shift`` × 10^j (m), j = 0 … ``scales`` − 1, each in
    eight directions (45° apart, the first at ``turn`` × 45°): the probe ensemble with
    the defaults; out-of-sample probes with other values."""
    out = []
    for k in range(8 * scales):
        a = 2.0 * math.pi * (k % 8 + turn) / 8
        r = shift * 10.0 ** (k // 8)
        c0 = np.asarray(scn.task.c0, dtype=float) + r * np.array([math.cos(a), math.sin(a)])
        task = dataclasses.replace(scn.task, c0=tuple(float(x) for x in c0))
        out.append(dataclasses.replace(scn, task=task))
    return out


def cases() -> list[tuple[str, str, str]]:
    """Every (scenario, mode, engine) with a committed baseline: each built-in scenario
    in each mode each engine runs (:data:`compare.run.engines.ENGINES`)."""
    return [
        (name, mode, engine.name)
        for name in builtin_names()
        for engine in ENGINES.values()
        for mode in engine.modes
    ]


def _compare(scn: Scenario, mode: str, engine: str) -> dict:
    return compare(scn, mode, engine=engine)


def _extract(out: dict, engine: str) -> tuple[dict, dict, dict]:
    return extract(out["summary"], out["analytic"], out[engine], engine)


def build(scn: Scenario, mode: str, engine: str = "mujoco") -> tuple[dict, dict]:
    """Run ``scn`` in ``mode`` on ``engine``, its probe ensemble and (for a built-in
    scenario) its platform variants; return (baseline doc, nominal comparison output)."""
    nominal = _compare(scn, mode, engine)
    members = [_extract(nominal, engine)]
    probes = probe_scenarios(scn)[:: ENGINES[engine].probe_stride]
    for probe in probes:
        members.append(_extract(_compare(probe, mode, engine), engine))
    variants = PLATFORM_VARIANTS if scn.name in builtin_names() else ()
    members += [platform_member(scn.name, mode, env, engine) for env in variants]
    (metrics, labels, series), rest = members[0], members[1:]
    settings = {"mujoco_settings": dataclasses.asdict(scn.mujoco)}
    if engine == "drake":
        from compare.run.drake_run import drake_settings

        settings = {"drake_settings": dataclasses.asdict(drake_settings(scn))}
    doc = {
        "format": FORMAT,
        "scenario": scn.name,
        "mode": mode,
        **({} if engine == "mujoco" else {"engine": engine}),
        "generated_with": {
            # Package versions only: a host string (kernel release, hostname) would make
            # every machine's `update` differ from the committed file.
            "versions": {
                k: v for k, v in nominal["summary"]["versions"].items() if k not in HOST_KEYS
            }
            | _engine_version(nominal["summary"], engine),
            "options": nominal["summary"]["options"],
            **settings,
            "probe": {
                "shift_m": PROBE_SHIFT,
                "members": len(rest),
                "factor": PROBE_FACTOR,
                "platform_variants": list(variants),
            },
        },
        "tiers": {name: tier.reason for name, tier in TIERS.items()},
        "metrics": {},
        "labels": {},
        "series": {"t": series["t"].tolist(), "t_force": series["t_force"].tolist()},
    }
    for name, (value, tier) in metrics.items():
        others = [mem[0].get(name, (None, tier))[0] for mem in rest]
        doc["metrics"][name] = {"value": value, "band": _band(value, others, tier), "tier": tier}
    for name, value in labels.items():
        stable = all(mem[1].get(name) == value for mem in rest)
        doc["labels"][name] = {"value": value, "stable": stable}
    for name, value in series.items():
        if name in ("t", "t_force"):
            continue
        tier = _tier_of(name.split(".")[0])
        others = [mem[2].get(name) for mem in rest]
        stack = np.array([value, *[o for o in others if o is not None]])
        spread = np.nanmax(stack, axis=0) - np.nanmin(stack, axis=0) if len(stack) > 1 else 0
        band = np.maximum(PROBE_FACTOR * spread, TIERS[tier].floor(value))
        band = np.where(np.isfinite(value), band, np.nan)
        doc["series"][name] = {"tier": tier, "value": value.tolist(), "band": band.tolist()}
    return doc, nominal


def _engine_version(summary: dict, engine: str) -> dict:
    """An optional engine's version (``{"drake": …}``; MuJoCo's is a core package's,
    already in the summary's ``versions``)."""
    if engine == "mujoco":
        return {}
    return {engine: summary.get(engine, {}).get("manifest", {}).get(f"{engine}_version")}


def platform_member(
    name: str, mode: str, env: dict, engine: str = "mujoco"
) -> tuple[dict, dict, dict]:
    """:func:`member` of the built-in scenario in a fresh interpreter with ``env`` added
    to its environment (a platform variant: the variables act when numpy and OpenBLAS
    load, so they need a new process): ``python -m compare.analyse.baseline NAME MODE
    ENGINE``.
    """
    cmd = [sys.executable, "-m", __name__, name, mode, engine]
    with tempfile.TemporaryDirectory() as cwd:  # MuJoCo may write MUJOCO_LOG.TXT there
        proc = subprocess.run(
            cmd, env={**os.environ, **env}, cwd=cwd, capture_output=True, text=True, check=False
        )
    if proc.returncode != 0:
        raise RuntimeError(f"platform variant {env} of {name} / {mode} failed:\n{proc.stderr}")
    m, lab, ser = json.loads(proc.stdout.splitlines()[-1])
    series = {k: np.asarray(v, dtype=float) for k, v in ser.items()}
    return {k: tuple(v) for k, v in m.items()}, lab, series


def member(name: str, mode: str, engine: str = "mujoco") -> list:
    """:func:`extract` of a built-in scenario's run, as the JSON-safe lists a baseline
    stores (NaN as None) — what :func:`platform_member` gets back from its process."""
    m, lab, ser = _extract(_compare(load_scenario(name), mode, engine), engine)
    return json.loads(json.dumps(_nan_to_null(io.to_jsonable([m, lab, ser]))))


def _band(value, others, tier: str) -> float | None:
    """The metric's band: its tier's floor, widened to PROBE_FACTOR × the ensemble's
    spread for probed tiers; None when the value is None."""
    if value is None:
        return None
    rule = TIERS[tier]
    floor = ONSET_FLOOR if tier == "onset" else rule.floor(float(value))
    if not rule.probed:
        return floor
    vals = [float(value)] + [float(o) for o in others if o is not None]
    return max(floor, PROBE_FACTOR * (max(vals) - min(vals)))


# ---------------------------------------------------------------------------- check
@dataclasses.dataclass(frozen=True)
class Deviation:
    """One quantity outside its band: what moved, from what to what."""

    name: str
    old: object
    new: object
    band: float | None
    tier: str
    at: float | None = None  # the time of the worst point of a series, s

    @property
    def severity(self) -> float:
        """|new − old| / band (inf for a change of kind: a label, None, a failure)."""
        try:
            delta = abs(float(self.new) - float(self.old))
        except (TypeError, ValueError):
            return math.inf
        return math.inf if not self.band else delta / self.band

    def __str__(self) -> str:
        where = f" at t = {self.at:.3f} s" if self.at is not None else ""
        band = f" (band ±{self.band:.3g}, tier {self.tier})" if self.band is not None else ""
        return f"{self.name}{where}: {_fmt(self.old)} → {_fmt(self.new)}{band}"


def _fmt(v) -> str:
    return f"{v:.6g}" if isinstance(v, float) else repr(v) if isinstance(v, str) else str(v)


def check(doc: dict, out: dict) -> list[Deviation]:
    """Compare one comparison's output with a baseline (of the engine it names); the
    deviations, most severe first (ties in baseline order)."""
    metrics, labels, series = _extract(out, engine_of(doc))
    devs = []
    for name, ref in doc["metrics"].items():
        new = metrics.get(name, (None, ref["tier"]))[0]
        old, band = ref["value"], ref["band"]
        if (old is None) != (new is None):
            devs.append(Deviation(name, old, new, band, ref["tier"]))
        elif old is not None and not abs(float(new) - float(old)) <= band:
            devs.append(Deviation(name, old, new, band, ref["tier"]))
    for name in metrics.keys() - doc["metrics"].keys():
        devs.append(Deviation(name, None, metrics[name][0], None, metrics[name][1]))
    for name, ref in doc["labels"].items():
        if ref["stable"] and labels.get(name) != ref["value"]:
            devs.append(Deviation(name, ref["value"], labels.get(name), None, "exact"))
    for name, ref in doc["series"].items():
        if name in ("t", "t_force"):
            continue
        t = doc["series"].get("t_force" if name.endswith(MEAN_SERIES) else "t")
        old, band = np.asarray(ref["value"], float), np.asarray(ref["band"], float)
        new = series.get(name)
        if new is None or t is None or new.shape != old.shape:
            what = "missing" if new is None else f"{new.size} points"
            devs.append(Deviation(f"series.{name}", f"{old.size} points", what, None, "exact"))
            continue
        t = np.asarray(t)
        same_nan = np.isnan(old) == np.isnan(new)
        excess = np.where(np.isfinite(old) & np.isfinite(new), np.abs(new - old) - band, -1.0)
        bad = (~same_nan) | (excess > 0)
        if bad.any():
            ratio = np.where(same_nan, np.abs(new - old) / np.where(band > 0, band, np.inf), np.inf)
            k = int(np.nanargmax(np.where(bad, ratio, -1.0)))
            dev = Deviation(
                f"series.{name}",
                float(old[k]),
                float(new[k]),
                float(band[k]),
                ref["tier"],
                float(t[k]),
            )
            devs.append(dev)
    return sorted(devs, key=lambda d: -d.severity)  # stable: ties keep baseline order


def report(
    scenario: str, mode: str, devs: list[Deviation], limit: int = 12, doc=None, out=None
) -> str:
    """A failure message: which quantities moved, from what to what (and, given the
    baseline and the run, the package versions that differ between them)."""
    engine = "" if doc is None or engine_of(doc) == "mujoco" else f" / {engine_of(doc)}"
    head = f"{scenario} / {mode}{engine}: {len(devs)} quantities moved beyond their bands"
    lines = [f"  {d}" for d in devs[:limit]]
    if len(devs) > limit:
        lines.append(f"  ... and {len(devs) - limit} more")
    if doc is not None and out is not None:
        old, new = doc["generated_with"]["versions"], out["summary"]["versions"]
        moved = [
            f"{k} {old.get(k)} → {new.get(k)}"
            for k in new
            if k not in HOST_KEYS and old.get(k) != new.get(k)
        ]
        if moved:
            lines.append("  versions differ from the baseline's: " + "; ".join(moved))
    return "\n".join([head, *lines])


def keep_recording(directory, scn: Scenario, mode: str, out: dict, engine="mujoco") -> Path:
    """Write the ``.rrd`` of a run that left its baseline, for a person to open."""
    from compare.output.recording import write_recording

    path = path_for(directory, scn.name, mode, engine).with_suffix(".rrd")
    return write_recording(
        path,
        scn,
        mode,
        out["analytic"],
        out.get("mujoco"),
        out["summary"],
        out.get("ensemble"),
        drake=out.get("drake"),
    )


# ---------------------------------------------------------------------------- files
def default_dir() -> Path:
    """The committed baselines: ``compare/baselines/``, shipped with the package."""
    return Path(__file__).resolve().parent.parent / "baselines"


def path_for(directory, scenario: str, mode: str, engine: str = "mujoco") -> Path:
    """``SCENARIO--MODE.json`` (MuJoCo's), ``SCENARIO--MODE--ENGINE.json`` (another's)."""
    tail = "" if engine == "mujoco" else f"--{engine}"
    return Path(directory) / f"{scenario}--{mode}{tail}.json"


def engine_of(doc: dict) -> str:
    """The engine a baseline is of (MuJoCo's files name none)."""
    return doc.get("engine", "mujoco")


def dumps(doc: dict) -> str:
    """The baseline as text: one metric, label or series per line (diffable)."""
    doc = _nan_to_null(io.to_jsonable(doc))
    out = ["{"]
    keys = list(doc)
    for j, key in enumerate(keys):
        comma = "," if j + 1 < len(keys) else ""
        val = doc[key]
        if key in ("metrics", "labels", "series", "tiers", "generated_with"):
            out.append(f"  {json.dumps(key)}: {{")
            items = list(val.items())
            for i, (name, v) in enumerate(items):
                c = "," if i + 1 < len(items) else ""
                text = json.dumps(v, sort_keys=True, ensure_ascii=False)
                out.append(f"    {json.dumps(name)}: {text}{c}")
            out.append(f"  }}{comma}")
        else:
            out.append(f"  {json.dumps(key)}: {json.dumps(val, ensure_ascii=False)}{comma}")
    out.append("}")
    return "\n".join(out) + "\n"


def quantity_diff(old: dict, new: dict, name: str = "baseline") -> list[str]:
    """Unified diff (no context) of two baselines' quantities — metrics, labels,
    series, tiers — leaving out ``generated_with``, which records how a file was made
    (package versions) and is reported on its own by :func:`provenance_changes`."""

    def body(doc):
        return dumps({k: v for k, v in doc.items() if k != "generated_with"}).splitlines()

    return list(difflib.unified_diff(body(old), body(new), name, name + " (new)", n=0, lineterm=""))


def provenance_changes(old: dict, new: dict) -> list[str]:
    """``generated_with`` entries that differ between two baselines, as text."""
    # As written to a file: a tuple in memory is the list the loaded file holds.
    a, b = (io.to_jsonable(doc.get("generated_with", {})) for doc in (old, new))
    out = []
    for key in sorted(set(a) | set(b)):
        if a.get(key) != b.get(key):
            if isinstance(a.get(key), dict) and isinstance(b.get(key), dict):
                sub = sorted(set(a[key]) | set(b[key]))
                out += [
                    f"{key}.{k}: {a[key].get(k)} → {b[key].get(k)}"
                    for k in sub
                    if a[key].get(k) != b[key].get(k)
                ]
            else:
                out.append(f"{key}: {a.get(key)} → {b.get(key)}")
    return out


def _nan_to_null(obj):
    """``to_jsonable`` writes a non-finite float as a string; a baseline uses null."""
    if isinstance(obj, dict):
        return {k: _nan_to_null(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_nan_to_null(v) for v in obj]
    if (isinstance(obj, float) and not math.isfinite(obj)) or obj in ("nan", "inf", "-inf"):
        return None
    return obj


#: The largest baseline file read, bytes: a committed one is ~100 kB; a device or a
#: runaway file in its place (a symlink to /dev/zero was read for ever) is refused.
MAX_BASELINE_BYTES = 64 * 2**20


def load(
    path, scenario: str | None = None, mode: str | None = None, engine: str | None = None
) -> dict:
    """The baseline at ``path``, checked on read: ParameterError (exit 2) naming the
    path and what is wrong — unreadable (a folder, no permission), not a regular file
    or larger than :data:`MAX_BASELINE_BYTES`, not UTF-8 text, not JSON (or nested
    too deep to read), not a JSON object, another ``format``, another scenario, mode or
    engine than the one it is read for, or a metric, label or series entry without the fields
    :func:`check` reads (bands are numbers ≥ 0 or null)."""
    path = Path(path)
    try:
        st = path.stat()
        if not stat.S_ISREG(st.st_mode):
            raise ParameterError(f"baseline {path}: not a regular file")
        if st.st_size > MAX_BASELINE_BYTES:
            raise ParameterError(
                f"baseline {path}: {st.st_size} bytes, more than a baseline's "
                f"{MAX_BASELINE_BYTES} at most"
            )
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise ParameterError(f"baseline {path}: not UTF-8 text (a binary file?)") from None
    except OSError as err:
        raise ParameterError(f"cannot read baseline {path}: {err.strerror or err}") from None
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as err:
        raise ParameterError(
            f"baseline {path}: not valid JSON ({err.msg} at line {err.lineno}; truncated?)"
        ) from None
    except RecursionError:
        raise ParameterError(f"baseline {path}: not a baseline (nested too deep)") from None
    if not isinstance(doc, dict):
        raise ParameterError(f"baseline {path}: a JSON {type(doc).__name__}, not an object")
    if doc.get("format") != FORMAT:
        raise ParameterError(
            f"baseline {path}: not a {FORMAT} baseline (format {short(doc.get('format'))})"
        )
    if doc.get("engine", "mujoco") not in ENGINES:
        raise ParameterError(f"baseline {path}: engine {short(doc.get('engine'))} is not known")
    got = {"scenario": doc.get("scenario"), "mode": doc.get("mode"), "engine": engine_of(doc)}
    for key, want in (("scenario", scenario), ("mode", mode), ("engine", engine)):
        if want is not None and got[key] != want:
            raise ParameterError(
                f"baseline {path}: {key} {short(got[key])}, not {want!r} (a file of "
                "another comparison in its place)"
            )
    _check_shape(path, doc)
    return doc


def _check_shape(path, doc: dict) -> None:
    """The fields :func:`check` reads: ``metrics`` {name: {value, band, tier}}, with a
    known tier and numbers (or null) for value and band; ``labels`` {name: {value,
    stable}}; ``series`` {name: {value, band}} of equal-length lists, and its ``t``."""
    for key in ("metrics", "labels", "series"):
        if not isinstance(doc.get(key), dict):
            raise ParameterError(f"baseline {path}: no {key!r} table")
    for name, m in doc["metrics"].items():
        ok = isinstance(m, dict) and m.get("tier") in TIERS
        ok = ok and all(_number_or_null(m.get(k)) for k in ("value", "band"))
        ok = ok and (m["band"] is None or m["band"] >= 0)
        if not ok:
            raise ParameterError(f"baseline {path}: metric {name!r} is not {{value, band, tier}}")
    for name, lab in doc["labels"].items():
        if not (isinstance(lab, dict) and "value" in lab and isinstance(lab.get("stable"), bool)):
            raise ParameterError(f"baseline {path}: label {name!r} is not {{value, stable}}")
    for name, ser in doc["series"].items():
        if name in ("t", "t_force"):
            ok = isinstance(ser, list) and all(_number_or_null(v) for v in ser)
        else:
            ok = (
                isinstance(ser, dict)
                and isinstance(ser.get("value"), list)
                and isinstance(ser.get("band"), list)
                and len(ser["value"]) == len(ser["band"])
                and all(_number_or_null(v) for v in ser["value"] + ser["band"])
                and all(b is None or b >= 0 for b in ser["band"])
            )
        if not ok:
            raise ParameterError(f"baseline {path}: series {name!r} is malformed")


def _number_or_null(v) -> bool:
    return v is None or (isinstance(v, int | float) and not isinstance(v, bool))


def write(doc: dict, path) -> Path:
    return io.write_atomic(path, dumps(doc))


if __name__ == "__main__":  # platform_member's child process: one member as JSON
    print(json.dumps(member(*sys.argv[1:4])))
