"""The ``twofinger`` command line: a thin front end over compare/ and analytic/.

Exit codes: 0 success, 1 the run failed (e.g. no IK solution), 2 bad input.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import signal
import sys
import threading
import traceback
import warnings
from pathlib import Path

from analytic.errors import ParameterError
from compare import io
from compare.run import scenario
from compare.run.engines import ENGINE_CHOICES, ENGINES
from compare.run.modes import CONTROL_RATE, MODE_SOURCES, MODES, STUDY_MODES
from compare.run.modes import DEFAULT as DEFAULT_MODE


def _cmd_list(args) -> int:
    for name in scenario.builtin_names():
        print(f"{name:16s} {scenario.load(name).description}")
    return 0


def _cmd_check(args) -> int:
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


def _cmd_evaluate(args) -> int:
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


def _cmd_simulate(args) -> int:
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
            _commit(outputs)
            print(f"  {len(run.columns['t'])} rows written to {args.out}")
    finally:
        outputs.abort()
    return 0 if res.success else 1


def _cmd_reproduce(args) -> int:
    from compare.output.reproduction import reproduce

    print(f"running the paper's scenarios, writing to {args.out}/ ...", flush=True)
    path = reproduce(args.out)
    print(f"  wrote {path}")
    return 0


def _cmd_export(args) -> int:
    from analytic.planning import plan
    from mujoco_model.build import CAMERA, build_model, to_xml
    from mujoco_model.plant import start_qpos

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


def _write_trajectories(args, scn, out: dict, staged: dict, outputs: io.OutputSet) -> None:
    """The runs' tables as DIR/analytic.parquet and DIR/ENGINE.parquet per engine (an
    engine's removed if it did not run: a set never keeps another run's table)."""
    from pathlib import Path

    s = out["summary"]
    meta = {
        "twofinger.scenario": scn.name,
        "twofinger.mode": args.mode,
        "twofinger.run_id": s["run_id"],
        "twofinger.status": s["status"],
    }
    io.write_parquet(staged["analytic"], out["analytic"], {**meta, "twofinger.model": "analytic"})
    for name in ENGINES:
        if out.get(name) is not None:
            block = s.get(name) or {}
            extra = {"twofinger.model": name, "twofinger.manifest": block.get("manifest")}
            io.write_parquet(staged[name], out[name], {**meta, **extra})
        else:  # an engine that did not run: no other run's table stays beside these
            outputs.drop(Path(args.trajectories) / f"{name}.parquet")


def _write_compare_outputs(args, scn, out: dict, outputs: io.OutputSet, staged: dict) -> None:
    """The summary JSON, the Rerun recording and the trajectories, each if asked for,
    replaced together (:class:`compare.io.OutputSet`)."""
    s = out["summary"]
    if args.summary:
        io.write_json(staged["summary"], s)
    if args.rrd:
        from compare.output.recording import write_recording

        write_recording(
            staged["rrd"],
            scn,
            args.mode,
            out["analytic"],
            out["mujoco"],
            s,
            out.get("ensemble"),
            drake=out.get("drake"),
            render=args.render,
        )
    if args.trajectories:
        _write_trajectories(args, scn, out, staged, outputs)
    _commit(outputs)
    if args.summary:
        print(f"  summary written to {args.summary}")
    if args.rrd:
        print(
            f"  recording written to {args.rrd} (open it with `twofinger view {args.rrd}` "
            f"or `rerun {args.rrd} --web-viewer`)"
        )
    if args.trajectories:
        print(f"  trajectories written to {args.trajectories}/")


def _cmd_compare(args) -> int:
    from analytic.errors import TwofingerError
    from compare.analyse.comparison import compare
    from compare.run import engines

    if args.render and not args.rrd:
        raise ParameterError("--render adds to the recording: give --rrd FILE.rrd too")
    scn = scenario.load(args.scenario)
    ran = engines.resolve(args.engine, args.mode)  # before anything runs
    outputs = io.OutputSet(io.new_run_id())
    try:
        staged = _stage_compare_outputs(args, outputs)
        print(f"comparing {scn.name} ({args.mode}, {' and '.join(ran)}) ...", flush=True)
        try:
            out = compare(
                scn,
                args.mode,
                control_rate=args.control_rate,
                mode_source=args.mode_source,
                engine=args.engine,
            )
        except ParameterError:
            raise  # bad input: main() reports it
        except TwofingerError as err:
            return _infeasible_start(err)
        s = out["summary"]
        from compare.output.text import summary_lines

        for line in summary_lines(s, scn.system.obj.size):
            print(f"  {line}")
        _write_compare_outputs(args, scn, out, outputs, staged)
    finally:
        outputs.abort()  # nothing left staged after a commit; the old set otherwise
    ok = all(s["status"][n] == "finished" for n in ("analytic", *ran))
    return 0 if ok else 1


def _baseline_scenarios(names: list[str]) -> list[str]:
    """The scenarios named (all built-in ones if none); ParameterError for any other."""
    for name in names:
        if name not in scenario.builtin_names():
            raise ParameterError(
                f"baseline scenario {name!r} is not built in; one of "
                f"{', '.join(scenario.builtin_names())}"
            )
    return names or scenario.builtin_names()


def _print_baseline_changes(old: dict, doc: dict, out: dict, path, say=print) -> None:
    """What a rebuilt baseline changes against the committed one: bands, text diff, provenance."""
    from compare.analyse import baseline

    devs = baseline.check(old, out)
    say(f"  {len(devs)} quantities moved beyond the committed bands")
    for d in devs[:20]:
        say(f"    {d}")
    diff = baseline.quantity_diff(old, doc, str(path))
    changed = sum(1 for x in diff if x.startswith("+") and not x.startswith("+++"))
    say(f"  text diff: {changed} lines changed")
    for line in baseline.provenance_changes(old, doc):
        say(f"    made with: {line}")
    for line in diff[:60]:
        say(f"    {line}")
    if len(diff) > 60:
        say(f"    ... {len(diff) - 60} more diff lines")


def _case(name: str, mode: str, engine: str) -> str:
    return f"{name} / {mode}" + ("" if engine == "mujoco" else f" / {engine}")


def _baseline_update(scn, case, path, old: dict | None, say=print) -> None:
    """Rebuild one baseline (with its probe ensemble), print what changed and write it."""
    from compare.analyse import baseline

    _, mode, engine = case
    say(f"{_case(*case)}: running it and its probe ensemble ...")
    doc, out = baseline.build(scn, mode, engine)
    if old is None:
        say("  new baseline")
    else:
        _print_baseline_changes(old, doc, out, path, say)
    baseline.write(doc, path)
    say(f"  written to {path}")


def _baseline_check(args, scn, case, path, old: dict | None, say=print) -> bool:
    """Run one comparison against its baseline; True (and a report) if it fails."""
    from compare.analyse import baseline
    from compare.analyse.comparison import compare

    name, mode, engine = case
    if old is None:
        print(f"{_case(*case)}: no baseline at {path}", file=sys.stderr)
        return True
    out = compare(scn, mode, engine=engine)
    devs = baseline.check(old, out)
    if not devs:
        say(f"{_case(*case)}: agrees with its baseline")
        return False
    rrd = baseline.keep_recording(args.rrd_dir, scn, mode, out, engine)
    say(baseline.report(name, mode, devs, doc=old, out=out) + f"\n  recording: {rrd}")
    return True


def _old_baseline(path, updating: bool, say, scenario=None, mode=None, engine=None):
    """The baseline at ``path`` (None where there is none).  A corrupt one is bad input
    to ``check`` (ParameterError, exit 2); ``update`` replaces it, with a note."""
    from compare.analyse import baseline

    if not path.exists() and not path.is_symlink():
        return None
    try:
        return baseline.load(path, scenario, mode, engine)
    except ParameterError as err:
        if not updating:
            raise
        say(f"  replacing an unreadable baseline: {err}")
        return None


def _cmd_baseline(args) -> int:
    from compare.analyse import baseline

    names = _baseline_scenarios(args.scenarios)
    directory = args.dir or baseline.default_dir()
    chosen = _baseline_engines(args.engine)
    cases = [
        (name, mode, engine)
        for name, mode, engine in baseline.cases()
        if name in names and engine in chosen and (not args.mode or mode in args.mode)
    ]
    if not cases:
        raise ParameterError(
            f"no baseline of engine {'/'.join(chosen)} in mode {'/'.join(args.mode)}: "
            f"the engines' modes are {_engine_modes()}"
        )
    failed = 0
    with Progress(len(cases), f"baseline {args.action}", echo=False) as bar:
        for case in cases:
            name, mode, engine = case
            scn = scenario.load(name)
            bar(_case(*case))
            path = baseline.path_for(directory, name, mode, engine)
            old = _old_baseline(path, args.action == "update", bar.write, *case)
            if args.action == "update":
                _baseline_update(scn, case, path, old, bar.write)
            else:
                failed += _baseline_check(args, scn, case, path, old, bar.write)
    return 1 if failed else 0


def _engine_modes() -> str:
    return "; ".join(f"{e.name}: {', '.join(e.modes)}" for e in ENGINES.values())


def _baseline_engines(asked: list[str] | None) -> list[str]:
    """The engines whose baselines ``baseline`` runs: those asked for (each must be
    installed), else every installed one — a note on stderr for each left out."""
    if asked:
        for name in asked:
            why = ENGINES[name].missing()
            if why:
                raise ParameterError(why)
        return asked
    out = []
    for name, engine in ENGINES.items():
        why = engine.missing()
        if why:
            print(f"twofinger: note: {name}'s baselines left out: {why}", file=sys.stderr)
        else:
            out.append(name)
    return out


def _cmd_view(args) -> int:
    import shutil
    from pathlib import Path

    from compare.output import viewer

    if args.port is not None and not args.web:
        raise ParameterError("--port is the web viewer's: use it with --web")
    if not Path(args.file).is_file():
        print(f"twofinger: error: no such recording {args.file!r}", file=sys.stderr)
        return 2
    exe = shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))
    with contextlib.suppress(OSError):  # a folder we may only read: view what is there
        io.recover(Path(args.file).parent)  # a set whose commit was killed: completed first
    problem = _unreadable_recording(exe, args.file)
    if problem:
        print(
            f"twofinger: error: {args.file} is not a readable recording: {problem}", file=sys.stderr
        )
        return 2
    if not args.web and _no_display():
        print(
            "twofinger: error: no display here ($DISPLAY and $WAYLAND_DISPLAY are unset): "
            f"the native viewer cannot open; serve the web viewer with `twofinger view "
            f"{args.file} --web` and open it in a browser",
            file=sys.stderr,
        )
        return 2
    return viewer.run(exe, args.file, args.web, args.port or viewer.WEB_PORT)


#: How long `rerun rrd verify` may take on a recording before view gives up on it, s
#: (a 20 MB report recording verifies in ~0.2 s).
VERIFY_TIMEOUT = 120.0


def _unreadable_recording(exe: str, path: str) -> str | None:
    """Why ``rerun rrd verify`` refuses the file (its last line), or None: a truncated
    recording was streamed into whatever viewer held the port, and a corrupt one made
    Rerun panic with 41 lines."""
    import os
    import subprocess

    if os.path.getsize(path) == 0:  # rerun rrd verify passes an empty file
        return "an empty file"
    try:
        proc = subprocess.run(
            [exe, "rrd", "verify", path],
            capture_output=True,
            text=True,
            timeout=VERIFY_TIMEOUT,
            check=False,
        )
    except subprocess.TimeoutExpired:
        return f"rerun rrd verify did not finish within {VERIFY_TIMEOUT:g} s"
    if proc.returncode == 0:
        return None
    lines = [ln.strip() for ln in (proc.stderr + proc.stdout).splitlines() if ln.strip()]
    return lines[-1] if lines else f"rerun rrd verify exited {proc.returncode}"


def _no_display() -> bool:
    """On Linux, no X11 or Wayland display to open a native window on."""
    import os

    linux = sys.platform.startswith("linux")
    return linux and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


class Progress:
    """A progress bar with an ETA (tqdm, on stderr) over ``total`` steps: calling it
    with a text starts the next step, the previous one done; as a context manager it
    closes with the last step done.  Where stderr is not a terminal (a log, CI) the bar
    is off and each step's text is printed as a line instead (``echo=False``: not,
    where the steps print their own lines)."""

    def __init__(self, total: int, desc: str, file=None, echo: bool = True):
        from tqdm import tqdm

        disable = None if file is None else False  # None: off unless a terminal
        self.bar = tqdm(
            total=total,
            desc=desc,
            unit="step",
            disable=disable,
            file=file or sys.stderr,
            dynamic_ncols=True,
        )
        self.started, self.echo = False, echo

    def __call__(self, text: str) -> None:
        if self.started:
            self.bar.update(1)
        self.started = True
        if not self.bar.disable:
            self.bar.set_postfix_str(text)
        elif self.echo:
            print(f"  {text}", flush=True)

    def write(self, text: str) -> None:
        """A line of output that does not break the bar."""
        if self.bar.disable:
            print(text, flush=True)
        else:
            self.bar.write(text, file=sys.stdout)

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc) -> None:
        if self.started and exc[0] is None:
            self.bar.update(1)
        self.bar.close()


def _cmd_report(args) -> int:
    from compare.output.report import report_steps, write_reports

    print(f"running every built-in scenario in every mode, writing {args.out}/ ...", flush=True)
    with Progress(report_steps(), "report") as bar:
        path = write_reports(args.out, progress=bar)
    print(f"  wrote {path}")
    return 0


def _cmd_converge(args) -> int:
    from compare.analyse.converge import study, study_steps
    from compare.output.report import write_converge

    scn = scenario.load(args.scenario)
    if args.engine == "drake":
        return _converge_drake(args, scn)
    modes = tuple(args.mode or STUDY_MODES)
    print(f"convergence study of {scn.name} ({', '.join(modes)}) ...", flush=True)
    with Progress(study_steps(scn, modes, not args.no_fit), "converge") as bar:
        result = study(scn, modes, with_fit=not args.no_fit, progress=bar)
    path = write_converge(result, args.out)
    rec = result["recommended"]
    print(f"  wrote {path} ({result['wall_s']:.0f} s)")
    if rec is not None:
        same = not rec["settings"]
        print(
            "  recommended: "
            + (
                "the base settings (the pad drive's: the comparison's own choice)"
                if same
                else str(rec["settings"])
            )
            + f" — {rec['reason']}"
        )
    for mode, t in (result.get("torque") or {}).items():
        r = t["recommended"]
        what = "no point holds the contact" if r is None else f"{r['settings'] or 'the base'}"
        print(f"  {mode}: recommended {what}" + ("" if r is None else f" — {r['reason']}"))
    return 0


def _converge_drake(args, scn) -> int:
    """`converge --engine drake`: Drake's study around its chosen settings."""
    from compare.analyse import drake_converge
    from compare.run import engines
    from compare.run.analytic_run import run_analytic

    modes = tuple(args.mode or drake_converge.DRAKE_MODES)
    for mode in modes:
        engines.resolve("drake", mode)  # ParameterError naming the modes Drake runs
    print(f"Drake's convergence study of {scn.name} ({', '.join(modes)}) ...", flush=True)
    ref = run_analytic(scn)
    with Progress(drake_converge.study_steps(ref, modes), "converge") as bar:
        result = drake_converge.study(scn, modes, progress=bar, ref=ref)
    path = drake_converge.write(result, args.out)
    print(f"  wrote {path} ({result['wall_s']:.0f} s)")
    for mode, m in result["modes"].items():
        r = m["recommended"]
        what = (
            "no point holds both contacts"
            if r is None
            else f"{r['settings']['approximation']}, δt {r['settings']['timestep']:g} s, "
            f"k {r['settings']['stiffness']:.3g} N/m — {r['reason']}"
        )
        print(f"  {mode}: recommended {what}")
    return 0


def _check_workers(workers: int) -> None:
    """--workers: 1 … the cores this process may use (more processes than cores only
    compete for them; none or fewer runs nothing)."""
    import os

    cores = getattr(os, "sched_getaffinity", None)
    top = len(cores(0)) if cores else os.cpu_count() or 1
    if not 1 <= workers <= top:
        raise ParameterError(
            f"--workers must be in [1, {top}] (the cores this process may use), got {workers}"
        )


def _cmd_sweep(args) -> int:
    from compare.analyse.sweep import NoWorkersError, pending, sweep
    from compare.run import sweep as specs

    if args.cluster and args.workers is not None:
        raise ParameterError("--workers sets the local pool: with --cluster the cluster's are used")
    if args.workers is not None:
        _check_workers(args.workers)
    spec = specs.load(args.spec)
    out = Path(args.out or f"sweep-{Path(args.spec).stem}")
    members, todo = spec.members(), pending(spec, out)
    print(
        f"sweep of {spec.base} ({', '.join(spec.modes)}): {len(members)} members, "
        f"{len(members) - len(todo)} already done, into {out}/",
        flush=True,
    )
    try:
        with Progress(len(todo), "sweep") as bar:
            table = sweep(
                spec,
                out,
                workers=args.workers,
                progress=lambda d, n, what: bar(what),
                cluster=args.cluster,
            )
    except NoWorkersError as err:
        print(f"twofinger: error: {err}", file=sys.stderr)
        return EXIT_NOT_FINISHED
    counts = {k: int((table["status"] == k).sum()) for k in sorted(set(table["status"]))}
    print(f"  wrote {out / 'sweep.parquet'}: " + ", ".join(f"{v} {k}" for k, v in counts.items()))
    if spec.map:
        from compare.output.maps import write_map

        drawn = write_map(spec, table, out, "map")
        print(f"  wrote {drawn['png']} and {drawn['rrd']}: {drawn['text']}")
    return 0


SCENARIO_HELP = "a built-in scenario name (`twofinger list`) or a TOML file"


def _subcommand(sub, name: str, func, help: str, description: str | None = None, scenario=None):
    """Add subcommand `name` running `func`, with a positional `scenario` if given its help."""
    s = sub.add_parser(name, help=help, description=description or help[0].upper() + help[1:] + ".")
    if scenario:
        s.add_argument("scenario", help=scenario)
    s.set_defaults(func=func)
    return s


def _add_out_folder(s) -> None:
    s.add_argument("--out", default="reports", help="output folder (default reports/)")


def _add_mode_filter(s, choices, default: str) -> None:
    s.add_argument(
        "--mode",
        action="append",
        choices=choices,
        help=f"only this comparison mode (repeatable; default: {default})",
    )


def _add_list(sub) -> None:
    _subcommand(sub, "list", _cmd_list, "list the built-in scenarios")


def _add_check(sub) -> None:
    s = _subcommand(
        sub, "check-scenario", _cmd_check, "validate a scenario and print its parameters"
    )
    s.add_argument("file", help="a built-in scenario name or a TOML file")


def _add_evaluate(sub) -> None:
    s = _subcommand(
        sub,
        "evaluate",
        _cmd_evaluate,
        "evaluate the analytic equations at a scenario's start and goal",
        "Inverse kinematics at the start and goal poses, contact geometry and "
        "validity, and at rest the contact forces, M, C, N and the PD torque (50) under "
        "every contact-mode hypothesis, in both model variants.",
        scenario=SCENARIO_HELP,
    )
    s.add_argument(
        "--summary", metavar="FILE.json", help="write the full summary as JSON (default: none)"
    )


def _add_simulate(sub) -> None:
    s = _subcommand(
        sub,
        "simulate",
        _cmd_simulate,
        "run a scenario through a model and write its trajectory",
        "The θ-driven run of the paper's §VII: IK for θ_0 and θ_d, the PD error "
        "dynamics (51)/(52), the object's motion with contact modes switching over time. "
        "Writes the trajectory as a parquet table (fixed-rate samples plus every event "
        "time) with the resolved parameters, versions and status in its metadata.",
        scenario=SCENARIO_HELP,
    )
    s.add_argument(
        "--out", metavar="FILE.parquet", help="write the trajectory table (default: none)"
    )
    from analytic.options import SimOptions

    rate = SimOptions().sample_rate
    s.add_argument("--rate", type=float, default=rate, help=f"sample rate, Hz (default {rate:g})")
    s.add_argument(
        "--variant",
        choices=["exact", "paper"],
        help="override the scenario's model variant (default: the scenario's own)",
    )


def _add_reproduce(sub) -> None:
    what = "re-plot the paper's Fig. 3, 4, 6 from our runs and compare its numbers"
    _add_out_folder(_subcommand(sub, "reproduce", _cmd_reproduce, what))


def _add_export(sub) -> None:
    s = _subcommand(
        sub,
        "export-mjcf",
        _cmd_export,
        "write a scenario's MuJoCo model as standalone MJCF",
        "The MJCF MuJoCo loads on its own: the hand with ε-coupled joints, "
        "BH8-282 link inertias, link contact boxes on the analytic link lines, and the "
        "object as a planar free body, with the scenario's contact and solver settings.",
        scenario=SCENARIO_HELP,
    )
    s.add_argument("--out", required=True, metavar="FILE.xml", help="where to write the MJCF")


def _add_compare(sub) -> None:
    s = _subcommand(
        sub,
        "compare",
        _cmd_compare,
        "run a scenario through both models and summarise where they diverge",
        "The analytic run and MuJoCo on the same task, in one of the comparison modes "
        f"({', '.join(MODES)}: see --mode). Prints per-signal divergence "
        "onsets and their causes; writes a JSON summary, a Rerun recording and, "
        "optionally, both trajectories as parquet.",
        scenario=SCENARIO_HELP,
    )
    s.add_argument(
        "--mode",
        choices=MODES,
        default=DEFAULT_MODE,
        metavar="MODE",
        help=f"how MuJoCo's fingers are driven (default {DEFAULT_MODE}): "
        + "; ".join(f"{name}: {m.help}" for name, m in MODES.items()),
    )
    s.add_argument(
        "--control-rate",
        type=float,
        default=CONTROL_RATE,
        help=f"closed-loop: PD law rate, Hz (default {CONTROL_RATE:g})",
    )
    s.add_argument(
        "--mode-source",
        choices=MODE_SOURCES,
        default=MODE_SOURCES[0],
        help="closed-loop: contact mode for 𝓜, 𝒞, 𝒩 from the analytic "
        f"prediction or from MuJoCo's contacts (default {MODE_SOURCES[0]})",
    )
    s.add_argument(
        "--engine",
        choices=ENGINE_CHOICES,
        default="mujoco",
        help="the engine beside the analytic model (default mujoco); 'both' runs every "
        "engine of the mode and compares them with each other too: "
        + "; ".join(f"{n}: {e.help}" for n, e in ENGINES.items()),
    )
    s.add_argument(
        "--summary", metavar="FILE.json", help="write the summary as JSON (default: none)"
    )
    s.add_argument("--rrd", metavar="FILE.rrd", help="write the Rerun recording (default: none)")
    s.add_argument(
        "--render",
        action="store_true",
        help="with --rrd: add MuJoCo's own render of its run (offscreen, camera grasp, "
        "25 frames/s; EGL without a display; skipped with a note where no GL exists)",
    )
    s.add_argument(
        "--trajectories",
        metavar="DIR",
        help="write both runs' tables there, analytic.parquet and mujoco.parquet (default: none)",
    )


def _port(text: str) -> int:
    """A TCP port number, 1024 … 65535 (below 1024 needs privileges)."""
    try:
        port = int(text)
    except ValueError:
        port = -1
    if not 1024 <= port <= 65535:
        raise argparse.ArgumentTypeError(f"a port is a number in 1024 … 65535, got {text!r}")
    return port


def _add_view(sub) -> None:
    s = _subcommand(
        sub,
        "view",
        _cmd_view,
        "open a recording in the Rerun viewer",
        "The native viewer needs a display and GPU; --web serves the web viewer "
        "on localhost (WebGL), for machines without them.",
    )
    s.add_argument("file", help="an .rrd written by `twofinger compare --rrd`")
    s.add_argument(
        "--web", action="store_true", help="serve the web viewer on localhost (127.0.0.1) only"
    )
    s.add_argument(
        "--port",
        type=_port,
        help="the web viewer page's port on 127.0.0.1 (default 9090; the recording is "
        "served on a free port beside it)",
    )


def _add_baseline(sub) -> None:
    s = _subcommand(
        sub,
        "baseline",
        _cmd_baseline,
        "regenerate or check the agreement baselines (compare/baselines/)",
        "Agreement baselines: per built-in scenario × comparison mode, the "
        "summary metrics, labels and golden series with their tolerance bands. 'update' "
        "reruns them on purpose (with the probe ensemble that sets the MuJoCo bands) and "
        "prints what changed against the committed ones; 'check' runs the comparisons "
        "and reports every quantity outside its band.",
    )
    s.add_argument(
        "action", choices=["update", "check"], help="rebuild the baselines, or check against them"
    )
    s.add_argument("scenarios", nargs="*", help="built-in scenario names (default: all)")
    _add_mode_filter(s, MODES, "all")
    s.add_argument(
        "--engine",
        action="append",
        choices=list(ENGINES),
        help="only this engine's baselines (repeatable; default: every installed engine, "
        "each in the modes it runs)",
    )
    s.add_argument(
        "--dir", help="baseline folder (default: compare/baselines, shipped with the package)"
    )
    s.add_argument(
        "--rrd-dir",
        default="agreement-failures",
        help="check: where the recordings of failing runs go (default agreement-failures/)",
    )


def _add_converge(sub) -> None:
    s = _subcommand(
        sub,
        "converge",
        _cmd_converge,
        "convergence study: MuJoCo's errors against timestep and contact settings",
        "Run MuJoCo on the scenario's analytic reference under timestep, "
        "contact solref/solimp, impratio, cone and pad-mass variants; report the errors "
        "before the first analytic event against the wall time (a speed–accuracy plot), "
        "the convergence rate, a least-squares fit of the contact settings and the "
        "settings it recommends.  Writes converge-SCENARIO.md, .png and .json.",
        scenario="a built-in scenario name or a TOML file",
    )
    _add_mode_filter(s, STUDY_MODES, "all of them")
    _add_out_folder(s)
    s.add_argument("--no-fit", action="store_true", help="skip the least-squares fit")
    s.add_argument(
        "--engine",
        choices=tuple(ENGINES),
        default="mujoco",
        help="whose settings to study (default mujoco); drake: timestep, solver and "
        "stiffness around Drake's chosen settings, its modes only, written to "
        "converge-SCENARIO-drake.md and .json",
    )


def _add_sweep(sub) -> None:
    s = _subcommand(
        sub,
        "sweep",
        _cmd_sweep,
        "run a sweep spec: one comparison per member, a resumable parquet table",
        "Run every member of the sweep spec (a base scenario, comparison modes, grid / "
        "list / random axes over scenario fields by dotted name) on a local process "
        "pool. Each finished member's row is kept in OUT/members/; running the same spec "
        "again skips them. Writes OUT/sweep.parquet, one row per member.",
    )
    s.add_argument("spec", help="a sweep spec (TOML)")
    s.add_argument("--out", help="output folder (default sweep-SPEC/, SPEC the file's stem)")
    s.add_argument(
        "--workers",
        type=int,
        default=None,
        help="processes (default: the cores this process may use; 1 runs in this one)",
    )
    s.add_argument(
        "--cluster",
        metavar="ADDRESS",
        help="run the members on the Dask distributed cluster whose scheduler is at "
        "ADDRESS (e.g. tcp://host:8786; its workers need twofinger installed); default: "
        "the local pool",
    )


def _add_report(sub) -> None:
    what = "regenerate reports/ from runs of every scenario and mode"
    _add_out_folder(_subcommand(sub, "report", _cmd_report, what))


#: The subcommands, in the order `twofinger --help` lists them.
SUBCOMMANDS = (
    _add_list,
    _add_check,
    _add_evaluate,
    _add_simulate,
    _add_reproduce,
    _add_export,
    _add_compare,
    _add_view,
    _add_baseline,
    _add_converge,
    _add_sweep,
    _add_report,
)


#: Exit codes (README, "Exit codes"): a script can tell a result from a failure.
EXIT_OK = 0  # finished
EXIT_NOT_FINISHED = 1  # ran, and a model did not finish (or a check did not pass): a finding
EXIT_BAD_INPUT = 2  # bad input or an output that cannot be written: nothing was run
EXIT_INTERNAL = 3  # a bug in twofinger: one line, the traceback with --debug
EXIT_SIGINT = 130  # interrupted (Ctrl-C), 128 + SIGINT
EXIT_SIGTERM = 143  # terminated, 128 + SIGTERM


class _Parser(argparse.ArgumentParser):
    """argparse's parser whose usage errors are one line (argparse prints the usage
    block first): ``twofinger: error: …`` and where to find the usage, exit 2."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see `{self.prog} --help`)\n")


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="twofinger",
        description="The analytic two-finger coupled-joint hand model beside MuJoCo.",
        epilog="Exit codes: 0 finished; 1 a model did not finish or a check failed; "
        "2 bad input or unwritable output (nothing ran); 3 internal error; "
        "130 interrupted; 143 terminated.",
    )
    p.add_argument("--debug", action="store_true", help="on an internal error, print the traceback")
    p.add_argument("--version", action="version", version=_version())
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for add in SUBCOMMANDS:
        add(sub)
    return p


def _version() -> str:
    """twofinger's version and the engines' it runs with (package metadata: no imports)."""
    from importlib import metadata

    def v(dist):
        try:
            return metadata.version(dist)
        except metadata.PackageNotFoundError:
            return "not installed"

    return f"twofinger {v('twofinger')} (mujoco {v('mujoco')}, rerun-sdk {v('rerun-sdk')})"


class _Terminated(BaseException):
    """SIGTERM, raised in the main thread so that outputs are cleaned up on the way out."""


def _on_sigterm(signum, frame):
    raise _Terminated


_SIGINTS: list[int] = []


def _on_sigint(signum, frame):
    """Ctrl-C, remembered: an import it breaks surfaces as an ImportError, not as a
    KeyboardInterrupt, and must still end as an interrupt."""
    _SIGINTS.append(signum)
    raise KeyboardInterrupt


def _commit(outputs: io.OutputSet) -> None:
    """Commit the run's output set; from then on SIGINT and SIGTERM change nothing.

    A signal during the commit, or any later one, finds the new set complete, so
    ending with 130 / 143 ("the previous outputs untouched") would misreport it.  The
    handlers go from holding the signals (:func:`compare.io.signals_held`) straight
    to :func:`_after_commit`: the command finishes its last lines and exits with its
    own code, the signal noted on stderr.  ``main`` puts the previous handlers back."""
    with io.signals_held(then=_after_commit) as got:
        got += outputs.commit()
    for signum in got[:1]:
        _after_commit(signum, None)


def _after_commit(signum, frame) -> None:
    name = signal.Signals(signum).name
    print(f"twofinger: {name} after the outputs were written: they are complete", file=sys.stderr)


_SHOW_WARNING = warnings.showwarning


def _show_note(message, category, filename, lineno, file=None, line=None) -> None:
    """twofinger's own warnings (a discarded compiled-code cache) as one line on
    stderr; any other warning as Python shows it."""
    from analytic.jit import CacheWarning

    if issubclass(category, CacheWarning) or category.__name__ == "RenderWarning":
        print(f"twofinger: note: {message}", file=sys.stderr)
    else:
        _SHOW_WARNING(message, category, filename, lineno, file, line)


def _route_mujoco_warnings() -> None:
    """MuJoCo's warnings to stderr instead of its default handler, which also appends
    them to a MUJOCO_LOG.TXT in the current folder: a command writes only the outputs
    asked for.  The plant still detects every warning by MuJoCo's counters and reports
    it with its time (PlantError, the summary's status)."""
    import mujoco

    mujoco.set_mju_user_warning(lambda text: print(f"MuJoCo warning: {text}", file=sys.stderr))


def _runs_mujoco(func) -> bool:
    return func in (_cmd_compare, _cmd_baseline, _cmd_converge, _cmd_report)


def main(argv=None) -> int:
    main_thread = threading.current_thread() is threading.main_thread()
    if main_thread:
        previous = (
            signal.signal(signal.SIGTERM, _on_sigterm),
            signal.signal(signal.SIGINT, _on_sigint),
        )
    _SIGINTS.clear()
    args = None
    notes = warnings.catch_warnings()
    notes.__enter__()
    warnings.showwarning = _show_note
    try:
        args = build_parser().parse_args(argv)
        if getattr(args, "render", False):
            from compare.output.render import prepare_gl

            prepare_gl()  # before anything imports MuJoCo, which reads MUJOCO_GL then
        if _runs_mujoco(args.func):
            _route_mujoco_warnings()
        return args.func(args)
    except ParameterError as err:
        print(f"twofinger: error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except BrokenPipeError:  # output piped into a pager that quit
        return EXIT_OK
    except OSError as err:  # an output path that cannot be written
        where = err.filename or "the outputs"  # a full disk may name no file
        print(f"twofinger: error: cannot write {where}: {err.strerror or err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("twofinger: interrupted", file=sys.stderr)
        return EXIT_SIGINT
    except _Terminated:
        print("twofinger: terminated", file=sys.stderr)
        return EXIT_SIGTERM
    except Exception as err:  # a bug: say so in one line, not as a traceback
        if _SIGINTS:  # Ctrl-C broke something on its way (an extension's import)
            print("twofinger: interrupted", file=sys.stderr)
            return EXIT_SIGINT
        debug = args is not None and args.debug
        if debug:
            traceback.print_exc()
        where = "" if debug else " (run with --debug for the traceback)"
        print(f"twofinger: internal error: {type(err).__name__}: {err}{where}", file=sys.stderr)
        return EXIT_INTERNAL
    finally:
        notes.__exit__(None, None, None)
        if main_thread:
            signal.signal(signal.SIGTERM, previous[0])
            signal.signal(signal.SIGINT, previous[1])


if __name__ == "__main__":
    sys.exit(main())
