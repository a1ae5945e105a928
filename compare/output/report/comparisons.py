"""`twofinger report`'s comparison pages (:func:`write_reports`): a page per built-in
scenario, a section per comparison mode, and the index with the overview table (a
row per comparison and engine, its verdict against the tolerances)."""

from __future__ import annotations

from pathlib import Path

from analytic.errors import TwofingerError
from compare import io
from compare.analyse.comparison import compare
from compare.output.report.sections import _section
from compare.output.report.sweeps import write_sweeps
from compare.run import scenario
from compare.run.engines import ENGINES
from compare.run.modes import MODES
from compare.schema import TOLERANCES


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
    from compare.run import sweep_spec

    members = sum(len(sweep_spec.load(n).members()) for n in sweep_spec.builtin_names())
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
        + "; ".join(f"{k} {t.value:g} {t.unit} ({t.reason})" for k, t in TOLERANCES.items())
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
        rows += _overview_rows(name, mode, out.summary)
    return page, rows
