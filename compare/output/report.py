"""`twofinger report`: regenerate ``reports/`` from runs of every built-in scenario and
comparison mode — per scenario a markdown page with plots (the paper's figures with
MuJoCo overlaid, the error series) and the divergence table with its causes, an
index page, and the reproduction report of the paper's figures.
"""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import matplotlib.ticker
import numpy as np

from analytic.errors import TwofingerError
from compare import io, schema
from compare.analyse.comparison import compare, error_series
from compare.output import plots, style, text
from compare.run import scenario
from compare.run.engines import ENGINES
from compare.run.modes import MODES
from compare.schema import MODE_CODE, MODE_NAMES, TOLERANCES

#: The divergence signals the errors figure draws (compare.schema.SIGNALS).
ERROR_SIGNALS = ("theta1", "theta2", "psi", "c")


def _save(fig, path: Path) -> None:
    io.write_png(path, fig, dpi=100)


def _errors_figure(a: dict, b: dict, size: float, title: str, ensemble=None):
    """The state signals' errors as the comparison defines them (error_series), a panel
    per unit; a short spike is clipped (plots.clip_spikes) and the panel says so.  With
    the analytic ensemble (:class:`compare.analyse.horizon.Ensemble`): its spread as a
    shaded band ±s(t) around zero and each signal's horizon as a dotted line."""
    err = error_series(a, b, size)
    units: dict[str, list[str]] = {}
    for sig in ERROR_SIGNALS:
        units.setdefault(schema.unit(sig), []).append(sig)
    fig, axes = plt.subplots(
        len(units),
        1,
        figsize=(8.0, 1.0 + 2.0 * len(units)),
        sharex=True,
        squeeze=False,
        layout="constrained",
    )
    for ax, (unit, sigs) in zip(axes[:, 0], units.items(), strict=True):
        for j, sig in enumerate(sigs):
            label = f"Δ{plots.SYMBOL[sig]}"  # a two-column signal's error is a distance
            label = f"|{label}|" if len(schema.SIGNAL[sig].columns) == 2 else label
            ax.plot(a["t"], err[sig], plots.STYLE[sig], color="k", label=label)
            if ensemble is not None and sig in ensemble.spread:
                _spread_band(ax, a["t"], ensemble, sig, label, f"C{j}")
        plots.clip_spikes(ax, a["t"], [err[sig] for sig in sigs], unit)
        ax.set_ylabel(f"MuJoCo − analytic\n({unit})")
        ax.grid(alpha=0.3)
        ax.legend(**plots.OUTSIDE)
    axes[0, 0].set_title(title)
    axes[-1, 0].set_xlabel("t (s)")
    return fig


def _spread_band(ax, t, ensemble, sig: str, label: str, colour: str) -> None:
    """The ensemble's spread of ``sig`` as a band ±s(t) and its horizon."""
    spread = np.asarray(ensemble.spread[sig], dtype=float)
    n = min(len(t), len(spread))
    ax.fill_between(
        t[:n],
        -spread[:n],
        spread[:n],
        color=colour,
        alpha=0.25,
        lw=0,
        label=f"analytic ensemble: ±spread of {label}",
    )
    h = ensemble.horizon.get(sig)
    if h is not None:
        ax.axvline(h, color=colour, ls=":", lw=1.2, label=f"horizon of {label} {h:.3f} s")


def _modes_figure(a: dict, b: dict, title: str):
    """Mode alignment: each contact's mode over time, analytic (blue, solid) against
    MuJoCo (orange, dashed; as the comparison reads it, smoothed over 11 samples)."""
    from mujoco_model.plant import smooth_modes

    fig, axes = plt.subplots(2, 1, figsize=(8.0, 3.8), sharex=True, layout="constrained")
    for i, ax in enumerate(axes):
        n = i + 1
        for cols, model, dash, smooth in (
            (a, "analytic", "-", False),
            (b, "mujoco", "--", True),
        ):
            modes = smooth_modes(cols[f"mode{n}"]) if smooth else cols[f"mode{n}"]
            y = [MODE_CODE[str(m)] for m in modes]
            label = plots.MODEL_LABELS[model] + (" (smoothed)" if smooth else "")
            colour = plots.MODEL_COLOURS[model]
            ax.step(cols["t"], y, dash, where="post", label=label, lw=1.4, color=colour)
        ax.set_yticks(range(len(MODE_NAMES)), MODE_NAMES)
        ax.set_ylim(-0.4, len(MODE_NAMES) - 0.6)
        ax.set_ylabel(f"contact {n} mode")
        ax.grid(alpha=0.3)
    axes[0].set_title(title)
    axes[0].legend(**plots.OUTSIDE)
    axes[-1].set_xlabel("t (s)")
    return fig


def _onset(v: dict) -> str:
    if v["onset"] is None:
        return "—"
    m = v.get("mechanism")
    return f"{v['onset']:.3f} s" + (f" ({m['mechanism']})" if m else "")


def _overview_rows(name: str, mode: str, s: dict) -> list[str]:
    """The overview's rows of one comparison: one per engine it ran (MuJoCo's, then
    Drake's in a three-way comparison), each with its status, onsets and goal; the
    MuJoCo row counts its onsets as Drake labelled them."""
    rows = [_overview_row(name, mode, "mujoco", s, s)]
    d = s.get("drake")
    if d and "divergence" in d:
        rows.append(_overview_row(name, mode, "drake", s, d))
    return rows


def _overview_row(name: str, mode: str, engine: str, s: dict, part: dict) -> str:
    st = s["status"]
    failed = st.get(f"{engine}_failed_at")
    status = st[engine] + (f" at {failed:.3f} s" if failed is not None else "")
    sig = part.get("divergence", {}).get("signals", {})
    onsets = " / ".join(_onset(sig[k]) if k in sig else "—" for k in ("theta1", "psi", "c"))
    goals = [
        "—" if not g else f"{g['c_error'] * 1e3:.2f} mm, {g['psi_error']:+.3f} rad"
        for g in (part.get("goal", {}).get(k) for k in ("analytic", engine))
    ]
    labels = [v["engines"]["label"] for v in sig.values() if v.get("engines")]
    counted = (
        ", ".join(f"{labels.count(x)} {x}" for x in ("engine-specific", "shared") if x in labels)
        or "—"
    )
    label = ENGINES[engine].label
    return (
        f"| [{name}]({name}.md) | {mode} | {label} | {status} | {_verdict(sig)} | {onsets} | "
        f"{' | '.join(goals)} | {counted} |"
    )


def _verdict(signals: dict) -> str:
    """Pass or fail against the divergence tolerances: a signal fails with an onset —
    in a torque-driven mode, one before the analytic model's own horizon (an onset
    after it is unpredictable, not failed)."""
    if not signals:
        return "—"
    failed = [
        (v["onset"], k)
        for k, v in signals.items()
        if v.get("onset") is not None and v.get("verdict", "disagrees") == "disagrees"
    ]
    late = sum(1 for v in signals.values() if v.get("verdict") == "unpredictable")
    after = f" ({late} unpredictable after their horizons)" if late else ""
    if not failed:
        return f"**pass**{after}"
    t, first = min(failed)
    return f"**fail**: {len(failed)} of {len(signals)} (first {first} at {t:.3f} s){after}"


def _section(name: str, mode: str, out: dict, outdir: Path, size: float) -> list[str]:
    """A comparison's section of its scenario's page; ``size``: the object's (m)."""
    s = out["summary"]
    lines = [f"### {mode}", "", _status_line(s["status"])]
    if out["mujoco"] is None:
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


def _figures(name: str, mode: str, out: dict, outdir: Path, size: float) -> list[str]:
    """Save the series, errors and modes figures of a comparison; the page's links to them."""
    tag = f"{name}-{mode}"
    a, b = out["analytic"], out["mujoco"]
    # (kinematic runs have no motor torque: their τ is NaN and not drawn)
    events = out["summary"]["analytic"]["events"]
    title = f"{name} {mode}: MuJoCo (thick) and analytic (thin)"
    fig = plots.fig_timeseries(b, events, title, overlay=a, model="mujoco")
    _save(fig, outdir / f"{tag}_series.png")
    fig = _errors_figure(a, b, size, f"{name} {mode}: errors", out.get("ensemble"))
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


#: The overview table's introduction and head (its rows follow, a comparison each).
_OVERVIEW_HEAD = (
    "",
    "## Overview",
    "",
    "Divergence onsets of θ1 / ψ / c, each with its mechanism "
    "(compare/analyse/explain.py: the number behind it is on the scenario's page), of "
    "each engine against the analytic model (Drake beside MuJoCo in the torque-driven "
    "modes, docs/engines.md); the goal errors ‖c − c_d‖, ψ − ψ_d of the analytic model "
    "and the engine; and how Drake labels MuJoCo's onsets (engine-specific: Drake "
    "still agrees with the analytic model there; shared: it does not). A comparison "
    "passes when no signal leaves its tolerance — in the torque-driven modes, none "
    "before the analytic model's own predictability horizon.",
    "",
    "| scenario | mode | engine | status | against the tolerances | onsets θ1 / ψ / c "
    "| analytic goal | engine goal | MuJoCo's onsets by Drake |",
    "|---|---|---|---|---|---|---|---|---|",
)


def report_steps() -> int:
    """How many times :func:`write_reports` calls its ``progress``: a comparison per
    built-in scenario and mode, the reproduction of the paper's figures, and one per
    member of the built-in sweeps."""
    from compare.run import sweep

    members = sum(len(sweep.load(n).members()) for n in sweep.builtin_names())
    return len(scenario.builtin_names()) * len(MODES) + 1 + members


def write_reports(outdir: str | Path = "reports", progress=None) -> Path:
    """Run every built-in scenario in every comparison mode; write the pages.

    ``progress(text)`` is called before each of the :func:`report_steps` steps.
    """
    from compare.output.reproduction import reproduce

    say = progress or (lambda text: None)
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    index, overview = _index_head(outdir), list(_OVERVIEW_HEAD)
    for name in scenario.builtin_names():
        scn = scenario.load(name)
        page, rows = _scenario_page(name, scn, outdir, say)
        io.write_atomic(outdir / f"{name}.md", "\n".join(page) + "\n")
        overview += rows
        index.append(f"- [{name}]({name}.md): {scn.description}")
    say("the paper's figures (reproduction.md)")
    reproduce(outdir)
    write_sweeps(outdir, say)
    index.append("- [Sweeps: maps over parameters and perturbations](sweeps.md)")
    path = outdir / "index.md"
    io.write_atomic(path, "\n".join(index + overview) + "\n")
    return path


def _index_head(outdir: Path) -> list[str]:
    """The index page's introduction and its links to the reproduction and convergence pages."""
    # The convergence studies (`twofinger converge SCENARIO`, ~1–2 min each) are not
    # rerun here; the pages they left are listed.
    return [
        "# twofinger reports",
        "",
        "Generated by `twofinger report`: every built-in scenario through the analytic "
        "model and MuJoCo in each comparison mode (kinematic: MuJoCo's fingers follow "
        "the analytic θ(t), their contact faces on normal-only pads; kinematic-rigid: "
        "the same with rigid faces; replay: the analytic τ(t) open loop; closed-loop: "
        "the PD law (50) on MuJoCo's state at 1 kHz with the analytic mode prediction). "
        "Every MuJoCo run starts pre-loaded with the analytic contact forces. In the "
        "torque-driven modes Drake runs beside MuJoCo where it is installed (the "
        "three-way comparison, docs/engines.md): each page's 'Drake beside MuJoCo' "
        "section labels MuJoCo's onsets by Drake's error there.",
        "",
        "Divergence tolerances: "
        + "; ".join(f"{k} {v[0]:g} {v[1]} ({v[2]})" for k, v in TOLERANCES.items())
        + ".",
        "",
        "- [Reproduction of the paper's figures](reproduction.md)",
        *(
            f"- [Convergence study: {p.stem.removeprefix('converge-')}]({p.name})"
            for p in sorted(outdir.glob("converge-*.md"))
        ),
    ]


def _engine_of(mode: str) -> str:
    """The engines the report runs in ``mode``: both where Drake runs it and is
    installed, else MuJoCo alone."""
    drake = ENGINES["drake"]
    return "both" if mode in drake.modes and drake.missing() is None else "mujoco"


def _scenario_page(name: str, scn, outdir: Path, say) -> tuple[list[str], list[str]]:
    """A scenario's page, a section per comparison mode, and its rows of the overview."""
    page, rows = [f"# {name}", "", scn.description, ""], []
    for mode in MODES:
        say(f"{name} / {mode}")
        try:
            out = compare(scn, mode, engine=_engine_of(mode))
        except TwofingerError as err:
            page += [f"### {mode}", "", f"Infeasible start: {err}", ""]
            rows.append(
                f"| [{name}]({name}.md) | {mode} | — | infeasible start | — | — | — | — | — |"
            )
            continue
        page += _section(name, mode, out, outdir, scn.system.obj.size)
        rows += _overview_rows(name, mode, out["summary"])
    return page, rows


# ---------------------------------------------------------------------------- converge
_FAMILY_MARK = {"default": "*", "timestep": "o", "solref": "s", "impratio": "^", "cone": "v"}
_FAMILY_MARK |= {"solimp": "D", "pad": "P", "damping": "h"}
#: Comparison modes of the study (all MuJoCo runs): no model colour (style.py).
_MODE_COLOUR = {name: m.colour for name, m in MODES.items()}


def _converge_figure(result: dict):
    """Speed–accuracy (error against MuJoCo's wall time, as in Erez, Tassa and
    Todorov's 2015 simulator comparison) for |Δc| and |Δψ|, and the errors of the
    timestep family against the contact time constant (the convergence rate)."""
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.8), layout="constrained")
    for key, ax, unit, scale in (
        ("c_m_max", axes[0], "µm", 1e6),
        ("psi_rad_max", axes[1], "mrad", 1e3),
    ):
        _speed_accuracy(ax, result, key, unit, scale)
    _rate_axes(axes[2], result["rates"])
    fig.legend(
        handles=_marker_handles(),
        loc="outside lower center",
        ncol=11,
        fontsize=7,
        title="marker: family of settings, colour: mode; filled: contact held; dashed: target",
        title_fontsize=7,
    )
    fig.suptitle(f"{result['scenario']}: MuJoCo against the analytic run, by setting")
    return fig


def _speed_accuracy(ax, result: dict, key: str, unit: str, scale: float) -> None:
    """Each point's error ``key`` (times ``scale``, in ``unit``) against its wall time."""
    for p in result["points"]:
        if p["early"] is None:
            continue
        ax.loglog(
            p["wall_s"],
            scale * p["early"][key],
            _FAMILY_MARK.get(p["family"], "x"),
            color=_MODE_COLOUR.get(p["mode"], "k"),
            mfc=_MODE_COLOUR.get(p["mode"], "k") if p["held"] else "none",
            ms=7,
        )
    target = result["thresholds"]["target"][key] * scale
    ax.axhline(target, color="0.4", ls="--", lw=0.8)
    ax.set_xlabel("MuJoCo wall time of the run (s)")
    ax.set_ylabel(f"max |Δ{'c' if key == 'c_m_max' else 'ψ'}| before the first event ({unit})")
    ax.grid(alpha=0.3, which="both")


def _rate_axes(ax, rates: dict) -> None:
    """The timestep family's errors against t_c, per mode and error, with their order."""
    for mode, key, rr in _fitted_rates(rates):
        style, scale = {"c_m_max": ("-o", 1e6), "psi_rad_max": ("--s", 1e3)}[key]
        ax.loglog(
            rr["tc"],
            scale * np.asarray(rr["errors"]),
            style,
            color=_MODE_COLOUR.get(mode, "k"),
            label=f"{mode} {'|Δc| µm' if key == 'c_m_max' else '|Δψ| mrad'} "
            f"(order {rr['order']:.2f})",
        )
    ax.set_xlabel("contact time constant t_c = 2·dt (s)")
    ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax.set_ylabel("max error before the first event (|Δc| µm, |Δψ| mrad)")
    ax.legend(**plots.OUTSIDE | {"fontsize": 7})
    ax.grid(alpha=0.3, which="both")


def _fitted_rates(rates: dict):
    """(mode, error key, rate) of each rate the study could fit, |Δc| before |Δψ|."""
    for mode, r in rates.items():
        for key in ("c_m_max", "psi_rad_max"):
            if r[key]["order"] is not None:
                yield mode, key, r[key]


def _marker_handles() -> list:
    """Legend entries: a marker per family of settings, a colour per mode."""
    return [
        plt.Line2D([], [], ls="", marker=m, color="k", label=f) for f, m in _FAMILY_MARK.items()
    ] + [plt.Line2D([], [], ls="", marker="o", color=c, label=m) for m, c in _MODE_COLOUR.items()]


def _fmt_settings(kw: dict) -> str:
    """MuJoCo settings as text, each with its unit (MujocoSettings' field metadata)."""
    import dataclasses

    from mujoco_model.settings import MujocoSettings

    if not kw:
        return "the base settings (the pad drive's: the comparison's choice for the task)"
    units = {f.name: f.metadata.get("unit", "") for f in dataclasses.fields(MujocoSettings)}
    return ", ".join(
        f"{k} = {_g(v)}" + (f" {units[k]}" if units.get(k, "-") not in ("", "-") else "")
        for k, v in kw.items()
    )


def _g(v):
    """A setting as text, floats to 6 significant digits."""
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, tuple | list):
        return "(" + ", ".join(str(_g(x)) for x in v) + ")"
    return str(v)


def _yes_no(flag) -> str:
    """A table's yes / no."""
    return "yes" if flag else "no"


def write_converge(result: dict, outdir: str | Path = "reports") -> Path:
    """``converge-SCENARIO.md``, ``.png`` and ``.json`` of a convergence study."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    name = result["scenario"]
    _save(_converge_figure(result), outdir / f"converge-{name}.png")
    io.write_atomic(
        outdir / f"converge-{name}.json", json.dumps(io.to_jsonable(result), indent=1) + "\n"
    )
    lines = [
        *_converge_intro(result),
        *(_point_row(p) for p in result["points"]),
        *_rate_lines(result["rates"]),
        *_fit_lines(result.get("fit")),
        *_recommended_lines(result.get("recommended")),
        *_automatic_lines(result.get("automatic")),
        *_torque_lines(result.get("torque") or {}, result["thresholds"].get("torque_held")),
    ]
    path = outdir / f"converge-{name}.md"
    io.write_atomic(path, "\n".join(lines) + "\n")
    return path


def _converge_intro(result: dict) -> list[str]:
    """The study's page up to its table: what was varied, the thresholds, the figure."""
    name = result["scenario"]
    held, target = result["thresholds"]["held"], result["thresholds"]["target"]
    return [
        f"# Convergence study: {name}",
        "",
        "Generated by `twofinger converge "
        f"{name}`: MuJoCo against the analytic run of the scenario, before the first "
        f"analytic event ({result['reference']['first_event_s']:.3f} s; the first 5 ms "
        "skipped), one family of settings varied at a time around the scenario's own — for "
        "the pad drive (`kinematic`) around the settings the comparison chooses for the "
        "task, its `default` row. "
        "A point *holds* the contact when each contact carries force in ≥ "
        f"{100 * (1 - held['no_force']):.0f} % of the samples, its raw mode agrees in ≥ "
        f"{100 * held['raw_mode_agreement']:.0f} % and its normal force stays ≤ "
        f"{held['max_f_m_over_analytic_peak']:g} × the analytic peak; it *meets* the "
        f"targets with |Δc| ≤ {1e6 * target['c_m_max']:g} µm and |Δψ| ≤ "
        f"{1e3 * target['psi_rad_max']:g} mrad.  The timestep family uses the stiffest "
        "contact MuJoCo accepts (t_c = 2·dt) and, in the pad drive, the pad mass the "
        "choice's mobility law gives at that t_c.  Wall time: MuJoCo's part of one run on "
        "this machine "
        f"(whole study {result['wall_s']:.0f} s).",
        "",
        f"![speed–accuracy](converge-{name}.png)",
        "",
        "| mode | family | settings | no force 1 / 2 | raw modes agree 1 / 2 | max f_m / peak "
        "| max \\|Δc\\| (µm) | max \\|Δψ\\| (mrad) | max \\|Δf_m\\| (N) | penetration (µm) "
        "| v_n / μ\\|v_t\\| 1 / 2 | wall (s) | held | meets |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]


def _point_row(p: dict) -> str:
    """A point's row of the study's table (its status alone where it has no samples)."""
    e = p["early"]
    torque = p["mode"] in MODES and not MODES[p["mode"]].kinematic
    settings = _fmt_settings(p["settings"])
    if torque and not p["settings"]:
        settings = "the base settings (the torque drive's contact)"
    head = f"| {p['mode']} | {p['family']} | {settings} | "
    if e is None or not e.get("samples"):
        return head + f"{p['status']} | | | | | | | | {p['wall_s']:.2f} | no | no |"
    c1, c2 = e["contact1"], e["contact2"]
    return (
        head + f"{100 * c1['no_force']:.1f} / {100 * c2['no_force']:.1f} % | "
        f"{100 * c1['raw_mode_agreement']:.1f} / {100 * c2['raw_mode_agreement']:.1f} % | "
        f"{max(c1['max_f_m_over_analytic_peak'], c2['max_f_m_over_analytic_peak']):.2f} | "
        f"{1e6 * e['c_m_max']:.1f} | {1e3 * e['psi_rad_max']:.2f} | "
        f"{e['f_m_error_N_max']:.3g} | "
        f"{1e6 * e['penetration_max_m']:.2f} | {_ratio(c1)} / {_ratio(c2)} | "
        f"{p['wall_s']:.2f} | {_yes_no(p['held'])} | {'—' if torque else _yes_no(p['meets'])} |"
    )


def _ratio(c: dict) -> str:
    """A contact's median normal speed over μ times its slip speed."""
    r = c["normal_speed_over_mu_slip_median"]
    return "—" if r is None else f"{r:.2g}"


def _rate_lines(rates: dict) -> list[str]:
    """The timestep family's convergence orders and whether the error still falls."""
    lines = ["", "## Rates (timestep family, error against t_c)", ""]
    for mode, key, rr in _fitted_rates(rates):
        label, unit = {"c_m_max": ("|Δc|", "m"), "psi_rad_max": ("|Δψ|", "rad")}[key]
        verdict = "stalls: a floor" if rr["stalled"] else "still falling"
        lines.append(
            f"- {mode}, {label}: order {rr['order']:.2f} in t_c; last halving "
            f"{rr['errors'][-2]:.3g} → {rr['errors'][-1]:.3g} {unit} ({verdict})"
        )
    return lines


def _fit_lines(fit: dict | None) -> list[str]:
    """The least-squares fit of the contact settings and how its point does."""
    if not fit:
        return []
    lines = [
        "",
        "## Least-squares fit of the contact settings (pad drive)",
        "",
        "scipy.optimize.least_squares on the log time constant (above 2·dt), the log "
        "impedance 1 − d and the log pad mass; residuals Δc / 20 µm, Δψ / 5 mrad and "
        f"Δf_m / 0.1 N at {fit['samples']} samples (every 5 ms before the first event), "
        "and 1 per sample where a MuJoCo contact carries no force.",
        "",
        f"- from {_fmt_settings(fit['start'])}: cost {fit['cost_start']:.4g}",
        f"- fitted {_fmt_settings(fit['fitted'])}: cost {fit['cost']:.4g} "
        f"({fit['nfev']} evaluations; {fit['message']})",
    ]
    fp = fit.get("fitted_point")
    if fp and fp["early"]:
        e = fp["early"]
        lines.append(
            f"- the fitted point: no force {100 * e['contact1']['no_force']:.1f} / "
            f"{100 * e['contact2']['no_force']:.1f} %, |Δc| ≤ {1e6 * e['c_m_max']:.1f} µm, "
            f"|Δψ| ≤ {1e3 * e['psi_rad_max']:.2f} mrad, |Δf_m| ≤ "
            f"{e['f_m_error_N_max']:.3g} N — holds the contact: "
            f"{_yes_no(fp['held'])}; meets the targets: {_yes_no(fp['meets'])}"
        )
    return lines


def _recommended_lines(rec: dict | None) -> list[str]:
    """The settings the study recommends, and why."""
    lines = ["", "## Recommended settings", ""]
    if rec is None:
        return [*lines, "No point of the pad drive holds the contact."]
    return [*lines, f"{_fmt_settings(rec['settings'])} ({rec['family']} family): {rec['reason']}."]


def _automatic_lines(auto: dict | None) -> list[str]:
    """The comparison's automatic choice beside the recommendation."""
    if not auto:
        return []
    ch = auto["choice"]
    fields = ", ".join(
        f"{_fmt_settings({k: v['value']})} ({v['source']})" for k, v in ch["fields"].items()
    )
    pred = ch["predicted"]
    steps = auto["grid_steps_to_recommended"]
    where = (
        "the same timestep"
        if steps == 0
        else f"{abs(steps)} grid step{'s' if abs(steps) > 1 else ''} "
        + ("coarser (cheaper)" if steps > 0 else "finer")
    )
    return [
        "",
        "## The comparison's automatic choice",
        "",
        f"{fields}; predicted |Δc| {1e6 * pred['c_m']:.3g} µm, |Δψ| {1e3 * pred['psi_rad']:.3g} "
        f"mrad, depth {1e6 * pred['depth_m']:.3g} µm (aiming at {ch['aim']:g} of the budget). "
        f"The study's recommendation lies at {where} (the `default` row is the choice).",
    ]


def _torque_lines(torque: dict, held: dict | None) -> list[str]:
    """The torque-driven modes' contact: the base the study varied (the comparison's
    choice for the task, mujoco_model.compliance.torque_contact), and the point it
    recommends."""
    if not torque:
        return []
    lines = [
        "",
        "## The torque-driven contact (replay, closed loop)",
        "",
        "The torque-driven rows vary the torque drive's contact chosen for the task (their "
        "`default` row; `mujoco_model/compliance.py`, `torque_contact`, "
        "docs/torque-driven.md).  Under torque drive a point holds "
        f"the contact with ≤ {100 * held['no_force']:.0f} % of the early samples without "
        f"force, raw modes agreeing in ≥ {100 * held['raw_mode_agreement']:.0f} % up to the "
        "analytic ensemble's mode horizon and a force peak ≤ "
        f"{held['max_f_m_over_analytic_peak']:g} × the analytic; its |Δc| and |Δψ| are what "
        "the comparison measures, not targets.",
        "",
    ]
    for mode, t in torque.items():
        rec, win = t["recommended"], t["raw_mode_window_end_s"]
        ends = ", ".join("end" if w is None else f"{w:.3f} s" for w in win)
        base = _fmt_settings({k: t["base"][k] for k in ("timestep", "solref_contact")})
        what = (
            "no point holds the contact"
            if rec is None
            else f"recommended {_fmt_settings(rec['settings']) if rec['settings'] else 'the base'} "
            f"({rec['family']} family): {rec['reason']}"
        )
        lines.append(f"- {mode}: base {base}; raw modes compared up to {ends}; {what}.")
    return lines


# ---------------------------------------------------------------------------- sweeps
def write_sweeps(outdir: str | Path = "reports", progress=None, workers: int | None = None) -> Path:
    """Run the built-in sweeps (compare/sweeps/*.toml) and write ``sweeps.md``: each
    one's map (``sweep-NAME.png``, ``.rrd``), its table (``sweep-NAME.parquet``) and a
    paragraph saying what it shows.  The members run in a temporary folder on the
    local pool (``workers``): the pages are regenerated from this code, never from an
    earlier run's rows."""
    import shutil
    import tempfile

    from compare.analyse import maps
    from compare.analyse.sweep import sweep
    from compare.output.maps import write_map
    from compare.run import sweep as specs

    say = progress or (lambda text: None)
    outdir = Path(outdir)
    lines = [
        "# Sweeps",
        "",
        "Generated by `twofinger report` from the built-in sweep specs in "
        "`compare/sweeps/` (rerun one with `twofinger sweep NAME`; its members are "
        "comparisons of the base scenario with the swept fields set, plant-only "
        "perturbations on the MuJoCo side alone). Each map's table is beside it as "
        "`sweep-NAME.parquet`, its Rerun recording as `sweep-NAME.rrd`.",
    ]
    for name in specs.builtin_names():
        spec = specs.load(name)
        kind = maps.KINDS[spec.map["kind"]]
        with tempfile.TemporaryDirectory(prefix=f"twofinger-sweep-{name}-") as work:
            table = sweep(spec, work, workers, lambda d, n, what, s=name: say(f"sweep {s}: {what}"))
            shutil.copyfile(Path(work) / "sweep.parquet", outdir / f"sweep-{name}.parquet")
        drawn = write_map(spec, table, outdir, f"sweep-{name}")
        lines += [
            "",
            f"## {kind.title}: `{name}`",
            "",
            f"{kind.help[0].upper()}{kind.help[1:]} (`compare/sweeps/{name}.toml`).",
            "",
            f"![{name}](sweep-{name}.png)",
            "",
            drawn["text"],
            *(["", SWEEP_NOTES[name]] if name in SWEEP_NOTES else []),
        ]
    path = outdir / "sweeps.md"
    io.write_atomic(path, "\n".join(lines) + "\n")
    return path


#: What a reader should take from each built-in map beyond the paragraph's counts,
#: read off the tables when the maps were last made (2026-12-17; the paragraph above
#: each note is computed from the current table).
SWEEP_NOTES: dict[str, str] = {
    "agreement": (
        "Reading: with MuJoCo's fingers on the analytic θ(t), the two contact models "
        "agree before the first mode change at every start that runs, but the margin "
        "shrinks with friction: the largest |Δc| grows from 0.03 to 0.35 tolerances and "
        "|Δψ| from 0.003 to 0.36 as μ goes from 0.05 to 0.29. From μ ≈ 0.38 up the "
        "paper's start has no consistent initial contact mode in the analytic model "
        "(InitialModeError: none of its contact modes is consistent with the start's "
        "forces), so nothing is compared there (grey)."
    ),
    "gains": (
        "Reading: within the paper's 0.93 s, c_d is reached in a band along critical "
        "damping (K_v ≈ 2√K_p: the paper's K_p = 36, K_v = 12 lies on it), widening "
        "towards more damping at high K_p; weak or lightly damped gains miss it. ψ_d is "
        "reached only at the paper's own gains (analytic 1.24 mm, −0.031 rad; MuJoCo "
        "1.32 mm, +0.023 rad). The two models give the same "
        "outcome in 79 of 81 cells; in the other two (K_p = 6.9 and 12 with light "
        "damping) MuJoCo ends within 3 mm and the analytic run 3.3–4.1 mm away, both "
        "0.1–0.3 rad off ψ_d."
    ),
    "reach": (
        "Reading: almost every goal with an IK solution has its c_d reached by both "
        "models, but ψ_d = −0.151 rad (the paper's, for its own goal) only near the "
        "paper's c_d: the final orientation varies smoothly with c_d, the analytic ψ "
        "error running from −1.63 to +1.45 rad across the map. "
        "The models differ in 5 of 74 cells: three on the edge of the ψ tolerance "
        "(|ψ − ψ_d| 0.03–0.07 rad on either side of 0.05) and two far goals "
        "(c_d x = 0.065, 0.08 m) that MuJoCo misses by 3.6–3.8 mm, beyond the 3 mm "
        "tolerance the analytic run meets."
    ),
    "robustness": (
        "Reading: the PD law is far more sensitive to friction it does not know than to "
        "a torque delay. At the model's μ a delay of up to 10 ms moves the goal error in "
        "c only from 1.3 to 2.5 mm but turns ψ away (0.017 → 0.20 rad). A plant with "
        "25 % or 50 % more friction makes contact 2 stick where the model has it "
        "sliding (its slip diverges within the first millisecond) and the disk ends "
        "28.5 mm from c_d, the same result for both; with 25 % or 50 % less, the "
        "contact forces diverge at once (an f_l or f_m onset within 1 ms) and it ends "
        "26–42 mm away. The analytic prediction, 1.24 mm, is the plant's own only at "
        "μ × 1."
    ),
}
