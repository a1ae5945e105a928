"""Benchmark: every speed figure of issue 14 in one run, each beside its target.

1. The analytic run (``run_analytic``: IK, initial mode, integration, 1 kHz table,
   metadata — what ``compare`` runs) against a bare ``mj_step`` loop over the
   scenario's MuJoCo steps, per built-in scenario.
2. One full evaluation per shape, sliding and rolling: the compiled kernel called
   from Python with preallocated buffers, the Python API ``evaluate``, and per state
   in a batch of 1000 (``evaluate_many``).
3. The MuJoCo side of each comparison mode on paper-disk (``run_mujoco``) against a
   bare ``mj_step`` loop over the same steps on the mode's own plant.
4. ``twofinger compare paper-disk`` end to end in a subprocess (interpreter included)
   with the breakdown of its summary's ``timings``, and the interpreter + imports floor.

Repeats are interleaved and medians reported: these machines are shared and noisy,
so the ratios measured in the same run are what count.  Each run is warmed up once
first (numba compiles its kernels, or loads them from the cache, on first use).
Not a test: nothing is asserted; ``met`` only compares the figure with its target.

    python tests/benchmarks/bench_speed.py [--repeats 7] [--quick] [--docs]

``--docs`` rewrites the table between ``<!-- bench:start -->`` and
``<!-- bench:end -->`` in docs/speed.md.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
import timeit
from importlib.metadata import version
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # tests/, for conftest
sys.path.insert(0, str(Path(__file__).resolve().parent))  # bench_startup, from anywhere

import mujoco
import numpy as np
from bench_startup import _RUN, HERE

from analytic import hybrid
from analytic.contact import Mode
from analytic.control import PDDriver
from analytic.state import pack
from compare.run import scenario
from compare.run.analytic_run import run_analytic
from compare.run.modes import MODES
from compare.run.mujoco_run import contact_margins, run_mujoco
from conftest import SYSTEMS, sample_states
from mujoco_model.plant import Plant
from mujoco_model.prescribe import prescribe

README = HERE / "docs" / "speed.md"
MARKERS = ("<!-- bench:start -->", "<!-- bench:end -->")
#: The README's sentence on the first and the warm run, rewritten by ``--docs``.
QUICK_START = HERE / "README.md"
QUICK_MARKERS = ("<!-- speed:start -->", "<!-- speed:end -->")
#: The figures of this run that the README quotes, filled in by the figures.
FIGURES: dict[str, float] = {}
PAIRS = {"sliding": (Mode.SLIDE_POS, Mode.SLIDE_NEG), "rolling": (Mode.STICK, Mode.SLIDE_POS)}
FLOOR = "import compare.analyse.comparison, mujoco, rerun"


def _clock(fn, *args):
    t = time.perf_counter()
    out = fn(*args)
    return time.perf_counter() - t, out


def _steps(plant: Plant, n: int, before=None) -> float:
    """Wall time of ``n`` bare mj_step calls on the plant from its current state;
    ``before(k)``, if given, runs before step k outside the timing."""
    m, d, step, clock = plant.model, plant.data, mujoco.mj_step, time.perf_counter
    if before is None:
        t = clock()
        for _ in range(n):
            step(m, d)
        return clock() - t
    total = 0.0
    for k in range(n):
        before(k)
        t = clock()
        step(m, d)
        total += clock() - t
    return total


def _nstep(scn) -> int:
    return round(scn.task.duration / scn.mujoco.timestep)


def _row(fig, item: str, measured: str, target: str, met: bool) -> tuple:
    return (fig, item, measured, target, "✓" if met else "✗")


def fig_analytic(repeats: int) -> list:
    """1: run_analytic vs a bare mj_step loop placed at the start under a squeeze."""
    scns = [scenario.load(name) for name in scenario.builtin_names()]
    times = {(s.name, k): [] for s in scns for k in ("analytic", "raw")}
    for _ in range(repeats):
        for scn in scns:
            times[scn.name, "analytic"].append(_clock(run_analytic, scn)[0])
            plant = Plant(scn.system, scn.mujoco)
            plant.place(scn.task.c0, scn.task.psi0)
            plant.data.ctrl[:] = (0.35, 0.37)  # a squeeze: both contacts active (bench_compare)
            times[scn.name, "raw"].append(_steps(plant, _nstep(scn)))
    rows = []
    for scn in scns:
        a, r = (statistics.median(times[scn.name, k]) for k in ("analytic", "raw"))
        disk = scn.name == "paper-disk"
        need = 50.0 if disk else 10.0
        if disk:
            FIGURES["analytic_ms"], FIGURES["ratio"] = a * 1e3, r / a
        rows.append(
            _row(
                1,
                f"{scn.name}: raw mj_step loop ({_nstep(scn)} steps) / analytic run",
                f"{r:.3f} s / {a * 1e3:.1f} ms = {r / a:.1f}×",
                f"≥ {need:.0f}×" + (", ≤ 10 ms" if disk else ""),
                r / a >= need and (not disk or a <= 0.010),
            )
        )
    return rows


def _evaluations(system, driver, mode, y, buf, batch, number: int) -> dict:
    """The three ways of one evaluation as (callable, calls per timing, states per call)."""
    Y, codes, drv, out = batch

    def kernel():
        hybrid.evaluate_kernel(system.packed, y, mode.codes, driver.compiled(0.0, y), buf)

    def api():
        hybrid.evaluate(system, driver, mode, 0.0, y)

    def many():
        hybrid.evaluate_many(hybrid.evaluation_address(), system.packed, Y, codes, drv, out)

    return {
        "kernel": (kernel, number, 1),
        "api": (api, number, 1),
        "batch": (many, max(1, number // len(Y)), len(Y)),
    }


def fig_evaluation(repeats: int, number: int) -> list:
    """2: one full evaluation per shape: kernel, Python API, per state in a batch."""
    cases = {}
    for shape, system in SYSTEMS.items():
        states = sample_states(system, 1000, seed=99)  # bench_equations' seed; [0] as there
        geom, dzeta = states[0]
        y = pack(geom.zeta[:2], dzeta[:2], geom.zeta[2], dzeta[2])
        driver = PDDriver(geom.zeta[:2] + 0.05, 36.0, 12.0)
        Y = np.array([pack(g.zeta[:2], d[:2], g.zeta[2], d[2]) for g, d in states])
        drv = np.tile(driver.compiled(0.0, y), (len(Y), 1))
        out = np.empty((len(Y), hybrid.INSTANT.size))
        buf = np.empty(hybrid.INSTANT.size)
        for pair, modes in PAIRS.items():
            mode = hybrid.HybridMode(modes, geom.hyp)
            codes = np.array([hybrid.HybridMode(modes, g.hyp).codes for g, _ in states])
            row, status = hybrid.evaluate_many(
                hybrid.evaluation_address(), system.packed, Y, codes, drv, out
            )
            if row >= 0:  # the batch would stop there: its time would mean nothing
                raise RuntimeError(f"{shape} {pair}: sample state {row} fails ({status})")
            batch = (Y, codes, drv, out)
            cases[shape, pair] = _evaluations(system, driver, mode, y, buf, batch, number)
    per = {(c, k): [] for c in cases for k in ("kernel", "api", "batch")}
    for fns in cases.values():  # warm-up: any specialisation compiled or loaded now
        for fn, _, _ in fns.values():
            fn()
    for _ in range(repeats):
        for case, fns in cases.items():
            for kind, (fn, n, states) in fns.items():
                per[case, kind].append(timeit.timeit(fn, number=n) / (n * states) * 1e6)
    rows = []
    for shape, pair in cases:
        k, a, b = (statistics.median(per[(shape, pair), x]) for x in ("kernel", "api", "batch"))
        need = 5.0 if shape == "disk" else 10.0
        rows.append(
            _row(
                2,
                f"{shape}, {pair}: evaluation (kernel · API · batch per state)",
                f"{k:.2f} · {a:.2f} · {b:.2f} µs",
                f"kernel ≤ {need:.0f} µs",
                k <= need,
            )
        )
    return rows


def _at_start(ref, plant: Plant, kinematic: bool, start: dict, nstep: int):
    """Put a mode's plant back at the mode's pre-loaded start under its first drive;
    the per-step drive ``pin(k)`` of a kinematic mode (else None, τ(0) held).

    The kinematic pins follow the references compare.run.mujoco_run._prescribed
    builds: held at θ(0) instead, the pads drift off and the contacts are lost within
    a few steps, and stepping without contact is twice as cheap."""
    y0, col = ref.result.y[:, 0], ref.columns
    c = np.array([col["cx"][0], col["cy"][0]]) + start["offset_m"]
    plant.set_state(y0[:2], y0[2:4], c, y0[4], v=(col["vx"][0], col["vy"][0]), dpsi=y0[5])
    if not kinematic:
        plant.data.ctrl[:] = (col["tau1"][0], col["tau2"][0])
        return None
    res = ref.result
    tk = float(res.t[0]) + plant.model.opt.timestep * np.arange(nstep)
    y = res.sol(np.minimum(tk, float(res.t[-1]))).T
    margin = contact_margins(ref, plant, tk)  # the depth the drive's margins carry
    pin = prescribe(plant, y[:, :2], y[:, 2:4], res.driver.accelerations(tk, y.T, None).T, margin)
    pin(0)
    return pin


def fig_modes(repeats: int, modes=("kinematic", "replay", "closed-loop")) -> list:
    """3: run_mujoco per mode vs a bare mj_step loop on the plant the mode built."""
    scn = scenario.load("paper-disk")
    ref = run_analytic(scn)
    span = float(ref.result.t[-1]) - float(ref.result.t[0])
    times = {(m, k): [] for m in modes for k in ("mode", "raw")}
    steps = {}  # each mode's own plant: the kinematic one at the settings it chose
    for mode in modes:
        _, plant, _ = run_mujoco(ref, mode)  # warm-up
        steps[mode] = round(span / plant.model.opt.timestep)
    for _ in range(repeats):
        for mode in modes:
            t, (_, plant, start) = _clock(run_mujoco, ref, mode)
            times[mode, "mode"].append(t)
            pin = _at_start(ref, plant, MODES[mode].kinematic, start, steps[mode])
            times[mode, "raw"].append(_steps(plant, steps[mode], pin))
    rows = []
    for mode in modes:
        t, r = (statistics.median(times[mode, k]) for k in ("mode", "raw"))
        rows.append(
            _row(
                3,
                f"paper-disk {mode}: run_mujoco / raw mj_step loop ({steps[mode]} steps)",
                f"{t:.3f} s / {r:.3f} s = {t / r:.2f}×",
                f"≤ {_MODE_TARGET.get(mode, 1.25)}×",
                t / r <= _MODE_TARGET.get(mode, 1.25),
            )
        )
    return rows


#: Each mode's target for its run against the raw loop (issue 29: the closed loop's).
_MODE_TARGET = {"closed-loop": 1.1}


def _time_code(code: str, cwd: str) -> float:
    """Like bench_startup's ``_time``, for ``python -c CODE``."""
    t = time.perf_counter()
    env = {**os.environ, "PYTHONPATH": str(HERE)}
    subprocess.run([sys.executable, "-c", code], env=env, cwd=cwd, capture_output=True, check=True)
    return time.perf_counter() - t


def _child(args: list[str], cwd: str, env: dict | None = None) -> tuple[float, float, str]:
    """``twofinger ARGS`` in a fresh process: (wall s, its peak RSS MB, its stderr).
    The peak is the child's own ``ru_maxrss`` (one child per call: getrusage's children
    figure is the largest so far, so each call runs under a fresh ``python -c`` that
    reports its child's)."""
    code = (
        "import resource, subprocess, sys, time; t = time.perf_counter(); "
        "p = subprocess.run(sys.argv[1:], capture_output=True, text=True); "
        "w = time.perf_counter() - t; "
        "print(w, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024); "
        "sys.stderr.write(p.stderr); sys.exit(p.returncode)"
    )
    cmd = [sys.executable, "-c", code, sys.executable, "-c", _RUN, *args]
    env = {**os.environ, "PYTHONPATH": str(HERE), **(env or {})}
    env = {k: v for k, v in env.items() if v is not None}  # None: unset it
    p = subprocess.run(cmd, env=env, cwd=cwd, capture_output=True, text=True, check=True)
    wall, peak = (float(x) for x in p.stdout.split())
    return wall, peak, p.stderr


def fig_cli(repeats: int) -> list:
    """4: `twofinger compare paper-disk` end to end (without and with --rrd), its peak
    memory, and the interpreter + imports floor."""
    runs = {"plain": [], "rrd": []}
    floor, parts = [], []
    with tempfile.TemporaryDirectory() as cwd, tempfile.TemporaryDirectory() as tmp:
        summary = Path(tmp) / "summary.json"
        cmds = {
            "plain": ["compare", "paper-disk", "--summary", str(summary)],
            "rrd": ["compare", "paper-disk", "--summary", str(summary), "--rrd", f"{tmp}/a.rrd"],
        }
        for cmd in cmds.values():
            _child(cmd, cwd)  # warm-up (the kernel cache, the OS's file cache)
        for _ in range(repeats):
            for name, cmd in cmds.items():
                wall, peak, _ = _child(cmd, cwd)
                runs[name].append((wall, peak))
                if name == "plain":
                    parts.append(json.loads(summary.read_text())["timings"])
            floor.append(_time_code(FLOOR, cwd))
    med = {k: [statistics.median(x[i] for x in v) for i in (0, 1)] for k, v in runs.items()}
    part = {
        k: statistics.median(p[k] for p in parts) for k in ("analytic_s", "mujoco_s", "metrics_s")
    }
    t = med["plain"][0]
    rest = t - sum(part.values())
    FIGURES.update(warm_s=t, warm_rrd_s=med["rrd"][0], peak_mb=med["plain"][1])
    return [
        _row(
            4,
            "`twofinger compare paper-disk` end to end (analytic · MuJoCo · metrics · rest)",
            f"{t:.2f} s ({part['analytic_s']:.2f} · {part['mujoco_s']:.2f} · "
            f"{part['metrics_s']:.2f} · {rest:.2f})",
            "≤ 2.0 s",
            t <= 2.0,
        ),
        _row(4, "… with `--rrd`", f"{med['rrd'][0]:.2f} s", "≤ 2.0 s", med["rrd"][0] <= 2.0),
        _row(
            4,
            "peak memory (ru_maxrss) of `compare paper-disk` · with `--rrd`",
            f"{med['plain'][1]:.0f} MB · {med['rrd'][1]:.0f} MB",
            "≤ 200 MB",
            med["plain"][1] <= 200.0,
        ),
        (4, f'floor: `python -c "{FLOOR}"`', f"{statistics.median(floor):.2f} s", "—", ""),
    ]


def fig_first_run(repeats: int) -> list:
    """5: the first `twofinger compare paper-disk` after installing: an empty
    compiled-code cache (a fresh XDG_CACHE_HOME), so every kernel it uses compiles;
    the progress line it prints while compiling."""
    walls, said = [], []
    with tempfile.TemporaryDirectory() as cwd:
        for _ in range(repeats):
            with tempfile.TemporaryDirectory() as cache:
                env = {"XDG_CACHE_HOME": cache, "NUMBA_CACHE_DIR": None}
                wall, _, err = _child(["compare", "paper-disk", "--summary", "s.json"], cwd, env)
                walls.append(wall)
                said.append(next((ln for ln in err.splitlines() if "compil" in ln), ""))
    t = statistics.median(walls)
    FIGURES["first_s"] = t
    line = said[0] if said and all(said) else "no progress line"
    return [
        _row(
            5,
            "first `compare paper-disk` on an empty kernel cache (compiles everything it uses)",
            f"{t:.1f} s ({min(walls):.1f}–{max(walls):.1f})",
            "≤ 15 s",
            t <= 15.0,
        ),
        (
            5,
            "its progress line (stderr)",
            f"`{line.strip()}`",
            "present",
            "✓" if all(said) else "✗",
        ),
    ]


def machine(repeats: int) -> str:
    cpu = platform.processor()
    if not cpu or cpu == platform.machine():
        try:
            text = Path("/proc/cpuinfo").read_text()
            cpu = next(
                ln.split(":", 1)[1].strip()
                for ln in text.splitlines()
                if ln.startswith("model name")
            )
        except (OSError, StopIteration):
            cpu = cpu or "unknown CPU"
    libs = ", ".join(f"{p} {version(p)}" for p in ("numpy", "numba", "mujoco"))
    return (
        f"{platform.machine()}, {os.cpu_count()} cores ({cpu}); Python "
        f"{platform.python_version()}, {libs}; medians of {repeats} interleaved repeats, "
        f"each run warmed up once first; {time.strftime('%Y-%m-%d')}"
    )


def table(rows: list) -> str:
    lines = ["| # | figure | measured | target | met |", "|---|---|---|---|:-:|"]
    lines += [f"| {' | '.join(str(c) for c in r)} |" for r in rows]
    return "\n".join(lines)


def _rewrite(path: Path, markers: tuple[str, str], block: str, sep: str = "\n\n") -> None:
    text = path.read_text()
    start, end = text.index(markers[0]), text.index(markers[1])  # ValueError if missing
    path.write_text(f"{text[: start + len(markers[0])]}{sep}{block}{sep}{text[end:]}")


def write_readme(block: str, cpu: str) -> None:
    """docs/speed.md's table, and the README's sentence on the first and a warm run."""
    _rewrite(README, MARKERS, block)
    f = FIGURES
    if {"first_s", "warm_s", "warm_rrd_s", "peak_mb"} <= f.keys():
        sentence = (
            f"In the benchmark's run on a {cpu} the first `compare paper-disk` took "
            f"{f['first_s']:.1f} s (it says so on stderr while it compiles) and a warm one "
            f"{f['warm_s']:.1f} s ({f['warm_rrd_s']:.1f} s writing the `.rrd`), with a peak "
            f"memory of {f['peak_mb']:.0f} MB; that shared machine's speed moves by ~1.5× "
            f"from run to run, and a loaded machine takes several times that"
        )
        _rewrite(QUICK_START, QUICK_MARKERS, sentence, sep="")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=None, help="default 7, 1 with --quick")
    ap.add_argument("--quick", action="store_true", help="a smoke check: fewer repeats and calls")
    ap.add_argument("--docs", action="store_true", help="rewrite docs/speed.md's table")
    args = ap.parse_args(argv)
    repeats = args.repeats or (1 if args.quick else 7)
    t0 = time.perf_counter()
    for name in scenario.builtin_names():  # warm-up: numba compiles or loads its kernels
        run_analytic(scenario.load(name))
    print(
        f"warm-up (one analytic run per scenario: numba kernels compiled or loaded from "
        f"the cache), not timed: {time.perf_counter() - t0:.1f} s\n"
    )
    rows = []
    for fig in (
        lambda: fig_analytic(repeats),
        lambda: fig_evaluation(repeats, 500 if args.quick else 5000),
        lambda: fig_modes(repeats),
        lambda: fig_cli(repeats),
        lambda: fig_first_run(1 if args.quick else 3),
    ):
        rows += fig()
    block = f"{machine(repeats)}\n\n{table(rows)}"
    print(block)
    if args.docs:
        write_readme(block, f"{os.cpu_count()}-core {platform.machine()} machine")
        print(f"table written to {README}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
