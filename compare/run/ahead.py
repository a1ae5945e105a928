"""Kernels compiled in a second process while a first run compiles the others.

On an empty kernel cache the first ``twofinger compare`` spends most of its time in
numba typing and lowering the model's kernels, one after another on one core.  Most
of that work is one chain, each kernel needing the types of those it calls: the
inverse kinematics' scan, the geometry, the evaluation of the equations, the
integrator's step and loop.  But some kernels hang off that chain without needing
anything of it: the force map with the sliding, rolling and edge contact forces it
calls, the hand's dynamics, the evaluation's velocities, slip accelerations and
energies, the integrator's event values and dense output, and the MuJoCo side's
stepping loop and contact decoding (``KERNELS``: ~⅓ of the work).  The types they
are called with are fixed by the flat buffers they take, not by the run's results.

The command line starts ``python -m compare.run.ahead SCENARIO`` as its first compile
starts (:class:`compare.cli.progress.CompileNote`).  That process compiles those
kernels into the run's cache, each with the types the run calls it with, and reports
each one when it is done (``ready NAME`` on stdout, or ``failed NAME: why``).  The
run, on reaching one of them (:data:`analytic.jit.before_compile`: from Python or
from a kernel it compiles), waits for its report, then loads it from the cache.  A
process that ended without reporting a kernel, or failed on it, leaves the run to
compile it itself, as without this.  On one core the two would only compete: no
process is started there.

Measured side by side on a 2-core machine: docs/speed.md.

    python -m compare.run.ahead SCENARIO
"""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Callable

import numpy as np

_F1, _F2, _I, _F = "float64[::1]", "float64[:, ::1]", "int64", "float64"

#: The kernels the second process compiles, in the order the run reaches them, by
#: the name :data:`analytic.jit.before_compile` is called with, and the argument
#: types the run's kernels call them with (numba's notation; the MuJoCo side's come
#: from a few steps of its drive, :func:`compile_mujoco_side`).
KERNELS = {
    "analytic.contact.force_map_kernel": (_F1, _F1, _F1, _I, _I, _I, _I, _F1, _F1),
    "analytic.hybrid.edge_length_k": (_F1, _F1, _I, _I, _I),
    "analytic.dynamics.hand_kernel": (_F1, _F1, _F1, _F, _F, _F1),
    "analytic.contact.velocity_kernel": (_F1, _F1, _F1, _F1),
    "analytic.contact.slip_acceleration_k": (_F1, _F1, _F, _F, _F, _I),
    "analytic.dynamics.hand_energy_k": (_F1, _F1, _F, _F),
    "analytic.geometry.object_energy_k": (_F1, _F1, _F1),
    "analytic.rk._value": (_F2, _I, _F, _F, _F1),
    "analytic.rk.dense_at": (_F2, _F1, _F1, _F2),
    "mujoco_model.stepping._loop": None,
    "mujoco_model.contacts._choose": None,
    "mujoco_model.contacts._link_readings": None,
}


def _kernel(name: str):
    import importlib

    module, _, attr = name.rpartition(".")
    return getattr(importlib.import_module(module), attr)


def compile_ahead(name: str, report: Callable[[str], None] = print) -> None:
    """Compile (or load) every kernel of ``KERNELS`` for the scenario ``name``, in
    turn, telling ``report`` of each (``ready NAME`` or ``failed NAME: why``: the run
    then compiles it itself)."""
    from numba.core import sigutils

    for kernel, types in KERNELS.items():
        if types is None:
            continue
        try:
            _kernel(kernel).compile(sigutils.normalize_signature(f"({', '.join(types)},)")[0])
        except Exception as err:  # this process's only job: say so and go on
            report(f"failed {kernel}: {type(err).__name__}: {err}")
        else:
            report(f"ready {kernel}")
    mujoco = [k for k, types in KERNELS.items() if types is None]
    try:
        compile_mujoco_side(name)
    except Exception as err:
        for kernel in mujoco:
            report(f"failed {kernel}: {type(err).__name__}: {err}")
    else:
        for kernel in mujoco:
            report(f"ready {kernel}")


def compile_mujoco_side(name: str) -> None:
    """A few steps of the kinematic drive on the scenario's plant, built as a
    comparison builds it (pads, no skybox), from its model's initial state: the loop
    and the decoding compile, or load, with the types a comparison calls them with."""
    from compare.run import scenario
    from mujoco_model.plant import Plant

    scn = scenario.load(name)
    plant = Plant(scn.system, scn.mujoco, pads=True, sky=False)
    n, ix = 3, plant.ix
    theta = np.tile(plant.data.qpos[[ix.qpos["f1_upper"], ix.qpos["f2_upper"]]], (n, 1))
    plant.run_prescribed(theta, np.zeros((n, 2)), np.zeros((n, 2)))


def signatures(names=KERNELS) -> dict[str, list[str]]:
    """The signatures this process has of the kernels ``names``."""
    return {name: sorted(str(s) for s in _kernel(name).signatures) for name in names}


class Ahead:
    """A started process of this module and what it has reported."""

    def __init__(self, proc: subprocess.Popen):
        self.proc, self.pending = proc, set(KERNELS)

    def wait_for(self, kernel: str) -> None:
        """Return once the process has reported ``kernel`` (or ended, or never was to
        compile it): what it reports is read as it comes."""
        while kernel in self.pending:
            line = self.proc.stdout.readline() if self.proc.stdout else ""
            if not line:  # it ended: the run compiles what is left itself
                self.pending.clear()
                return
            _, _, rest = line.partition(" ")  # "ready NAME" or "failed NAME: why"
            self.pending.discard(rest.split(":")[0].strip())

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait()
        if self.proc.stdout:
            self.proc.stdout.close()


def start(name: str) -> Ahead | None:
    """``python -m compare.run.ahead NAME`` in another process, with this one's
    environment (so the same cache), its reports piped back; None where this process
    has one core only, or where no process can be started (the run then compiles
    everything itself)."""
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    if (cores or 1) < 2:
        return None
    try:
        proc = subprocess.Popen(
            [sys.executable, "-m", "compare.run.ahead", name],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            text=True,
        )
    except OSError:  # no process to spare (a limit, no executable): nothing lost
        return None
    return Ahead(proc)


if __name__ == "__main__":
    compile_ahead(sys.argv[1], report=lambda line: print(line, flush=True))
