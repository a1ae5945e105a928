"""The model's equations compiled: numba's ``njit`` and the flat buffers the compiled
functions share.

Each stage module writes its equations once, as compiled functions on plain floats
and flat float64 arrays (``@kernel``); its Python API (``contact_geometry``,
``force_map``, ``hand_dynamics``, ``evaluate`` …) calls them and returns named views
of their output.  There is no second implementation: the verification tests (finite
differences, Newton–Euler, energy balance) exercise the compiled path that ships.

Compiled code is cached on disk (numba's ``cache=True``) in a folder named after a
hash of this package's sources: ``~/.cache/twofinger/numba-<hash>`` (under
``$XDG_CACHE_HOME`` if set, under ``$NUMBA_CACHE_DIR`` if that is set).  numba checks
a cached function against its own file only, while a kernel inlines the kernels of
other modules: naming the folder after every source means no edit anywhere in
``analytic`` can leave a stale kernel in use.  Only the first run after an install or
a change compiles (~15 s for ``twofinger compare paper-disk`` on a 2-core machine; the
command line says so on stderr through :data:`on_compile`).  ``NUMBA_DISABLE_JIT=1``
runs the same source as plain Python (tested to agree), e.g. for a debugger.
Constants the kernels read (``analytic.tolerances``) are fixed when they compile.

Three buffers carry everything:

- the *packed system* ``P`` (:data:`PARAMS` offsets): hand, friction, gravity,
  object mass properties, the model variant and the shape (kind, sizes, polygon
  vertices and hull), packed once per :class:`~analytic.system.System`;
- the *codes* of a hybrid mode (:data:`CODES`): links, vertices (−1: the supporting
  one), contact modes as :data:`analytic.contact.MODE_NAMES` indices, and the far
  vertex of an edge lying flush on a link (−1: a point contact);
- the *instant* buffer (:data:`analytic.hybrid.INSTANT`), one evaluation's output.
"""

from __future__ import annotations

import hashlib
import math
import os
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np


def cache_empty() -> bool:
    """Whether no kernel is cached yet for these sources (:func:`cache_dir`): the first
    run after an install or an edit of analytic/."""
    try:
        return not any(cache_dir().iterdir())
    except OSError:
        return False


def cache_dir() -> Path:
    """Where the compiled kernels are cached: a folder named after a hash of this
    package's sources (see the module docstring), created if need be; under the
    system's temporary folder if the user's cache cannot be written."""
    h = hashlib.sha256()
    for path in sorted(Path(__file__).parent.glob("*.py")):
        h.update(path.name.encode() + b"\0" + path.read_bytes())
    name = f"numba-{h.hexdigest()[:16]}"
    home = os.path.expanduser("~")
    user = os.environ.get("XDG_CACHE_HOME") or (
        os.path.join(home, ".cache") if os.path.isabs(home) else None  # no home: no cache
    )
    roots = [os.environ.get("NUMBA_CACHE_DIR") or (user and os.path.join(user, "twofinger"))]
    # The shared temporary folder only in a folder of this user's own (numba's index
    # files are pickles: another user's would be code to run).
    uid = os.getuid() if hasattr(os, "getuid") else None
    roots.append(os.path.join(tempfile.gettempdir(), f"twofinger-{uid}"))
    for root in filter(None, roots):
        try:
            path = Path(root) / name
            path.mkdir(parents=True, exist_ok=True, mode=0o700)
            mine = uid is None or Path(root).stat().st_uid == uid
            if mine and os.access(path, os.W_OK):
                return path
        except OSError:
            continue
    return Path(tempfile.mkdtemp(prefix="twofinger-numba-"))


_CONFIGURED = []


def kernel(fn):
    """Compile ``fn`` with numba (no Python objects, cached on disk, numpy's error
    model: a division by zero gives inf or NaN, which the callers check, instead of
    raising inside compiled code).  numba loads with the first module that compiles
    (~0.4 s), not with this one: the parameters and the command line use the layouts
    below without it."""
    import numba

    if not _CONFIGURED:  # before the first cached function: numba reads it then
        numba.config.CACHE_DIR = str(cache_dir())
        _watch_compiles()
        _blas_check_deferred()
        _typing_trimmed()
        _CONFIGURED.append(True)
    dispatcher = numba.njit(cache=True, nogil=True, error_model="numpy")(fn)
    if not hasattr(dispatcher, "py_func"):  # NUMBA_DISABLE_JIT=1: the plain function
        fn.py_func = fn
        return fn
    name = f"{fn.__module__}.{fn.__qualname__}"
    dispatcher._compile_for_args = _awaited(
        name,
        _signals_deferred(_cache_faults_recovered(dispatcher, dispatcher._compile_for_args)),
    )
    dispatcher.get_call_template = _awaited(name, _unliteral(dispatcher.get_call_template))
    return dispatcher


def inline(fn):
    """Compiled into each kernel that calls it (numba inlines it there, with no compile
    or cache entry of its own: for small helpers and for a kernel's inner loop); from
    Python, the function as written runs (:func:`python`)."""
    import numba

    return numba.njit(inline="always", nogil=True, error_model="numpy")(fn)


def python(fn):
    """The Python function of an :func:`inline` one or a kernel (itself with numba's
    JIT off)."""
    return getattr(fn, "py_func", fn)


def _blas_check_deferred() -> None:
    """Import numba's array implementations (``numba.np.arraymath``) now, with the BLAS
    check its import makes answered without importing ``scipy.linalg``.

    numba's first compile or cache load of any function imports them, and that import
    asks whether BLAS is there by importing ``scipy.linalg.cython_blas``: all of
    ``scipy.linalg`` (~13 MB resident, ~0.1 s) on every run, for kernels none of which
    calls BLAS.  The answer only picks ``np.dot``'s implementation when a kernel that
    calls it compiles (``_HAVE_BLAS``), and scipy is a dependency: it is True, as the
    check would find.  numba's own ``ensure_blas`` stays for everything else (its BLAS
    and LAPACK functions call it when they compile, importing scipy.linalg then), so no
    compiled code changes.  Where numba's names differ (another version), nothing is
    done: the check runs as numba ships it."""
    import sys

    try:
        from numba.np import linalg
    except ImportError:
        return
    real = getattr(linalg, "ensure_blas", None)
    if real is None or "numba.np.arraymath" in sys.modules:
        return
    linalg.ensure_blas = lambda: None
    try:
        from numba.np import arraymath
    finally:
        linalg.ensure_blas = real
    if getattr(arraymath, "ensure_blas", real) is not real:
        arraymath.ensure_blas = real


def _typing_trimmed() -> None:
    """Two costs of numba's typing cut, every answer the same (numba 0.68: ~0.8 s of a
    cold paper-disk analytic compile, per-call times × counts; docs/speed.md).

    - Typing a call to an overloaded function looks its implementation up under a key
      that holds the compile's flags (a ``TargetConfig``), whose hash and equality
      rebuild a dict of all 22 options, each read through a property, every time
      (~41 000 look-ups, 12.0 µs each).  The hash stays what numba's is (a hash of the
      sorted option names: one number per class, so it is computed once) and equality
      compares the options set in either, the defaults standing for the others
      (1.2 µs a look-up).
    - Typing a scalar operator first tries numpy's rules for it: they match the
      ufunc's loops and only then decline, for want of an array argument (~10 900
      times, 32.7 µs each).  They now decline first (0.6 µs; their answer without an
      array argument is None either way).

    Checked here on sample flags (else numba's own methods are put back) and in
    tests/test_analytic/test_typing_trimmed.py; where numba's names differ, nothing is
    changed."""
    try:
        from numba.core import targetconfig as tc
        from numba.core import types
        from numba.core.compiler import Flags
        from numba.core.typing import npydecl
    except ImportError:
        return
    cls, op = tc.TargetConfig, getattr(npydecl, "NumpyRulesArrayOperator", None)
    if "_values" not in getattr(cls, "__slots__", ()) or op is None or "generic" not in vars(op):
        return
    original = cls.values, cls.__hash__, cls.__eq__
    hashes: dict[type, int] = {}

    def values(self):
        get = self._values.get
        return {k: get(k, opt.default) for k, opt in self.options.items()}

    def hash_(self):
        kind = type(self)
        if kind not in hashes:
            hashes[kind] = hash(tuple(sorted(self.options)))
        return hashes[kind]

    def eq(self, other):
        if not isinstance(other, cls):
            return NotImplemented
        opts = self.options
        if opts is not type(other).options:
            return values(self) == values(other)
        a, b = self._values, other._values
        if a == b:
            return True
        return all(a.get(k, opts[k].default) == b.get(k, opts[k].default) for k in a | b)

    samples = [Flags() for _ in range(4)]
    samples[1].nrt = True
    samples[2].nrt, samples[2].no_cpython_wrapper = True, True
    samples[3].nrt = False  # set, to its default
    before = [(original[1](a), [original[2](a, b) for b in samples]) for a in samples]
    cls.values, cls.__hash__, cls.__eq__ = values, hash_, eq
    after = [(hash(a), [a == b for b in samples]) for a in samples]
    if after != before or any(a.values() != original[0](a) for a in samples):
        cls.values, cls.__hash__, cls.__eq__ = original
    generic = op.generic

    def declined_first(self, args, kws):
        if not any(isinstance(a, types.ArrayCompatible) for a in args):
            return None
        return generic(self, args, kws)

    declined_first.__wrapped__ = generic
    op.generic = declined_first


def _unliteral(get_call_template):
    """A dispatcher's ``get_call_template`` (how a call from compiled code is typed,
    compiling the callee's specialisation if need be) on the arguments' plain types.

    numba types an int constant argument as a literal and compiled the callee once per
    constant (``fail(G, 225, …)``, ``finger_row(P, 0, …)``) besides its int64 version:
    each one the front end's typing and lowering of the whole callee again (~3 s of a
    first run).  The constant is passed as an argument either way, to the same
    arithmetic: one int64 specialisation serves every call site, with the same results
    bit for bit (checked on every kernel output of the test systems' states)."""
    from numba.core.types import unliteral

    def wrapped(args, kws):
        args = tuple(unliteral(a) for a in args)
        return get_call_template(args, {k: unliteral(v) for k, v in kws.items()})

    return wrapped


#: Set by a front end (the command line) to hear when kernels compile (the first run
#: after an install or an edit of analytic/; a cache load is not a compile): called
#: with the cache folder as each outermost compile starts.  analytic prints nothing.
on_compile: Callable[[Path], None] | None = None

#: Set by a front end whose other process compiles some kernels into the same cache
#: (compare.run.ahead): called with a kernel's name (``module.qualname``) before a call
#: from Python, or the typing of a call from a kernel being compiled, compiles it or
#: loads it from the cache, to wait there until that process is done with it (then the
#: cache has it).  analytic starts no process itself.
before_compile: Callable[[str], None] | None = None


def _awaited(name: str, compile_):
    """``compile_`` (a dispatcher's first-call compile or cache load, or the typing of a
    call to it from compiled code) after :data:`before_compile`, if set, has had its
    say on the kernel ``name``."""

    def wrapped(*args, **kwargs):
        if before_compile is not None:
            before_compile(name)
        return compile_(*args, **kwargs)

    wrapped.__wrapped__ = compile_
    return wrapped


#: The outermost compile under way: its depth and start; the seconds of those done.
_COMPILES = {"depth": 0, "started": 0.0, "seconds": 0.0}


def compile_seconds() -> float:
    """Seconds this process has spent compiling kernels so far (0.0: every kernel it
    used came from the cache)."""
    return _COMPILES["seconds"]


def _watch_compiles() -> None:
    """Listen to numba's "numba:compile" events (fired around a compile, not around a
    cache load): the outermost ones call :data:`on_compile` and add their duration to
    :func:`compile_seconds`.  Compiles hold numba's global lock: the events nest."""
    import time

    import numba
    from numba.core import event

    class Watch(event.Listener):
        def on_start(self, ev):
            c = _COMPILES
            c["depth"] += 1
            if c["depth"] == 1:
                c["started"] = time.perf_counter()
                if on_compile is not None:
                    on_compile(Path(numba.config.CACHE_DIR))

        def on_end(self, ev):
            c = _COMPILES
            c["depth"] -= 1
            if c["depth"] == 0:
                c["seconds"] += time.perf_counter() - c["started"]

    event.register("numba:compile", Watch())


class CacheWarning(UserWarning):
    """The compiled-code cache had a file that could not be read or written: it was
    discarded and the kernel compiled again (the command line prints it as one
    line)."""


_WARNED: list[str] = []


def _cache_faults_recovered(dispatcher, compile_):
    """``compile_`` that survives a broken cache entry.

    numba unpickles its cache files without a check: a file cut short by a killed
    compile or a full disk, emptied or overwritten raised ``UnpicklingError`` /
    ``EOFError`` from numba's caching on every later run, until someone deleted the
    cache.  A fault raised inside numba's caching (and only there) removes the cache
    files of the kernel whose entry failed — this one or a kernel it calls, found in
    the traceback; its index and data, nothing of other kernels — warns once per
    process (:class:`CacheWarning`) and compiles again, which writes a fresh entry.
    A failed save (a full disk) leaves the compiled kernel in memory: the retry
    finds it, and the next run compiles it again."""

    def wrapped(*args, **kwargs):
        discarded = set()
        while True:
            try:
                return compile_(*args, **kwargs)
            except Exception as err:
                files = _broken_cache_entry(err)
                if files is None or files._index_path in discarded:
                    raise
                discarded.add(files._index_path)
                stem = files._index_name.removesuffix(".nbi")
                for path in Path(files._cache_path).glob(f"{stem}.*"):
                    path.unlink(missing_ok=True)
                if not _WARNED:
                    import warnings

                    _WARNED.append(stem)
                    warnings.warn(
                        CacheWarning(
                            f"the compiled-code cache in {files._cache_path} had a broken "
                            f"entry ({type(err).__name__}: {err}): discarded, compiling again"
                        ),
                        stacklevel=2,
                    )

    return wrapped


def _broken_cache_entry(err: BaseException):
    """numba's cache file object (its ``_index_name``, ``_cache_path``) whose load or
    save raised ``err``, or None if ``err`` was not raised in numba's caching."""
    found, tb = None, err.__traceback__
    while tb is not None:
        frame = tb.tb_frame
        if frame.f_code.co_filename.replace(os.sep, "/").endswith("numba/core/caching.py"):
            owner = frame.f_locals.get("self")
            if hasattr(owner, "_index_name") and hasattr(owner, "_cache_path"):
                found = owner  # the innermost: the entry that failed
        tb = tb.tb_next
    return found


#: The signals whose handlers a compile holds back (those a command turns into
#: exceptions: Ctrl-C and a polite kill).
_DEFERRED = ("SIGINT", "SIGTERM")


def _signals_deferred(compile_):
    """``compile_`` (a dispatcher's first-call compile or cache load) with SIGINT and
    SIGTERM held until it returns, then handled as they would have been.

    While numba compiles or loads a kernel, LLVM calls back into Python through ctypes;
    an exception raised there — the KeyboardInterrupt of Ctrl-C — is printed as
    "Exception ignored" and lost, and the command runs on.  So the handlers only
    record a signal during those few hundred ms, and the previous handlers run on it
    after (main thread only: signal handlers can only be changed there).
    """
    import signal
    import threading

    def wrapped(*args, **kwargs):
        if threading.current_thread() is not threading.main_thread():
            return compile_(*args, **kwargs)
        sigs = [getattr(signal, name) for name in _DEFERRED if hasattr(signal, name)]
        previous = {sig: signal.getsignal(sig) for sig in sigs}
        if None in previous.values():  # a handler not set from Python: leave them be
            return compile_(*args, **kwargs)
        got = []
        for sig in sigs:
            signal.signal(sig, lambda signum, frame: got.append(signum))
        try:
            return compile_(*args, **kwargs)
        finally:
            for sig in sigs:
                signal.signal(sig, previous[sig])
            for signum in got[:1]:  # the first one, as it would have been handled
                handler = previous[signum]
                if callable(handler):
                    handler(signum, None)
                elif handler == signal.SIG_DFL:
                    signal.raise_signal(signum)

    return wrapped


class Layout:
    """Named blocks of a flat float64 buffer: ``Layout(c=2, c_z=(2, 3))``.

    ``offset[name]`` is an int the compiled code indexes with; :meth:`view` gives the
    block as an array of its shape (a view, not a copy).
    """

    def __init__(self, start: int = 0, **blocks):
        self.offset, self.shape = {}, {}
        at = start
        for name, shape in blocks.items():
            shape = (shape,) if isinstance(shape, int) else tuple(shape)
            self.offset[name], self.shape[name] = at, shape
            at += math.prod(shape)
        self.start, self.end = start, at

    @property
    def size(self) -> int:
        return self.end - self.start

    def view(self, buf: np.ndarray, name: str) -> np.ndarray:
        o, shape = self.offset[name], self.shape[name]
        return buf[..., o : o + math.prod(shape)].reshape(*buf.shape[:-1], *shape)


# --------------------------------------------------------------- the packed system

#: Shape kinds of the packed system: closed forms for the disk, the ellipse and the
#: polygon; any other smooth curve's support is computed in Python and passed in.
DISK, ELLIPSE, POLYGON, GENERIC = 0, 1, 2, 3

#: Offsets of the packed system P (floats; the polygon's vertices and hull follow):
#: hand (rad, m, kg, kg m²; half_palm = ‖o1 − o2‖/2), μ, g (m/s²), the object's m (kg)
#: and ρ (kg m²), exact (1.0: the exact variant, 0.0: the paper's), the shape kind,
#: its sizes a, b (m: disk radius a; ellipse semi-axes a, b) and polygon counts.
PARAMS = Layout(
    **{
        k: (2 if k == "g" else 1)
        for k in (
            "alpha",
            "beta",
            "eps",
            "l_u",
            "half_palm",
            "rho_u",
            "rho_l",
            "m_u",
            "m_l",
            "h_u",
            "h_l",
            "mu",
            "g",
            "m",
            "rho",
            "exact",
            "kind",
            "a",
            "b",
            "n_vertices",
            "n_hull",
        )
    }
)
P_ALPHA = PARAMS.offset["alpha"]
P_BETA = PARAMS.offset["beta"]
P_EPS = PARAMS.offset["eps"]
P_LU = PARAMS.offset["l_u"]
P_HALF_PALM = PARAMS.offset["half_palm"]
P_RHO_U = PARAMS.offset["rho_u"]
P_RHO_L = PARAMS.offset["rho_l"]
P_M_U = PARAMS.offset["m_u"]
P_M_L = PARAMS.offset["m_l"]
P_H_U = PARAMS.offset["h_u"]
P_H_L = PARAMS.offset["h_l"]
P_MU = PARAMS.offset["mu"]
P_G = PARAMS.offset["g"]
P_M = PARAMS.offset["m"]
P_RHO = PARAMS.offset["rho"]
P_EXACT = PARAMS.offset["exact"]
P_KIND = PARAMS.offset["kind"]
P_A = PARAMS.offset["a"]
P_B = PARAMS.offset["b"]
P_NV = PARAMS.offset["n_vertices"]
P_NH = PARAMS.offset["n_hull"]
#: Where the polygon's vertices (x_0, y_0, x_1, …) start; its hull indices follow them.
P_VERTICES = PARAMS.end

#: Offsets of a hybrid mode's codes (int64): link of each finger (0 upper, 1 lower),
#: vertex of each contact (−1: none given), contact mode of each (MODE_NAMES index),
#: the far vertex of a flush edge at each contact (−1: a point contact).
CODES = Layout(links=2, vertices=2, modes=2, edges=2)
C_LINKS = CODES.offset["links"]
C_VERTICES = CODES.offset["vertices"]
C_MODES = CODES.offset["modes"]
C_EDGES = CODES.offset["edges"]
