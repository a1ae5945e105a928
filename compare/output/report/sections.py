"""A comparison's section of its scenario's page: the status, MuJoCo's drive, settings
and start, the early window, the landings, the figures, the divergence table, the
modes, the goals, and the Drake part of a three-way comparison."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from compare.output import plots, style, text
from compare.output.report.figures import _errors_figure, _modes_figure, _save

if TYPE_CHECKING:
    from compare.analyse.comparison import Comparison


def _section(name: str, mode: str, out: Comparison, outdir: Path, size: float) -> list[str]:
    """A comparison's section of its scenario's page; ``size``: the object's (m)."""
    s = out.summary
    lines = [f"### {mode}", "", _status_line(s["status"])]
    if out.mujoco is None:
        return [*lines, ""]
    return [
        *lines,
        *_start_lines(s["mujoco"]),
        *_early_lines(s.get("early", {})),
        *_landing_lines(s.get("landings") or []),
        *_figures(name, mode, out, outdir, size),
        *_divergence_table(s["divergence"]["signals"]),
        *_mode_lines(s["divergence"]["modes"]),
        *_goal_lines(s.get("goal", {}), (s.get("ensemble") or {}).get("goal")),
        "",
        *_drake_lines(s),
    ]


def _drake_lines(s: dict) -> list[str]:
    """The Drake part of a three-way comparison (docs/engines.md): its status, its
    early window, its divergence from the analytic model, how each MuJoCo onset is
    labelled, MuJoCo against Drake, and its goal."""
    d = s.get("drake")
    if not d or "divergence" not in d:
        return []
    labels = {
        k: v["engines"] for k, v in s.get("divergence", {}).get("signals", {}).items()
        if v.get("engines")
    }  # fmt: skip
    k = d["manifest"]["settings"]
    lines = [
        "#### Drake beside MuJoCo",
        "",
        f"Drake {s['status']['drake']}: SAP, δt {k['timestep']:g} s, k "
        f"{k['stiffness']:.3g} N/m (chosen by the glide law, docs/engines.md).",
        *_early_lines(d.get("early", {}), "Drake"),
        *_landing_lines(d.get("landings") or [], "Drake"),
        "",
        "MuJoCo's onsets, labelled by Drake (engine-specific: Drake still agrees with the "
        "analytic model there; shared: it does not):",
        "",
        "| signal | MuJoCo onset (s) | label | Drake's error there | tolerance "
        "| Drake's onset (s) |",
        "|---|---|---|---|---|---|",
        *(
            _label_row(sig, s["divergence"]["signals"][sig]["onset"], lab)
            for sig, lab in labels.items()
        ),
        "",
        "Drake against the analytic model:",
        "",
        *_divergence_table(d["divergence"]["signals"]),
    ]
    between = (s.get("engines") or {}).get("divergence", {}).get("signals", {})
    if between:
        lines += [
            "MuJoCo against Drake, largest difference per signal: "
            + ", ".join(
                f"{sig} {v['max']:.3g} {v.get('unit', '')}".rstrip()
                for sig, v in between.items()
                if v.get("max") is not None
            )
            + ".",
            "",
        ]
    g = (d.get("goal") or {}).get("drake")
    if g:
        lines += [
            f"- goal (Drake): |c − c_d| = {g['c_error'] * 1e3:.2f} mm, "
            f"ψ − ψ_d = {g['psi_error']:+.3f} rad.",
            "",
        ]
    return lines


def _label_row(sig: str, onset: float, lab: dict) -> str:
    at, other = lab["other_error_at_onset"], lab["other_onset"]
    return (
        f"| {sig} | {onset:.3f} | {lab['label']} | {'—' if at is None else f'{at:.3g}'} | "
        f"{lab['tolerance']:g} | {'—' if other is None else f'{other:.3f}'} |"
    )


def _status_line(st: dict) -> str:
    """How each model's run ended."""
    return (
        f"Status: analytic {st['analytic']}, MuJoCo {st['mujoco']} {st['mujoco_message']}".rstrip()
        + "."
    )


def _start_lines(mj: dict) -> list[str]:
    """MuJoCo's drive and its pre-loaded start against the analytic contact forces."""
    lines = ["", f"Drive: {mj['drive']}."] if mj.get("drive") else []
    choice = (mj.get("manifest") or {}).get("choice")
    if choice and choice.get("drive") == "torque":
        settings = mj["manifest"]["settings"]
        lines += [
            "",
            f"Settings ({choice['applied']}, docs/torque-driven.md): the torque drive's "
            f"contact, t_c {settings['solref_contact'][0]:g} s at timestep "
            f"{settings['timestep']:g} s — softer than the kinematic drive's (chosen per "
            "task, t_c = 2·dt): under torque drive a stiff contact rattles.",
        ]
    elif choice:
        f, pred, got = choice["fields"], choice["predicted"], choice.get("measured") or {}
        measured = (
            f"; measured {1e6 * got['c_m']:.3g} µm, {1e3 * got['psi_rad']:.3g} mrad"
            if got.get("c_m") is not None
            else ""
        )
        lines += [
            "",
            f"Settings ({choice['applied']}, docs/mujoco-settings.md): timestep "
            f"{f['timestep']['value']:g} s, contact t_c {f['solref_contact']['value'][0]:g} s, "
            f"pad {1e3 * f['pad_mass']['value']:.3g} g; predicted |Δc| ≤ "
            f"{1e6 * pred['c_m']:.3g} µm, |Δψ| ≤ {1e3 * pred['psi_rad']:.3g} mrad{measured}.",
        ]
    st = mj.get("start")
    if st and "depth_m" in st:
        lines += [
            "",
            f"Start: settled — each contact at the static depth its analytic force settles "
            f"to ({1e6 * st['depth_m'][0]:.3g} / {1e6 * st['depth_m'][1]:.3g} µm), the object "
            f"moved by {1e6 * float(np.hypot(*st['offset_m'])):.3g} µm; MuJoCo's first contact "
            f"solve carries {st['f_m_N'][0]:.4g} / {st['f_m_N'][1]:.4g} N (analytic "
            f"{st['target_f_m_N'][0]:.4g} / {st['target_f_m_N'][1]:.4g} N)"
            + ("" if st["converged"] else "; beyond the impedance's 1 − d_min")
            + ".",
        ]
    elif st:
        lines += [
            "",
            f"Start: pre-loaded — the object moved by "
            f"{1e6 * float(np.hypot(*st['offset_m'])):.3g} µm so that MuJoCo's first contact "
            f"solve carries {st['f_m_N'][0]:.4g} / {st['f_m_N'][1]:.4g} N (analytic "
            f"{st['target_f_m_N'][0]:.4g} / {st['target_f_m_N'][1]:.4g} N)"
            + ("" if st["converged"] else "; not converged")
            + ".",
        ]
    return lines


def _landing_lines(landings: list, label: str = "MuJoCo") -> list[str]:
    """How the engine settles onto each analytic flush edge (docs/edge-contact.md)."""
    if not landings:
        return []
    return ["", *(f"- {line}." for line in text.landing_lines(label, landings))]


def _early_lines(e: dict, label: str = "MuJoCo") -> list[str]:
    """How the engine (``label``) holds the contacts before the first analytic event."""
    if not e.get("samples"):
        return []
    c1, c2 = e["contact1"], e["contact2"]
    return [
        "",
        f"Before the first analytic event ({e['window_s'][0]:.3f}–{e['window_s'][1]:.3f} "
        f"s): {label}'s contacts carry no force in {100 * c1['no_force']:.1f} / "
        f"{100 * c2['no_force']:.1f} % of the samples"
        + (
            ""
            if c1.get("no_force_steps") is None
            else f" ({100 * c1['no_force_steps']:.1f} / {100 * c2['no_force_steps']:.1f} % "
            "of its steps)"
        )
        + ", raw modes agree in "
        f"{100 * c1['raw_mode_agreement']:.1f} / {100 * c2['raw_mode_agreement']:.1f} %"
        f"{style.mode_window_note(e)}, "
        f"largest normal force {c1['max_f_m_over_analytic_peak']:.2f} / "
        f"{c2['max_f_m_over_analytic_peak']:.2f} × the analytic peak, "
        f"|Δc| ≤ {1e6 * e['c_m_max']:.1f} µm, |Δψ| ≤ {1e3 * e['psi_rad_max']:.2f} mrad, "
        f"penetration ≤ {1e6 * e['penetration_max_m']:.2f} µm"
        + (
            f", pad excursion ≤ {1e6 * e['pad_excursion_max_m']:.2f} µm per step"
            if "pad_excursion_max_m" in e
            else ""
        )
        + ".",
    ]


def _figures(name: str, mode: str, out: Comparison, outdir: Path, size: float) -> list[str]:
    """Save the series, errors and modes figures of a comparison; the page's links to them."""
    tag = f"{name}-{mode}"
    a, b = out.analytic, out.mujoco
    # (kinematic runs have no motor torque: their τ is NaN and not drawn)
    events = out.summary["analytic"]["events"]
    title = f"{name} {mode}: MuJoCo (thick) and analytic (thin)"
    fig = plots.fig_timeseries(b, events, title, overlay=a, model="mujoco")
    _save(fig, outdir / f"{tag}_series.png")
    fig = _errors_figure(a, b, size, f"{name} {mode}: errors", out.ensemble)
    _save(fig, outdir / f"{tag}_errors.png")
    _save(_modes_figure(a, b, f"{name} {mode}: contact modes"), outdir / f"{tag}_modes.png")
    return [
        "",
        f"![series]({tag}_series.png)",
        "",
        f"![errors]({tag}_errors.png)",
        "",
        f"![modes]({tag}_modes.png)",
        "",
    ]


def _divergence_table(signals: dict) -> list[str]:
    """Per signal its errors, onset and the mechanism and event behind it."""
    horizons = any("verdict" in v for v in signals.values())
    lines = [
        "| signal | unit | max | RMS | final | coverage | tolerance | onset (s) | mechanism "
        "| last event |" + (" horizon (s) | verdict |" if horizons else ""),
        "|---|---|---|---|---|---|---|---|---|---|" + ("---|---|" if horizons else ""),
    ]
    for sig, v in signals.items():
        unit = v.get("unit", "")
        tail = ""
        if horizons:
            h = v.get("horizon")
            tail = f" {'—' if h is None else f'{h:.3f}'} | {v.get('verdict', '—')} |"
        if v["max"] is None:
            lines.append(
                f"| {sig} | {unit} | — | — | — | 0 % | {v['tolerance']:g} | — | — | — |{tail}"
            )
            continue
        c, m = v["cause"], v.get("mechanism")
        after = f"{c['kind']} ({c['source']}, {c['t']:.3f} s)" if c else "—"
        why = f"{m['mechanism']}: {m['text']}" if m else "—"
        onset = "—" if v["onset"] is None else f"{v['onset']:.3f}"
        lines.append(
            f"| {sig} | {unit} | {v['max']:.3g} | {v['rms']:.3g} | {v['final']:.3g} | "
            f"{100 * v['coverage']:.0f} % | {v['tolerance']:g} | {onset} | {why} | {after} |" + tail
        )
    if horizons:
        lines += [
            "",
            "Horizon: the time up to which the analytic model itself stays within the "
            "signal's tolerance under the perturbations no harness avoids (μ ± 0.1 %, "
            "the pre-loaded start, the τ table's sampling; compare/analyse/horizon.py); "
            "— : over the whole run.  An onset before it is a disagreement; at or after "
            "it the signal is unpredictable from the horizon on.",
        ]
    return [*lines, ""]


def _mode_lines(modes: dict) -> list[str]:
    """Per contact: mode agreement, matched transitions and MuJoCo's creep while it sticks."""
    lines = []
    for cname, m in modes.items():
        creep = m["mujoco_slip_while_analytic_sticks"]
        matched = sum(1 for x in m["transitions"] if x["matched"])
        lines.append(
            f"- {cname}: modes agree in {100 * m['agreement']:.0f} % of samples; "
            f"{matched}/{len(m['transitions'])} analytic transitions matched in "
            f"MuJoCo within 50 ms"
            + (
                f"; MuJoCo slips {creep * 1e3:.3g} mm/s while the analytic contact sticks"
                if creep is not None
                else ""
            )
            + "."
        )
    return lines


def _goal_lines(g: dict, ensemble: dict | None = None) -> list[str]:
    """Both models' goal errors |c − c_d| and ψ − ψ_d (none without a goal), and the
    analytic ensemble's range (its members that reached the end)."""
    if not g:
        return []
    spread = ""
    if ensemble and ensemble["c_error"]["members_min"] is not None:
        c, p = ensemble["c_error"], ensemble["psi_error"]
        lo_c, hi_c = sorted((c["analytic"], c["members_min"], c["members_max"]))[::2]
        lo_p, hi_p = sorted((p["analytic"], p["members_min"], p["members_max"]))[::2]
        spread = (
            f" The analytic ensemble spans {1e3 * lo_c:.3f} … {1e3 * hi_c:.3f} mm and "
            f"{lo_p:+.4f} … {hi_p:+.4f} rad."
        )
    elif ensemble:
        spread = " Not every member of the analytic ensemble reached the end."
    ga, gb = g["analytic"], g["mujoco"]
    mj = (
        "not reached (the run failed)"
        if gb is None
        else f"{gb['c_error'] * 1e3:.2f} mm, {gb['psi_error']:+.3f} rad"
    )
    return [
        f"- goal: analytic |c − c_d| = {ga['c_error'] * 1e3:.2f} mm, "
        f"ψ − ψ_d = {ga['psi_error']:+.3f} rad; MuJoCo {mj}.{spread}"
    ]
