"""The MuJoCo side's kernels compiled ahead, in a second process, while a first run
compiles the analytic model's.

On an empty kernel cache the first ``twofinger compare`` spends most of its time in
numba typing and lowering the model's kernels, one after another on one core.  The
MuJoCo side's (the kinematic drive's stepping loop, ``mujoco_model.stepping._loop``,
and the contact decoding's two passes, ``mujoco_model.contacts._choose`` and
``_link_readings``: ~2.5 s of it) are needed only once the analytic run is done, and
they call no analytic kernel.  The command line starts this module in a second
process as its first compile starts (:class:`compare.cli.progress.CompileNote`); it
compiles them into the same cache on another core meanwhile (~2 s, imports included),
and the run loads them from there (numba looks in the cache when a kernel is first
called; had the run got there first, it would compile them itself, as without this).
Measured side by side on a 2-core machine: the first ``compare paper-disk`` took
15.5–20.0 s against 17.6–20.7 s without it (four pairs, interleaved; docs/speed.md).
Compiling the 1 kHz table's kernels ahead too (they call the evaluation: the second
process then compiles it as well) made the first run no faster there: the two
processes compete.  On one core this one would only compete: it is not started there.

    python -m compare.run.ahead SCENARIO
"""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np


def compile_mujoco_side(name: str) -> dict[str, list[str]]:
    """A few steps of the kinematic drive on the scenario's plant, built as a
    comparison builds it (pads, no skybox), from its model's initial state: the loop
    and the decoding compile, or load, with the types a comparison calls them with.
    Returns each kernel's signatures (:func:`signatures`)."""
    from compare.run import scenario
    from mujoco_model.plant import Plant

    scn = scenario.load(name)
    plant = Plant(scn.system, scn.mujoco, pads=True, sky=False)
    n, ix = 3, plant.ix
    theta = np.tile(plant.data.qpos[[ix.qpos["f1_upper"], ix.qpos["f2_upper"]]], (n, 1))
    plant.run_prescribed(theta, np.zeros((n, 2)), np.zeros((n, 2)))
    return signatures()


def signatures() -> dict[str, list[str]]:
    """The signatures this process has of the kernels compiled ahead."""
    from mujoco_model import contacts, stepping

    kernels = (stepping._loop, contacts._choose, contacts._link_readings)
    return {k.py_func.__name__: sorted(str(s) for s in k.signatures) for k in kernels}


def start(name: str) -> subprocess.Popen | None:
    """:func:`compile_mujoco_side` in a second process, silent, with this one's
    environment (so the same cache); None where this process has one core only, or
    where no process can be started (the run then compiles everything itself)."""
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    if (cores or 1) < 2:
        return None
    try:
        return subprocess.Popen(
            [sys.executable, "-m", "compare.run.ahead", name],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
    except OSError:  # no process to spare (a limit, no executable): nothing lost
        return None


if __name__ == "__main__":
    compile_mujoco_side(sys.argv[1])
