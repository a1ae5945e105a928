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

MODEL_BLUE = style.unit_float(style.MODEL_COLOURS["analytic"])
#: Annotate cells with numbers up to this many cells.
ANNOTATE_MAX = 80


#: What a swept field is, as an axis names it (its spec path in brackets).
FIELD_NAMES = {
    "physics.mu": "friction coefficient μ",
    "perturb.mu_scale": "plant μ / model μ",
    "perturb.torque_delay": "torque delay",
    "perturb.measure_delay": "measurement delay",
    "perturb.actuator_noise": "actuator noise",
    "object.density": "object density",
    "task.kp": "gain K_p",
    "task.kv": "gain K_v",
    "task.c0[0]": "start c₀,x",
    "task.c0[1]": "start c₀,y",
    "task.cd[0]": "goal c_d,x",
    "task.cd[1]": "goal c_d,y",
    "task.duration": "duration",
}
#: Axis units shown in a handier multiple: (printed unit, factor from SI).
_AXIS_UNITS = {"m": ("mm", 1e3), "s": ("ms", 1e3)}


def _label(field: str, units: dict) -> str:
    unit = units.get(field, "")
    shown = _AXIS_UNITS.get(unit, (unit, 1.0))[0]
    name = FIELD_NAMES.get(field)
    text = f"{name} [{field}]" if name else field
    return f"{text} ({shown})" if shown and shown != "-" else text


def _axis_factor(field: str, units: dict) -> float:
    return _AXIS_UNITS.get(units.get(field, ""), ("", 1.0))[1]


def _edges(v: np.ndarray, log: bool = False) -> np.ndarray:
    """Cell edges around sorted centres: half-way between (geometrically on a log
    axis), half a step beyond the ends — but not below zero for a field swept from
    zero up (a delay's axis does not run to negative delays)."""
    if log:
        return np.exp(_edges(np.log(v)))
    if len(v) == 1:
        return np.array([v[0] - 0.5, v[0] + 0.5]) if v[0] == 0 else v[0] * np.array([0.5, 1.5])
    mid = 0.5 * (v[1:] + v[:-1])
    out = np.r_[v[0] - (mid[0] - v[0]), mid, v[-1] + (v[-1] - mid[-1])]
    if v[0] >= 0 > out[0]:
        out[0] = 0.0
    return out


#: Ticks at every swept value up to this many; a locator's round numbers beyond.
TICKS_MAX = 7


def _mesh(ax, g: maps.Grid, z, chart: dict, **kw):
    """``z`` on the grid's cells, each axis logarithmic where its sweep was, ticked at
    the swept values (:data:`TICKS_MAX`) in the axis's unit (mm, ms)."""
    log = chart.get("log", {})
    scale = chart.get("scale", {})
    for axis, set_scale, key in ((ax.xaxis, ax.set_xscale, "x"), (ax.yaxis, ax.set_yscale, "y")):
        values, k = (g.x if key == "x" else g.y), scale.get(key, 1.0)
        if log.get(key):
            set_scale("log")
        if len(values) <= TICKS_MAX:
            axis.set_major_locator(ticker.FixedLocator(values))
        elif log.get(key):  # 1, 2, 5 per decade: a log axis of one decade still reads
            axis.set_major_locator(ticker.LogLocator(base=10.0, subs=(1.0, 2.0, 5.0)))
        else:
            axis.set_major_locator(ticker.MaxNLocator(TICKS_MAX))
        axis.set_major_formatter(ticker.FuncFormatter(lambda v, _, k=k: f"{k * v:.3g}"))
        axis.set_minor_formatter(ticker.NullFormatter())
    xe, ye = _edges(g.x, log.get("x", False)), _edges(g.y, log.get("y", False))
    ax.set_xlim(xe[0], xe[-1])
    ax.set_ylim(ye[0], ye[-1])
    return ax.pcolormesh(xe, ye, z, shading="flat", **kw)


def _not_run(ax, table: dict, chart: dict) -> bool:
    """Grey the cells of the members that did not run; whether there were any."""
    status = np.asarray(table["status"])
    g = maps.grid(table, chart["x"], chart["y"], np.where(status == "ok", np.nan, 1.0))
    if not np.isfinite(g.z).any():
        return False
    _mesh(ax, g, g.z, chart, cmap=ListedColormap([(0.8, 0.8, 0.8)]), vmin=0.0, vmax=2.0)
    return True


def _annotate(ax, g: maps.Grid, z, mesh=None, factor: float = 1.0, chart=None) -> None:
    """Each cell's value (× ``factor``), in black on a light cell and white on a dark
    one (``mesh``'s colours), where there is room (:data:`ANNOTATE_MAX`)."""
    if z.size > ANNOTATE_MAX:
        return
    log = chart.get("log", {}) if chart else {}
    # At each cell's middle: a cell clipped at zero has its value at its edge.
    xe, ye = _edges(g.x, log.get("x", False)), _edges(g.y, log.get("y", False))
    mid = {
        k: np.sqrt(e[1:] * e[:-1]) if log.get(k) else 0.5 * (e[1:] + e[:-1])
        for k, e in (("x", xe), ("y", ye))
    }
    for j, y in enumerate(mid["y"]):
        for i, x in enumerate(mid["x"]):
            if np.isfinite(z[j, i]):
                colour = "black"
                if mesh is not None:
                    r, gg, b, _ = mesh.cmap(mesh.norm(z[j, i]))
                    colour = "black" if 0.299 * r + 0.587 * gg + 0.114 * b > 0.5 else "white"
                ax.text(
                    x, y, f"{factor * z[j, i]:.2g}", ha="center", va="center", fontsize=8,
                    color=colour,
                )  # fmt: skip


def _axes(ax, chart: dict, units: dict) -> None:
    ax.set_xlabel(_label(chart["x"], units))
    ax.set_ylabel(_label(chart["y"], units))


def outcome_figure(table: dict, chart: dict, units: dict, title: str):
    """The gain-success or reachable-goal map: each model's outcome side by side, and
    a third panel marking where the two models' outcomes differ."""
    cmap = ListedColormap([style.unit_float(c) for c in style.MODEL_OUTCOME_COLOURS])
    norm = BoundaryNorm(np.arange(len(maps.MODEL_OUTCOMES) + 1) - 0.5, cmap.N)
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.6), layout="constrained", sharey=True)
    present, grids = set(), {}
    for ax, model in zip(axes[:2], ("analytic", "mujoco"), strict=True):
        g = grids[model] = maps.grid(
            table, chart["x"], chart["y"], maps.model_outcomes(table, model)
        )
        _mesh(ax, g, g.z, chart, cmap=cmap, norm=norm, edgecolors="white", linewidth=0.5)
        present |= {int(v) for v in g.z[np.isfinite(g.z)]}
        _axes(ax, chart, units)
        ax.set_title(style.MODEL_LABELS[model], fontsize=9)
    a, m = grids["analytic"].z, grids["mujoco"].z
    differ = np.where(np.isfinite(a) & np.isfinite(m), (a != m).astype(float), np.nan)
    two = ListedColormap([(0.93, 0.93, 0.93), style.unit_float((204, 121, 167))])
    _mesh(axes[2], grids["analytic"], differ, chart, cmap=two, vmin=-0.5, vmax=1.5,
          edgecolors="white", linewidth=0.5)  # fmt: skip
    _axes(axes[2], chart, units)
    n_diff = int(np.nansum(differ))
    axes[2].set_title(
        f"where they differ: {n_diff} of {int(np.isfinite(differ).sum())}", fontsize=9
    )
    handles = [Patch(color=cmap(i), label=maps.MODEL_OUTCOMES[i]) for i in sorted(present)]
    handles.append(Patch(color=two(1), label="outcomes differ"))
    axes[2].legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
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
    for key, unit, factor, symbol in (
        ("c", "mm", 1e3, "‖c − c_d‖"),
        ("psi", "rad", 1.0, "|ψ − ψ_d|"),
    ):
        limit = factor * maps.SUCCESS[key] * (size if key == "c" else 1.0)
        out.append(
            {
                "values": factor * np.abs(np.asarray(table[f"goal_{key}_mujoco"], dtype=float)),
                "text": f"MuJoCo's goal error {symbol} ({unit})",
                "limit": limit,
                "limit_label": f"reached below {limit:.3g} {unit}",
                "analytic": factor
                * float(
                    np.nanmedian(np.abs(np.asarray(table[f"goal_{key}_analytic"], dtype=float)))
                ),
            }
        )
    return out


#: A grid this coarse (fewest cells along an axis) gets no contour of its limit —
#: matplotlib's contour of a coarse mask cuts cells diagonally — but an outline
#: around each cell within the limit.
CONTOUR_MIN = 10


def _over_limit(ax, g: maps.Grid, over: np.ndarray, chart: dict) -> str:
    """Mark where the limit is crossed: a contour on a fine grid, a red outline around
    each cell within the limit on a coarse one; returns what the mark means."""
    from matplotlib.patches import Rectangle

    if min(g.z.shape) >= CONTOUR_MIN:
        ax.contour(g.x, g.y, over.astype(float), levels=[0.5], colors="red", linewidths=1)
        return "red line: the limit"
    log = chart.get("log", {})
    xe, ye = _edges(g.x, log.get("x", False)), _edges(g.y, log.get("y", False))
    within = np.isfinite(g.z) & ~over
    for j, i in zip(*np.nonzero(within), strict=True):
        ax.add_patch(
            Rectangle((xe[i], ye[j]), xe[i + 1] - xe[i], ye[j + 1] - ye[j], fill=False,
                      edgecolor="red", linewidth=1.5)
        )  # fmt: skip
    return "red outline: within the limit"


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
        if over.any() and not over.all():
            meaning = _over_limit(ax, g, over, chart)
            bar.set_label(bar.ax.get_ylabel() + f"\n({meaning})", fontsize=8)
        _annotate(ax, g, z, mesh, chart=chart)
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
    from compare.output.recording.sweep import write_sweep_recording
    from compare.run.sweep_spec import MAP_KINDS, field_unit

    logs = {a.field: a.log for a in spec.axes}
    chart = dict(spec.map, log={k: logs.get(spec.map[k], False) for k in ("x", "y")})
    units = {f: field_unit(f) for f in (chart["x"], chart["y"])}
    chart["scale"] = {k: _axis_factor(chart[k], units) for k in ("x", "y")}
    kind = MAP_KINDS[chart["kind"]]
    title = f"{kind.title}: {spec.base} — {kind.help}"
    out = Path(out)
    fig = figure(table, chart, units, title)
    png = out / f"{name}.png"
    io.write_png(png, fig, dpi=110)
    text = paragraph(table, chart)
    about = {"base": spec.base, "map": chart, "source": spec.source, "versions": io.versions()}
    rrd = write_sweep_recording(out / f"{name}.rrd", table, about, chart, png, text)
    return {"png": png, "rrd": rrd, "text": text}
