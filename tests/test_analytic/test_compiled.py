"""The compiled evaluation (analytic/jit.py, docs/architecture.md): its entry points
agree with each other, the staged paths (a smooth curve with a Python support, a
driver with Python methods) run the same kernels, and the cache folder follows the
sources.  The equations themselves are checked by the oracles of the other test
files (finite differences, Newton–Euler, energy), all of which run compiled."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from test_properties import SearchedEllipse

from analytic import jit
from analytic.contact import Mode
from analytic.control import PDDriver
from analytic.hybrid import INSTANT, HybridMode, evaluate, evaluate_batch
from analytic.shapes import Ellipse
from analytic.state import pack
from conftest import SYSTEMS, sample_states

MODES = [
    (Mode.SLIDE_POS, Mode.SLIDE_NEG),
    (Mode.STICK, Mode.SLIDE_POS),
    (Mode.SLIDE_NEG, Mode.STICK),
]


def _states(system, n, seed):
    out = []
    rng = np.random.default_rng(seed)
    for geom, dzeta in sample_states(system, n, seed=seed):
        theta, psi = geom.zeta[:2], geom.zeta[2]
        y = pack(theta, dzeta[:2], psi, dzeta[2])
        out.append((HybridMode(MODES[rng.integers(len(MODES))], geom.hyp), y))
    return out


@pytest.mark.parametrize("name", sorted(SYSTEMS))
def test_the_batch_equals_one_evaluation_per_row(name):
    """evaluate_batch (one compiled pass over rows of different modes and hypotheses)
    gives, row by row, the buffer of evaluate: bit for bit, the same kernel on the same
    inputs."""
    system = SYSTEMS[name]
    rows = _states(system, 12, seed=5)
    driver = PDDriver((0.5, 0.7), 36.0, 12.0)
    ts = np.linspace(0.0, 1.0, len(rows))
    modes, Y = [m for m, _ in rows], np.array([y for _, y in rows])
    batch = evaluate_batch(system, driver, modes, ts, Y)
    assert batch.shape == (len(rows), INSTANT.size)
    for k, (m, y) in enumerate(rows):
        np.testing.assert_array_equal(batch[k, : INSTANT.offset["err"]], evaluate(
            system, driver, m, ts[k], y
        ).buf[: INSTANT.offset["err"]])  # fmt: skip


def test_a_python_support_runs_the_same_kernels():
    """A smooth curve without a compiled support (the searched ellipse) is evaluated in
    stages with its Python support between them; it agrees with the closed-form ellipse
    to the search's rounding (MACHINE-level in the support, amplified by the 2×2 solves
    of (7) and (21)–(22): 1e-9 relative to each quantity's scale)."""
    closed = dataclasses.replace(SYSTEMS["ellipse"], obj=Ellipse(a=0.035, b=0.022, density=40.0))
    searched = dataclasses.replace(closed, obj=SearchedEllipse(a=0.035, b=0.022, density=40.0))
    assert int(searched.packed[jit.P_KIND]) == jit.GENERIC
    driver = PDDriver((0.5, 0.7), 36.0, 12.0)
    for m, y in _states(closed, 6, seed=8):
        a, b = evaluate(closed, driver, m, 0.0, y), evaluate(searched, driver, m, 0.0, y)
        for field in ("ddtheta", "tau", "f_local", "slip", "v"):
            x, z = getattr(a, field), getattr(b, field)
            np.testing.assert_allclose(z, x, rtol=0, atol=1e-9 * (np.abs(x).max() + 1e-12))
        np.testing.assert_allclose(b.geom.c_zz, a.geom.c_zz, atol=1e-9 * np.abs(a.geom.c_zz).max())


class _PythonPD(PDDriver):
    """The PD law through the Python methods (compiled() is None for a subclass that
    overrides them): the staged path."""

    def accelerations(self, t, y, dyn):
        return super().accelerations(t, y, dyn) + 0.0


def test_a_python_driver_gets_the_compiled_dynamics():
    """A driver the kernels do not know gives θ̈ and τ from its Python methods on the
    compiled 𝓜, 𝒞, 𝒩: the same instant as the compiled PD law, to the rounding of
    numpy's matrix products against the kernel's sums (MACHINE, 1e-12 relative)."""
    system = SYSTEMS["pentagon"]
    fast, slow = PDDriver((0.5, 0.7), 36.0, 12.0), _PythonPD((0.5, 0.7), 36.0, 12.0)
    assert slow.compiled(0.0, None) is None and fast.compiled(0.0, None) is not None
    for m, y in _states(system, 6, seed=3):
        a, b = evaluate(system, fast, m, 0.0, y), evaluate(system, slow, m, 0.0, y)
        for field in ("ddtheta", "ddpsi", "tau", "f_local", "slip_accel"):
            x, z = np.asarray(getattr(a, field)), np.asarray(getattr(b, field))
            np.testing.assert_allclose(z, x, rtol=1e-12, atol=1e-12 * np.abs(x).max())


def test_the_cache_folder_is_named_after_the_sources(tmp_path, monkeypatch):
    """The compiled kernels' cache folder sits under NUMBA_CACHE_DIR (when set), named
    after a hash of analytic's sources: a changed source gets a new folder."""
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    first = jit.cache_dir()
    assert first.parent == tmp_path and first.name.startswith("numba-") and first.is_dir()
    src = tmp_path / "analytic"
    src.mkdir()
    for path in sorted(jit.Path(jit.__file__).parent.glob("*.py")):
        (src / path.name).write_bytes(path.read_bytes())
    monkeypatch.setattr(jit, "__file__", str(src / "jit.py"))
    assert jit.cache_dir() == first  # same sources, same folder
    (src / "geometry.py").write_bytes((src / "geometry.py").read_bytes() + b"\n# edited\n")
    assert jit.cache_dir() != first


def test_ctrl_c_during_a_compile_is_handled_after_it():
    """A SIGINT that arrives while a kernel compiles or loads (LLVM then calls back into
    Python, where an exception would be lost) waits for the compile to finish, then
    raises KeyboardInterrupt from the call as the default handler would.

    The test sets Python's default SIGINT handler itself (a CLI process has it): an
    earlier test in the same worker, or the test runner, may have left another."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        pytest.skip("signal handlers can only be set in the main thread")
    saved = signal.getsignal(signal.SIGINT)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        _deferred_interrupt_is_raised_after_the_compile()
    finally:
        signal.signal(signal.SIGINT, saved if saved is not None else signal.default_int_handler)


def _deferred_interrupt_is_raised_after_the_compile():
    import signal

    done = []

    def compile_():
        signal.raise_signal(signal.SIGINT)  # Ctrl-C in the middle of the compile
        done.append("finished")
        return 7

    wrapped = jit._signals_deferred(compile_)
    with pytest.raises(KeyboardInterrupt):
        wrapped()
    assert done == ["finished"]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # restored
    assert jit._signals_deferred(lambda: 7)() == 7  # no signal: the compile's own result


def test_every_kernel_defers_the_signals_while_it_compiles():
    """The wiring of the test above: each compiled function's first-call compile (or
    cache load) is the deferring wrapper."""
    from analytic import geometry, hybrid

    for fn in (geometry.frames_stage, hybrid.evaluate_kernel, hybrid.evaluate_many):
        assert "_signals_deferred" in _wrappers(fn._compile_for_args), fn
        assert "_awaited" in _wrappers(fn._compile_for_args), fn  # and the wait hook


def _wrappers(fn) -> list[str]:
    """The functions a wrapper of analytic.jit wraps, outermost first, by what made
    them (``_unliteral``, ``_signals_deferred`` …): their ``__wrapped__`` chain."""
    out = []
    while fn is not None:
        out.append(fn.__qualname__.split(".")[0])
        fn = getattr(fn, "__wrapped__", None)
    return out


_KERNELS = """
from analytic.jit import kernel


@kernel
def put(out, k, x):
    out[k] = x
    return k


@kernel
def fill(out):
    put(out, 0, 1.5)
    put(out, 1, 2.5)
    return put(out, 2, 3.5)
"""


def _kernels(tmp_path, monkeypatch, name: str):
    """The two kernels above, as a module of their own compiled into a cache folder of
    their own (a fresh import: new dispatchers, as in a new process)."""
    import importlib.util

    import numba

    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path / "cache"))
    path = tmp_path / "two_kernels.py"
    if not path.exists():
        path.write_text(_KERNELS)
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_a_constant_argument_compiles_no_specialisation_of_its_own(tmp_path, monkeypatch):
    """numba types an int constant passed from compiled code as a literal and compiled
    the callee once per constant (geometry.fail ×4, kinematics.finger_row ×3, … ~3 s
    of a first run): calls from compiled code now resolve on the plain types, so one
    int64 specialisation serves every call site, with the same results."""
    module = _kernels(tmp_path, monkeypatch, "two_kernels_literal")
    out = np.zeros(3)
    assert module.fill(out) == 2
    assert out.tolist() == [1.5, 2.5, 3.5]
    assert [tuple(str(t) for t in sig) for sig in module.put.signatures] == [
        ("array(float64, 1d, C)", "int64", "float64")
    ]


def test_every_kernel_types_its_callers_arguments_plainly():
    """The wiring of the test above, for the model's kernels (whether they come from the
    cache or not): each one's typing of a call from compiled code is the unliteral
    wrapper."""
    from analytic import contact, geometry, hybrid, kinematics, support

    kernels = (geometry.fail, kinematics.finger_row, support.support_point,
               contact.rolling_kernel, hybrid.evaluate_kernel)  # fmt: skip
    for fn in kernels:
        assert "_unliteral" in _wrappers(fn.get_call_template), fn
        assert "_awaited" in _wrappers(fn.get_call_template), fn  # and the wait hook


def test_the_compile_hook_hears_compiles_and_not_cache_loads(tmp_path, monkeypatch):
    """jit.on_compile (the command line's first-run note) is called with the cache
    folder as each outermost compile starts — once for a kernel and the callee it
    compiles — and compile_seconds grows; the same kernels in a new import load from
    the cache: no call, no seconds."""
    calls = []
    monkeypatch.setattr(jit, "on_compile", calls.append)
    before = jit.compile_seconds()
    module = _kernels(tmp_path, monkeypatch, "two_kernels_hook_a")
    module.fill(np.zeros(3))
    assert calls == [tmp_path / "cache"]
    compiled = jit.compile_seconds()
    assert compiled > before
    again = _kernels(tmp_path, monkeypatch, "two_kernels_hook_b")
    out = np.zeros(3)
    again.fill(out)
    assert out.tolist() == [1.5, 2.5, 3.5]
    assert calls == [tmp_path / "cache"] and jit.compile_seconds() == compiled


def test_the_same_source_runs_as_plain_python():
    """NUMBA_DISABLE_JIT=1 runs the kernels' source as Python (for a debugger): the
    same evaluation, to the rounding of LLVM's against CPython's float operations and
    libm (MACHINE, 1e-12 relative)."""
    import json
    import os
    import subprocess
    import sys

    code = (
        "import json, numpy as np; from conftest import SYSTEMS, sample_states; "
        "from analytic.contact import Mode; from analytic.control import PDDriver; "
        "from analytic.hybrid import HybridMode, evaluate; from analytic.state import pack; "
        "s = SYSTEMS['concave_hexagon']; g, dz = sample_states(s, 1, seed=4)[0]; "
        "y = pack(g.zeta[:2], dz[:2], g.zeta[2], dz[2]); "
        "m = HybridMode((Mode.STICK, Mode.SLIDE_NEG), g.hyp); "
        "d = PDDriver((0.5, 0.7), 36.0, 12.0); "
        "print(json.dumps(evaluate(s, d, m, 0.0, y).buf[:-3].tolist()))"
    )
    tests = str(jit.Path(__file__).resolve().parents[1])
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1", "PYTHONPATH": tests}
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    )
    plain = np.array(json.loads(out.stdout))
    env["NUMBA_DISABLE_JIT"] = "0"
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    )
    compiled = np.array(json.loads(out.stdout))
    scale = np.nanmax(np.abs(compiled))  # NaN where a vertex has no curve parameter
    np.testing.assert_allclose(plain, compiled, rtol=1e-12, atol=1e-12 * scale)


def test_a_whole_run_runs_as_plain_python():
    """NUMBA_DISABLE_JIT=1 runs a whole analytic run as Python too — the kernels that
    call the evaluation through its address (hybrid.evaluation_address) call the
    function itself there: the same status, evaluations and events as compiled, the
    end state to 1e-9 relative (LLVM's against CPython's rounding, ~1e-13 an
    evaluation, grown over 421 evaluations and one event)."""
    import json
    import os
    import subprocess
    import sys

    code = (
        "import json; from compare.run import scenario; "
        "from compare.run.analytic_run import run_analytic; "
        "r = run_analytic(scenario.load('paper-disk')).result; "
        "print(json.dumps([r.status, r.nfev, [e.kind for e in r.events], r.y[:, -1].tolist()]))"
    )
    runs = []
    for disable in ("1", "0"):
        env = {**os.environ, "NUMBA_DISABLE_JIT": disable}
        out = subprocess.run(
            [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
        )
        runs.append(json.loads(out.stdout.splitlines()[-1]))
    (plain, compiled) = runs
    assert plain[:3] == compiled[:3] and compiled[0] == "finished"
    np.testing.assert_allclose(plain[3], compiled[3], rtol=1e-9, atol=1e-12)


def test_polygon_vertices_outside_the_polygon_are_refused():
    """The kernels read vertex indices unchecked: the Python API refuses an index past
    the polygon's vertices, or a negative one, instead of reading past its block."""
    from analytic.geometry import Hypothesis, contact_geometry
    from analytic.kinematics import Link

    system = SYSTEMS["pentagon"]
    zeta = (0.5, 0.73, 0.3)
    with pytest.raises(IndexError, match="5 vertices"):
        contact_geometry(system, zeta, Hypothesis((Link.LOWER, Link.LOWER), (7, 0)))
    with pytest.raises(ValueError, match="≥ 0"):
        contact_geometry(system, zeta, Hypothesis((Link.LOWER, Link.LOWER), (-1, 2)))
    with pytest.raises(IndexError, match="vertex"):
        system.obj.support(np.array([0.1, 0.2]), (0, 9))


def test_a_singular_mass_matrix_reports_its_determinant():
    """The torque driver's forward dynamics on a singular 𝓜: the error names 𝓜 of
    (48) with its determinant and scale (here a crafted 𝓜 = [[1, 2], [2, 4]])."""
    from analytic import geometry as gm
    from analytic.hybrid import TORQUE, instant_kernel

    system = SYSTEMS["disk"]
    ((m, y),) = _states(system, 1, seed=2)
    B = evaluate(system, PDDriver((0.5, 0.7), 36.0, 12.0), m, 0.0, y).buf.copy()
    mc = INSTANT.offset["dyn"]
    B[mc : mc + 4] = (1.0, 2.0, 2.0, 4.0)
    drv = np.zeros(11)
    drv[0] = TORQUE
    status = instant_kernel(system.packed, y, drv, B)
    with pytest.raises(
        gm.SingularConfigurationError,
        match=r"𝓜 of eq\. \(48\).*det = 0\.000e\+00 \(scale 1\.600e\+01\)",
    ):
        gm.raise_status(status, B, INSTANT.offset["err"])
