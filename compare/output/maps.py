"""A sweep's map as a figure and a paragraph (compare/analyse/maps.py computes them).

Each figure: the two swept fields on the axes with their units, one cell per member;
outcome maps in a fixed palette with a legend outside the axes; value maps on a
logarithmic colour scale with the tolerance (or the analytic prediction) marked on the
colour bar, every cell annotated where there is room.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")  # files only; no display on these machines

import matplotlib.pyplot as plt
import numpy as np
from matplotlib import ticker
from matplotlib.colors import BoundaryNorm, ListedColormap, LogNorm
from matplotlib.patches import Patch

from compare.analyse import maps
from compare.output import style
from compare.schema import SIGNAL

#: The outcome classes' colours (maps.OUTCOMES order).
OUTCOME_COLOURS = (
    (60, 160, 90),  # both reach
    style.MODEL_COLOURS["analytic"],  # analytic only
    style.MODEL_COLOURS["mujoco"],  # MuJoCo only
    (200, 60, 60),  # neither reaches
    (120, 60, 20),  # MuJoCo failed
    (30, 50, 110),  # analytic failed
    (170, 170, 170),  # no start
    (235, 235, 235),  # no IK at goal
)
MODEL_BLUE = style.unit_float(style.MODEL_COLOURS["analytic"])
#: Annotate cells with numbers up to this many cells.
ANNOTATE_MAX = 80


def _label(field: str, units: dict) -> str:
    unit = units.get(field, "")
    return f"{field} ({unit})" if unit and unit != "-" else field


def _edges(v: np.ndarray, log: bool = False) -> np.ndarray:
    """Cell edges around sorted centres: half-way between (geometrically on a log
    axis), half a step beyond the ends."""
    if log:
        return np.exp(_edges(np.log(v)))
    if len(v) == 1:
        return np.array([v[0] - 0.5, v[0] + 0.5]) if v[0] == 0 else v[0] * np.array([0.5, 1.5])
    mid = 0.5 * (v[1:] + v[:-1])
    return np.r_[v[0] - (mid[0] - v[0]), mid, v[-1] + (v[-1] - mid[-1])]


def _mesh(ax, g: maps.Grid, z, chart: dict, **kw):
    """``z`` on the grid's cells, each axis logarithmic where its sweep was."""
    log = chart.get("log", {})
    for axis, scale, key in ((ax.xaxis, ax.set_xscale, "x"), (ax.yaxis, ax.set_yscale, "y")):
        if log.get(key):
            scale("log")
            axis.set_major_formatter(ticker.FormatStrFormatter("%g"))
            axis.set_minor_formatter(ticker.NullFormatter())
    xe, ye = _edges(g.x, log.get("x", False)), _edges(g.y, log.get("y", False))
    return ax.pcolormesh(xe, ye, z, shading="flat", **kw)


def _not_run(ax, table: dict, chart: dict) -> bool:
    """Grey the cells of the members that did not run; whether there were any."""
    status = np.asarray(table["status"])
    g = maps.grid(table, chart["x"], chart["y"], np.where(status == "ok", np.nan, 1.0))
    if not np.isfinite(g.z).any():
        return False
    _mesh(ax, g, g.z, chart, cmap=ListedColormap([(0.8, 0.8, 0.8)]), vmin=0.0, vmax=2.0)
    return True


def _annotate(ax, g: maps.Grid, z) -> None:
    if z.size > ANNOTATE_MAX:
        return
    for j, y in enumerate(g.y):
        for i, x in enumerate(g.x):
            if np.isfinite(z[j, i]):
                ax.text(x, y, f"{z[j, i]:.2g}", ha="center", va="center", fontsize=6, color="w")


def _axes(ax, chart: dict, units: dict) -> None:
    ax.set_xlabel(_label(chart["x"], units))
    ax.set_ylabel(_label(chart["y"], units))


#: The per-model outcome classes' colours (maps.MODEL_OUTCOMES order).
MODEL_OUTCOME_COLOURS = (
    (60, 160, 90),  # reaches c_d and ψ_d
    (240, 200, 80),  # reaches c_d, not ψ_d
    (200, 60, 60),  # misses c_d
    (90, 40, 40),  # failed
    (170, 170, 170),  # no start
    (235, 235, 235),  # no IK at goal
)


def outcome_figure(table: dict, chart: dict, units: dict, title: str):
    """The gain-success or reachable-goal map: each model's outcome, side by side."""
    cmap = ListedColormap([style.unit_float(c) for c in MODEL_OUTCOME_COLOURS])
    norm = BoundaryNorm(np.arange(len(maps.MODEL_OUTCOMES) + 1) - 0.5, cmap.N)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6), layout="constrained", sharey=True)
    present = set()
    for ax, model in zip(axes, ("analytic", "mujoco"), strict=True):
        g = maps.grid(table, chart["x"], chart["y"], maps.model_outcomes(table, model))
        _mesh(ax, g, g.z, chart, cmap=cmap, norm=norm, edgecolors="white", linewidth=0.5)
        present |= {int(v) for v in g.z[np.isfinite(g.z)]}
        _axes(ax, chart, units)
        ax.set_title(style.MODEL_LABELS[model], fontsize=9)
    handles = [Patch(color=cmap(i), label=maps.MODEL_OUTCOMES[i]) for i in sorted(present)]
    axes[1].legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    tol = maps.SUCCESS
    reach = f"reach: ‖c − c_d‖ ≤ {tol['c']} object sizes and |ψ − ψ_d| ≤ {tol['psi']} rad"
    fig.suptitle(f"{title}\n{reach}", fontsize=10)
    return fig


def _panels(table: dict, kind: str) -> list[dict]:
    """The two panels of a value map: values per member, colour-bar text, the limit
    drawn on the bar and, for the robustness map, the analytic prediction."""
    if kind == "targets":
        return [
            {
                "values": np.asarray(table["early_target_ratio"], dtype=float),
                "text": "the worst early target, measured / allowed",
                "limit": 1.0,
                "limit_label": "the targets",
            },
            {
                "values": np.asarray(table["mujoco_wall_s"], dtype=float),
                "text": "MuJoCo's wall time (s)",
                "limit": np.nan,
                "limit_label": "",
            },
        ]
    if kind == "agreement":
        vals = maps.agreement(table)
        return [
            {
                "values": vals[k],
                "text": f"max |Δ{s}| before the first mode change / its tolerance",
                "limit": 1.0,
                "limit_label": "the tolerance",
            }
            for k, s in (("c", "c"), ("psi", "ψ"))
        ]
    size = float(np.nanmedian(np.asarray(table["object_size"], dtype=float)))
    out = []
    for key, unit, symbol in (("c", "m", "‖c − c_d‖"), ("psi", "rad", "|ψ − ψ_d|")):
        limit = maps.SUCCESS[key] * (size if key == "c" else 1.0)
        out.append(
            {
                "values": np.abs(np.asarray(table[f"goal_{key}_mujoco"], dtype=float)),
                "text": f"MuJoCo's goal error {symbol} ({unit})",
                "limit": limit,
                "limit_label": f"reached below {limit:.3g}",
                "analytic": float(
                    np.nanmedian(np.abs(np.asarray(table[f"goal_{key}_analytic"], dtype=float)))
                ),
            }
        )
    return out


def value_figure(table: dict, chart: dict, units: dict, title: str):
    """The robustness or agreement map: two panels of values on a log colour scale,
    the limit (and the analytic prediction) marked on each colour bar and outlined
    on the map."""
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6), layout="constrained")
    for ax, panel in zip(axes, _panels(table, chart["kind"]), strict=True):
        g = maps.grid(table, chart["x"], chart["y"], panel["values"])
        limit = panel["limit"]
        z = np.where(g.z > 0, g.z, np.nan)
        marks = [limit, panel.get("analytic", np.nan)]
        finite = np.r_[z[np.isfinite(z)], [v for v in marks if np.isfinite(v) and v > 0]]
        lo, hi = finite.min(), finite.max()
        mesh = _mesh(ax, g, z, chart, cmap="viridis", norm=LogNorm(lo, hi))
        grey = _not_run(ax, table, chart)
        bar = fig.colorbar(mesh, ax=ax)
        marks = []
        if np.isfinite(limit):
            bar.ax.axhline(limit, color="red", lw=2)
            marks.append(f"red: {panel['limit_label']}")
        if np.isfinite(panel.get("analytic", np.nan)):
            bar.ax.axhline(panel["analytic"], color=MODEL_BLUE, lw=2)
            marks.append("blue: the analytic prediction")
        if grey:
            marks.append("grey: did not run")
        bar.set_label(f"{panel['text']}" + (f"\n({'; '.join(marks)})" if marks else ""), fontsize=8)
        over = np.where(np.isfinite(g.z), g.z > limit, False)
        if over.any() and not over.all() and min(g.z.shape) > 1:
            ax.contour(g.x, g.y, over.astype(float), levels=[0.5], colors="red", linewidths=1)
        _annotate(ax, g, z)
        _axes(ax, chart, units)
    fig.suptitle(title, fontsize=10)
    return fig


def figure(table: dict, chart: dict, units: dict, title: str):
    """The map of ``chart`` (a spec's [map]: kind, x, y) from a sweep ``table``."""
    if chart["kind"] in ("gain-success", "reachable-goal"):
        return outcome_figure(table, chart, units, title)
    return value_figure(table, chart, units, title)


def paragraph(table: dict, chart: dict) -> str:
    """What the map shows, in numbers: a paragraph for the report."""
    kind, n = chart["kind"], len(table["status"])
    xs = maps.describe_axis(chart["x"], maps.axis_values(table, chart["x"]))
    ys = maps.describe_axis(chart["y"], maps.axis_values(table, chart["y"]))
    status = np.asarray(table["status"])
    ran = ", ".join(f"{int(np.sum(status == k))} {k}" for k in sorted(set(status)))
    head = f"{n} members over {xs} × {ys} ({', '.join(sorted(set(table['mode'])))}: {ran})."
    if np.any(status == "infeasible"):
        reasons = sorted(
            {str(m).split(":")[0] for m in np.asarray(table["message"])[status == "infeasible"]}
        )
        head += f" The infeasible ones did not start ({', '.join(reasons)})."
    if kind in ("gain-success", "reachable-goal"):
        c = maps.counts(maps.outcomes(table), maps.OUTCOMES)
        parts = ", ".join(f"{v} {k}" for k, v in c.items())
        per = {
            m: maps.counts(maps.model_outcomes(table, m), maps.MODEL_OUTCOMES)
            for m in ("analytic", "mujoco")
        }
        models = "; ".join(
            f"{style.MODEL_LABELS[m]}: " + ", ".join(f"{v} {k}" for k, v in per[m].items())
            for m in per
        )
        tol = maps.SUCCESS
        return (
            f"{head} A model reaches the goal when its run ends within {tol['c']} object "
            f"sizes of c_d and {tol['psi']} rad of ψ_d. {models}. Together: {parts}."
        )
    if kind == "targets":
        r = np.asarray(table["early_target_ratio"], dtype=float)
        wall = np.asarray(table["mujoco_wall_s"], dtype=float)
        dt = np.asarray(table["timestep"], dtype=float)
        ran = np.isfinite(r)
        met = ran & (r <= 1.0)
        worst = int(np.nanargmax(r)) if ran.any() else None
        tail = (
            f" The worst is {r[worst]:.2g} × its target, at {chart['x']} = "
            f"{maps.axis_values(table, chart['x'])[worst]:.3g}, {chart['y']} = "
            f"{maps.axis_values(table, chart['y'])[worst]:.3g}."
            if worst is not None
            else ""
        )
        steps = ", ".join(f"{v:g} s: {int(np.sum(dt[ran] == v))}" for v in np.unique(dt[ran]))
        return (
            f"{head} At the settings the comparison chooses for each task, {int(met.sum())} "
            f"of {int(ran.sum())} members that ran meet every early target.{tail} Timesteps "
            f"chosen ({steps}); MuJoCo's wall time {np.nanmin(wall):.2g}–{np.nanmax(wall):.2g} "
            f"s a member (median {np.nanmedian(wall):.2g} s)."
        )
    if kind == "agreement":
        v = maps.agreement(table)
        ran = np.isfinite(v["c"]) & np.isfinite(v["psi"])
        agree = ran & (v["c"] <= 1) & (v["psi"] <= 1)
        worst = int(np.nanargmax(v["psi"])) if ran.any() else None
        tail = (
            f" The largest |Δψ| is {v['psi'][worst]:.2g} tolerances, at "
            f"{chart['x']} = {maps.axis_values(table, chart['x'])[worst]:.3g}, "
            f"{chart['y']} = {maps.axis_values(table, chart['y'])[worst]:.3g}."
            if worst is not None
            else ""
        )
        return (
            f"{head} Before the first analytic mode change the two models agree within the "
            f"divergence tolerances (|Δc| ≤ {SIGNAL['c'].tolerance} sizes, |Δψ| ≤ "
            f"{SIGNAL['psi'].tolerance} rad) in {int(agree.sum())} of {int(ran.sum())} "
            f"members that ran.{tail}"
        )
    mj = np.asarray(table["goal_c_mujoco"], dtype=float)
    an = np.asarray(table["goal_c_analytic"], dtype=float)
    reach = maps.reached(table, "mujoco")
    return (
        f"{head} The analytic model predicts a goal error of {np.nanmedian(an) * 1e3:.3g} mm "
        f"whatever the plant; MuJoCo's closed loop ends {np.nanmin(mj) * 1e3:.3g}–"
        f"{np.nanmax(mj) * 1e3:.3g} mm away and reaches the goal in {int(reach.sum())} of "
        f"{n} members."
    )


def write_map(spec, table: dict, out, name: str) -> dict:
    """The map of ``spec`` (its [map]) from its ``table``, written into the folder
    ``out`` as ``{name}.png`` and ``{name}.rrd``; returns their paths and the paragraph."""
    from pathlib import Path

    from compare import io
    from compare.output.recording import write_sweep_recording
    from compare.run.sweep import field_unit

    logs = {a.field: a.log for a in spec.axes}
    chart = dict(spec.map, log={k: logs.get(spec.map[k], False) for k in ("x", "y")})
    units = {f: field_unit(f) for f in (chart["x"], chart["y"])}
    title = f"{maps.KINDS[chart['kind']].title}: {spec.base} — {maps.KINDS[chart['kind']].help}"
    out = Path(out)
    fig = figure(table, chart, units, title)
    png = out / f"{name}.png"
    io.write_png(png, fig, dpi=110)
    text = paragraph(table, chart)
    about = {"base": spec.base, "map": chart, "source": spec.source, "versions": io.versions()}
    rrd = write_sweep_recording(out / f"{name}.rrd", table, about, chart, png, text)
    return {"png": png, "rrd": rrd, "text": text}
