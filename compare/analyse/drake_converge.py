"""Drake's convergence study (``twofinger converge SCENARIO --engine drake``): Drake's
runs of the scenario's analytic reference around the settings the comparison chooses
(:func:`compare.run.drake_run.choose`), one family varied at a time — the timestep
(with the stiffness the glide law gives at each), the solver (Lagged against SAP) and
the stiffness at the chosen step — each measured before the first analytic event and
costed per step; the recommendation is the cheapest point that holds both contacts
and comes within :data:`NEAR_BEST` of the best held error.  docs/engines.md reads it.
"""

from __future__ import annotations

import dataclasses
import json
import time

import numpy as np

from compare import io
from compare.analyse.early import TORQUE_HELD, early_agreement, holds
from compare.run.analytic_run import event_records, run_analytic
from compare.run.drake_run import DRAKE_MODES, choose, drake_settings, run_drake
from compare.run.scenario import Scenario

#: The timesteps the study tries, s (the stiffness follows the glide law at each).
TIMESTEPS = (4e-5, 2e-5, 1e-5, 5e-6)
#: The stiffness factors around the choice at its own timestep.
STIFFNESS_FACTORS = (0.25, 0.5, 2.0)
#: Lagged's timesteps, s, at the default stiffness.
LAGGED_TIMESTEPS = (1e-4, 1e-5)
#: A recommended point's |Δψ| and |Δc| may be this many times the best held point's.
NEAR_BEST = 1.5


def points_of(base, ratio: float) -> list[tuple[str, object]]:
    """(family, settings) of the study around the chosen ``base``; ``ratio``: the
    task's smallest f_n / (μ|v_t|), N s/m (the glide law's input)."""
    from drake_model.compliance import GLIDE_SHARE

    out = [("chosen", base)]
    for dt in TIMESTEPS:
        if not np.isclose(dt, base.timestep):
            k = min(drake_settings(None).stiffness, GLIDE_SHARE * ratio / dt)
            out.append(("timestep", dataclasses.replace(base, timestep=dt, stiffness=k)))
    for dt in LAGGED_TIMESTEPS:
        lagged = dataclasses.replace(base, approximation="lagged", timestep=dt)
        out.append(
            ("solver", dataclasses.replace(lagged, stiffness=drake_settings(None).stiffness))
        )
    for f in STIFFNESS_FACTORS:
        out.append(("stiffness", dataclasses.replace(base, stiffness=f * base.stiffness)))
    return out


def _around(ref) -> tuple[object, dict, list]:
    """The chosen settings, their record and the study's points around them."""
    base, record = choose(ref, drake_settings(ref.scenario))
    return base, record, points_of(base, record["min_f_over_mu_slip_Ns_per_m"])


def study(scn: Scenario, modes=DRAKE_MODES, progress=None, ref=None) -> dict:
    """Every point of every mode: its settings, early-window agreement, whether it
    holds the contacts (TORQUE_HELD), its wall time and cost per step; and the
    recommendation per mode.  ``ref``: ``scn``'s analytic run, if already run."""
    t_start = time.perf_counter()
    ref = ref or run_analytic(scn)
    _, record, points = _around(ref)
    events = event_records(ref.result)
    first = events[0]["t"] if events else float(ref.result.t[-1])
    # Each point runs to the first analytic event only: what the early window reads.
    short = dataclasses.replace(scn, task=dataclasses.replace(scn.task, duration=first))
    ref = run_analytic(short)
    out = {"scenario": scn.name, "engine": "drake", "choice": record, "modes": {}}
    for mode in modes:
        rows = []
        for family, s in points:
            if progress:
                progress(
                    f"{mode}: {family} {s.approximation} {s.timestep:g} s, k {s.stiffness:.3g}"
                )
            t0 = time.perf_counter()
            cols, _, _ = run_drake(ref, mode, settings=s)
            wall = time.perf_counter() - t0
            e = early_agreement(ref.columns, cols, event_records(ref.result), scn.system.mu, 1e-3)
            rows.append(
                {
                    "family": family,
                    "settings": dataclasses.asdict(s),
                    "early": e,
                    "held": holds(e, TORQUE_HELD),
                    "wall_s": wall,
                    "ms_per_step": 1e3 * wall / max(first / s.timestep, 1.0),
                }
            )
        out["modes"][mode] = {"points": rows, "recommended": recommend(rows)}
    out["first_event_s"] = first
    out["versions"] = io.versions()
    out["wall_s"] = time.perf_counter() - t_start
    return out


def study_steps(ref, modes=DRAKE_MODES) -> int:
    """The study's runs (for a progress bar) on the analytic run ``ref``: the timestep
    family has one point fewer where the choice's step is one of :data:`TIMESTEPS`."""
    return len(modes) * len(_around(ref)[2])


def recommend(rows: list[dict]) -> dict | None:
    """The cheapest point (largest step) that holds both contacts and whose |Δψ| and
    |Δc| are each within NEAR_BEST of the best held point's (of that error; the point
    nearest both if none is); None if none holds."""
    held = [r for r in rows if r["held"]]
    if not held:
        return None
    best = {k: min(r["early"][k] for r in held) for k in ("psi_rad_max", "c_m_max")}

    def worst_ratio(r) -> float:  # how far the point is from the best held, both errors
        return max(r["early"][k] / max(best[k], 1e-300) for k in best)

    # No point may be best in both errors: the one nearest both stands in then.
    near = [r for r in held if worst_ratio(r) <= NEAR_BEST] or [min(held, key=worst_ratio)]
    pick = max(near, key=lambda r: (r["settings"]["timestep"], -r["ms_per_step"]))
    return {
        "family": pick["family"],
        "settings": pick["settings"],
        "reason": f"the cheapest point that holds both contacts with |Δψ|, |Δc| within "
        f"{NEAR_BEST:g}× the best held point's ({1e3 * best['psi_rad_max']:.3g} mrad, "
        f"{1e6 * best['c_m_max']:.3g} µm)",
    }


def write(result: dict, outdir) -> object:
    """``converge-SCENARIO-drake.md`` and ``.json``."""
    from pathlib import Path

    outdir = Path(outdir)
    name = result["scenario"]
    io.write_atomic(
        outdir / f"converge-{name}-drake.json",
        json.dumps(io.to_jsonable(result), indent=1) + "\n",
    )
    c = result["choice"]
    lines = [
        f"# Drake's convergence study: {name}",
        "",
        f"Generated by `twofinger converge {name} --engine drake`: Drake's runs of the "
        f"scenario's analytic reference up to its first event "
        f"({result['first_event_s']:.3f} s), around the settings the comparison chooses "
        f"(SAP, k = {c['fields']['stiffness']['value']:.3g} N/m by the glide law, "
        "docs/engines.md). A point *holds* when each contact carries force in ≥ 98 % of "
        "the samples, its raw modes agree in ≥ 95 % and its force stays ≤ 1.25× the "
        "analytic peak. Wall times and costs per step are this machine's, in one run.",
        "",
    ]
    for mode, m in result["modes"].items():
        lines += [
            f"## {mode}",
            "",
            "| family | solver | δt (s) | k (N/m) | no force (steps) | \\|Δψ\\| (mrad) | "
            "\\|Δc\\| (µm) | holds | ms / step |",
            "|---|---|---|---|---|---|---|---|---|",
        ]
        for r in m["points"]:
            s, e = r["settings"], r["early"]
            a, b = (100 * e[f"contact{n}"]["no_force_steps"] for n in (1, 2))
            nf = f"{a:.1f} / {b:.1f} %"
            lines.append(
                f"| {r['family']} | {s['approximation']} | {s['timestep']:g} | "
                f"{s['stiffness']:.3g} | {nf} | {1e3 * e['psi_rad_max']:.3g} | "
                f"{1e6 * e['c_m_max']:.3g} | {'yes' if r['held'] else 'no'} | "
                f"{r['ms_per_step']:.2f} |"
            )
        rec = m["recommended"]
        lines += [
            "",
            "Recommended: "
            + (
                "no point holds both contacts"
                if rec is None
                else f"{rec['settings']['approximation']}, δt {rec['settings']['timestep']:g} s, "
                f"k {rec['settings']['stiffness']:.3g} N/m ({rec['family']}) — {rec['reason']}"
            ),
            "",
        ]
    path = outdir / f"converge-{name}-drake.md"
    io.write_atomic(path, "\n".join(lines))
    return path
