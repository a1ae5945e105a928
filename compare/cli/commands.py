"""The commands on one scenario: list, check-scenario, evaluate, simulate, reproduce,
export-mjcf and compare.  Each imports what it runs when it runs."""

from __future__ import annotations

import dataclasses
import json
import sys
from typing import TYPE_CHECKING

from analytic.errors import ParameterError
from compare import io
from compare.cli.process import commit
from compare.run import scenario
from compare.run.engines import ENGINES

if TYPE_CHECKING:
    from compare.analyse.comparison import Comparison


def cmd_list(args) -> int:
    for name in scenario.builtin_names():
        print(f"{name:16s} {scenario.load(name).description}")
    return 0


def cmd_check(args) -> int:
    from compare.run.analytic_run import resolved_parameters

    scn = scenario.load(args.file)
    out = {
        "name": scn.name,
        "source": scn.source,
        **resolved_parameters(scn),
        "mujoco": dataclasses.asdict(scn.mujoco),
    }
    print(json.dumps(io.to_jsonable(out), indent=2))
    return 0


def _fmt(values, digits: int) -> str:
    return "[" + ", ".join(f"{float(x):.{digits}g}" for x in values) + "]"


def cmd_evaluate(args) -> int:
    from compare.analyse.evaluate import evaluate

    scn = scenario.load(args.scenario)
    result = evaluate(scn)
    result["versions"] = io.versions()
    if args.summary:
        io.write_json(args.summary, result)
    s = result.get("start", {})
    print(f"scenario {scn.name}: {result['status']} {result['message']}".rstrip())
    if s:
        for label, pose in (("start", s), ("goal", result["goal"])):
            print(
                f"  {label:5s}: theta = {_fmt(pose['theta'], 7)} rad, links {pose['links']}, "
                f"d = {_fmt(pose['d'], 5)} m, valid = {pose['valid']}"
            )
        print("  at rest at the start, PD torque (50) and contact forces per mode hypothesis:")
        for h in result["at_rest_start"]["exact"]:
            print(
                f"    {','.join(h['modes']):14s} tau = {_fmt(h['tau_pd'], 5)} N m, "
                f"f_m = {_fmt(h['f_m'], 5)} N, f_l = {_fmt(h['f_l'], 5)} N"
            )
        print(
            "  paper − exact variant, max |difference|: τ "
            f"{result['paper_minus_exact_tau_pd_max_N_m']:.3e} N m, f_m "
            f"{result['paper_minus_exact_f_m_max_N']:.3e} N"
        )
    if args.summary:
        print(f"  summary written to {args.summary}")
    return 0 if result["status"] == "ok" else 1


def _infeasible_start(err) -> int:
    """Report a start the run could not begin from (nothing was simulated): exit code 2."""
    print(f"twofinger: error: infeasible start: {type(err).__name__}: {err}", file=sys.stderr)
    return 2


def cmd_simulate(args) -> int:
    from analytic.errors import TwofingerError
    from analytic.options import SimOptions
    from compare.run.analytic_run import run_analytic

    scn = scenario.load(args.scenario)
    if args.variant:
        import dataclasses

        scn = dataclasses.replace(scn, system=dataclasses.replace(scn.system, variant=args.variant))
    options = SimOptions(sample_rate=args.rate)
    outputs = io.OutputSet(io.new_run_id())
    try:
        staged = outputs.stage(args.out) if args.out else None  # checked before the run
        print(
            f"simulating {scn.name} (analytic, {scn.system.variant} variant, "
            f"{scn.task.duration:g} s) ...",
            flush=True,
        )
        try:
            run = run_analytic(scn, options)
        except ParameterError:
            raise  # bad input: main() reports it
        except TwofingerError as err:
            return _infeasible_start(err)
        res = run.result
        print(f"  {res.status}: {res.message} ({run.wall_time:.3f} s, {res.nfev} evaluations)")
        print(f"  initial modes {res.modes[0].label}")
        for e in res.events:
            print(f"  t = {e.t:.4f} s  {e.kind:15s} {e.before} -> {e.after or 'end'}")
        if args.out:
            io.write_parquet(staged, run.columns, run.metadata)
            commit(outputs)
            print(f"  {len(run.columns['t'])} rows written to {args.out}")
    finally:
        outputs.abort()
    return 0 if res.success else 1


def cmd_reproduce(args) -> int:
    from compare.output.reproduction import reproduce

    print(f"running the paper's scenarios, writing to {args.out}/ ...", flush=True)
    path = reproduce(args.out)
    print(f"  wrote {path}")
    return 0


def cmd_export(args) -> int:
    from analytic.planning import plan
    from mujoco_model.build import CAMERA, build_model, to_xml
    from mujoco_model.state import start_qpos

    scn = scenario.load(args.scenario)
    start = plan(scn.system, scn.task).start  # the IK start: the hand holds the object
    qpos = start_qpos(
        build_model(scn.system, scn.mujoco),
        scn.system.hand.epsilon,
        start.theta,
        scn.task.c0,
        scn.task.psi0,
    )
    io.write_atomic(args.out, to_xml(scn.system, scn.mujoco, keyframes={"start": qpos}))
    print(
        f"{scn.name}: MJCF written to {args.out}, with keyframe 'start' (the IK start "
        f"pose) and camera '{CAMERA}'. Open it with `python -m mujoco.viewer "
        f"--mjcf={args.out}` on a machine with a display and load the keyframe."
    )
    return 0


def _stage_compare_outputs(args, outputs: io.OutputSet) -> dict:
    """Stage every output of `compare` before running (each path checked now, the
    run lost to none of them later): {"summary" | "rrd" | "analytic" | "mujoco": path
    to write to}."""
    from pathlib import Path

    staged = {}
    for key, target in (("summary", args.summary), ("rrd", args.rrd)):
        if target:
            staged[key] = outputs.stage(target)
    if args.trajectories:
        for model in ("analytic", *ENGINES):
            staged[model] = outputs.stage(Path(args.trajectories) / f"{model}.parquet")
    return staged


def _write_trajectories(args, scn, out: Comparison, staged: dict, outputs: io.OutputSet) -> None:
    """The runs' tables as DIR/analytic.parquet and DIR/ENGINE.parquet per engine (an
    engine's removed if it did not run: a set never keeps another run's table)."""
    from pathlib import Path

    s = out.summary
    meta = {
        "twofinger.scenario": scn.name,
        "twofinger.mode": args.mode,
        "twofinger.run_id": s["run_id"],
        "twofinger.status": s["status"],
    }
    io.write_parquet(staged["analytic"], out.analytic, {**meta, "twofinger.model": "analytic"})
    for name in ENGINES:
        if out.engines.get(name) is not None:
            block = s.get(name) or {}
            extra = {"twofinger.model": name, "twofinger.manifest": block.get("manifest")}
            io.write_parquet(staged[name], out.engines[name], {**meta, **extra})
        else:  # an engine that did not run: no other run's table stays beside these
            outputs.drop(Path(args.trajectories) / f"{name}.parquet")


def _write_compare_outputs(args, scn, out: Comparison, outputs: io.OutputSet, staged: dict) -> None:
    """The summary JSON, the Rerun recording and the trajectories, each if asked for,
    replaced together (:class:`compare.io.OutputSet`)."""
    s = out.summary
    if args.summary:
        io.write_json(staged["summary"], s)
    if args.rrd:
        from compare.output.recording.comparison import write_recording

        write_recording(
            staged["rrd"],
            scn,
            args.mode,
            out.analytic,
            out.mujoco,
            s,
            out.ensemble,
            drake=out.drake,
            render=args.render,
        )
    if args.trajectories:
        _write_trajectories(args, scn, out, staged, outputs)
    commit(outputs)
    if args.summary:
        print(f"  summary written to {args.summary}")
    if args.rrd:
        print(
            f"  recording written to {args.rrd} (open it with `twofinger view {args.rrd}` "
            f"or `rerun {args.rrd} --web-viewer`)"
        )
    if args.trajectories:
        print(f"  trajectories written to {args.trajectories}/")


def cmd_compare(args) -> int:
    from analytic.errors import TwofingerError
    from compare.analyse.comparison import compare
    from compare.run import engines
    from compare.run.options import RunOptions

    if args.render and not args.rrd:
        raise ParameterError("--render adds to the recording: give --rrd FILE.rrd too")
    scn = scenario.load(args.scenario)
    ran = engines.resolve(args.engine, args.mode)  # before anything runs
    if "mujoco" in ran:
        from analytic import jit
        from compare.cli.progress import compile_ahead
        from compare.run import ahead
        from compare.run.modes import MODES

        # At the first compile, or at once on an empty kernel cache (a first run: its
        # first compile would start ~0.5 s from now, and the other process is what the
        # run ends up waiting for).
        drive = MODES[args.mode].kinematic  # the kinematic drive's kernels, meanwhile
        compile_ahead(lambda: ahead.start(scn.name, drive), now=jit.cache_empty())
    outputs = io.OutputSet(io.new_run_id())
    try:
        staged = _stage_compare_outputs(args, outputs)
        print(f"comparing {scn.name} ({args.mode}, {' and '.join(ran)}) ...", flush=True)
        try:
            options = RunOptions(
                mode=args.mode, control_rate=args.control_rate, mode_source=args.mode_source
            )
            out = compare(scn, options, engine=args.engine)
        except ParameterError:
            raise  # bad input: main() reports it
        except TwofingerError as err:
            return _infeasible_start(err)
        s = out.summary
        from compare.output.text import summary_lines

        for line in summary_lines(s, scn.system.obj.size):
            print(f"  {line}")
        _write_compare_outputs(args, scn, out, outputs, staged)
    finally:
        outputs.abort()  # nothing left staged after a commit; the old set otherwise
    ok = all(s["status"][n] == "finished" for n in ("analytic", *ran))
    return 0 if ok else 1
