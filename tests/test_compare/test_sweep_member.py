"""A sweep member's run (compare/analyse/sweep.py): a row per member, every column of
the table's schema filled, a failing member a row with its status and message."""

from __future__ import annotations

import math

import numpy as np
import pytest

from compare.analyse import sweep as runs
from compare.run import sweep_spec


def test_members_become_rows_and_an_infeasible_one_a_row_with_its_reason():
    """Two short paper-disk comparisons (50 ms) and one whose start no finger reaches:
    three rows with every column; the reachable ones ran and agree at the goal to what
    the models do over 50 ms; the other says why it did not run."""
    spec = sweep_spec.from_data(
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
    ok, bad = rows[:2], rows[2]
    for r in ok:
        assert r["status"] == "ok" and r["analytic_status"] == "finished", r["message"]
        assert r["mujoco_status"] == "finished"
        assert 0.0 < r["goal_c_analytic"] < 0.1 and math.isfinite(r["goal_c_mujoco"])
        assert 0.0 <= r["mode_agreement_1"] <= 1.0
    assert ok[0]["goal_c_analytic"] != ok[1]["goal_c_analytic"]  # the start was swept
    assert bad["status"] == "infeasible" and "InverseKinematicsError" in bad["message"]
    assert math.isnan(bad["goal_c_analytic"]) and bad["analytic_status"] == ""


def _short_spec(n: int = 4):
    """n short (50 ms) paper-disk comparisons from different starts."""
    starts = [[-0.02, -0.13 + 0.002 * k] for k in range(n)]
    return sweep_spec.from_data(
        {
            "base": "paper-disk",
            "axes": {"task.duration": {"list": [0.05]}, "task.c0": {"list": starts}},
        }
    )


def _same(a: dict, b: dict) -> None:
    """Two tables equal in every column but the wall times (measurements of the machine)."""
    import numpy as np

    assert set(a) == set(b)
    for k in a:
        if k not in runs.MEASURED:
            np.testing.assert_array_equal(a[k], b[k], err_msg=k)


def test_a_resumed_sweep_runs_only_the_missing_members_and_gives_the_same_table(tmp_path):
    spec = _short_spec()
    full = runs.sweep(spec, tmp_path / "a", workers=1)
    assert list(full["index"]) == [0, 1, 2, 3] and set(full["status"]) == {"ok"}
    members = sorted((tmp_path / "a" / "members").iterdir())
    for path in members[:2]:
        path.unlink()
    seen = []
    again = runs.sweep(spec, tmp_path / "a", workers=1, progress=lambda d, n, what: seen.append(d))
    assert seen == [3, 4]  # resumed with 2 done, ran the 2 missing
    _same(full, again)
    from compare.io import read_parquet

    cols, meta = read_parquet(tmp_path / "a" / "sweep.parquet")
    _same(full, cols)
    assert meta["twofinger.sweep"]["units"]["goal_c_mujoco"] == "m"
    for k in runs.ROW:  # numbers stay numbers through the row files, NaN (no onset) too
        assert (cols[k].dtype.kind in "if") == (k not in runs._TEXT), (k, cols[k].dtype)
    assert np.isnan(cols["onset_t"]).all()  # paper-disk agrees over 50 ms: no onset


def test_a_killed_sweep_rerun_gives_the_uninterrupted_table(tmp_path):
    """SIGKILL once the first member's row is on disk, then the same sweep again: the
    table of an uninterrupted run, each member once."""
    import os
    import signal
    import subprocess
    import sys
    import time

    spec = _short_spec()
    whole = runs.sweep(spec, tmp_path / "whole", workers=1)
    out = tmp_path / "killed"
    code = (
        "import sys; from compare.analyse import sweep as runs; "
        "sys.path.insert(0, sys.argv[2]); from test_sweep_member import _short_spec; "
        "runs.sweep(_short_spec(), sys.argv[1], workers=1)"
    )
    here = os.path.dirname(__file__)
    proc = subprocess.Popen([sys.executable, "-c", code, str(out), here])
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not list((out / "members").glob("*.json")):
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    finished = len(list((out / "members").glob("*.json")))
    assert 1 <= finished < 4, finished  # killed half-way
    assert not (out / "sweep.parquet").exists()
    _same(whole, runs.sweep(spec, out, workers=1))
    assert len(list((out / "members").glob("*.json"))) == 4


@pytest.mark.slow  # a spawn pool, ~3 s
def test_the_pool_gives_the_table_of_one_process(tmp_path):
    spec = _short_spec()
    one = runs.sweep(spec, tmp_path / "one", workers=1)
    _same(one, runs.sweep(spec, tmp_path / "two", workers=2))


@pytest.mark.slow  # starts a Dask cluster, ~6 s
def test_a_local_dask_cluster_gives_the_table_of_the_pool(tmp_path):
    """The same spec on a local Dask cluster of 2 worker processes (``--cluster``'s
    path, by the scheduler's address) and on the local pool: the same table."""
    from distributed import LocalCluster

    spec = _short_spec()
    pool = runs.sweep(spec, tmp_path / "pool", workers=2)
    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0"
    ) as cluster:
        on_cluster = runs.sweep(spec, tmp_path / "cluster", cluster=cluster.scheduler_address)
    _same(pool, on_cluster)


def test_an_unreachable_cluster_is_a_parameter_error(tmp_path, monkeypatch):
    """No scheduler at the address: a ParameterError naming it (exit 2 in the CLI),
    not a traceback; nothing written but the folder."""
    from analytic.errors import ParameterError

    monkeypatch.setattr(runs, "CLUSTER_TIMEOUT", 1.0)
    with pytest.raises(ParameterError, match=r"tcp://127\.0\.0\.1:9.*no Dask scheduler"):
        runs.sweep(_short_spec(), tmp_path / "x", cluster="tcp://127.0.0.1:9")
    assert not list((tmp_path / "x" / "members").iterdir())


def test_the_sweep_command_writes_the_table_and_resumes(tmp_path):
    """`twofinger sweep SPEC --out DIR --workers 1` twice: the table, then a resume with
    every member already done (nothing run again, the same table)."""
    from compare import cli
    from compare.io import read_parquet

    spec = tmp_path / "s.toml"
    spec.write_text(
        'base = "paper-disk"\n[axes]\n"task.duration" = { list = [0.05] }\n'
        '"physics.mu" = { list = [0.2, 0.3] }\n'
    )
    args = ["sweep", str(spec), "--out", str(tmp_path / "o"), "--workers", "1"]
    assert cli.main(args) == 0
    first, _ = read_parquet(tmp_path / "o" / "sweep.parquet")
    assert list(first["value:physics.mu"]) == [0.2, 0.3] and set(first["status"]) == {"ok"}
    stamps = sorted(p.stat().st_mtime_ns for p in (tmp_path / "o" / "members").iterdir())
    assert cli.main(args) == 0
    again = sorted(p.stat().st_mtime_ns for p in (tmp_path / "o" / "members").iterdir())
    assert again == stamps  # no member ran twice
    _same(first, read_parquet(tmp_path / "o" / "sweep.parquet")[0])


def test_a_bad_sweep_spec_exits_2_naming_the_field(tmp_path, capsys):
    from compare import cli
    from compare.cli import process

    spec = tmp_path / "s.toml"
    spec.write_text('base = "paper-disk"\n[axes]\n"physics.mu" = { list = [50.0] }\n')
    assert cli.main(["sweep", str(spec), "--out", str(tmp_path / "o")]) == process.EXIT_BAD_INPUT
    assert "physics.mu" in capsys.readouterr().err


def test_a_member_that_hits_a_bug_is_a_row_not_a_crash(monkeypatch):
    """An unexpected exception in one member's comparison (a bug) becomes that member's
    row with status "error" and the exception, and the sweep goes on."""

    def broken(scn, mode, **options):
        raise RuntimeError("boom")

    monkeypatch.setattr(runs, "compare", broken)
    spec = _short_spec(2)
    rows = [runs.run_member(spec, m) for m in spec.members()]
    assert [r["status"] for r in rows] == ["error", "error"]
    assert rows[0]["message"] == "RuntimeError: boom"


def test_a_finished_member_says_its_values_and_its_result():
    """The sweep's progress line names the member's swept values, its status, each
    model's goal error and its first onset (not just ``member 0: ok``)."""
    from compare.analyse.sweep import member_line

    row = {
        "index": 3,
        "mode": "closed-loop",
        "status": "ok",
        "value:physics.mu": 0.25,
        "value:task.c0": "[0.0, -0.13]",
        "goal_psi_analytic": -0.0314,
        "goal_psi_mujoco": float("nan"),
        "onset_t": 0.186,
        "onset_signal": "psi",
    }
    line = member_line(row)
    assert line.startswith("member 3 (physics.mu = 0.25, task.c0 = [0.0, -0.13], closed-loop): ok")
    assert "ψ − ψ_d analytic -31.4 mrad" in line and "mujoco" not in line.split("ψ")[1][:40]
    assert line.endswith("first onset psi at 0.186 s")
    quiet = member_line(row | {"onset_t": float("nan"), "goal_psi_mujoco": -0.03})
    assert "mujoco -30 mrad" in quiet and quiet.endswith("no onset")
