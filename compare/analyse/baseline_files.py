"""Agreement baseline files: where each one is, its diffable text, the checks made on
reading one, and what two of them differ in."""

from __future__ import annotations

import difflib
import json
import math
import stat
from pathlib import Path

from analytic.errors import ParameterError
from analytic.params import short
from compare import io
from compare.analyse.baseline import FORMAT, TIERS
from compare.run.engines import ENGINES


def default_dir() -> Path:
    """The committed baselines: ``compare/baselines/``, shipped with the package."""
    return Path(__file__).resolve().parent.parent / "baselines"


def path_for(directory, scenario: str, mode: str, engine: str = "mujoco") -> Path:
    """``SCENARIO--MODE.json`` (MuJoCo's), ``SCENARIO--MODE--ENGINE.json`` (another's)."""
    tail = "" if engine == "mujoco" else f"--{engine}"
    return Path(directory) / f"{scenario}--{mode}{tail}.json"


def engine_of(doc: dict) -> str:
    """The engine a baseline is of (MuJoCo's files name none)."""
    return doc.get("engine", "mujoco")


def dumps(doc: dict) -> str:
    """The baseline as text: one metric, label or series per line (diffable)."""
    doc = nan_to_null(io.to_jsonable(doc))
    out = ["{"]
    keys = list(doc)
    for j, key in enumerate(keys):
        comma = "," if j + 1 < len(keys) else ""
        val = doc[key]
        if key in ("metrics", "labels", "series", "tiers", "generated_with"):
            out.append(f"  {json.dumps(key)}: {{")
            items = list(val.items())
            for i, (name, v) in enumerate(items):
                c = "," if i + 1 < len(items) else ""
                text = json.dumps(v, sort_keys=True, ensure_ascii=False)
                out.append(f"    {json.dumps(name)}: {text}{c}")
            out.append(f"  }}{comma}")
        else:
            out.append(f"  {json.dumps(key)}: {json.dumps(val, ensure_ascii=False)}{comma}")
    out.append("}")
    return "\n".join(out) + "\n"


def quantity_diff(old: dict, new: dict, name: str = "baseline") -> list[str]:
    """Unified diff (no context) of two baselines' quantities — metrics, labels,
    series, tiers — leaving out ``generated_with``, which records how a file was made
    (package versions) and is reported on its own by :func:`provenance_changes`."""

    def body(doc):
        return dumps({k: v for k, v in doc.items() if k != "generated_with"}).splitlines()

    return list(difflib.unified_diff(body(old), body(new), name, name + " (new)", n=0, lineterm=""))


def provenance_changes(old: dict, new: dict) -> list[str]:
    """``generated_with`` entries that differ between two baselines, as text."""
    # As written to a file: a tuple in memory is the list the loaded file holds.
    a, b = (io.to_jsonable(doc.get("generated_with", {})) for doc in (old, new))
    out = []
    for key in sorted(set(a) | set(b)):
        if a.get(key) != b.get(key):
            if isinstance(a.get(key), dict) and isinstance(b.get(key), dict):
                sub = sorted(set(a[key]) | set(b[key]))
                out += [
                    f"{key}.{k}: {a[key].get(k)} → {b[key].get(k)}"
                    for k in sub
                    if a[key].get(k) != b[key].get(k)
                ]
            else:
                out.append(f"{key}: {a.get(key)} → {b.get(key)}")
    return out


def nan_to_null(obj):
    """``to_jsonable`` writes a non-finite float as a string; a baseline uses null."""
    if isinstance(obj, dict):
        return {k: nan_to_null(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [nan_to_null(v) for v in obj]
    if (isinstance(obj, float) and not math.isfinite(obj)) or obj in ("nan", "inf", "-inf"):
        return None
    return obj


#: The largest baseline file read, bytes: a committed one is ~100 kB; a device or a
#: runaway file in its place (a symlink to /dev/zero was read for ever) is refused.
MAX_BASELINE_BYTES = 64 * 2**20


def load(
    path, scenario: str | None = None, mode: str | None = None, engine: str | None = None
) -> dict:
    """The baseline at ``path``, checked on read: ParameterError (exit 2) naming the
    path and what is wrong — unreadable (a folder, no permission), not a regular file
    or larger than :data:`MAX_BASELINE_BYTES`, not UTF-8 text, not JSON (or nested
    too deep to read), not a JSON object, another ``format``, another scenario, mode or
    engine than the one it is read for, or a metric, label or series entry without the fields
    :func:`check` reads (bands are numbers ≥ 0 or null)."""
    path = Path(path)
    try:
        st = path.stat()
        if not stat.S_ISREG(st.st_mode):
            raise ParameterError(f"baseline {path}: not a regular file")
        if st.st_size > MAX_BASELINE_BYTES:
            raise ParameterError(
                f"baseline {path}: {st.st_size} bytes, more than a baseline's "
                f"{MAX_BASELINE_BYTES} at most"
            )
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise ParameterError(f"baseline {path}: not UTF-8 text (a binary file?)") from None
    except OSError as err:
        raise ParameterError(f"cannot read baseline {path}: {err.strerror or err}") from None
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as err:
        raise ParameterError(
            f"baseline {path}: not valid JSON ({err.msg} at line {err.lineno}; truncated?)"
        ) from None
    except RecursionError:
        raise ParameterError(f"baseline {path}: not a baseline (nested too deep)") from None
    if not isinstance(doc, dict):
        raise ParameterError(f"baseline {path}: a JSON {type(doc).__name__}, not an object")
    if doc.get("format") != FORMAT:
        raise ParameterError(
            f"baseline {path}: not a {FORMAT} baseline (format {short(doc.get('format'))})"
        )
    if doc.get("engine", "mujoco") not in ENGINES:
        raise ParameterError(f"baseline {path}: engine {short(doc.get('engine'))} is not known")
    got = {"scenario": doc.get("scenario"), "mode": doc.get("mode"), "engine": engine_of(doc)}
    for key, want in (("scenario", scenario), ("mode", mode), ("engine", engine)):
        if want is not None and got[key] != want:
            raise ParameterError(
                f"baseline {path}: {key} {short(got[key])}, not {want!r} (a file of "
                "another comparison in its place)"
            )
    _check_shape(path, doc)
    return doc


def _check_shape(path, doc: dict) -> None:
    """The fields :func:`check` reads: ``metrics`` {name: {value, band, tier}}, with a
    known tier and numbers (or null) for value and band; ``labels`` {name: {value,
    stable}}; ``series`` {name: {value, band}} of equal-length lists, and its ``t``."""
    for key in ("metrics", "labels", "series"):
        if not isinstance(doc.get(key), dict):
            raise ParameterError(f"baseline {path}: no {key!r} table")
    for name, m in doc["metrics"].items():
        ok = isinstance(m, dict) and m.get("tier") in TIERS
        ok = ok and all(_number_or_null(m.get(k)) for k in ("value", "band"))
        ok = ok and (m["band"] is None or m["band"] >= 0)
        if not ok:
            raise ParameterError(f"baseline {path}: metric {name!r} is not {{value, band, tier}}")
    for name, lab in doc["labels"].items():
        if not (isinstance(lab, dict) and "value" in lab and isinstance(lab.get("stable"), bool)):
            raise ParameterError(f"baseline {path}: label {name!r} is not {{value, stable}}")
    for name, ser in doc["series"].items():
        if name in ("t", "t_force"):
            ok = isinstance(ser, list) and all(_number_or_null(v) for v in ser)
        else:
            ok = (
                isinstance(ser, dict)
                and isinstance(ser.get("value"), list)
                and isinstance(ser.get("band"), list)
                and len(ser["value"]) == len(ser["band"])
                and all(_number_or_null(v) for v in ser["value"] + ser["band"])
                and all(b is None or b >= 0 for b in ser["band"])
            )
        if not ok:
            raise ParameterError(f"baseline {path}: series {name!r} is malformed")


def _number_or_null(v) -> bool:
    return v is None or (isinstance(v, int | float) and not isinstance(v, bool))


def write(doc: dict, path) -> Path:
    return io.write_atomic(path, dumps(doc))


def load_old(path, updating: bool, say, scenario=None, mode=None, engine=None):
    """The baseline at ``path`` (None where there is none).  A corrupt one is bad input
    to ``check`` (ParameterError, exit 2); ``update`` replaces it, with a note."""
    if not path.exists() and not path.is_symlink():
        return None
    try:
        return load(path, scenario, mode, engine)
    except ParameterError as err:
        if not updating:
            raise
        say(f"  replacing an unreadable baseline: {err}")
        return None
