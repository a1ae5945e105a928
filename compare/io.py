"""Output helpers: atomic writes and the provenance every output carries."""

from __future__ import annotations

import contextlib
import json
import os
import platform
import sys
import tempfile
from importlib import metadata
from pathlib import Path

import numpy as np


def versions() -> dict[str, str]:
    """Versions of Python and of every package that can change a result."""
    out = {"python": sys.version.split()[0], "platform": platform.platform()}
    for dist in ("twofinger", "numpy", "scipy", "mujoco", "rerun-sdk"):
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[dist] = "not installed"
    return out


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


def check_writable(path: str | os.PathLike, directory: bool = False) -> None:
    """Fail before a run, not after it, on an output that cannot be written: create the
    folder and a probe file there (removed at once).

    Raises:
        OSError: naming the path (the CLI turns it into exit code 2).
    """
    folder = Path(path) if directory else Path(path).parent
    folder.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=".twofinger-probe.", suffix=".tmp")
    os.close(fd)
    os.unlink(tmp)


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike):
    """A temporary path beside ``path`` to write to; renamed onto ``path`` when the
    block ends without an error, removed when it raises: never a half-written file.

    For writers that take a path (a Rerun recording stream); :func:`write_atomic` for
    data in memory."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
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
    with (
        atomic_path(path) as tmp,
        open(tmp, mode, **({} if mode == "wb" else {"encoding": "utf-8"})) as fh,
    ):
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())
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
