"""`twofinger report`: regenerate ``reports/`` from runs of every built-in scenario and
comparison mode — per scenario a markdown page with plots (the paper's figures with
MuJoCo overlaid, the error series) and the divergence table with its causes, an
index page, and the reproduction report of the paper's figures.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np

from analytic.errors import TwofingerError
from compare import io, plots, scenario
from compare.comparison import TOLERANCES, compare
from compare.mujoco_runs import MODES

ERROR_SIGNALS = ("theta1", "theta2", "psi", "cx", "cy")


def _save(fig, path: Path) -> None:
    io.write_png(path, fig, dpi=100)


def _errors_figure(a: dict, b: dict, title: str):
    fig, ax = plt.subplots(figsize=(6.4, 3.2))
    t = a["t"]
    for sig in ERROR_SIGNALS:
        ax.plot(t, np.asarray(b[sig]) - np.asarray(a[sig]), label=f"Δ{sig}")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("MuJoCo − analytic (rad, m)")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=3)
    fig.tight_layout()
    return fig


MODE_LEVELS = ("none", "stick", "slide-", "slide+")


def _modes_figure(a: dict, b: dict, title: str):
    """Mode alignment: each contact's mode over time, analytic against MuJoCo (MuJoCo's
    as the comparison reads it, smoothed over 11 samples)."""
    from mujoco_model.plant import smooth_modes

    fig, axes = plt.subplots(2, 1, figsize=(6.4, 3.6), sharex=True)
    level = {m: k for k, m in enumerate(MODE_LEVELS)}
    for i, ax in enumerate(axes):
        n = i + 1
        for cols, label, style, smooth in (
            (a, "analytic", "-", False),
            (b, "MuJoCo", "--", True),
        ):
            modes = smooth_modes(cols[f"mode{n}"]) if smooth else cols[f"mode{n}"]
            y = [level[str(m)] for m in modes]
            ax.step(cols["t"], y, style, where="post", label=label, lw=1.2)
        ax.set_yticks(range(len(MODE_LEVELS)), MODE_LEVELS)
        ax.set_ylabel(f"contact {n}")
        ax.grid(alpha=0.3)
    axes[0].set_title(title)
    axes[0].legend(fontsize=7, loc="upper right")
    axes[-1].set_xlabel("t (s)")
    fig.tight_layout()
    return fig


def _onset(v: dict) -> str:
    if v["onset"] is None:
        return "—"
    m = v.get("mechanism")
    return f"{v['onset']:.3f} s" + (f" ({m['mechanism']})" if m else "")


def _overview_row(name: str, mode: str, s: dict) -> str:
    st = s["status"]
    status = st["mujoco"] + (
        f" at {st['mujoco_failed_at']:.3f} s" if st.get("mujoco_failed_at") is not None else ""
    )
    sig = s.get("divergence", {}).get("signals", {})
    onsets = " / ".join(_onset(sig[k]) if k in sig else "—" for k in ("theta1", "psi", "c"))
    goals = [
        "—" if not g else f"{g['c_error'] * 1e3:.2f} mm, {g['psi_error']:+.3f} rad"
        for g in (s.get("goal", {}).get(k) for k in ("analytic", "mujoco"))
    ]
    return f"| [{name}]({name}.md) | {mode} | {status} | {onsets} | {' | '.join(goals)} |"


def _section(name: str, mode: str, out: dict, outdir: Path) -> list[str]:
    s = out["summary"]
    tag = f"{name}-{mode}"
    lines = [f"### {mode}", ""]
    lines.append(
        f"Status: analytic {s['status']['analytic']}, MuJoCo {s['status']['mujoco']} "
        f"{s['status']['mujoco_message']}".rstrip()
        + "."
    )
    if out["mujoco"] is None:
        return [*lines, ""]
    if s["mujoco"].get("drive"):
        lines += ["", f"Drive: {s['mujoco']['drive']}."]
    st = s["mujoco"].get("start")
    if st:
        lines += [
            "",
            f"Start: pre-loaded — the object moved by "
            f"{1e6 * float(np.hypot(*st['offset_m'])):.3g} µm so that MuJoCo's first contact "
            f"solve carries {st['f_m_N'][0]:.4g} / {st['f_m_N'][1]:.4g} N (analytic "
            f"{st['target_f_m_N'][0]:.4g} / {st['target_f_m_N'][1]:.4g} N)"
            + ("" if st["converged"] else "; not converged")
            + ".",
        ]
    e = s.get("early", {})
    if e.get("samples"):
        c1, c2 = e["contact1"], e["contact2"]
        lines += [
            "",
            f"Before the first analytic event ({e['window_s'][0]:.3f}–{e['window_s'][1]:.3f} "
            f"s): MuJoCo's contacts carry no force in {100 * c1['no_force']:.1f} / "
            f"{100 * c2['no_force']:.1f} % of the samples, raw modes agree in "
            f"{100 * c1['raw_mode_agreement']:.1f} / {100 * c2['raw_mode_agreement']:.1f} %, "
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
    # (kinematic runs have no motor torque: their τ is NaN and not drawn)
    fig = plots.fig_timeseries(
        out["mujoco"], [], f"{name} {mode}: MuJoCo (dotted: analytic)", overlay=out["analytic"]
    )
    _save(fig, outdir / f"{tag}_series.png")
    _save(
        _errors_figure(out["analytic"], out["mujoco"], f"{name} {mode}: errors"),
        outdir / f"{tag}_errors.png",
    )
    _save(
        _modes_figure(out["analytic"], out["mujoco"], f"{name} {mode}: contact modes"),
        outdir / f"{tag}_modes.png",
    )
    lines += ["", f"![series]({tag}_series.png)", "", f"![errors]({tag}_errors.png)"]
    lines += ["", f"![modes]({tag}_modes.png)", ""]
    lines += [
        "| signal | max | RMS | final | coverage | tolerance | onset (s) | mechanism "
        "| last event |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for sig, v in s["divergence"]["signals"].items():
        if v["max"] is None:
            lines.append(f"| {sig} | — | — | — | 0 % | {v['tolerance']:g} | — | — | — |")
            continue
        c, m = v["cause"], v.get("mechanism")
        after = f"{c['kind']} ({c['source']}, {c['t']:.3f} s)" if c else "—"
        why = f"{m['mechanism']}: {m['text']}" if m else "—"
        onset = "—" if v["onset"] is None else f"{v['onset']:.3f}"
        lines.append(
            f"| {sig} | {v['max']:.3g} | {v['rms']:.3g} | {v['final']:.3g} | "
            f"{100 * v['coverage']:.0f} % | {v['tolerance']:g} | {onset} | {why} | {after} |"
        )
    lines.append("")
    for cname, m in s["divergence"]["modes"].items():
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
    g = s.get("goal", {})
    if g:
        ga, gb = g["analytic"], g["mujoco"]
        mj = (
            "not reached (the run failed)"
            if gb is None
            else f"{gb['c_error'] * 1e3:.2f} mm, {gb['psi_error']:+.3f} rad"
        )
        lines.append(
            f"- goal: analytic |c − c_d| = {ga['c_error'] * 1e3:.2f} mm, "
            f"ψ − ψ_d = {ga['psi_error']:+.3f} rad; MuJoCo {mj}."
        )
    return [*lines, ""]


def write_reports(outdir: str | Path = "reports") -> Path:
    """Run every built-in scenario in every comparison mode; write the pages."""
    from compare.reproduction import reproduce

    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    index = [
        "# twofinger reports",
        "",
        "Generated by `twofinger report`: every built-in scenario through the analytic "
        "model and MuJoCo in each comparison mode (kinematic: MuJoCo's fingers follow "
        "the analytic θ(t), their contact faces on normal-only pads; kinematic-rigid: "
        "the same with rigid faces; replay: the analytic τ(t) open loop; closed-loop: "
        "the PD law (50) on MuJoCo's state at 1 kHz with the analytic mode prediction). "
        "Every MuJoCo run starts pre-loaded with the analytic contact forces.",
        "",
        "Divergence tolerances: "
        + "; ".join(f"{k} {v[0]:g} {v[1]} ({v[2]})" for k, v in TOLERANCES.items())
        + ".",
        "",
        "- [Reproduction of the paper's figures](reproduction.md)",
    ]
    overview = [
        "",
        "## Overview",
        "",
        "Divergence onsets of θ1 / ψ / c, each with its mechanism "
        "(compare/explain.py: the number behind it is on the scenario's page); the goal "
        "errors ‖c − c_d‖, ψ − ψ_d of both models.",
        "",
        "| scenario | mode | MuJoCo | onsets θ1 / ψ / c | analytic goal | MuJoCo goal |",
        "|---|---|---|---|---|---|",
    ]
    for name in scenario.builtin_names():
        scn = scenario.load(name)
        page = [f"# {name}", "", scn.description, ""]
        for mode in MODES:
            try:
                out = compare(scn, mode)
            except TwofingerError as err:
                page += [f"### {mode}", "", f"Infeasible start: {err}", ""]
                overview.append(f"| [{name}]({name}.md) | {mode} | infeasible start | — | — | — |")
                continue
            page += _section(name, mode, out, outdir)
            overview.append(_overview_row(name, mode, out["summary"]))
        io.write_atomic(outdir / f"{name}.md", "\n".join(page) + "\n")
        index.append(f"- [{name}]({name}.md): {scn.description}")
    reproduce(outdir)
    path = outdir / "index.md"
    io.write_atomic(path, "\n".join(index + overview) + "\n")
    return path
