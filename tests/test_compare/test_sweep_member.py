"""A sweep member's run (compare/analyse/sweep.py): a row per member, every column of
the table's schema filled, a failing member a row with its status and message."""

from __future__ import annotations

import math

from compare.analyse import sweep as runs
from compare.run import sweep


def test_members_become_rows_and_an_infeasible_one_a_row_with_its_reason():
    """Two short paper-disk comparisons (50 ms) and one whose start no finger reaches:
    three rows with every column; the reachable ones ran and agree at the goal to what
    the models do over 50 ms; the other says why it did not run."""
    spec = sweep.from_data(
        {
            "base": "paper-disk",
            "axes": {
                "task.duration": {"list": [0.05]},
                "task.c0": {"list": [[-0.02, -0.13], [-0.02, -0.12], [0.0, -0.5]]},
            },
        }
    )
    rows = [runs.run_member(spec, m) for m in spec.members()]
    assert [r["index"] for r in rows] == [0, 1, 2]
    for r in rows:
        assert set(runs.ROW) <= set(r) and {"value:task.duration", "value:task.c0"} <= set(r)
        assert r["wall_s"] > 0.0
    ok, bad = rows[:2], rows[2]
    for r in ok:
        assert r["status"] == "ok" and r["analytic_status"] == "finished", r["message"]
        assert r["mujoco_status"] == "finished"
        assert 0.0 < r["goal_c_analytic"] < 0.1 and math.isfinite(r["goal_c_mujoco"])
        assert 0.0 <= r["mode_agreement_1"] <= 1.0
    assert ok[0]["goal_c_analytic"] != ok[1]["goal_c_analytic"]  # the start was swept
    assert bad["status"] == "infeasible" and "InverseKinematicsError" in bad["message"]
    assert math.isnan(bad["goal_c_analytic"]) and bad["analytic_status"] == ""
