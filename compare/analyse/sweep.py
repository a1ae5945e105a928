"""A sweep's runs (issue 15): one comparison per member of a spec
(:mod:`compare.run.sweep_spec`), its summary flattened into one row of the sweep table, on
a local process pool.  A member that cannot run or fails is a row with its status and
message, never an exception out of the sweep.

Where: a local spawn pool (the default), or an existing Dask distributed cluster
(``cluster=`` a scheduler's address), chosen over Ray by measuring both here
(README, "Sweeps").

Resumable: each finished member's row is written, atomically, to
``OUT/members/<id>.json`` as it arrives; a sweep run again over the same folder skips
the members whose rows exist, so a killed sweep loses only the members in flight and
nothing is run twice.  The table, ``OUT/sweep.parquet``, is assembled from the rows in
member order: the same spec and seed give the same table.

Every row has the columns of :data:`ROW` (name → unit), NaN or "" where a run gave
nothing, plus one ``value:<field>`` column per swept field (a vector value as JSON
text).  ``wall_s`` and ``mujoco_wall_s`` (:data:`MEASURED`) are measurements of this
machine, not of the models: everything else is the same for the same spec and seed.
"""

from __future__ import annotations

import concurrent.futures
import json
import math
import multiprocessing
import os
import time
from pathlib import Path

import numpy as np

from analytic.errors import ParameterError, TwofingerError
from compare import io
from compare.analyse.comparison import compare
from compare.analyse.early import target_ratios
from compare.run.sweep_spec import Member, SweepSpec

#: The sweep table's fixed columns and their units.
ROW: dict[str, str] = {
    "index": "-",
    "id": "-",
    "mode": "-",
    # "ok", "infeasible" (nothing ran), "analytic-failed", "mujoco-failed", "error" (a bug)
    "status": "-",
    "message": "-",
    "analytic_status": "-",
    "engine": "-",  # the spec's: mujoco, drake or both
    "mujoco_status": "-",
    "drake_status": "-",
    # the goal's inverse kinematics: 1 the fingers can hold the object at (c_d, ψ_d)
    "goal_ik": "-",
    "object_size": "m",
    "goal_c_analytic": "m",
    "goal_psi_analytic": "rad",
    "goal_c_mujoco": "m",
    "goal_psi_mujoco": "rad",
    "goal_c_drake": "m",
    "goal_psi_drake": "rad",
    "onset_t": "s",  # the first divergence onset over every signal
    "onset_signal": "-",
    "onset_cause": "-",
    "mode_agreement_1": "-",  # before the first analytic event (summary's "early")
    "mode_agreement_2": "-",
    "early_c_max": "m",
    "early_psi_max": "rad",
    # the worst of the early window's targets as measured over allowed (≤ 1: all met;
    # compare.analyse.early.EARLY_TARGETS)
    "early_target_ratio": "-",
    "timestep": "s",  # the first engine's, as run (chosen for the task or the scenario's)
    "pad_mass": "kg",
    "mujoco_wall_s": "s",  # MuJoCo's part of the member's wall time
    "penetration_max": "m",
    "cone_violation_max": "N",
    "energy_residual": "J",
    "local_psi_max": "rad",
    "wall_s": "s",
}
#: The columns that measure this machine, not the member: they differ between runs.
MEASURED = ("wall_s", "mujoco_wall_s")
_TEXT = {"id", "mode", "status", "message", "analytic_status", "mujoco_status", "drake_status"}
_TEXT |= {"engine"}
_TEXT |= {"onset_signal", "onset_cause"}


def run_member(spec: SweepSpec, member: Member) -> dict:
    """The member's row: its comparison run, or why it did not run."""
    t0 = time.perf_counter()
    row = {k: ("" if k in _TEXT else math.nan) for k in ROW}
    row.update(index=member.index, id=member.id, mode=member.mode, engine=spec.engine)
    for field, value in member.values.items():
        row[f"value:{field}"] = value if isinstance(value, int | float) else json.dumps(value)
    try:
        scn = spec.scenario(member)
        row.update(goal_ik=_goal_ik(scn), object_size=scn.system.obj.size)
        summary = compare(
            scn, member.mode, local_error=spec.local_error, engine=spec.engine
        ).summary
    except TwofingerError as err:  # a bad combination, an infeasible start (IK, modes)
        row.update(status="infeasible", message=f"{type(err).__name__}: {err}")
    except Exception as err:  # a bug in one member must not end the sweep: its row says so
        row.update(status="error", message=f"{type(err).__name__}: {err}")
    else:
        row.update(_from_summary(summary))
    row["wall_s"] = time.perf_counter() - t0
    return row


def _goal_ik(scn) -> float:
    """1.0 if the fingers can hold the object at the task's goal (inverse kinematics
    has a valid solution there), 0.0 if not."""
    from analytic import ik

    try:
        ik.solve(scn.system, scn.task.cd, scn.task.psid)
    except TwofingerError:  # no roots, or only singular ones
        return 0.0
    return 1.0


def _from_summary(s: dict) -> dict:
    """The row's measured columns from a comparison summary."""
    st = s["status"]
    ran = [n for n in ("mujoco", "drake") if n in st]
    out = {"analytic_status": st["analytic"]} | {f"{n}_status": st[n] for n in ran}
    failed = [n for n in ran if st[n] == "failed"]
    out["status"] = (
        "analytic-failed"
        if st["analytic"] == "failed"
        else f"{failed[0]}-failed"
        if failed
        else "ok"
    )
    out["message"] = next((st[f"{n}_message"] for n in ran if st.get(f"{n}_message")), "")
    goals = dict(s.get("goal") or {}) | ((s.get("drake") or {}).get("goal") or {})
    for model in ("analytic", *ran):
        goal = goals.get(model) or {}
        out[f"goal_c_{model}"] = goal.get("c_error", math.nan)
        out[f"goal_psi_{model}"] = goal.get("psi_error", math.nan)
    onsets = [
        (v["onset"], name, v.get("cause") or "")
        for name, v in s.get("divergence", {}).get("signals", {}).items()
        if v.get("onset") is not None
    ]
    if onsets:
        t, name, cause = min(onsets)
        out.update(onset_t=t, onset_signal=name, onset_cause=str(cause))
    early = s.get("early") or {}
    for i in (1, 2):
        contact = early.get(f"contact{i}", {})
        out[f"mode_agreement_{i}"] = contact.get("raw_mode_agreement", math.nan)
    out["early_c_max"] = early.get("c_m_max", math.nan)
    out["early_psi_max"] = early.get("psi_rad_max", math.nan)
    out["early_target_ratio"] = max(target_ratios(early).values())
    first = ran[0] if ran else "mujoco"  # the summary's top-level comparison's engine
    settings = ((s.get(first) or {}).get("manifest") or {}).get("settings") or {}
    out["timestep"] = settings.get("timestep", math.nan)
    out["pad_mass"] = settings.get("pad_mass", math.nan)
    out["mujoco_wall_s"] = (s.get("timings") or {}).get("mujoco_s", math.nan)
    res = s.get("residuals") or {}
    out["penetration_max"] = res.get(first, {}).get("penetration_m", math.nan)
    out["cone_violation_max"] = res.get(first, {}).get("cone_violation_N", math.nan)
    out["energy_residual"] = res.get("analytic", {}).get("energy_residual_J", math.nan)
    psi = (s.get("local_error") or {}).get("psi_max")
    out["local_psi_max"] = math.nan if psi is None else psi
    return {k: (math.nan if v is None else v) for k, v in out.items()}


def sweep(
    spec: SweepSpec | str,
    out=None,
    workers: int | None = None,
    progress=None,
    cluster: str | None = None,
) -> dict:
    """The sweep table of ``spec`` (a :class:`SweepSpec`, a spec file or a built-in's
    name), by columns in member order: ``table["goal_c_mujoco"]`` is a float array.

    Runs every member of ``spec`` not yet finished in the folder ``out`` (None: a
    temporary one, so nothing is kept or resumed) on a local
    pool of ``workers`` processes (default: the cores this process may use; 1 runs them
    here, in order), or on the Dask distributed cluster whose scheduler is at
    ``cluster`` (an address such as ``tcp://host:8786``; its workers need this project
    installed), then write and return the table (columns, member order).  Either way
    the rows are written here, by this process, as they arrive.

    ``progress(done, total, label)``, if given, is called as each member finishes
    (``done`` counts the members found done too).  The workers are spawned: a script
    that calls this with several workers needs ``if __name__ == "__main__":``, as for
    any spawned pool.
    """
    if not isinstance(spec, SweepSpec):
        from compare.run.sweep_spec import load

        spec = load(spec)
    if out is None:
        import tempfile

        with tempfile.TemporaryDirectory(prefix="twofinger-sweep-") as tmp:
            return sweep(spec, tmp, workers, progress, cluster)
    members = spec.members()
    folder = Path(out) / "members"
    folder.mkdir(parents=True, exist_ok=True)
    todo = pending(spec, out)
    done = len(members) - len(todo)
    rows_of = _cluster_rows(spec, todo, cluster) if cluster else _rows(spec, todo, workers)
    for row in rows_of:
        # NaN as JSON's NaN literal (Python reads it back as a float), not as text
        io.write_atomic(folder / f"{row['id']}.json", json.dumps(row, indent=1) + "\n")
        done += 1
        if progress:
            progress(done, len(members), member_line(row))
    rows = [json.loads((folder / f"{m.id}.json").read_text()) for m in members]
    table = _columns(rows)
    io.write_parquet(Path(out) / "sweep.parquet", table, {"twofinger.sweep": _about(spec)})
    return table


def member_line(row: dict) -> str:
    """One finished member as a person reads it: its swept values, its status, the
    models' goal errors and its first divergence onset."""
    values = ", ".join(
        f"{k.removeprefix('value:')} = {v:.4g}" if isinstance(v, float) else f"{k[6:]} = {v}"
        for k, v in row.items()
        if k.startswith("value:")
    )
    mode = f", {row['mode']}" if row.get("mode") else ""
    parts = [f"member {row['index']} ({values or 'the base'}{mode}): {row['status']}"]
    goals = [
        f"{who} {1e3 * row[f'goal_psi_{who}']:+.3g} mrad"
        for who in ("analytic", "mujoco", "drake")
        if isinstance(row.get(f"goal_psi_{who}"), float) and math.isfinite(row[f"goal_psi_{who}"])
    ]
    if goals:
        parts.append("ψ − ψ_d " + ", ".join(goals))
    onset = row.get("onset_t")
    if isinstance(onset, float) and math.isfinite(onset):
        parts.append(f"first onset {row['onset_signal']} at {onset:.3f} s")
    elif row["status"] == "ok":
        parts.append("no onset")
    return "; ".join(parts)


def pending(spec: SweepSpec, out) -> list[Member]:
    """The members of ``spec`` whose rows are not yet in the folder ``out``."""
    folder = Path(out) / "members"
    return [m for m in spec.members() if not (folder / f"{m.id}.json").exists()]


def _rows(spec: SweepSpec, todo: list[Member], workers: int | None):
    """The rows of the members ``todo``, as they finish (here if one worker)."""
    if workers is None:
        cores = getattr(os, "sched_getaffinity", None)
        workers = len(cores(0)) if cores else os.cpu_count() or 1
    if workers <= 1 or len(todo) <= 1:
        yield from (run_member(spec, m) for m in todo)
        return
    # spawn, not fork: the parent may hold threads (MuJoCo's rollout, numba) that a
    # forked child would inherit half-way.
    ctx = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(min(workers, len(todo)), mp_context=ctx) as pool:
        futures = [pool.submit(run_member, spec, m) for m in todo]
        for future in concurrent.futures.as_completed(futures):
            yield future.result()


#: How long to wait for a Dask scheduler to answer, s.
CLUSTER_TIMEOUT = 20.0


def _cluster_rows(spec: SweepSpec, todo: list[Member], address: str):
    """The rows of the members ``todo`` run on the Dask cluster at ``address``, as they
    finish.  Dask's own scheduler places, retries and balances them (no home-made
    one); a member's row is its status, so a task never raises.

    Raises:
        ParameterError: distributed is not installed, or no scheduler answers there.
    """
    try:
        from distributed import Client
    except ImportError:
        raise ParameterError(
            "--cluster needs Dask distributed: pip install 'twofinger[cluster]'"
        ) from None
    try:
        client = Client(address, timeout=CLUSTER_TIMEOUT)
    except (OSError, TimeoutError, ValueError) as err:
        raise ParameterError(f"cluster {address!r}: no Dask scheduler answered: {err}") from None
    with client:
        # One task per member, keyed by its content id: the same member is the same task.
        futures = [
            client.submit(run_member, spec, m, key=f"twofinger-member-{m.id}", pure=False)
            for m in todo
        ]
        yield from _as_they_finish(client, address, futures)


#: How long a cluster may have no worker at all before the sweep stops, s: Dask waits
#: for one for ever (a sweep whose workers died waited with no message); a worker that
#: restarts, or an adaptive cluster scaling up, comes well within a minute.
NO_WORKER_TIMEOUT = 60.0
#: How often the scheduler is asked whether it has a worker while no row comes, s.
WORKER_POLL = 1.0


class NoWorkersError(RuntimeError):
    """The cluster had no worker for :data:`NO_WORKER_TIMEOUT`: the rows that came are
    kept, the same command resumes (exit 1 in the CLI)."""


def _as_they_finish(client, address: str, futures: list):
    """The results of ``futures`` as they finish; :class:`NoWorkersError` once the cluster
    has had no worker for :data:`NO_WORKER_TIMEOUT` s with results still to come."""
    import time

    from distributed import wait

    left, idle_since = set(futures), None
    while left:
        try:
            done, left = wait(left, timeout=WORKER_POLL, return_when="FIRST_COMPLETED")
        except TimeoutError:
            done = set()
        for future in [f for f in futures if f in done]:  # in submission order
            yield future.result()
        if done or client.nthreads():
            idle_since = None
            continue
        idle_since = idle_since or time.monotonic()
        if time.monotonic() - idle_since >= NO_WORKER_TIMEOUT:
            raise NoWorkersError(
                f"the cluster at {address} has had no worker for {NO_WORKER_TIMEOUT:g} s: "
                f"{len(left)} members not run (the finished rows are kept; the same "
                "command resumes)"
            )


def _columns(rows: list[dict]) -> dict:
    """The table's columns from the rows: every key any row has, NaN or "" where a row
    lacks it (a value column of a field another member did not sweep cannot occur: all
    members of a spec sweep the same fields)."""
    keys = list(ROW) + sorted({k for r in rows for k in r} - set(ROW))
    out = {}
    for k in keys:
        vals = [r.get(k) for r in rows]
        text = k in _TEXT or any(isinstance(v, str) for v in vals)
        out[k] = np.array(
            ["" if v is None else str(v) for v in vals]
            if text
            else [math.nan if v is None else v for v in vals]
        )
    return out


def _about(spec: SweepSpec) -> dict:
    """What made the table: the spec, the units, the versions."""
    return {
        "base": spec.base,
        "modes": list(spec.modes),
        "axes": [{"field": a.field, "kind": a.kind, "values": list(a.values)} for a in spec.axes],
        "seed": spec.seed,
        "samples": spec.samples,
        "local_error": spec.local_error,
        "units": dict(ROW),
        "versions": io.versions(),
    }
