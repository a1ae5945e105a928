"""Output helpers: atomic writes and the provenance every output carries."""

from __future__ import annotations

import contextlib
import errno
import functools
import hashlib
import json
import os
import platform
import re
import signal
import sys
import tempfile
import uuid
from pathlib import Path

import numpy as np

#: Provenance keys of :func:`versions` that name the host, not a package: left out of
#: what must be the same on every machine (baselines, run ids).
HOST_KEYS = ("platform",)


def versions() -> dict[str, str]:
    """Versions of Python and of every package that can change a result (numba compiles
    the analytic model's equations)."""
    return dict(_versions())


@functools.cache
def _versions() -> tuple[tuple[str, str], ...]:
    """:func:`versions`, read once per process (the package metadata costs ~10 ms each;
    importlib.metadata ~15 ms to import, which the commands that print no versions,
    such as ``list``, skip)."""
    from importlib import metadata

    out = {"python": sys.version.split()[0], "platform": platform.platform()}
    for dist in ("twofinger", "numpy", "scipy", "numba", "mujoco", "rerun-sdk"):
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[dist] = "not installed"
    return tuple(out.items())


def to_jsonable(obj):
    """numpy arrays and scalars, enums and tuples → plain JSON types."""
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, float) and not np.isfinite(obj):
        return str(obj)
    if hasattr(obj, "value") and hasattr(obj, "name"):  # enum
        return obj.value
    return obj


def _public(path) -> None:
    """Give a temporary file the permissions a plain open() would (mkstemp uses 0600)."""
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(path, 0o666 & ~umask)


# ----------------------------------------------------------------- output sets


def new_run_id() -> str:
    """A random identifier, for the staged files of one process's output set."""
    return uuid.uuid4().hex[:16]


def content_id(inputs) -> str:
    """A run's id from everything that made it (its resolved inputs, settings and
    package versions, no host string): the same inputs give the same id — and, runs
    being deterministic, the same files — while files of two different runs carry
    different ids.  Every file of an output set records it."""
    text = json.dumps(to_jsonable(inputs), sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


class OutputSet:
    """The files one run writes, replaced as a set or not at all.

    :meth:`stage` checks a target before the run — its folder is writable, it is not a
    folder itself, its name fits — by creating its staged file, and returns the path to
    write to.  :meth:`commit` renames every staged file onto its target (and removes
    the targets this run did not produce, :meth:`drop`) with SIGINT and SIGTERM held,
    under a journal: a run killed in the middle of a commit is rolled forward by the
    next run that writes to the folder (:func:`recover`), so a folder never keeps a
    mix of two runs' files.  A run that ends before its commit leaves the old set; its
    staged files are removed then, or by the next run if it was killed.
    """

    def __init__(self, run_id: str):
        self.run_id = run_id
        self._staged: list[tuple[Path, Path]] = []  # (staged, target)
        self._drop: list[Path] = []

    def stage(self, target) -> Path:
        """The path to write ``target``'s new content to (created empty now)."""
        target = Path(target)
        folder = target.parent
        try:
            folder.mkdir(parents=True, exist_ok=True)
            recover(folder)
            if target.is_dir():
                raise IsADirectoryError(errno.EISDIR, "is a folder", str(target))
            limit = os.pathconf(folder, "PC_NAME_MAX")
            if len(os.fsencode(target.name)) > limit:
                raise OSError(errno.ENAMETOOLONG, f"name longer than {limit} bytes", str(target))
            staged = folder / f".tf-{os.getpid()}-{self.run_id}-{len(self._staged)}.tmp"
            self._staged.append((staged, target))  # before it exists: abort() removes it
            _TARGET_OF[str(staged)] = str(target)
            staged.touch(exist_ok=False)
        except OSError as err:  # name the user's path, not a temporary one
            raise OSError(err.errno, err.strerror, str(target)) from None
        return staged

    def drop(self, target) -> None:
        """Remove ``target`` at the commit (a member of the set this run does not write;
        its staged file, if any, goes now)."""
        target = Path(target)
        for staged, t in [e for e in self._staged if e[1] == target]:
            staged.unlink(missing_ok=True)
            self._staged.remove((staged, t))
        self._drop.append(target)

    def commit(self) -> list[int]:
        """Replace the targets by the staged files, as one step for signals and kills:
        the signals that arrived meanwhile (SIGINT, SIGTERM: :func:`signals_held`)
        are returned, not acted on — the new set is complete, the caller decides."""
        if not self._staged:
            return []
        # The journal goes into every folder of the set: whichever the next run writes
        # to finishes the whole commit.
        folders = {target.parent for _, target in self._staged}
        journals = [f / f".tf-{os.getpid()}-{self.run_id}.commit" for f in sorted(folders)]
        entries = [[os.path.abspath(a), os.path.abspath(b)] for a, b in self._staged]
        entries += [[None, os.path.abspath(b)] for b in self._drop]
        doc = {"entries": entries, "journals": [os.path.abspath(j) for j in journals]}
        with signals_held() as got:
            for journal in journals:
                write_atomic(journal, json.dumps(doc))
            _finish(doc)
        self._staged, self._drop = [], []
        return got

    def abort(self) -> None:
        """Remove the staged files: the old set stays."""
        for staged, _ in self._staged:
            staged.unlink(missing_ok=True)
        self._staged = []


#: The user's path of each staged file, for the errors of writing to it.
_TARGET_OF: dict[str, str] = {}


def _finish(doc: dict) -> None:
    """Carry out a journaled commit (again, if it was cut short: renames already done
    are skipped), then remove its journals from every folder of the set: no folder
    keeps the journal of a finished commit (a stale one would, when replayed, remove
    the files a later run wrote where this one dropped its own)."""
    for staged, target in doc["entries"]:
        if staged is None:
            Path(target).unlink(missing_ok=True)
        elif Path(staged).exists():
            _public(staged)
            os.replace(staged, target)
    for journal in doc["journals"]:
        Path(journal).unlink(missing_ok=True)


@contextlib.contextmanager
def signals_held(then=None):
    """SIGINT and SIGTERM recorded, not handled, inside the block (main thread; a list
    of the signal numbers that came); afterwards the previous handlers again, or
    ``then`` for both if the block ended without an error.

    The Python handlers are swapped, not the signal mask: in a process with threads
    (MuJoCo's, Rerun's) a blocked signal is delivered to another thread, and Python
    runs the handler in the main thread anyway — a mask held nothing, and a SIGTERM
    in a commit raised half-way through it."""
    import threading

    got: list[int] = []
    if threading.current_thread() is not threading.main_thread():
        yield got
        return
    sigs = (signal.SIGINT, signal.SIGTERM)
    previous = [signal.getsignal(sig) for sig in sigs]
    for sig in sigs:
        signal.signal(sig, lambda signum, frame: got.append(signum))
    try:
        yield got
    except BaseException:
        then = None
        raise
    finally:
        for sig, handler in zip(sigs, previous, strict=True):
            handler = then or (handler if handler is not None else signal.SIG_DFL)
            signal.signal(sig, handler)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def recover(folder) -> None:
    """Finish the commits and remove the staged files that killed runs left in
    ``folder`` (of processes no longer alive).  Every command that writes to a folder
    calls it, and so does ``view`` before it reads: a set whose commit was killed is
    completed before anyone of ours looks at it."""
    folder = Path(folder)
    for path in sorted(folder.glob(".tf-*")):
        m = _JOURNAL.match(path.name)
        if m and not _alive(int(m.group(1))):
            _finish(json.loads(path.read_text()))
            path.unlink(missing_ok=True)
    for path in folder.glob(".tf-*.tmp"):
        m = _STAGED.match(path.name)
        if m and not _alive(int(m.group(1))):
            path.unlink(missing_ok=True)


#: Staged files are named ``.tf-PID-RUN-K.tmp`` beside their targets (short, whatever
#: the target's name: a 250-character target still fits the 255-byte name limit), and
#: a commit in progress is journaled in ``.tf-PID-RUN.commit``.
_STAGED = re.compile(r"^\.tf-(\d+)-([0-9a-z_]+)-\d+\.tmp$")
_JOURNAL = re.compile(r"^\.tf-(\d+)-([0-9a-f]+)\.commit$")


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike):
    """A temporary path beside ``path`` to write to; renamed onto ``path`` when the
    block ends without an error, removed when it raises: never a half-written file.

    For writers that take a path (a Rerun recording stream); :func:`write_atomic` for
    data in memory."""
    path = Path(path)
    if _STAGED.match(path.name):  # already an OutputSet's staged file: write it directly
        yield str(path)
        return
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        recover(path.parent)  # what a killed writer left here
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".tf-{os.getpid()}-", suffix="-0.tmp")
    except OSError as err:  # name the user's path, not a temporary one
        raise OSError(err.errno, err.strerror, str(path)) from None
    os.close(fd)
    try:
        yield tmp
        _public(tmp)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_atomic(path: str | os.PathLike, data: str | bytes) -> Path:
    """Write ``data`` to ``path`` via a temporary file and a rename: never half-written."""
    mode = "wb" if isinstance(data, bytes) else "w"
    try:
        with (
            atomic_path(path) as tmp,
            open(tmp, mode, **({} if mode == "wb" else {"encoding": "utf-8"})) as fh,
        ):
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
    except OSError as err:  # a full disk names no file, a staged one is not the user's
        raise OSError(err.errno, err.strerror, _TARGET_OF.get(str(path), str(path))) from None
    return Path(path)


def write_parquet(path, columns: dict, metadata: dict) -> Path:
    """Atomically write a table of equal-length columns with JSON metadata.

    ``metadata`` values are stored as JSON strings under their keys in the parquet
    schema metadata (read back with :func:`read_parquet`).
    """
    import io as _io

    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.table({k: np.asarray(v) for k, v in columns.items()})
    meta = {k: json.dumps(to_jsonable(v)) for k, v in metadata.items()}
    table = table.replace_schema_metadata({**(table.schema.metadata or {}), **meta})
    buf = _io.BytesIO()
    pq.write_table(table, buf)
    return write_atomic(path, buf.getvalue())


def read_parquet(path) -> tuple[dict, dict]:
    """(columns as numpy arrays, metadata decoded from JSON) of a table we wrote."""
    import pyarrow.parquet as pq

    table = pq.read_table(path)
    meta = {
        k.decode(): json.loads(v)
        for k, v in (table.schema.metadata or {}).items()
        if not k.startswith(b"ARROW")
    }
    return {name: table[name].to_numpy() for name in table.column_names}, meta


def write_png(path, fig, dpi: int = 100) -> Path:
    """Atomically write a matplotlib figure as PNG (no timestamp metadata) and close it."""
    import io as _io

    import matplotlib.pyplot as plt

    buf = _io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, metadata={"Software": None})
    plt.close(fig)
    return write_atomic(path, buf.getvalue())


def write_json(path, obj) -> Path:
    """Atomically write ``obj`` as indented JSON."""
    return write_atomic(path, json.dumps(to_jsonable(obj), indent=2, sort_keys=False) + "\n")
