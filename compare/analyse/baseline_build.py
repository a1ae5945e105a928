"""An agreement baseline built: the run, its probe ensemble and platform variants, and
each quantity's band from their spread (:mod:`compare.analyse.baseline` says what a
baseline records and why its bands are measured)."""

from __future__ import annotations

import dataclasses
import json
import math
import os
import subprocess
import sys
import tempfile

import numpy as np

from compare import io
from compare.analyse.baseline import (
    FORMAT,
    HOST_KEYS,
    ONSET_FLOOR,
    PROBE_FACTOR,
    PROBE_SCALES,
    PROBE_SHIFT,
    TIERS,
    extract_output,
    tier_of,
)
from compare.analyse.baseline_files import nan_to_null
from compare.analyse.comparison import compare
from compare.run.engines import ENGINES
from compare.run.scenario import Scenario, builtin_names
from compare.run.scenario import load as load_scenario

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


def _compare(scn: Scenario, mode: str, engine: str) -> dict:
    return compare(scn, mode, engine=engine)


def build(scn: Scenario, mode: str, engine: str = "mujoco") -> tuple[dict, dict]:
    """Run ``scn`` in ``mode`` on ``engine``, its probe ensemble and (for a built-in
    scenario) its platform variants; return (baseline doc, nominal comparison output)."""
    nominal = _compare(scn, mode, engine)
    members = [extract_output(nominal, engine)]
    probes = probe_scenarios(scn)[:: ENGINES[engine].probe_stride]
    for probe in probes:
        members.append(extract_output(_compare(probe, mode, engine), engine))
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
            "versions": {k: v for k, v in nominal.summary["versions"].items() if k not in HOST_KEYS}
            | _engine_version(nominal.summary, engine),
            "options": nominal.summary["options"],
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
        tier = tier_of(name.split(".")[0])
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
    load, so they need a new process): ``python -m compare.analyse.baseline_build NAME
    MODE ENGINE``.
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
    """:func:`compare.analyse.baseline.extract` of a built-in scenario's run, as the
    JSON-safe lists a baseline stores (NaN as None) — what :func:`platform_member` gets
    back from its process."""
    m, lab, ser = extract_output(_compare(load_scenario(name), mode, engine), engine)
    return json.loads(json.dumps(nan_to_null(io.to_jsonable([m, lab, ser]))))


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


if __name__ == "__main__":  # platform_member's child process: one member as JSON
    print(json.dumps(member(*sys.argv[1:4])))
