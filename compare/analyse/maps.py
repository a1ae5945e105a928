"""What a sweep's table says over two of its axes (issue 15; paper §VIII): the four
kinds of map, as arrays (no plotting here: compare/output/map_figures.py draws them).

- ``gain-success``: over K_p × K_v, does each model reach the goal (c_d, ψ_d) within
  :data:`SUCCESS` at the run's end?
- ``reachable-goal``: over c_d, can the fingers hold the object there (inverse
  kinematics), does the run start (a consistent initial mode), and which model
  reaches it?
- ``robustness``: over two plant perturbations (e.g. torque delay × μ mismatch), the
  closed-loop goal error in MuJoCo beside the analytic model's prediction (the
  unperturbed run).
- ``agreement``: over μ × pose, the largest |Δc| and |Δψ| before the first analytic
  mode change against the divergence tolerances (:data:`compare.schema.SIGNAL`).
- ``targets``: over any two fields (the agreement atlas: force scale × μ), the worst of
  the early window's targets (:data:`compare.analyse.early.EARLY_TARGETS`) as
  measured over allowed, beside what the member cost in MuJoCo wall time.

A map names its kind and the two swept fields it is drawn over (the spec's ``[map]``
table); every other swept field must have one value (or the map's cells would mix
members).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from compare.schema import SIGNAL

#: A run *reaches* its goal when, at its end, ‖c − c_d‖ ≤ ``c`` object sizes and
#: |ψ − ψ_d| ≤ ``psi`` rad: a tenth of the object and ~3°, what a pick-and-place asks of
#: a grasp (paper-disk's analytic run ends 1.24 mm = 0.04 sizes and 0.031 rad away).
SUCCESS = {"c": 0.1, "psi": 0.05}

#: The outcome of a member on the gain and reachability maps, in the legend's order.
OUTCOMES = (
    "both reach",
    "analytic only",
    "MuJoCo only",
    "neither reaches",
    "MuJoCo failed",
    "analytic failed",
    "no start",  # infeasible: no IK at the start, or no consistent initial mode
    "no IK at goal",
)


@dataclasses.dataclass(frozen=True)
class Grid:
    """A table column over two swept fields: ``x`` (nx,), ``y`` (ny,) the values,
    ``z`` (ny, nx) the column (NaN where no member), ``rows`` (ny, nx) the member
    indices (−1 where none)."""

    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    rows: np.ndarray


def axis_values(table: dict, field: str) -> np.ndarray:
    """The swept values of ``field`` per member (a vector value decoded from its JSON
    text: not a map axis)."""
    col = table[f"value:{field}"]
    if col.dtype.kind not in "if":
        raise ValueError(f"map axis {field!r}: its values are not numbers ({col[0]!r})")
    return np.asarray(col, dtype=float)


def grid(table: dict, x: str, y: str, values) -> Grid:
    """``values`` (one per member) on the grid of the swept fields ``x`` × ``y``.

    Raises:
        ValueError: two members on one cell (another swept field varies too).
    """
    xv, yv = axis_values(table, x), axis_values(table, y)
    xs, ys = np.unique(xv), np.unique(yv)
    z = np.full((len(ys), len(xs)), np.nan)
    rows = np.full(z.shape, -1)
    ix, iy = np.searchsorted(xs, xv), np.searchsorted(ys, yv)
    for r, (i, j) in enumerate(zip(ix, iy, strict=True)):
        if rows[j, i] >= 0:
            raise ValueError(
                f"map over {x} × {y}: members {rows[j, i]} and {r} share a cell "
                "(sweep one value of every other field)"
            )
        rows[j, i], z[j, i] = r, values[r]
    return Grid(xs, ys, z, rows)


def reached(table: dict, model: str) -> np.ndarray:
    """Per member: the model's run ended within :data:`SUCCESS` of the goal."""
    c = np.asarray(table[f"goal_c_{model}"], dtype=float)
    psi = np.asarray(table[f"goal_psi_{model}"], dtype=float)
    size = np.asarray(table["object_size"], dtype=float)
    with np.errstate(invalid="ignore"):
        return (c <= SUCCESS["c"] * size) & (np.abs(psi) <= SUCCESS["psi"])


def outcomes(table: dict) -> np.ndarray:
    """Per member, its index in :data:`OUTCOMES`."""
    status = np.asarray(table["status"])
    a, m = reached(table, "analytic"), reached(table, "mujoco")
    out = np.select(
        [a & m, a & ~m, ~a & m],
        [
            OUTCOMES.index("both reach"),
            OUTCOMES.index("analytic only"),
            OUTCOMES.index("MuJoCo only"),
        ],
        OUTCOMES.index("neither reaches"),
    )
    out = np.where(status == "mujoco-failed", OUTCOMES.index("MuJoCo failed"), out)
    out = np.where(status == "analytic-failed", OUTCOMES.index("analytic failed"), out)
    out = np.where(status == "infeasible", OUTCOMES.index("no start"), out)
    ik = np.asarray(table["goal_ik"], dtype=float)
    return np.where(ik == 0.0, OUTCOMES.index("no IK at goal"), out)


#: The outcome of one model's run on the gain and reachability maps' panels.
MODEL_OUTCOMES = (
    "reaches c_d and ψ_d",
    "reaches c_d, not ψ_d",
    "misses c_d",
    "failed",
    "no start",
    "no IK at goal",
)


def model_outcomes(table: dict, model: str) -> np.ndarray:
    """Per member, the index in :data:`MODEL_OUTCOMES` of ``model``'s run."""
    c = np.asarray(table[f"goal_c_{model}"], dtype=float)
    size = np.asarray(table["object_size"], dtype=float)
    with np.errstate(invalid="ignore"):
        c_ok = c <= SUCCESS["c"] * size
    out = np.select([reached(table, model), c_ok], [0, 1], MODEL_OUTCOMES.index("misses c_d"))
    status = np.asarray(table["status"])
    failed = (status == f"{model}-failed") | (status == "analytic-failed") | ~np.isfinite(c)
    out = np.where(failed, MODEL_OUTCOMES.index("failed"), out)
    out = np.where(status == "infeasible", MODEL_OUTCOMES.index("no start"), out)
    ik = np.asarray(table["goal_ik"], dtype=float)
    return np.where(ik == 0.0, MODEL_OUTCOMES.index("no IK at goal"), out)


def agreement(table: dict) -> dict[str, np.ndarray]:
    """Per member, the early errors in units of their divergence tolerance: |Δc| (in
    object sizes) / c's, |Δψ| / ψ's; NaN where the member did not run."""
    size = np.asarray(table["object_size"], dtype=float)
    c = np.asarray(table["early_c_max"], dtype=float) / size / SIGNAL["c"].tolerance
    psi = np.asarray(table["early_psi_max"], dtype=float) / SIGNAL["psi"].tolerance
    return {"c": c, "psi": psi}


def counts(values, names) -> dict[str, int]:
    """How many members fall in each named class (``values`` indices into ``names``)."""
    v = np.asarray(values)
    return {n: int(np.sum(v == i)) for i, n in enumerate(names) if np.any(v == i)}


def describe_axis(field: str, values) -> str:
    """A field's swept range for a sentence: "physics.mu from 0.05 to 1"."""
    v = np.asarray(values, dtype=float)
    return f"{field} from {v.min():.3g} to {v.max():.3g} ({len(np.unique(v))} values)"
