"""The ``twofinger`` command line: a thin front end over compare/ and analytic/.

Exit codes: 0 success, 1 the run failed (e.g. no IK solution), 2 bad input.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys

from analytic.errors import ParameterError
from compare import io
from compare.run import scenario
from compare.run.modes import CONTROL_RATE, MODE_SOURCES, MODES, STUDY_MODES


def _cmd_list(args) -> int:
    for name in scenario.builtin_names():
        print(f"{name:16s} {scenario.load(name).description}")
    return 0


def _cmd_check(args) -> int:
    from analytic.params import describe

    scn = scenario.load(args.file)
    sys_ = scn.system
    out = {
        "name": scn.name,
        "source": scn.source,
        "hand": describe(sys_.hand),
        "object": {
            "type": type(sys_.obj).__name__,
            **describe(sys_.obj),
            "m": sys_.obj.m,
            "rho": sys_.obj.rho,
            "area": sys_.obj.area,
        },
        "mu": sys_.mu,
        "gravity": sys_.gravity,
        "variant": sys_.variant,
        "task": describe(scn.task),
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
            f"  paper - exact variant, max |difference| = {result['paper_minus_exact_max_abs']:.3e}"
        )
    if args.summary:
        print(f"  summary written to {args.summary}")
    return 0 if result["status"] == "ok" else 1


def _cmd_simulate(args) -> int:
    from analytic.errors import TwofingerError
    from analytic.simulate import SimOptions
    from compare.run.analytic_run import run_analytic

    scn = scenario.load(args.scenario)
    if args.variant:
        import dataclasses

        scn = dataclasses.replace(scn, system=dataclasses.replace(scn.system, variant=args.variant))
    options = SimOptions(sample_rate=args.rate)
    if args.out:
        io.check_writable(args.out)
    print(
        f"simulating {scn.name} ({args.model}, {scn.system.variant} variant, "
        f"{scn.task.duration:g} s) ...",
        flush=True,
    )
    try:
        run = run_analytic(scn, options)
    except TwofingerError as err:  # infeasible start: nothing was simulated
        print(f"twofinger: error: infeasible start: {type(err).__name__}: {err}", file=sys.stderr)
        return 2
    res = run.result
    print(f"  {res.status}: {res.message} ({run.wall_time:.3f} s, {res.nfev} evaluations)")
    print(f"  initial modes {res.modes[0].label}")
    for e in res.events:
        print(f"  t = {e.t:.4f} s  {e.kind:15s} {e.before} -> {e.after or 'end'}")
    if args.out:
        io.write_parquet(args.out, run.columns, run.metadata)
        print(f"  {len(run.columns['t'])} rows written to {args.out}")
    return 0 if res.success else 1


def _cmd_reproduce(args) -> int:
    from compare.output.reproduction import reproduce

    print(f"running the paper's scenarios, writing to {args.out}/ ...", flush=True)
    path = reproduce(args.out)
    print(f"  wrote {path}")
    return 0


def _cmd_export(args) -> int:
    from mujoco_model.build import to_xml

    scn = scenario.load(args.scenario)
    io.write_atomic(args.out, to_xml(scn.system, scn.mujoco))
    print(
        f"{scn.name}: MJCF written to {args.out} (open it with `python -m mujoco.viewer "
        f"--mjcf={args.out}` on a machine with a display)"
    )
    return 0


def _cmd_compare(args) -> int:
    from analytic.errors import TwofingerError
    from compare.analyse.comparison import compare

    scn = scenario.load(args.scenario)
    for out_path in (args.summary, args.rrd):
        if out_path:
            io.check_writable(out_path)
    if args.trajectories:
        io.check_writable(args.trajectories, directory=True)
    print(f"comparing {scn.name} ({args.mode}) ...", flush=True)
    try:
        out = compare(scn, args.mode, control_rate=args.control_rate, mode_source=args.mode_source)
    except TwofingerError as err:
        print(f"twofinger: error: infeasible start: {type(err).__name__}: {err}", file=sys.stderr)
        return 2
    s = out["summary"]
    print(
        f"  analytic: {s['status']['analytic']}; mujoco: {s['status']['mujoco']} "
        f"{s['status']['mujoco_message']}".rstrip()
    )
    if s.get("mujoco", {}).get("drive"):
        print(f"  drive: {s['mujoco']['drive']}")
    if s.get("early", {}).get("samples"):
        e = s["early"]
        c1, c2 = e["contact1"], e["contact2"]
        print(
            f"  before the first analytic event ({e['window_s'][0]:.3f}–{e['window_s'][1]:.3f} "
            f"s): no force {100 * c1['no_force']:.1f} / {100 * c2['no_force']:.1f} %, raw "
            f"modes agree {100 * c1['raw_mode_agreement']:.1f} / "
            f"{100 * c2['raw_mode_agreement']:.1f} %, |Δc| ≤ {1e6 * e['c_m_max']:.1f} µm, "
            f"|Δψ| ≤ {1e3 * e['psi_rad_max']:.2f} mrad"
        )
    for name, v in s.get("divergence", {}).get("signals", {}).items():
        cause, mech = v["cause"], v.get("mechanism")
        onset = "none" if v["onset"] is None else f"{v['onset']:.3f} s"
        if v["max"] is None:
            print(f"  {name:7s} no samples to compare (MuJoCo's contact never carried force)")
            continue
        why = f": {mech['mechanism']} — {mech['text']}" if mech else ""
        if cause:
            why += f" (last event: {cause['kind']}, {cause['source']}, t = {cause['t']:.3f} s)"
        print(f"  {name:7s} max {v['max']:.3g}  onset {onset}{why}".rstrip())
    for name, g in s.get("goal", {}).items():
        if g is None:
            print(f"  goal ({name}): not reached (the run failed)")
            continue
        print(
            f"  goal ({name}): |c − c_d| = {g['c_error'] * 1e3:.2f} mm, "
            f"ψ − ψ_d = {g['psi_error']:+.4f} rad"
        )
    if args.summary:
        io.write_json(args.summary, s)
        print(f"  summary written to {args.summary}")
    if args.rrd:
        from compare.output.recording import write_recording

        write_recording(args.rrd, scn, args.mode, out["analytic"], out["mujoco"], s)
        print(
            f"  recording written to {args.rrd} (open it with `twofinger view {args.rrd}` "
            f"or `rerun {args.rrd} --web-viewer`)"
        )
    if args.trajectories:
        from pathlib import Path

        meta = {
            "twofinger.scenario": scn.name,
            "twofinger.mode": args.mode,
            "twofinger.status": s["status"],
        }
        io.write_parquet(
            Path(args.trajectories) / "analytic.parquet",
            out["analytic"],
            {**meta, "twofinger.model": "analytic"},
        )
        if out["mujoco"] is not None:
            io.write_parquet(
                Path(args.trajectories) / "mujoco.parquet",
                out["mujoco"],
                {
                    **meta,
                    "twofinger.model": "mujoco",
                    "twofinger.manifest": s["mujoco"]["manifest"],
                },
            )
        print(f"  trajectories written to {args.trajectories}/")
    ok = s["status"]["analytic"] == "finished" and s["status"]["mujoco"] == "finished"
    return 0 if ok else 1


def _cmd_baseline(args) -> int:
    from compare.analyse import baseline
    from compare.analyse.comparison import compare

    names = args.scenarios or scenario.builtin_names()
    for name in names:
        if name not in scenario.builtin_names():
            raise ParameterError(
                f"baseline scenario {name!r} is not built in; one of "
                f"{', '.join(scenario.builtin_names())}"
            )
    directory = args.dir or baseline.default_dir()
    failed = 0
    for name in names:
        scn = scenario.load(name)
        for mode in args.mode or MODES:
            path = baseline.path_for(directory, name, mode)
            old = baseline.load(path) if path.exists() else None
            if args.action == "update":
                print(f"{name} / {mode}: running it and its probe ensemble ...", flush=True)
                doc, out = baseline.build(scn, mode)
                if old is None:
                    print("  new baseline")
                else:
                    devs = baseline.check(old, out)
                    print(f"  {len(devs)} quantities moved beyond the committed bands")
                    for d in devs[:20]:
                        print(f"    {d}")
                    diff = baseline.quantity_diff(old, doc, str(path))
                    changed = sum(1 for x in diff if x.startswith("+") and not x.startswith("+++"))
                    print(f"  text diff: {changed} lines changed")
                    for line in baseline.provenance_changes(old, doc):
                        print(f"    made with: {line}")
                    for line in diff[:60]:
                        print(f"    {line}")
                    if len(diff) > 60:
                        print(f"    ... {len(diff) - 60} more diff lines")
                baseline.write(doc, path)
                print(f"  written to {path}")
            else:
                if old is None:
                    print(f"{name} / {mode}: no baseline at {path}", file=sys.stderr)
                    failed += 1
                    continue
                out = compare(scn, mode)
                devs = baseline.check(old, out)
                if not devs:
                    print(f"{name} / {mode}: agrees with its baseline")
                    continue
                failed += 1
                rrd = baseline.keep_recording(args.rrd_dir, scn, mode, out)
                print(baseline.report(name, mode, devs, doc=old, out=out) + f"\n  recording: {rrd}")
    return 1 if failed else 0


def _cmd_view(args) -> int:
    import shutil
    import subprocess
    from pathlib import Path

    if not Path(args.file).is_file():
        print(f"twofinger: error: no such recording {args.file!r}", file=sys.stderr)
        return 2
    exe = shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))
    cmd = [exe, args.file] + (["--web-viewer", "--renderer", "webgl"] if args.web else [])
    print("running: " + " ".join(cmd), flush=True)
    return subprocess.call(cmd)


def _cmd_report(args) -> int:
    from compare.output.report import write_reports

    print(f"running every built-in scenario in every mode, writing {args.out}/ ...", flush=True)
    print(f"  wrote {write_reports(args.out)}")
    return 0


def _cmd_converge(args) -> int:
    from compare.analyse.converge import study
    from compare.output.report import write_converge

    scn = scenario.load(args.scenario)
    modes = tuple(args.mode or STUDY_MODES)
    print(f"convergence study of {scn.name} ({', '.join(modes)}) ...", flush=True)
    result = study(
        scn, modes, with_fit=not args.no_fit, progress=lambda s: print(f"  {s}", flush=True)
    )
    path = write_converge(result, args.out)
    rec = result["recommended"]
    print(f"  wrote {path} ({result['wall_s']:.0f} s)")
    if rec is not None:
        same = not rec["settings"]
        print(
            "  recommended: "
            + ("the scenario's own settings" if same else str(rec["settings"]))
            + f" — {rec['reason']}"
        )
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="twofinger",
        description="The analytic two-finger coupled-joint hand model beside MuJoCo.",
    )
    sub = p.add_subparsers(dest="command", required=True)
    s = sub.add_parser("list", help="list the built-in scenarios")
    s.set_defaults(func=_cmd_list)
    s = sub.add_parser("check-scenario", help="validate a scenario and print its parameters")
    s.add_argument("file", help="a built-in scenario name or a TOML file")
    s.set_defaults(func=_cmd_check)
    s = sub.add_parser(
        "evaluate",
        help="evaluate the analytic equations at a scenario's start and goal",
        description="Inverse kinematics at the start and goal poses, contact geometry and "
        "validity, and at rest the contact forces, M, C, N and the PD torque (50) under "
        "every contact-mode hypothesis, in both model variants.",
    )
    s.add_argument("scenario", help="a built-in scenario name (`twofinger list`) or a TOML file")
    s.add_argument("--summary", metavar="FILE.json", help="write the full summary as JSON")
    s.set_defaults(func=_cmd_evaluate)
    s = sub.add_parser(
        "simulate",
        help="run a scenario through a model and write its trajectory",
        description="The θ-driven run of the paper's §VII: IK for θ_0 and θ_d, the PD error "
        "dynamics (51)/(52), the object's motion with contact modes switching over time. "
        "Writes the trajectory as a parquet table (fixed-rate samples plus every event "
        "time) with the resolved parameters, versions and status in its metadata.",
    )
    s.add_argument("scenario", help="a built-in scenario name (`twofinger list`) or a TOML file")
    s.add_argument(
        "--model",
        choices=["analytic"],
        default="analytic",
        help="which model runs it (MuJoCo runs against it with `twofinger compare`)",
    )
    s.add_argument("--out", metavar="FILE.parquet", help="write the trajectory table")
    s.add_argument("--rate", type=float, default=1000.0, help="sample rate, Hz (default 1000)")
    s.add_argument(
        "--variant", choices=["exact", "paper"], help="override the scenario's model variant"
    )
    s.set_defaults(func=_cmd_simulate)
    s = sub.add_parser(
        "reproduce",
        help="re-plot the paper's Fig. 3, 4, 6 from our runs and compare its numbers",
    )
    s.add_argument("--out", default="reports", help="output folder (default reports/)")
    s.set_defaults(func=_cmd_reproduce)
    s = sub.add_parser(
        "export-mjcf",
        help="write a scenario's MuJoCo model as standalone MJCF",
        description="The MJCF MuJoCo loads on its own: the hand with ε-coupled joints, "
        "BH8-282 link inertias, link contact boxes on the analytic link lines, and the "
        "object as a planar free body, with the scenario's contact and solver settings.",
    )
    s.add_argument("scenario", help="a built-in scenario name (`twofinger list`) or a TOML file")
    s.add_argument("--out", required=True, metavar="FILE.xml", help="where to write the MJCF")
    s.set_defaults(func=_cmd_export)
    s = sub.add_parser(
        "compare",
        help="run a scenario through both models and summarise where they diverge",
        description="The analytic run and MuJoCo on the same task: 'kinematic' (MuJoCo's "
        "fingers follow the analytic θ(t), contact faces on normal-only pads), "
        "'kinematic-rigid' (the same with rigid faces), 'replay' (the analytic τ(t) open "
        "loop) or "
        "'closed-loop' (the PD law (50) on MuJoCo's state). Prints per-signal divergence "
        "onsets and their causes; writes a JSON summary, a Rerun recording and, "
        "optionally, both trajectories as parquet.",
    )
    s.add_argument("scenario", help="a built-in scenario name (`twofinger list`) or a TOML file")
    s.add_argument("--mode", choices=MODES, default="kinematic")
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
        "prediction or from MuJoCo's contacts",
    )
    s.add_argument("--summary", metavar="FILE.json", help="write the summary as JSON")
    s.add_argument("--rrd", metavar="FILE.rrd", help="write the Rerun recording")
    s.add_argument("--trajectories", metavar="DIR", help="write both runs' tables there")
    s.set_defaults(func=_cmd_compare)
    s = sub.add_parser(
        "view",
        help="open a recording in the Rerun viewer",
        description="The native viewer needs a display and GPU; --web serves the web viewer "
        "on localhost (WebGL), for machines without them.",
    )
    s.add_argument("file", help="an .rrd written by `twofinger compare --rrd`")
    s.add_argument("--web", action="store_true", help="serve the web viewer on localhost")
    s.set_defaults(func=_cmd_view)
    s = sub.add_parser(
        "baseline",
        help="regenerate or check the agreement baselines (compare/baselines/)",
        description="Agreement baselines: per built-in scenario × comparison mode, the "
        "summary metrics, labels and golden series with their tolerance bands. 'update' "
        "reruns them on purpose (with the probe ensemble that sets the MuJoCo bands) and "
        "prints what changed against the committed ones; 'check' runs the comparisons "
        "and reports every quantity outside its band.",
    )
    s.add_argument("action", choices=["update", "check"])
    s.add_argument("scenarios", nargs="*", help="built-in scenario names (default: all)")
    s.add_argument(
        "--mode",
        action="append",
        choices=MODES,
        help="only this comparison mode (repeatable; default: all)",
    )
    s.add_argument(
        "--dir", help="baseline folder (default: compare/baselines, shipped with the package)"
    )
    s.add_argument(
        "--rrd-dir",
        default="agreement-failures",
        help="check: where the recordings of failing runs go (default agreement-failures/)",
    )
    s.set_defaults(func=_cmd_baseline)
    s = sub.add_parser(
        "converge",
        help="convergence study: MuJoCo's errors against timestep and contact settings",
        description="Run MuJoCo on the scenario's analytic reference under timestep, "
        "contact solref/solimp, impratio, cone and pad-mass variants; report the errors "
        "before the first analytic event against the wall time (a speed–accuracy plot), "
        "the convergence rate, a least-squares fit of the contact settings and the "
        "settings it recommends.  Writes converge-SCENARIO.md, .png and .json.",
    )
    s.add_argument("scenario", help="a built-in scenario name or a TOML file")
    s.add_argument(
        "--mode",
        action="append",
        choices=STUDY_MODES,
        help="only this comparison mode (repeatable; default: these three)",
    )
    s.add_argument("--out", default="reports", help="output folder (default reports/)")
    s.add_argument("--no-fit", action="store_true", help="skip the least-squares fit")
    s.set_defaults(func=_cmd_converge)
    s = sub.add_parser("report", help="regenerate reports/ from runs of every scenario and mode")
    s.add_argument("--out", default="reports", help="output folder (default reports/)")
    s.set_defaults(func=_cmd_report)
    return p


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except ParameterError as err:
        print(f"twofinger: error: {err}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # output piped into a pager that quit
        return 0
    except OSError as err:  # an output path that cannot be written
        print(
            f"twofinger: error: cannot write {err.filename or ''}: {err.strerror or err}",
            file=sys.stderr,
        )
        return 2


if __name__ == "__main__":
    sys.exit(main())
