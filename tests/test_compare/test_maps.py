"""Sweep maps (compare/analyse/maps.py, compare/output/map_figures.py): members on their
cells, each member's outcome by the stated rule, the early errors in tolerances, the
[map] table's checks, and the figure, paragraph and recording written from a table
whose numbers are set here (so every class and value is known in advance)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from analytic.errors import ParameterError
from compare.analyse import maps
from compare.run import sweep_spec

SIZE = 0.03  # m: paper-disk's


def _table(rows: list[dict]) -> dict:
    """A sweep table of ``rows`` (x, y, status, goal errors, …; the rest NaN)."""
    keys = ["status", "message", "mode", "goal_ik", "object_size", "early_c_max", "early_psi_max"]
    keys += ["early_target_ratio", "mujoco_wall_s", "timestep"]
    keys += [f"goal_{k}_{m}" for k in ("c", "psi") for m in ("analytic", "mujoco")]
    out = {k: [] for k in [*keys, "value:task.kp", "value:task.kv"]}
    for r in rows:
        out["value:task.kp"].append(r["x"])
        out["value:task.kv"].append(r["y"])
        for k in keys:
            default = {"status": "ok", "mode": "closed-loop", "message": ""}.get(k, math.nan)
            default = 1.0 if k == "goal_ik" else SIZE if k == "object_size" else default
            out[k].append(r.get(k, default))
    return {k: np.array(v) for k, v in out.items()}


REACH = {"goal_c_analytic": 0.001, "goal_psi_analytic": 0.01}
MISS_C = {"goal_c_mujoco": 0.1 * SIZE * 1.01, "goal_psi_mujoco": 0.01}  # just outside c
HIT = {"goal_c_mujoco": 0.1 * SIZE * 0.99, "goal_psi_mujoco": -0.049}  # just inside both

CASES = [  # (row, outcome): one of each class
    (dict(REACH, **HIT), "both reach"),
    (dict(REACH, **MISS_C), "analytic only"),
    (dict(goal_c_analytic=0.001, goal_psi_analytic=0.051, **HIT), "MuJoCo only"),
    (dict(goal_c_analytic=0.01, goal_psi_analytic=0.0, **MISS_C), "neither reaches"),
    (dict(REACH, status="mujoco-failed"), "MuJoCo failed"),
    ({"status": "analytic-failed"}, "analytic failed"),
    ({"status": "infeasible", "message": "InitialModeError: no modes"}, "no start"),
    (
        {"status": "infeasible", "goal_ik": 0.0, "message": "InverseKinematicsError: x"},
        "no IK at goal",
    ),
]


def test_each_member_gets_its_outcome_by_the_success_rule():
    """The boundaries of SUCCESS (0.1 object sizes, 0.05 rad) on both sides, a failed
    or infeasible run, and no IK at the goal (which overrides the rest)."""
    rows = [dict(r, x=float(i), y=0.0) for i, (r, _) in enumerate(CASES)]
    got = [maps.OUTCOMES[k] for k in maps.outcomes(_table(rows))]
    assert got == [name for _, name in CASES]


def test_each_model_gets_its_own_outcome_on_the_panels():
    """Per model: c_d and ψ_d reached, c_d only (ψ off by more than 0.05 rad), c_d
    missed, a failed run (its goal error unknown), and the start and goal classes."""
    rows = [dict(r, x=float(i), y=0.0) for i, (r, _) in enumerate(CASES)]
    table = _table(rows)
    got = {
        m: [maps.MODEL_OUTCOMES[k] for k in maps.model_outcomes(table, m)]
        for m in ("analytic", "mujoco")
    }
    assert got["analytic"] == [
        "reaches c_d and ψ_d",
        "reaches c_d and ψ_d",
        "reaches c_d, not ψ_d",
        "misses c_d",
        "reaches c_d and ψ_d",
        "failed",
        "no start",
        "no IK at goal",
    ]
    assert got["mujoco"] == [
        "reaches c_d and ψ_d",
        "misses c_d",
        "reaches c_d and ψ_d",
        "misses c_d",
        "failed",
        "failed",
        "no start",
        "no IK at goal",
    ]


def test_a_grid_puts_each_member_on_its_cell_and_refuses_two_on_one():
    rows = [{"x": x, "y": y, "early_c_max": 10 * x + y} for x in (4.0, 1.0) for y in (2.0, 3.0)]
    table = _table(rows)
    g = maps.grid(table, "task.kp", "task.kv", table["early_c_max"])
    np.testing.assert_array_equal(g.x, [1.0, 4.0])
    np.testing.assert_array_equal(g.y, [2.0, 3.0])
    np.testing.assert_array_equal(g.z, [[12.0, 42.0], [13.0, 43.0]])  # z[y, x]
    np.testing.assert_array_equal(g.rows, [[2, 0], [3, 1]])
    with pytest.raises(ValueError, match="members 0 and 1 share a cell"):
        dup = _table([{"x": 1.0, "y": 2.0}, {"x": 1.0, "y": 2.0}])
        maps.grid(dup, "task.kp", "task.kv", np.zeros(2))


def test_agreement_is_in_units_of_the_divergence_tolerances():
    """|Δc| in object sizes over c's tolerance (0.01 sizes), |Δψ| over ψ's (0.01 rad)."""
    table = _table([{"x": 1.0, "y": 1.0, "early_c_max": 0.5 * 0.01 * SIZE, "early_psi_max": 0.02}])
    got = maps.agreement(table)
    assert got["c"][0] == pytest.approx(0.5) and got["psi"][0] == pytest.approx(2.0)


@pytest.mark.parametrize(
    ("chart", "match"),
    [
        ({"kind": "heat", "x": "task.kp", "y": "task.kv"}, r"\[map\]\.kind must be one of"),
        ({"kind": "agreement", "x": "task.kp"}, r"\[map\] needs exactly the keys kind, x, y"),
        ({"kind": "agreement", "x": "task.kp", "y": "physics.mu"}, r"\[map\]\.y must be a swept"),
        ({"kind": "agreement", "x": "task.kp", "y": "task.kp"}, "two different fields"),
        ({"kind": "agreement", "x": "task.kp", "y": "task.cd"}, r"\[map\]\.y must be a swept"),
        ({"kind": "agreement", "x": "task.kp", "y": "task.kv"}, "task.psid would put several"),
    ],
)
def test_a_bad_map_table_names_the_key(chart, match):
    """Checked when the spec loads, not after its run: a map needs its cells to hold
    one member each (one mode, one value of every other swept field)."""
    axes = {"task.kp": {"list": [16.0, 36.0]}, "task.cd": {"list": [[0.02, -0.1]]}}
    if "psid" in match:  # a third field with two values
        axes |= {"task.kv": {"list": [12.0]}, "task.psid": {"list": [-0.1, -0.2]}}
    with pytest.raises(ParameterError, match=match):
        sweep_spec.from_data(
            {"base": "paper-disk", "modes": ["closed-loop"], "axes": axes, "map": chart}
        )
    if "psid" in match:  # and two modes
        axes["task.psid"] = {"list": [-0.1]}
        spec = {"base": "paper-disk", "modes": ["closed-loop", "replay"], "axes": axes}
        with pytest.raises(ParameterError, match="a map is of one mode, the spec has 2"):
            sweep_spec.from_data(spec | {"map": chart})


@pytest.mark.parametrize("kind", list(sweep_spec.MAP_KINDS))
def test_every_kind_of_map_writes_its_figure_paragraph_and_recording(kind, tmp_path):
    """From a 3 × 2 table with one member of each class: a PNG, a paragraph with the
    table's numbers, and an .rrd holding the figure, one point per member and the
    paragraph."""
    from rerun.chunk import RrdReader

    from compare.output.map_figures import write_map

    rows = [
        dict(r, x=x, y=y)
        for (r, _), (x, y) in zip(
            CASES, [(x, y) for x in (4.0, 16.0, 64.0) for y in (2.0, 8.0)], strict=False
        )
    ]
    for r in rows:
        r.setdefault("early_c_max", 0.002 * SIZE * r["x"])
        r.setdefault("early_psi_max", 0.001 * r["y"])
        r.setdefault("early_target_ratio", 0.05 * r["x"])  # ≤ 1 but at x = 64
        r.setdefault("mujoco_wall_s", 0.1 * r["y"])
        r.setdefault("timestep", 1e-4)
    table = _table(rows)
    spec = sweep_spec.from_data(
        {
            "base": "paper-disk",
            "modes": ["closed-loop"],
            "axes": {"task.kp": {"list": [4.0, 16.0, 64.0]}, "task.kv": {"list": [2.0, 8.0]}},
            "map": {"kind": kind, "x": "task.kp", "y": "task.kv"},
        }
    )
    out = write_map(spec, table, tmp_path, "m")
    assert out["png"].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "6 members over task.kp from 4 to 64 (3 values) × task.kv from 2 to 8" in out["text"]
    assert "(closed-loop: 1 analytic-failed, 1 mujoco-failed, 4 ok)" in out["text"]
    if kind in ("gain-success", "reachable-goal"):
        assert "Together: 1 both reach, 1 analytic only, 1 MuJoCo only, 1 neither" in out["text"]
        assert "analytic: 3 reaches c_d and ψ_d, 1 reaches c_d, not ψ_d," in out["text"]
    elif kind == "agreement":  # |Δc| = 0.2 x tolerances (0.8 at x = 4), |Δψ| = 0.1 y
        assert "in 2 of 6 members that ran" in out["text"]
        assert "largest |Δψ| is 0.8 tolerances, at task.kp = 4, task.kv = 8" in out["text"]
    elif kind == "targets":  # the worst target 0.05 x: met at x = 4, 16, not at 64
        assert "4 of 6 members that ran meet every early target" in out["text"]
        assert "The worst is 3.2 × its target, at task.kp = 64" in out["text"]
        assert "Timesteps chosen (0.0001 s: 6)" in out["text"]
    reader = RrdReader(str(out["rrd"]))
    for entity in ("/map/figure", "/map/members", "/map/what", "/info/sweep"):
        assert list(reader.stream().filter(content=entity)), entity
    (points,) = [c.to_record_batch() for c in reader.stream().filter(content="/map/members")]
    positions = [n for n in points.schema.names if n.endswith("positions")]
    assert len(points.column(positions[0]).to_pylist()[0]) == 6
