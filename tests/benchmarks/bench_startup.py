"""Benchmark: how long a `twofinger` command takes to start, interpreter included —
`list`, `--version`, `compare --help` and `compare paper-disk` end to end — as medians
of interleaved runs, optionally beside another checkout of the project in the same run
(ratios measured side by side; these machines are shared and noisy).  Not a test.

    python tests/benchmarks/bench_startup.py [--repeats 7] [--against OTHER_CHECKOUT]

``--against`` puts that checkout first on PYTHONPATH for its runs (e.g. a
``git worktree add /tmp/old <commit>``), so both use this environment's packages.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parents[2]
COMMANDS = {
    "list": ["list"],
    "--version": ["--version"],
    "compare --help": ["compare", "--help"],
    "compare paper-disk": ["compare", "paper-disk"],
}
_RUN = "import sys; from compare.entry import main; sys.argv[0] = 'twofinger'; sys.exit(main())"


def _time(tree: Path, args: list[str], cwd: str) -> float:
    env = {**os.environ, "PYTHONPATH": str(tree)}
    t = time.perf_counter()
    subprocess.run(
        [sys.executable, "-c", _RUN, *args], env=env, cwd=cwd, capture_output=True, check=True
    )
    return time.perf_counter() - t


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--against", type=Path, help="another checkout, timed beside this one")
    args = ap.parse_args(argv)
    trees = {"this": HERE} | ({"other": args.against.resolve()} if args.against else {})
    times: dict[tuple[str, str], list[float]] = {}
    with tempfile.TemporaryDirectory() as cwd:  # outputs (none asked for) stay out of the repo
        for _ in range(args.repeats):
            for label, tree in trees.items():
                for name, cmd in COMMANDS.items():
                    times.setdefault((name, label), []).append(_time(tree, cmd, cwd))
    print(
        f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}; median of {args.repeats} interleaved runs"
    )
    for name in COMMANDS:
        this = statistics.median(times[(name, "this")])
        line = f"  {name:20s} {this:6.3f} s"
        if "other" in trees:
            other = statistics.median(times[(name, "other")])
            line += f"   other {other:6.3f} s   other/this {other / this:4.1f}×"
        print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
