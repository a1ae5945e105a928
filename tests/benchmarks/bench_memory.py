"""Benchmark: where `twofinger compare paper-disk` spends its memory and its time —
the peak RSS and the wall time of the command end to end (a fresh process each run,
with and without ``--rrd``; medians of interleaved runs, optionally beside another
checkout in the same run), and, in one fresh process, the RSS and the peak RSS after
each stage: the interpreter, numpy, numba, MuJoCo, the package's imports, the analytic
run, the MuJoCo run, the local one-step errors, the rest of the metrics, Rerun's
import and the ``.rrd``.  Not a test: nothing is asserted.

    python tests/benchmarks/bench_memory.py [--repeats 5] [--against OTHER_CHECKOUT ...]
        [--scenario paper-disk] [--mode MODE] [--no-stages]

Without ``--mode`` the command is the README's quick start as it stands (no ``--mode``:
the CLI's default, ``compare.run.modes.DEFAULT``), and the stage table runs that mode.

``--against`` (repeatable) puts that checkout first on PYTHONPATH for its runs (e.g. a
``git worktree add /tmp/old <commit>``), so all use this environment's packages; each
is labelled by its folder's name.

RSS is resident memory as Linux counts it (``VmRSS``; the peak is ``ru_maxrss``):
shared library pages that were touched count, file-backed or not (numba's
libllvmlite.so is ~70 MB of it once a compiled function is loaded).  The stage table
splits it as ``/proc/self/smaps_rollup`` does: anonymous (the heap, numpy's arrays,
Python's objects, the libraries' private writes) and file-backed (the libraries' code
and read-only data as they are touched).  It also names the first importer of each
scipy subpackage the run loads.  The stages are
marked by wrapping the names ``compare.analyse.comparison`` calls (``run_analytic``,
``run_mujoco``, ``local_errors``); a stage whose name is gone is reported as such.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parents[2]
_RUN = "import sys; from compare.entry import main; sys.argv[0] = 'twofinger'; sys.exit(main())"


def _rss_mb() -> float:
    """This process's resident set now, MB (from /proc: Linux only)."""
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def _split_mb() -> tuple[float, float]:
    """(anonymous, file-backed) parts of this process's resident set now, MB."""
    got = {}
    with open("/proc/self/smaps_rollup") as f:
        for line in f:
            key, _, rest = line.partition(":")
            if key in ("Rss", "Anonymous"):
                got[key] = int(rest.split()[0]) / 1024
    return got["Anonymous"], got["Rss"] - got["Anonymous"]


def _first_importers() -> dict:
    """{scipy subpackage: the frame outside scipy and the import machinery that first
    imported it}, filled as the run imports them (an import hook)."""
    import importlib.abc
    import traceback

    seen: dict = {}

    class Hook(importlib.abc.MetaPathFinder):
        def find_spec(self, name, path, target=None):
            parts = name.split(".")
            if parts[0] == "scipy" and len(parts) == 2 and name not in seen:
                frames = [
                    f
                    for f in traceback.extract_stack()[:-1]
                    if "importlib" not in f.filename
                    and "<frozen" not in f.filename
                    and "/scipy/" not in f.filename
                ]
                f = frames[-1] if frames else None
                where = "/".join(Path(f.filename).parts[-2:]) if f else "?"
                seen[name] = f"{where}:{f.lineno} {f.name}" if f else "?"
            return None

    sys.meta_path.insert(0, Hook())
    return seen


def _peak_mb() -> float:
    """This process's peak resident set so far, MB (ru_maxrss is in KiB on Linux)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def _stages(scenario_name: str, mode: str | None, rrd: bool) -> list[tuple]:
    """In this (fresh) process: (stage, RSS MB, peak RSS MB, wall s since start,
    anonymous MB, file-backed MB) after each stage."""
    t0 = time.perf_counter()
    out = []
    importers = _first_importers()

    def mark(name):
        out.append((name, _rss_mb(), _peak_mb(), time.perf_counter() - t0, *_split_mb()))

    mark("interpreter")
    import numpy  # noqa: F401

    mark("numpy")
    import numba  # noqa: F401

    mark("numba (import)")
    import mujoco  # noqa: F401

    mark("mujoco (import)")
    import compare.cli  # noqa: F401

    mark("compare.cli")
    from compare.analyse import comparison
    from compare.run import modes, scenario

    mark("compare.analyse.comparison")
    mode = mode or modes.DEFAULT
    scn = scenario.load(scenario_name)
    seen = set()

    def staged(name: str, label: str, before: str | None = None) -> None:
        """Mark ``label`` after the first call of ``comparison.<name>`` (and ``before``
        ahead of it)."""
        fn = getattr(comparison, name, None)
        if fn is None:
            mark(f"({name} not found: its stage merged into the next)")
            return

        def call(*args, **kwargs):
            first = name not in seen
            seen.add(name)
            if first and before:
                mark(before)
            result = fn(*args, **kwargs)
            if first:
                mark(label)
            return result

        setattr(comparison, name, call)

    staged("run_analytic", "analytic run (numba's first use, the kernels)")
    staged("run_mujoco", "MuJoCo run (its plant, start, record)")
    staged("local_errors", "local one-step errors", before="metrics up to the local errors")
    result = comparison.compare(scn, mode)
    mark("rest of the metrics (compare returned)")
    if rrd:
        from compare.output.recording.comparison import write_recording

        mark("rerun (import)")
        with tempfile.TemporaryDirectory() as tmp:
            write_recording(
                Path(tmp) / "x.rrd",
                scn,
                mode,
                result.analytic,
                result.mujoco,
                result.summary,
                result.ensemble,
                drake=result.drake,
            )
        mark(".rrd written")
    scipy = sorted(m for m in sys.modules if m.split(".")[0] == "scipy" and m.count(".") == 1)
    out.append(("scipy subpackages loaded: " + (", ".join(scipy) or "none"),))
    for name, where in sorted(importers.items()):
        out.append((f"  {name} first imported from {where}",))
    out.append((f"mode {mode}; the package from {Path(comparison.__file__).parents[2]}",))
    return out


def _end_to_end(tree: Path, args: list[str], cwd: str) -> tuple[float, float, float]:
    """(wall s, CPU s, peak RSS MB) of one command in a fresh process, the package from
    ``tree`` (CPU: user + system, all its threads: less shaken than the wall time by
    other work on a shared machine, but blind to what runs in parallel)."""
    env = {**os.environ, "PYTHONPATH": str(tree)}
    t = time.perf_counter()
    proc = subprocess.Popen(
        [sys.executable, "-c", _RUN, *args],
        env=env,
        cwd=cwd,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    _, status, usage = os.wait4(proc.pid, 0)  # this child's own rusage
    wall = time.perf_counter() - t
    proc.returncode = os.waitstatus_to_exitcode(status)
    err = proc.stderr.read().decode()
    proc.stderr.close()
    if proc.returncode not in (0, 1):  # 1: a model did not finish, still a run
        raise RuntimeError(f"{' '.join(args)} failed ({proc.returncode}): {err[-500:]}")
    return wall, usage.ru_utime + usage.ru_stime, usage.ru_maxrss / 1024


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument(
        "--against", type=Path, action="append", default=[], help="another checkout, run beside"
    )
    ap.add_argument("--scenario", default="paper-disk")
    ap.add_argument("--mode", help="default: none given, the CLI's own default mode")
    ap.add_argument("--no-stages", action="store_true", help="only the end-to-end runs")
    ap.add_argument("--child-stages", choices=("plain", "rrd"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child_stages:  # the fresh process of the stage table
        print(json.dumps(_stages(args.scenario, args.mode, args.child_stages == "rrd")))
        return 0
    trees = {"this": HERE} | {p.resolve().name: p.resolve() for p in args.against}
    base = ["compare", args.scenario, *(["--mode", args.mode] if args.mode else [])]
    commands = {
        "without --rrd": [*base, "--summary", "s.json"],
        "with --rrd": [*base, "--summary", "s.json", "--rrd", "a.rrd"],
    }
    runs: dict[tuple[str, str], list[tuple[float, float, float]]] = {}
    with tempfile.TemporaryDirectory() as cwd:  # the outputs stay out of the repo
        for tree in trees.values():  # warm-up: a cold numba cache or page cache is not it
            _end_to_end(tree, base, cwd)
        for _ in range(args.repeats):
            for label, tree in trees.items():
                for name, cmd in commands.items():
                    runs.setdefault((name, label), []).append(_end_to_end(tree, cmd, cwd))
    print(
        f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, Python "
        f"{platform.python_version()}; `twofinger {' '.join(base)}` end to end: medians of "
        f"{args.repeats} interleaved runs (fresh processes, after one warm-up run each)"
    )
    for name in commands:
        for label in trees:
            walls, cpus, peaks = zip(*runs[(name, label)], strict=True)
            print(
                f"  {name:14s} {label:10s}  wall {statistics.median(walls):5.2f} s "
                f"(min {min(walls):.2f})  CPU {statistics.median(cpus):5.2f} s  "
                f"peak RSS {statistics.median(peaks):6.1f} MB (max {max(peaks):.1f})"
            )
    if args.no_stages:
        return 0
    for label, tree in trees.items():
        env = {**os.environ, "PYTHONPATH": str(tree)}
        cmd = [sys.executable, __file__, "--child-stages", "rrd", "--scenario", args.scenario]
        cmd += ["--mode", args.mode] if args.mode else []
        got = subprocess.run(cmd, env=env, capture_output=True, text=True, check=True)
        stages = json.loads(got.stdout.strip().splitlines()[-1])
        print(f"\nRSS by stage ({label}: {tree}), one fresh process:")
        head = f"{'stage':48s} {'RSS MB':>7s} {'+MB':>6s} {'+anon':>6s} {'+file':>6s}"
        print(f"  {head} {'peak MB':>8s} {'at s':>6s}")
        prev = (0.0, 0.0, 0.0)
        for row in stages:
            if len(row) == 1:
                print(f"  {row[0]}")
                continue
            name, rss, peak, at, anon, file = row
            d = " ".join(f"{x:+6.1f}" for x in (rss - prev[0], anon - prev[1], file - prev[2]))
            print(f"  {name:48s} {rss:7.1f} {d} {peak:8.1f} {at:6.2f}")
            prev = (rss, anon, file)
    return 0


if __name__ == "__main__":
    sys.exit(main())
