"""The ``baseline`` command: each chosen case updated (rebuilt and written, with what
changed) or checked against its committed baseline, behind a progress bar.  What it
runs and decides is in compare/analyse/ (``baseline_cases``, ``baseline_build``,
``baseline_check``, ``baseline_files``); this module prints it."""

from __future__ import annotations

import sys

from compare.cli.progress import Progress
from compare.run import scenario


def cmd_baseline(args) -> int:
    from compare.analyse import baseline_cases, baseline_files

    names = baseline_cases.scenarios(args.scenarios)
    directory = args.dir or baseline_files.default_dir()
    chosen, left_out = baseline_cases.engines(args.engine)
    for name, why in left_out.items():
        print(f"twofinger: note: {name}'s baselines left out: {why}", file=sys.stderr)
    cases = baseline_cases.select(names, args.mode, chosen)
    failed = 0
    with Progress(len(cases), f"baseline {args.action}", echo=False) as bar:
        for case in cases:
            name, mode, engine = case
            scn = scenario.load(name)
            bar(_case(*case))
            path = baseline_files.path_for(directory, name, mode, engine)
            old = baseline_files.load_old(path, args.action == "update", bar.write, *case)
            if args.action == "update":
                _baseline_update(scn, case, path, old, bar.write)
            else:
                failed += _baseline_check(args, scn, case, path, old, bar.write)
    return 1 if failed else 0


def _case(name: str, mode: str, engine: str) -> str:
    return f"{name} / {mode}" + ("" if engine == "mujoco" else f" / {engine}")


def _print_baseline_changes(old: dict, doc: dict, out: dict, path, say=print) -> None:
    """What a rebuilt baseline changes against the committed one: bands, text diff, provenance."""
    from compare.analyse import baseline_check, baseline_files

    devs = baseline_check.check(old, out)
    say(f"  {len(devs)} quantities moved beyond the committed bands")
    for d in devs[:20]:
        say(f"    {d}")
    diff = baseline_files.quantity_diff(old, doc, str(path))
    changed = sum(1 for x in diff if x.startswith("+") and not x.startswith("+++"))
    say(f"  text diff: {changed} lines changed")
    for line in baseline_files.provenance_changes(old, doc):
        say(f"    made with: {line}")
    for line in diff[:60]:
        say(f"    {line}")
    if len(diff) > 60:
        say(f"    ... {len(diff) - 60} more diff lines")


def _baseline_update(scn, case, path, old: dict | None, say=print) -> None:
    """Rebuild one baseline (with its probe ensemble), print what changed and write it."""
    from compare.analyse import baseline_build, baseline_files

    _, mode, engine = case
    say(f"{_case(*case)}: running it and its probe ensemble ...")
    doc, out = baseline_build.build(scn, mode, engine)
    if old is None:
        say("  new baseline")
    else:
        _print_baseline_changes(old, doc, out, path, say)
    baseline_files.write(doc, path)
    say(f"  written to {path}")


def _baseline_check(args, scn, case, path, old: dict | None, say=print) -> bool:
    """Run one comparison against its baseline; True (and a report) if it fails."""
    from compare.analyse import baseline_check

    name, mode, engine = case
    if old is None:
        print(f"{_case(*case)}: no baseline at {path}", file=sys.stderr)
        return True
    devs, out, rrd = baseline_check.run_check(scn, mode, engine, old, args.rrd_dir)
    if not devs:
        say(f"{_case(*case)}: agrees with its baseline")
        return False
    say(baseline_check.report(name, mode, devs, doc=old, out=out) + f"\n  recording: {rrd}")
    return True
