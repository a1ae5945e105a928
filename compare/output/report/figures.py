"""The report's figures: a comparison's errors and contact modes (the series figure
is :func:`compare.output.plots.fig_timeseries`), and a convergence study's
speed–accuracy and rate figure; each saved as a PNG (:func:`_save`)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import matplotlib.ticker
import numpy as np

from compare import io, schema
from compare.analyse.divergence import error_series
from compare.output import plots
from compare.run.modes import MODES
from compare.schema import MODE_CODE, MODE_NAMES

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
    from mujoco_model.contacts import smooth_modes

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
