"""A sweep's ``.rrd``: its map as the rendered figure and as a point per member, the
paragraph, a table of every member and the spec (:func:`write_sweep_recording`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from compare.output import style
from compare.output.recording.common import _json
from compare.output.recording.stream import _stream


def write_sweep_recording(path, table: dict, about: dict, chart: dict, png, text: str) -> Path:
    """A sweep's ``.rrd`` (atomically): its map as the rendered figure (``png``) and as
    one point per member at its (x, y) values, coloured and labelled by the map's
    value; the paragraph ``text`` and the spec, units and versions (``about``)."""
    from compare.analyse import maps

    x = maps.axis_values(table, chart["x"])
    y = maps.axis_values(table, chart["y"])
    if chart["kind"] in ("gain-success", "reachable-goal"):
        kinds = maps.outcomes(table)
        colours = [style.OUTCOME_COLOURS[k] for k in kinds]
        labels = [maps.OUTCOMES[k] for k in kinds]
    else:
        values = (
            maps.agreement(table)["psi"]
            if chart["kind"] == "agreement"
            else np.asarray(table["goal_c_mujoco"], dtype=float)
        )
        finite = values[np.isfinite(values) & (values > 0)]
        lo, hi = (np.log(finite.min()), np.log(finite.max())) if finite.size else (0.0, 1.0)
        share = np.clip(
            (np.log(np.where(values > 0, values, np.nan)) - lo) / max(hi - lo, 1e-12), 0, 1
        )
        from matplotlib import colormaps

        viridis = colormaps["viridis"]  # the map's own scale (colour-blind safe)
        colours = [
            (128, 128, 128)
            if not np.isfinite(s)
            else tuple(round(255 * c) for c in viridis(float(s))[:3])
            for s in share
        ]
        labels = [f"{v:.3g}" for v in values]
    # Cell-sized points in map units: the axes' spans differ, so both are scaled to 1.
    span = [max(np.ptp(v), 1e-12) for v in (x, y)]
    positions = np.c_[(x - x.min()) / span[0], -(y - y.min()) / span[1]]
    n = len(table["status"])
    index = table.get("index", range(n))
    labels = [f"#{i}: {lab}" for i, lab in zip(index, labels, strict=True)]
    rid = f"sweep-{about.get('base', 'sweep')}-{chart['kind']}"
    layout = rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial2DView(origin="/map/figure", name="the map (as in the report)"),
            rrb.Vertical(
                rrb.Spatial2DView(
                    origin="/map/members",
                    name=f"members at ({chart['x']}, {chart['y']}): hover one for its value",
                ),
                rrb.Tabs(
                    rrb.TextDocumentView(origin="/map/what", name="what it shows"),
                    rrb.TextDocumentView(origin="/map/table", name="every member"),
                    rrb.TextDocumentView(origin="/map/axes", name="axes"),
                ),
                row_shares=[3, 2],
            ),
            column_shares=[3, 2],
        ),
        collapse_panels=True,
    )
    with _stream(path, rid, f"sweep · {chart['kind']}", layout) as rec:
        rec.log(
            "/map/table",
            rr.TextDocument(_member_table(table), media_type="text/markdown"),
            static=True,
        )
        rec.log("/map/figure", rr.EncodedImage(path=png), static=True)
        rec.log(
            "/map/members",
            rr.Points2D(
                positions, colors=colours, labels=labels, radii=0.5 / max(len(np.unique(x)), 1)
            ),
            static=True,
        )
        rec.log("/map/what", rr.TextDocument(text, media_type="text/markdown"), static=True)
        axes = (
            f"x: {chart['x']} from {x.min():g} to {x.max():g}; "
            f"y: {chart['y']} from {y.min():g} to {y.max():g} (drawn downwards)"
        )
        rec.log("/map/axes", rr.TextDocument(axes), static=True)
        rec.log("/info/sweep", rr.TextDocument(_json(about)), static=True)
    return Path(path)


def _member_table(table: dict) -> str:
    """Every member of a sweep as a markdown table: its swept values, status, goal
    errors, first onset and the folder its row is in."""
    fields = [k for k in table if str(k).startswith("value:")]
    head = ["#", *(f[6:] for f in fields), "mode", "status", "ψ − ψ_d analytic (mrad)",
            "ψ − ψ_d MuJoCo (mrad)", "first onset"]  # fmt: skip
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]

    def num(v, k=1.0):
        v = float(v)
        return "—" if not np.isfinite(v) else f"{k * v:+.3g}"

    n = len(table["status"])
    nan = [float("nan")] * n
    blank = {"index": list(range(n)), "mode": ["—"] * n, "onset_signal": ["—"] * n}
    blank |= dict.fromkeys(("goal_psi_analytic", "goal_psi_mujoco", "onset_t"), nan)
    table = blank | dict(table)
    for j in range(n):
        onset = float(table["onset_t"][j])
        first = f"{table['onset_signal'][j]} {onset:.3f} s" if np.isfinite(onset) else "—"
        row = [str(table["index"][j]), *(f"{table[f][j]}" for f in fields), str(table["mode"][j]),
               str(table["status"][j]), num(table["goal_psi_analytic"][j], 1e3),
               num(table["goal_psi_mujoco"][j], 1e3), first]  # fmt: skip
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines) + "\n"
