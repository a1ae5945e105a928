"""Kernels compiled in a second process while a first run compiles the others.

On an empty kernel cache the first ``twofinger compare`` spends most of its time in
numba typing and lowering the model's kernels.  Most of that work is one chain in the
run, each kernel needing the types of those it calls: the inverse kinematics' scan,
the geometry, the evaluation of the equations.  But some kernels need nothing of it:
the force map with the sliding, rolling and edge contact forces it calls, the hand's
dynamics, the integrator's event values, and the integrator's step and loop, which
call the evaluation through its address (:func:`analytic.hybrid.evaluation_address`)
and so compile without it (``KERNELS``).  The types they are called with are fixed by
the flat buffers they take, not by the run's results.

The command line starts ``python -m compare.run.ahead`` at once on an empty
kernel cache, else at its first compile (:class:`compare.cli.progress.CompileNote`).
That process compiles those kernels into the run's cache, each with the types the run
calls it with, and reports each one when it is done (``ready NAME`` on stdout, or
``failed NAME: why``).  The run, on reaching one of them
(:data:`analytic.jit.before_compile`: from Python or from a kernel it compiles),
waits for its report, then loads it from the cache.  A process that ended without
reporting a kernel, or failed on it, leaves the run to compile it itself, as without
this.  The run, done with its own chain before the other process is done with the
integrator (``MEANWHILE_AT``), compiles the dense output and the MuJoCo side's
kernels while it waits (:func:`compile_meanwhile`).  The shares are balanced by
measurement (docs/speed.md): the evaluation's rates and energies, which could go
either way, the run compiles itself.  On one core the two would only compete: no
process is started there.

Measured side by side on a 2-core machine: docs/speed.md.

    python -m compare.run.ahead
"""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Callable

import numpy as np

_F1, _F2, _I, _F = "float64[::1]", "float64[:, ::1]", "int64", "float64"
_I1 = "int64[::1]"
#: rk.advance's arguments after the evaluation's address (an int64).
_ADVANCE = (_F1, _I1, _F1, _F1, _F1, *(_F,) * 6, _I, _F1, _F1, _F2, _F, _F1, _F2, _I, _F2)

#: The kernels the second process compiles, in the order the run reaches them, by
#: the name :data:`analytic.jit.before_compile` is called with, and the argument
#: types the run's kernels call them with (numba's notation).
KERNELS = {
    "analytic.contact.force_map_kernel": (_F1, _F1, _F1, _I, _I, _I, _I, _F1, _F1),
    "analytic.hybrid.edge_length_k": (_F1, _F1, _I, _I, _I),
    "analytic.dynamics.hand_kernel": (_F1, _F1, _F1, _F, _F, _F1),
    "analytic.rk._value": (_F2, _I, _F, _F, _F1),
    "analytic.rk.advance": (_I, *_ADVANCE),
}
#: What the run compiles itself while it waits for ``MEANWHILE_AT``: the dense output
#: (which it calls next, sampling the run: :func:`compile_meanwhile`) and the MuJoCo
#: side's kernels (their types from a few steps of its drive).
DENSE = ("analytic.rk.dense_at", (_F2, _F1, _F1, _F2))
MUJOCO_SIDE = (
    "mujoco_model.stepping._loop",
    "mujoco_model.contacts._choose",
    "mujoco_model.contacts._link_readings",
)
#: The kernel the run reaches after its own chain of compiles, from Python: while the
#: other process is still on it, the run compiles ``MUJOCO_SIDE``.
MEANWHILE_AT = "analytic.rk.advance"


def _kernel(name: str):
    import importlib

    module, _, attr = name.rpartition(".")
    return getattr(importlib.import_module(module), attr)


def compile_ahead(report: Callable[[str], None] = print) -> None:
    """Compile (or load) every kernel of ``KERNELS``, in turn, telling ``report`` of
    each (``ready NAME`` or ``failed NAME: why``: the run then compiles it itself).
    Their types do not depend on the scenario."""
    for kernel, types in KERNELS.items():
        try:
            _kernel(kernel).compile(argument_types(types))
        except Exception as err:  # this process's only job: say so and go on
            report(f"failed {kernel}: {type(err).__name__}: {err}")
        else:
            report(f"ready {kernel}")


def argument_types(types: tuple[str, ...]) -> tuple:
    """numba's types of a ``KERNELS`` entry."""
    from numba.core import sigutils

    return sigutils.normalize_signature(f"({', '.join(types)},)")[0]


def compile_meanwhile(name: str, drive: bool = True) -> None:
    """What the run compiles while it waits: ``DENSE``, then, for a comparison whose
    MuJoCo side follows the analytic θ(t) (``drive``), ``MUJOCO_SIDE``."""
    _kernel(DENSE[0]).compile(argument_types(DENSE[1]))
    if drive:
        compile_mujoco_side(name)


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


def signatures(names=(*KERNELS, DENSE[0], *MUJOCO_SIDE)) -> dict[str, list[str]]:
    """The signatures this process has of the kernels ``names``."""
    return {name: sorted(str(s) for s in _kernel(name).signatures) for name in names}


class Ahead:
    """A started process of this module and what it has reported; ``meanwhile``, what
    the run does while it waits for ``MEANWHILE_AT`` (once)."""

    def __init__(self, proc: subprocess.Popen, meanwhile: Callable[[], None] | None = None):
        self.proc, self.pending, self.meanwhile = proc, set(KERNELS), meanwhile

    def wait_for(self, kernel: str) -> None:
        """Return once the process has reported ``kernel`` (or ended, or never was to
        compile it): what it reports is read as it comes."""
        if kernel == MEANWHILE_AT and kernel in self.pending and self.meanwhile is not None:
            work, self.meanwhile = self.meanwhile, None
            try:
                work()
            except Exception:  # only a head start: the run compiles it later itself
                pass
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


def start(name: str, drive: bool = True) -> Ahead | None:
    """``python -m compare.run.ahead`` in another process, with this one's
    environment (so the same cache), its reports piped back, and the run's share while
    it waits (:func:`compile_meanwhile` on the scenario ``name``; ``drive``: the
    comparison's MuJoCo side follows the analytic θ(t)); None where this process has one
    core only, or where no process can be started (the run then compiles everything
    itself)."""
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    if (cores or 1) < 2:
        return None
    try:
        proc = subprocess.Popen(
            [sys.executable, "-m", "compare.run.ahead"],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            text=True,
        )
    except OSError:  # no process to spare (a limit, no executable): nothing lost
        return None
    return Ahead(proc, meanwhile=lambda: compile_meanwhile(name, drive))


if __name__ == "__main__":
    compile_ahead(report=lambda line: print(line, flush=True))
