"""What every part of a recording shares: the models and signals it draws, in their
views' order and places, their display names, the colour key, and readings of the
summary (its divergence signals, the pre-load note, JSON text)."""

from __future__ import annotations

import json
import re

import numpy as np

from compare import io
from compare.output import style
from compare.run.engines import ENGINES

MODELS = ("analytic", "mujoco")  # the default: a MuJoCo comparison
#: The views of both models' signals, in their tab order: (title, columns).
SERIES_VIEWS = (
    ("ψ", ("psi",)),
    ("θ", ("theta1", "theta2")),
    ("c", ("cx", "cy")),
    ("normal force f_m", ("f1m", "f2m")),
    ("tangential force f_l", ("f1l", "f2l")),
    ("slip", ("slip1", "slip2")),
    ("τ", ("tau1", "tau2")),
)
SERIES = tuple(col for _, cols in SERIES_VIEWS for col in cols if not col.startswith("tau"))
#: Each model's physics residuals, a view each: (title, columns).
_ENGINE_RESIDUALS = tuple(
    (name.replace("_", " "), (f"{name}1", f"{name}2"))
    for name in ("penetration", "cone_violation", "force_at_distance", "coupling")
)
RESIDUAL_VIEWS = {
    "analytic": (("energy residual", ("energy_residual",)),),
    **dict.fromkeys(ENGINES, _ENGINE_RESIDUALS),  # every engine's table has these
}
RESIDUALS = {m: tuple(c for _, cols in v for c in cols) for m, v in RESIDUAL_VIEWS.items()}
#: A column's place in its view (1 or 2): the second is drawn in the lighter shade —
#: finger / contact 2, or c_y beside c_x.
_PLACE = {
    col: k
    for _, cols in (*SERIES_VIEWS, *(v for views in RESIDUAL_VIEWS.values() for v in views))
    for k, col in enumerate(cols, start=1)
}


_SYMBOLS = {"theta": "θ", "psi": "ψ", "tau": "τ"}


def _contact_of(name: str) -> int | None:
    """The contact (or finger) number in a signal name, None for ψ, c."""
    digits = re.findall(r"\d", name)
    return int(digits[0]) if digits else None


def _symbol(name: str) -> str:
    """A column's display name: theta1 → θ1, psi → ψ, f1m stays."""
    for word, sym in _SYMBOLS.items():
        name = name.replace(word, sym)
    return name


def _colour_key(models) -> str:
    """ "analytic blue, MuJoCo orange, Drake magenta" for the models drawn."""
    return ", ".join(f"{style.MODEL_LABELS[m]} {style.MODEL_COLOUR_NAMES[m]}" for m in models)


def _signals(summary: dict) -> dict:
    """The first engine's divergence signals of a summary ({} without a comparison)."""
    return (summary.get("divergence") or {}).get("signals") or {}


def _preload_note(summary: dict, engine: str) -> str:
    """The c error view's note: its value at t = 0 is the engine's deliberate pre-load
    offset, not a divergence."""
    start = (summary.get(engine) or {}).get("start") or {}
    offset = start.get("offset_m")
    if offset is None:
        return ""
    return (
        f"; the start's {style.length(float(np.hypot(*offset)))} is the deliberate "
        "pre-load offset (the contact depth the analytic forces need)"
    )


def _json(obj) -> str:
    """``obj`` as indented JSON text."""
    return json.dumps(io.to_jsonable(obj), indent=2)
