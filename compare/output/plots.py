"""Static matplotlib figures of runs (the paper's Fig. 2–6 style).  Pure: each function
returns a Figure; callers save it."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")  # files only; no display on these machines

import matplotlib.pyplot as plt
import numpy as np

from analytic.geometry import rotation
from analytic.kinematics import SIDE, finger_joint, link_frames, palm_joints
from analytic.system import System

MODE_COLOURS = {"stick": "tab:orange", "slide+": "tab:blue", "slide-": "tab:cyan", "none": "0.8"}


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


def draw_object(ax, system: System, c, psi, style="-", colour="tab:blue", alpha=1.0):
    """The object's outline at pose (c, ψ)."""
    pts = system.obj.outline(256) @ rotation(psi).T + np.asarray(c)
    pts = np.vstack([pts, pts[:1]])
    ax.plot(pts[:, 0], pts[:, 1], style, color=colour, alpha=alpha)


def fig_paths(system: System, cols: dict, snapshot_times, title: str):
    """Fig. 2/3/5: hand and object at snapshots, the path of c, the contact points, and
    the orientation vector c → q (q on the boundary, initially at polar angle π/4)."""
    fig, ax = plt.subplots(figsize=(6.4, 6.0))
    t = cols["t"]
    q_body = np.array([np.cos(np.pi / 4), np.sin(np.pi / 4)]) * system.obj.size
    for k, ts in enumerate(snapshot_times):
        n = int(np.argmin(np.abs(t - ts)))
        a = 0.35 + 0.65 * k / max(1, len(snapshot_times) - 1)
        theta = np.array([cols["theta1"][n], cols["theta2"][n]])
        c = np.array([cols["cx"][n], cols["cy"][n]])
        draw_hand(ax, system, theta, alpha=a)
        draw_object(ax, system, c, cols["psi"][n], alpha=a)
        ax.annotate(f"{t[n]:.3g} s", c, fontsize=8, ha="center")
    ax.plot(cols["cx"], cols["cy"], "-", color="tab:blue", lw=1, label="c")
    step = max(1, len(t) // 60)
    ax.plot(cols["p1x"][::step], cols["p1y"][::step], ".", color="tab:red", ms=3, label="p₁")
    ax.plot(cols["p2x"][::step], cols["p2y"][::step], ".", color="tab:green", ms=3, label="p₂")
    for n in range(0, len(t), max(1, len(t) // 12)):
        c = np.array([cols["cx"][n], cols["cy"][n]])
        q = c + rotation(cols["psi"][n]) @ q_body
        ax.plot([c[0], q[0]], [c[1], q[1]], "-", color="tab:purple", lw=0.8)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title)
    ax.legend(loc="upper right", fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def _mode_bands(ax, cols, events):
    t = cols["t"]
    for e in events:
        ax.axvline(e["t"], color="0.5", lw=0.8, ls="--")
    for i, (lo, hi) in enumerate(((0.0, 0.04), (0.04, 0.08))):
        modes = cols[f"mode{i + 1}"]
        start = 0
        for n in range(1, len(t) + 1):
            if n == len(t) or modes[n] != modes[start]:
                ax.axvspan(
                    t[start],
                    t[min(n, len(t) - 1)],
                    ymin=lo,
                    ymax=hi,
                    color=MODE_COLOURS.get(str(modes[start]), "0.5"),
                    lw=0,
                )
                start = n


def fig_timeseries(cols: dict, events: list, title: str, overlay: dict | None = None):
    """Fig. 4/6: (a) θ_1, θ_2, ψ and (b) τ_1, τ_2 against time, events dashed, and the
    contact modes as two colour bands (contact 1 lowest) — orange stick, blue slide+,
    cyan slide−.  ``overlay``: another run's columns drawn thin (e.g. a variant)."""
    fig, (a, b) = plt.subplots(2, 1, figsize=(6.4, 6.4), sharex=True)
    t = cols["t"]
    a.plot(t, cols["theta1"], label="θ₁")
    a.plot(t, cols["theta2"], label="θ₂")
    a.plot(t, cols["psi"], label="ψ")
    b.plot(t, cols["tau1"], label="τ₁")
    b.plot(t, cols["tau2"], label="τ₂")
    if overlay is not None:
        ot = overlay["t"]
        for name, ax in (("theta1", a), ("theta2", a), ("psi", a), ("tau1", b), ("tau2", b)):
            ax.plot(ot, overlay[name], color="0.3", lw=0.7, ls=":")
    from matplotlib.patches import Patch

    for ax in (a, b):
        _mode_bands(ax, cols, events)
        ax.grid(alpha=0.3)
        handles, _ = ax.get_legend_handles_labels()
        bands = [Patch(color=c, label=m) for m, c in MODE_COLOURS.items() if m != "none"]
        ax.legend(handles=handles + bands, fontsize=7, loc="best", ncol=2)
    a.set_ylabel("rad")
    b.set_ylabel("N m")
    b.set_xlabel("t (s)")
    a.set_title(title)
    fig.tight_layout()
    return fig
