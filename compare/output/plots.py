"""Static matplotlib figures of runs (the paper's Fig. 2–6 style).  Pure: each function
returns a Figure; callers save it.

Conventions of every figure: each axis carries its unit; where both models are drawn
the analytic one is blue and MuJoCo orange (:data:`MODEL_COLOURS`, the recording's
colours) and a model's signals differ by line style (:data:`STYLE`); contact modes
have their own palette (:data:`MODE_COLOURS`); legends sit outside the axes.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")  # files only; no display on these machines

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Patch

from analytic.contact import MODE_NAMES
from analytic.geometry import rotation
from analytic.kinematics import SIDE, finger_joint, link_frames, palm_joints
from analytic.system import System
from compare.output import style

#: The models' colours and the modes' palette (compare/output/style.py), as floats.
MODEL_COLOURS = {k: style.unit_float(v) for k, v in style.MODEL_COLOURS.items()}
MODEL_LABELS = style.MODEL_LABELS
MODE_COLOURS = {k: style.unit_float(v) for k, v in style.MODE_COLOURS.items()}
#: A signal's symbol and line style (a model's signals share its colour).
SYMBOL = {"theta1": "θ₁", "theta2": "θ₂", "psi": "ψ", "tau1": "τ₁", "tau2": "τ₂", "c": "c"}
STYLE = {"theta1": "-", "theta2": "--", "psi": "-.", "tau1": "-", "tau2": "--", "c": "-"}
#: Where a legend goes: outside, right of its axes.
OUTSIDE = {"loc": "upper left", "bbox_to_anchor": (1.01, 1.0), "fontsize": 8}


def draw_hand(ax, system: System, theta, style="-", colour="k", alpha=1.0, extension=True):
    """The palm and both fingers at θ; the massless contact-surface extension dashed."""
    hand = system.hand
    o = palm_joints(hand)
    j = finger_joint(hand, theta)
    l_all, _ = link_frames(hand, theta)
    ax.plot(o[:, 0], o[:, 1], style, color=colour, lw=3, alpha=alpha)
    for i in (0, 1):
        tip = j[i] + SIDE[i] * hand.l_l * l_all[i, 1]
        ax.plot(
            [o[i, 0], j[i, 0], tip[0]],
            [o[i, 1], j[i, 1], tip[1]],
            style,
            color=colour,
            lw=2,
            alpha=alpha,
            marker="o",
            ms=3,
        )
        L = hand.contact_lengths[1]
        if extension and L > hand.l_l:
            end = j[i] + SIDE[i] * L * l_all[i, 1]
            ax.plot([tip[0], end[0]], [tip[1], end[1]], ":", color=colour, lw=1, alpha=alpha)


def draw_object(ax, system: System, c, psi, style="-", colour=MODEL_COLOURS["analytic"], alpha=1.0):
    """The object's outline at pose (c, ψ)."""
    pts = system.obj.outline(256) @ rotation(psi).T + np.asarray(c)
    pts = np.vstack([pts, pts[:1]])
    ax.plot(pts[:, 0], pts[:, 1], style, color=colour, alpha=alpha)


def fig_paths(system: System, cols: dict, snapshot_times, title: str):
    """Fig. 2/3/5: hand and object at snapshots, the path of c, the contact points, and
    the orientation vector c → q (q on the boundary, initially at polar angle π/4)."""
    fig, ax = plt.subplots(figsize=(7.2, 6.0), layout="constrained")
    t = cols["t"]
    q_body = system.obj.mark()
    for k, ts in enumerate(snapshot_times):
        n = int(np.argmin(np.abs(t - ts)))
        a = 0.35 + 0.65 * k / max(1, len(snapshot_times) - 1)
        theta = np.array([cols["theta1"][n], cols["theta2"][n]])
        c = np.array([cols["cx"][n], cols["cy"][n]])
        draw_hand(ax, system, theta, alpha=a)
        draw_object(ax, system, c, cols["psi"][n], alpha=a)
        ax.annotate(
            f"{t[n]:.3g} s", c, fontsize=8, ha="center", bbox={"fc": "w", "ec": "none", "pad": 1}
        )
    ax.plot(cols["cx"], cols["cy"], "-", color=MODEL_COLOURS["analytic"], lw=1, label="path of c")
    step = max(1, len(t) // 60)
    ax.plot(cols["p1x"][::step], cols["p1y"][::step], ".", color="tab:red", ms=3, label="p₁")
    ax.plot(cols["p2x"][::step], cols["p2y"][::step], ".", color="tab:green", ms=3, label="p₂")
    for k, n in enumerate(range(0, len(t), max(1, len(t) // 12))):
        c = np.array([cols["cx"][n], cols["cy"][n]])
        q = c + rotation(cols["psi"][n]) @ q_body
        label = "c → q (orientation)" if k == 0 else None
        ax.plot([c[0], q[0]], [c[1], q[1]], "-", color="tab:purple", lw=0.8, label=label)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title)
    ax.legend(**OUTSIDE)
    ax.grid(alpha=0.3)
    return fig


def _mode_bands(ax, cols, label: str) -> None:
    """Each contact's mode over time as a colour strip (contact 1 lowest) on ``ax``;
    ``label``: whose modes they are."""
    t = np.asarray(cols["t"])
    for i in (0, 1):
        modes = np.asarray(cols[f"mode{i + 1}"]).astype(str)
        cut = np.flatnonzero(modes[1:] != modes[:-1]) + 1
        starts, ends = np.r_[0, cut], np.r_[cut, len(t) - 1]
        ax.broken_barh(
            [(t[s], t[e] - t[s]) for s, e in zip(starts, ends, strict=True)],
            (i + 0.1, 0.8),
            facecolors=[MODE_COLOURS.get(modes[s], "w") for s in starts],
        )
    ax.set_ylim(0, 2)
    ax.set_yticks([0.5, 1.5], ["contact 1", "contact 2"], fontsize=8)
    ax.set_ylabel(f"modes:\n{label}", fontsize=8)
    names = {"slide-": "slide−"}
    patches = [Patch(color=MODE_COLOURS[m], label=names.get(m, m)) for m in MODE_NAMES]
    ax.legend(handles=patches, ncol=2, **OUTSIDE | {"fontsize": 7})


def _plot_model(a, b, cols: dict, model: str, lw: float, both: bool) -> list[str]:
    """One model's θ, ψ (on ``a``) and τ (on ``b``); the names of its all-NaN series,
    which are not drawn."""
    missing = []
    for name, ax in (("theta1", a), ("theta2", a), ("psi", a), ("tau1", b), ("tau2", b)):
        y = np.asarray(cols[name], dtype=float)
        if not np.isfinite(y).any():
            missing.append(name)
            continue
        label = SYMBOL[name] + (f" {MODEL_LABELS[model]}" if both else "")
        ax.plot(cols["t"], y, STYLE[name], color=MODEL_COLOURS[model], lw=lw, label=label)
    return missing


def fig_timeseries(
    cols: dict, events: list, title: str, overlay: dict | None = None, model: str = "analytic"
):
    """Fig. 4/6: (a) θ_1, θ_2, ψ and (b) τ_1, τ_2 against time, events dotted, and
    ``cols``' contact modes as two colour strips below.  ``model``: whose run ``cols``
    is; ``overlay``: the other model's run, drawn thin on top.  A model's all-NaN τ (a
    kinematic drive) is not drawn and the τ panel says so."""
    fig, (a, b, m) = plt.subplots(
        3,
        1,
        figsize=(8.4, 6.6),
        sharex=True,
        height_ratios=(3, 2.2, 0.55),
        layout="constrained",
    )
    runs = [(cols, model, 1.8)]
    if overlay is not None:
        runs.append((overlay, "mujoco" if model == "analytic" else "analytic", 1.0))
    no_tau = [
        MODEL_LABELS[name]
        for c, name, lw in runs
        if {"tau1", "tau2"} <= set(_plot_model(a, b, c, name, lw, overlay is not None))
    ]
    if len(no_tau) == len(runs):
        b.text(0.5, 0.5, "τ: none (kinematic drive)", transform=b.transAxes, ha="center")
    for k, e in enumerate(events):
        for ax in (a, b, m):
            label = "analytic event" if k == 0 and ax is a else None
            ax.axvline(e["t"], color="0.5", lw=0.8, ls=":", label=label)
    _mode_bands(m, cols, MODEL_LABELS[model])
    tau_note = f"{no_tau[0]} τ: none\n(kinematic drive)" if 0 < len(no_tau) < len(runs) else None
    for ax in (a, b):
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(**OUTSIDE, title=tau_note if ax is b else None, title_fontsize=7)
    a.set_ylabel("θ, ψ (rad)")
    b.set_ylabel("τ (N m)")
    m.set_xlabel("t (s)")
    a.set_title(title)
    return fig


def clip_spikes(ax, t, series, unit: str, pct: float = 99.0) -> bool:
    """Robust y-limits for ``series`` drawn on ``ax``: where a short spike would flatten
    the rest (the full range more than 4× that of the central 2·``pct`` − 100 % of the
    samples), limit the axis to that central range with a margin and say, right of the
    panel, where the largest clipped value is.  NaN samples are ignored.  Whether it clipped."""
    v = np.concatenate([np.asarray(y, dtype=float) for y in series])
    tt = np.tile(np.asarray(t, dtype=float), len(series))
    ok = np.isfinite(v)
    if not ok.any():
        return False
    v, tt = v[ok], tt[ok]
    lo, hi = np.percentile(v, [100 - pct, pct])
    span = hi - lo
    if span <= 0 or v.max() - v.min() <= 4 * span:
        return False
    lo, hi = lo - 0.15 * span, hi + 0.15 * span
    ax.set_ylim(lo, hi)
    out = np.flatnonzero((v < lo) | (v > hi))
    n = out[np.argmax(np.abs(v[out]))]
    ax.text(  # in the margin below the legend: it covers no data
        1.01,
        0.0,
        f"clipped to the central\n{2 * pct - 100:g} %: max {v[n]:.3g} {unit}\nat t = {tt[n]:.3f} s",
        transform=ax.transAxes,
        va="bottom",
        fontsize=7,
        bbox={"fc": "w", "ec": "0.6", "pad": 2},
    )
    return True
