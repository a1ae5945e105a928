"""The reproduction report: the paper's Fig. 3, 4 and 6 re-plotted from our runs, and
the paper's reported numbers beside ours, each difference with the check that
explains it.  ``twofinger reproduce --out reports/`` writes ``reproduction.md`` and PNGs.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from analytic.errors import TwofingerError
from analytic.planning import gain_search
from compare import io
from compare.output import plots
from compare.run import scenario
from compare.run.analytic_run import AnalyticRun, run_analytic

#: What the paper reports (§VII, Fig. 2–6): anchors, not tolerances.
PAPER = {
    "paper-disk": {
        "transition": (0.3727, 2),  # s, finger
        "psi_min": -0.519,
        "psi_d": -0.151,
        "duration": 0.93,
    },
    "paper-hexagon": {
        "modes": ["S,S", "S,R", "S,S", "R,S", "S,S", "S,R"],
        "transitions": [0.010, 0.170, 0.193, 0.788, 0.790],
        "duration": 1.5,
    },
}


def _mode_sequence(cols) -> tuple[list[str], list[float]]:
    """Consecutive distinct ⟨S/R, S/R⟩ pairs (S = sliding either way, R = sticking)."""
    letters = [
        ("R" if a == "stick" else "S") + "," + ("R" if b == "stick" else "S")
        for a, b in zip(cols["mode1"], cols["mode2"], strict=True)
    ]
    seq, times = [letters[0]], []
    for t, m in zip(cols["t"], letters, strict=True):
        if m != seq[-1]:
            seq.append(m)
            times.append(float(t))
    return seq, times


def _variant_run(scn, task_changes=None, **system_changes) -> AnalyticRun | str:
    s = dataclasses.replace(scn.system, **system_changes)
    task = dataclasses.replace(scn.task, **(task_changes or {}))
    try:
        return run_analytic(dataclasses.replace(scn, system=s, task=task))
    except TwofingerError as err:
        return f"{type(err).__name__}: {err}"


def _summary(alt: AnalyticRun | str) -> str:
    """Status, the contact events and ψ's minimum of a variant run."""
    if not isinstance(alt, AnalyticRun):
        return alt
    ev = [
        f"{e.kind} (F{e.contact + 1}) at {e.t:.3f} s"
        for e in alt.result.events
        if e.contact is not None
    ]
    n = int(np.argmin(alt.columns["psi"]))
    return (
        f"{alt.result.status}; events: {', '.join(ev) or 'none'}; ψ min "
        f"{alt.columns['psi'][n]:.3f} rad at {alt.columns['t'][n]:.3f} s"
    )


def _disk_checks(scn, run: AnalyticRun) -> list[tuple[str, str]]:
    """Checks that explain where our disk run can and cannot differ from the paper's."""
    cols = run.columns
    first = run.result.events[0].t if run.result.events else cols["t"][-1]
    return [
        *_mass_check(scn, cols, first),
        *_finger_check(scn, cols),
        *_variant_check(scn, cols),
        *_gravity_checks(scn),
        _f2_slip_check(cols, first),
        *_sensitivity_checks(scn),
        ("conclusion", _DISK_CONCLUSION),
    ]


def _mass_check(scn, cols, first: float) -> list[tuple[str, str]]:
    """The disk's mass, which the paper leaves out, against ψ(t) while both contacts slide."""
    heavy = _variant_run(scn, obj=dataclasses.replace(scn.system.obj, density=80.0))
    if not isinstance(heavy, AnalyticRun):
        return []
    n = cols["t"] < first
    dpsi = np.max(np.abs(heavy.columns["psi"][n] - cols["psi"][n]))
    return [
        (
            "disk mass (not given by the paper)",
            f"doubling it changes ψ(t) by at most {dpsi:.1e} rad while both contacts slide "
            f"(t < {first:.3f} s) — ψ does not depend on m there; the torques scale with it",
        )
    ]


def _finger_check(scn, cols) -> list[tuple[str, str]]:
    """The finger inertias, which the paper does not print, against ψ(t) and τ_1."""
    hand2 = dataclasses.replace(
        scn.system.hand, m_u=2 * scn.system.hand.m_u, rho_l=2 * scn.system.hand.rho_l
    )
    fingers = _variant_run(scn, hand=hand2)
    if not isinstance(fingers, AnalyticRun):
        return []
    dpsi = np.max(np.abs(fingers.columns["psi"] - cols["psi"]))
    dtau = np.max(np.abs(fingers.columns["tau1"] - cols["tau1"]))
    return [
        (
            "finger inertias (BH8-282 values, not printed in the paper)",
            f"doubling m_u and ρ_l changes ψ(t) by {dpsi:.1e} rad (the run is θ-driven: the "
            f"object sees only θ(t)) and τ_1 by up to {dtau:.3g} N m",
        )
    ]


def _variant_check(scn, cols) -> list[tuple[str, str]]:
    """The paper's model variant against the exact one: the same for a disk."""
    paper = _variant_run(scn, variant="paper")
    if not isinstance(paper, AnalyticRun):
        return []
    dpsi = np.max(np.abs(paper.columns["psi"] - cols["psi"]))
    return [
        (
            "model variant",
            f"paper and exact variants differ by {dpsi:.1e} rad in ψ "
            "for a disk (γ_i·t̂_i = 0: the moment arms agree)",
        )
    ]


def _gravity_checks(scn) -> list[tuple[str, str]]:
    """Runs without gravity and with the Moon's, the paper not saying which."""
    return [
        (f"gravity g = {g} m/s² (the paper does not say)", _summary(_variant_run(scn, gravity=g)))
        for g in ((0.0, 0.0), (0.0, -1.62))
    ]


def _f2_slip_check(cols, first: float) -> tuple[str, str]:
    """Why F1 and not F2 sticks first: F2's slip comes close to zero but turns back."""
    n = (cols["t"] > 0.1) & (cols["t"] < first)  # after the start, where every slip is 0
    k = int(np.argmin(np.abs(cols["slip2"][n])))
    return (
        "F2's slip while both slide",
        f"its magnitude has a minimum of {abs(cols['slip2'][n][k]):.4f} m/s at "
        f"{cols['t'][n][k]:.3f} s and then grows again: our run sits just short of an F2 "
        "stick.  While both slide ψ̈ ∝ μ(f_1m − f_2m)/(m r), a small difference of two "
        "≈ 3–4.6 N forces, so small changes in unstated inputs move the F2 threshold",
    )


def _sensitivity_checks(scn) -> list[tuple[str, str]]:
    """Small changes of the gain, the direction of gravity and μ, each moving F2's stick."""
    probes = [
        ("K_p = 32 instead of 36 1/s²", {"kp": 32.0}, {}),
        (
            "gravity tilted 0.7° towards +x",
            {},
            {"gravity": (9.81 * np.sin(np.radians(0.7)), -9.81 * np.cos(np.radians(0.7)))},
        ),
        ("μ = 0.30 instead of 0.2", {}, {"mu": 0.3}),
    ]
    return [
        (f"sensitivity: {what}", _summary(_variant_run(scn, task_changes, **sys_changes)))
        for what, task_changes, sys_changes in probes
    ]


_DISK_CONCLUSION = (
    "each of these small changes makes F2 stick first (at 0.25–0.31 s) with ψ's minimum "
    "at −0.51 to −0.54, like the paper's −0.519; none of them puts the F2 transition at "
    "the paper's 0.3727 s.  A one-off sweep (not re-run here) found no single reading "
    "of the paper that reproduces all three numbers: flipping the friction sign or "
    "Euler's equation makes the initial mode ambiguous (5 consistent) or ψ run away; "
    "the printed rolling typos of (34), (38), (31) leave the first transition (F1, "
    "0.490 s) unchanged; K_p ↔ K_v swapped, ρ = m r², ε = 1/3, α ↔ β, other palm "
    "widths, mirrored finger numbering and other IK roots for θ_d all give F1 first "
    "or ψ far off"
)


def reproduce(outdir: str | Path, gain_search_disk: bool = True) -> Path:
    """Run the paper's scenarios, write figures and ``reproduction.md`` into ``outdir``."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    lines = [*_intro(), *_disk_section(outdir, gain_search_disk)]
    if "paper-hexagon" in scenario.builtin_names():
        lines += _hexagon_section(outdir)
    path = outdir / "reproduction.md"
    io.write_atomic(path, "\n".join(lines) + "\n")
    return path


def _intro() -> list[str]:
    """The report's title and what made it, with the versions of the software."""
    return [
        "# Reproduction of the paper's simulations (§VII)",
        "",
        "Generated by `twofinger reproduce` from the analytic model (θ-driven runs: the PD "
        "error dynamics (51)/(52) give θ(t); the object follows from the contact "
        "forces).  Versions: "
        + ", ".join(f"{k} {v}" for k, v in io.versions().items() if k != "platform")
        + ".",
        "",
    ]


def _plot_run(outdir: Path, prefix: str, scn, run: AnalyticRun, snaps, titles) -> None:
    """Save a run's paths (the hand and object at ``snaps``) and time series figures."""
    cols, events = run.columns, run.metadata["twofinger.events"]
    _save(plots.fig_paths(scn.system, cols, snaps, titles[0]), outdir / f"{prefix}_paths.png")
    _save(plots.fig_timeseries(cols, events, titles[1]), outdir / f"{prefix}_timeseries.png")


def _run_head(scn, run: AnalyticRun, prefix: str) -> list[str]:
    """A run's status, its two figures and the head of the table of paper against ours."""
    return [
        f"Scenario `{scn.source.split('/')[-1]}`: {scn.description}.  Status: "
        f"{run.result.status} ({run.result.message}); initial modes "
        f"{run.result.modes[0].label}.",
        "",
        f"![paths]({prefix}_paths.png)",
        "",
        f"![time series]({prefix}_timeseries.png)",
        "",
        "| quantity | paper | ours |",
        "|---|---|---|",
    ]


def _checked(checks: list[tuple[str, str]]) -> list[str]:
    """The checks that explain the differences, as a list."""
    return [
        "",
        "What we checked to explain the differences:",
        "",
        *[f"- **{what}**: {text}." for what, text in checks],
    ]


def _disk_section(outdir: Path, gain_search_disk: bool) -> list[str]:
    """The disk (Fig. 2–4): its figures, the paper's numbers beside ours, the checks."""
    scn = scenario.load("paper-disk")
    run = run_analytic(scn)
    cols, events = run.columns, run.metadata["twofinger.events"]
    snaps = [0.0, *[e["t"] for e in events][:1], float(cols["t"][-1])]
    _plot_run(
        outdir, "disk", scn, run, snaps, ("paper-disk (cf. Fig. 2–3)", "paper-disk (cf. Fig. 4)")
    )
    gs = gain_search(scn.system, scn.task) if gain_search_disk else None
    return [
        "## Disk (Fig. 2–4)",
        "",
        *_run_head(scn, run, "disk"),
        *_disk_rows(scn, cols, events, gs),
        *_checked(_disk_checks(scn, run)),
    ]


def _disk_rows(scn, cols, events, gs) -> list[str]:
    """The disk's table rows: first transition, ψ's minimum and end, modes, the gains."""
    P = PAPER["paper-disk"]
    first = events[0] if events else None
    n_min = int(np.argmin(cols["psi"]))
    rows = [
        f"| first contact transition | F{P['transition'][1]} at {P['transition'][0]} s | "
        + (
            f"F{first['contact']} at {first['t']:.4f} s ({first['before']} → {first['after']})"
            if first
            else "none"
        )
        + " |",
        f"| ψ minimum | {P['psi_min']} rad | {cols['psi'][n_min]:.4f} rad at "
        f"{cols['t'][n_min]:.3f} s |",
        f'| rotation at the end (target ψ_d = {P["psi_d"]} rad) | reached "very early", then '
        f"continued | {cols['psi'][-1]:.4f} rad at {cols['t'][-1]:.2f} s |",
        f"| duration | {P['duration']} s | {scn.task.duration} s |",
        f"| mode sequence | ⟨S,S⟩ then a change on F2 | {' '.join(_mode_sequence(cols)[0])} |",
    ]
    if gs is not None:
        rows.append(
            f"| gains reaching ψ_d at the end (§VI gain search) | K_p = 36 1/s², K_v = 12 1/s | "
            f"K_p = {gs.kp:.3f} 1/s², K_v = {gs.kv:.3f} 1/s ({gs.status}, {gs.iterations} "
            f"bisections, "
            f"ψ(T) − ψ_d = {gs.deviation:.1e} rad) |"
        )
    return rows


def _hexagon_section(outdir: Path) -> list[str]:
    """The concave 6-gon (Fig. 5–6): its figures, the paper's numbers beside ours, the checks."""
    scn = scenario.load("paper-hexagon")
    head = ["", "## Concave 6-gon (Fig. 5–6)", ""]
    try:
        run = run_analytic(scn)
    except TwofingerError as err:
        return [*head, f"Infeasible start: {err}"]
    cols, events = run.columns, run.metadata["twofinger.events"]
    snaps = [0.0, float(cols["t"][-1])]
    titles = ("paper-hexagon (cf. Fig. 5)", "paper-hexagon (cf. Fig. 6)")
    _plot_run(outdir, "hexagon", scn, run, snaps, titles)
    seq, times = _mode_sequence(cols)
    P = PAPER["paper-hexagon"]
    ev_text = "; ".join(f"{e['kind']} c{e['contact']} {e['t']:.3f} s" for e in events)
    return [
        *head,
        *_run_head(scn, run, "hexagon"),
        f"| mode sequence | {' '.join('⟨' + m + '⟩' for m in P['modes'])} | "
        f"{' '.join('⟨' + m + '⟩' for m in seq)} |",
        f"| transition times (s) | {', '.join(f'{x:.3f}' for x in P['transitions'])} | "
        f"{', '.join(f'{x:.3f}' for x in times) or 'none'} |",
        f"| events | — | {ev_text or 'none'} |",
        f"| duration | {P['duration']} s | {scn.task.duration} s |",
        *_checked(_hexagon_checks(scn)),
    ]


def _hexagon_checks(scn) -> list[tuple[str, str]]:
    out = [
        (
            "the 6-gon itself",
            "the paper gives only m, ρ and the density; our vertices match all three "
            "exactly but are a design of ours (compare/scenarios/derive_paper_hexagon.py), "
            "so the contact vertices, lever arms and link angles differ from the paper's. "
            "Of 1041 seeded designs × orientations × ψ_d that start from a unique ⟨S,S⟩ "
            "at μ = 0.7, 11 reached 1.5 s: most ran a contact off the 0.13 m contact "
            "surface, chattered with an edge flush on a link (no edge-contact mode), or "
            "found no consistent mode after an impact",
        )
    ]
    out.append(
        (
            "model variant: paper (disk-only torque arm)",
            _summary(_variant_run(scn, variant="paper")),
        )
    )
    for dpsi in (-0.04, 0.04):
        psid = scn.task.psid + dpsi
        out.append(
            (f"ψ_d = {psid:.2f} (open in the paper)", _summary(_variant_run(scn, {"psid": psid})))
        )
    out.append(
        (
            "why ψ_d matters at the start",
            "at rest θ̈(0) = K_p(θ_d − θ_0), so the initial mode depends on the goal; ⟨S,S⟩ is "
            "consistent only in a narrow band of θ_d − θ_0 (finger 1 opening while finger 2 "
            "closes), which ψ_d selects",
        )
    )
    return out


def _save(fig, path: Path) -> None:
    io.write_png(path, fig, dpi=110)
