"""Scenario files (TOML): the resolved System and Task of one comparison run.

A scenario is a TOML file with the tables ``[hand]``, ``[object]``, ``[physics]`` and
``[task]`` (see compare/scenarios/*.toml).  Omitted hand fields take the Hand
defaults (the paper's Fig. 2 geometry with BH8-282 inertias).  Unknown keys are
errors, so a typo never silently falls back to a default.
"""

from __future__ import annotations

import dataclasses
import tomllib
from pathlib import Path

from analytic import Hand, Polygon, System
from analytic.errors import ParameterError
from analytic.shapes import SHAPES
from analytic.system import Task
from mujoco_model.settings import MujocoSettings

SCENARIO_DIR = Path(__file__).resolve().parent.parent / "scenarios"


@dataclasses.dataclass(frozen=True)
class Scenario:
    """A named, resolved scenario."""

    name: str
    description: str
    system: System
    task: Task
    source: str  # the file it came from
    mujoco: MujocoSettings = dataclasses.field(default_factory=MujocoSettings)


def builtin_names() -> list[str]:
    """Names of the built-in scenarios (compare/scenarios/*.toml)."""
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.toml"))


def _fields(cls, table: dict, where: str, extra=()) -> dict:
    known = {f.name for f in dataclasses.fields(cls)} | set(extra)
    unknown = sorted(set(table) - known)
    if unknown:
        raise ParameterError(
            f"{where}: unknown key(s) {', '.join(unknown)}; allowed: {', '.join(sorted(known))}"
        )
    return dict(table)


def _shape(table: dict):
    table = dict(table)
    kind = table.pop("shape", None)
    if kind not in SHAPES:
        raise ParameterError(f"[object].shape must be one of {', '.join(SHAPES)}, got {kind!r}")
    cls = SHAPES[kind]
    kw = _fields(cls, table, f"[object] ({kind})", extra=("recentre",))
    if cls is Polygon:
        recentre = kw.pop("recentre", False)
        vertices = kw.pop("vertices", None)
        if vertices is None:
            raise ParameterError("[object].vertices is required for shape = 'polygon'")
        if recentre:
            return Polygon.centred(vertices, **kw)
        return Polygon(vertices=tuple(map(tuple, vertices)), **kw)
    kw.pop("recentre", None)
    return cls(**kw)


def load(name_or_path: str) -> Scenario:
    """Load a built-in scenario by name, or a TOML file by path.

    Raises:
        ParameterError: unknown scenario, unreadable TOML, unknown keys or invalid values.
    """
    path = Path(name_or_path)
    if not path.suffix and (SCENARIO_DIR / f"{name_or_path}.toml").exists():
        path = SCENARIO_DIR / f"{name_or_path}.toml"
    if not path.is_file():
        raise ParameterError(
            f"no scenario {name_or_path!r}: not a file, and the built-in ones are "
            f"{', '.join(builtin_names())}"
        )
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as err:
        raise ParameterError(f"{path}: not valid TOML: {err}") from None
    allowed = {"name", "description", "hand", "object", "physics", "task", "mujoco"}
    unknown = sorted(set(data) - allowed)
    if unknown:
        raise ParameterError(f"{path}: unknown table(s)/key(s) {', '.join(unknown)}")
    if "object" not in data:
        raise ParameterError(f"{path}: an [object] table is required")
    hand = Hand(**_fields(Hand, data.get("hand", {}), "[hand]"))
    physics = _fields(System, data.get("physics", {}), "[physics]")
    for key in ("hand", "obj"):
        if key in physics:
            raise ParameterError(f"[physics]: unknown key {key}")
    system = System(hand=hand, obj=_shape(data["object"]), **physics)
    task_kw = _fields(Task, data.get("task", {}), "[task]")
    task = Task(**task_kw)
    mj = MujocoSettings(**_fields(MujocoSettings, data.get("mujoco", {}), "[mujoco]"))
    return Scenario(
        name=str(data.get("name", path.stem)),
        description=str(data.get("description", "")),
        system=system,
        task=task,
        source=str(path),
        mujoco=mj,
    )
