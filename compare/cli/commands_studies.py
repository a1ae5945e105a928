"""The commands that run many comparisons behind a progress bar: report, converge and
sweep."""

from __future__ import annotations

import sys
from pathlib import Path

from analytic.errors import ParameterError
from compare.cli.process import EXIT_NOT_FINISHED
from compare.cli.progress import Progress
from compare.run import scenario
from compare.run.modes import STUDY_MODES


def cmd_report(args) -> int:
    from compare.output.report.comparisons import report_steps, write_reports

    print(f"running every built-in scenario in every mode, writing {args.out}/ ...", flush=True)
    with Progress(report_steps(), "report") as bar:
        path = write_reports(args.out, progress=bar)
    print(f"  wrote {path}")
    return 0


def cmd_converge(args) -> int:
    from compare.analyse.converge import study, study_steps
    from compare.output.report.converge import write_converge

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


def cmd_sweep(args) -> int:
    from compare.analyse.sweep import NoWorkersError, pending, sweep
    from compare.run import sweep_spec as specs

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
        from compare.output.map_figures import write_map

        drawn = write_map(spec, table, out, "map")
        print(f"  wrote {drawn['png']} and {drawn['rrd']}: {drawn['text']}")
    return 0
