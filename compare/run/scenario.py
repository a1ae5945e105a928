"""Scenario files (TOML): the resolved System and Task of one comparison run.

A scenario is a TOML file with the tables ``[hand]``, ``[object]``, ``[physics]`` and
``[task]`` (see compare/scenarios/*.toml), and optionally ``[mujoco]`` (the MuJoCo
model's settings) and ``[perturb]`` (what the MuJoCo plant and its loop have that the
controller's model has not: :class:`mujoco_model.settings.Perturbation`).  Omitted
hand fields take the Hand defaults (the paper's Fig. 2 geometry with BH8-282
inertias).  Unknown keys are errors, so a typo never silently falls back to a default.
"""

from __future__ import annotations

import dataclasses
import re
import tomllib
from pathlib import Path

from analytic import Hand, Polygon, System
from analytic.errors import ParameterError
from analytic.params import short
from analytic.shapes import SHAPES, UncentredPolygonError
from analytic.system import Task
from mujoco_model.settings import MujocoSettings, Perturbation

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
    #: applied to the MuJoCo side alone (mujoco_model.settings.Perturbation)
    perturb: Perturbation = dataclasses.field(default_factory=Perturbation)
    #: the [mujoco] fields the file sets itself: the kinematic drive's automatic choice
    #: (compare.run.choice) leaves them as they are
    pinned: tuple[str, ...] = ()

    def __post_init__(self):
        steps = self.steps
        if steps < MIN_STEPS:
            raise ParameterError(
                f"[task].duration = {self.task.duration:g} s is {steps:.3g} MuJoCo steps of "
                f"[mujoco].timestep = {self.mujoco.timestep:g} s: at least {MIN_STEPS} are needed"
            )
        mu = self.system.mu * self.perturb.mu_scale
        if mu > MU_MAX:
            raise ParameterError(
                f"[perturb].mu_scale = {self.perturb.mu_scale:g} gives the plant "
                f"μ = {mu:g}, outside the allowed range [0, {MU_MAX:g}]"
            )
        if steps > MAX_STEPS:
            raise ParameterError(
                f"[task].duration / [mujoco].timestep = {steps:.3g} MuJoCo steps: more than "
                f"the {MAX_STEPS:,} a comparison may take (about {1.5e-6 * steps:.3g} GB of "
                "records at ~1.5 kB a step); shorten the run or lengthen the step"
            )

    def plant_side(self) -> Scenario:
        """The scenario MuJoCo's model is built from: this one with the plant's μ
        (``perturb.mu_scale`` applied to ``system.mu``, so its own scale is 1)."""
        if self.perturb.mu_scale == 1.0:
            return self
        system = dataclasses.replace(self.system, mu=self.system.mu * self.perturb.mu_scale)
        applied = dataclasses.replace(self.perturb, mu_scale=1.0)  # in system.mu now
        return dataclasses.replace(self, system=system, perturb=applied)

    @property
    def steps(self) -> float:
        """MuJoCo steps a comparison of this scenario takes (duration / timestep)."""
        return self.task.duration / self.mujoco.timestep


def builtin_names() -> list[str]:
    """Names of the built-in scenarios (compare/scenarios/*.toml)."""
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.toml"))


#: The tables a scenario file may have, and its two top-level strings.
TABLES = ("hand", "object", "physics", "task", "mujoco", "perturb")
TEXT_KEYS = ("name", "description")
#: The largest friction coefficient (System.mu's range), also for the plant's.
MU_MAX = next(f.metadata["hi"] for f in dataclasses.fields(System) if f.name == "mu")
#: A run shorter than this many MuJoCo steps compares nothing (duration / timestep).
MIN_STEPS = 10
#: A run longer than this many MuJoCo steps is refused before it starts: the plant
#: record and its decode take ~1.5 kB a step (measured: 930,000 steps, 1.4 GB), so
#: this caps a comparison near 3 GB.
MAX_STEPS = 2_000_000


def table_classes() -> dict:
    """The parameter class each scenario table's keys are fields of (``object``'s
    depend on its shape: not listed)."""
    return {
        "hand": Hand,
        "physics": System,
        "task": Task,
        "mujoco": MujocoSettings,
        "perturb": Perturbation,
    }


def _table(data: dict, key: str, where: str) -> dict:
    """``data[key]`` as a table (a missing one is empty)."""
    table = data.get(key, {})
    if not isinstance(table, dict):
        kind = "an array of tables" if isinstance(table, list) else type(table).__name__
        raise ParameterError(f"{where}[{key}] must be a table ([{key}] … key = value), got {kind}")
    return table


def _fields(cls, table: dict, where: str, extra=()) -> dict:
    """The keys of a table that name fields of ``cls`` (plus ``extra``)."""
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
    if not isinstance(kind, str) or kind not in SHAPES:
        raise ParameterError(
            f"[object].shape must be one of {', '.join(SHAPES)}, got {short(kind)}"
        )
    cls = SHAPES[kind]
    kw = _fields(cls, table, f"[object] ({kind})", extra=("recentre",))
    recentre = kw.pop("recentre", False)
    if not isinstance(recentre, bool):
        raise ParameterError(f"[object].recentre must be true or false, got {short(recentre)}")
    if cls is Polygon:
        vertices = kw.pop("vertices", None)
        if vertices is None:
            raise ParameterError("[object].vertices is required for shape = 'polygon'")
        if recentre:
            return Polygon.centred(vertices, **kw)
        try:
            return Polygon(vertices=_vertex_rows(vertices), **kw)
        except UncentredPolygonError as err:
            raise ParameterError(
                f"{err}: in a scenario, set [object].recentre = true to shift them"
            ) from None
    return cls(**kw)


def _vertex_rows(vertices):
    """Vertices as a tuple of rows for Polygon, which validates them (a row that is not
    a sequence stays as it is, for Polygon's message)."""
    if isinstance(vertices, list):
        return tuple(tuple(v) if isinstance(v, list) else v for v in vertices)
    return vertices


def resolve(name_or_path: str) -> Path:
    """The scenario file ``name_or_path`` names: a path to a file, or a built-in's name.

    Raises:
        ParameterError: when it is neither, or when it could be both (a file of that
            name here and a built-in scenario), naming both.
    """
    path = Path(name_or_path)
    builtin = (
        SCENARIO_DIR / f"{name_or_path}.toml"
        if not path.suffix and path.name == name_or_path
        else None
    )
    try:
        here, is_file = path.exists(), path.is_file()
    except OSError as err:  # a name too long for the filesystem: a read, not a write
        raise ParameterError(
            f"cannot read scenario {short(name_or_path)}: {err.strerror or err}"
        ) from None
    if builtin is not None and builtin.exists():
        if here:
            raise ParameterError(
                f"{name_or_path!r} is both a file here and a built-in scenario: write "
                f"./{name_or_path} for the file, or run from another folder for the built-in"
            )
        return builtin
    if not is_file:
        raise ParameterError(
            f"no scenario {name_or_path!r}: not a file, and the built-in ones are "
            f"{', '.join(builtin_names())}"
        )
    return path


def load(name_or_path: str) -> Scenario:
    """Load a built-in scenario by name, or a TOML file by path (:func:`resolve`).

    Raises:
        ParameterError: unknown or ambiguous scenario, an unreadable file, invalid
            TOML, unknown keys or invalid values — naming the field and its range.
    """
    data, source, name = load_data(name_or_path)
    return from_data(data, source, name)


def load_data(name_or_path: str) -> tuple[dict, str, str]:
    """The parsed TOML of a scenario (:func:`resolve`), not yet validated, with its
    source and default name: what :func:`load` validates, and what a sweep varies.

    Raises:
        ParameterError: unknown or ambiguous scenario, an unreadable file, invalid TOML.
    """
    path = resolve(name_or_path)
    try:
        # bytes, then text: read_text() would turn a bare CR into a newline unseen
        text = path.read_bytes().decode("utf-8-sig")  # a UTF-8 byte-order mark is fine
    except UnicodeDecodeError as err:
        raise ParameterError(
            f"{path}: not a UTF-8 text file ({err.reason} at byte {err.start})"
        ) from None
    except OSError as err:
        raise ParameterError(f"cannot read scenario {path}: {err.strerror}") from None
    return parse_toml(text, str(path)), str(path), path.stem


def loads(text: str, source: str = "<string>", default_name: str = "scenario") -> Scenario:
    """A scenario from TOML text (``source`` names where it came from in messages)."""
    return from_data(parse_toml(text, source), source, default_name)


def parse_toml(text: str, source: str) -> dict:
    """TOML text as a dict; ParameterError naming ``source`` for what TOML is not (a
    bare CR line ending, which tomllib takes) and what tomllib refuses."""
    if re.search(r"\r(?!\n)", text):  # TOML's newlines are LF or CRLF; tomllib takes CR
        raise ParameterError(
            f"{source}: not valid TOML: a bare CR line ending (an old Mac file?); use LF or CRLF"
        )
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ParameterError(f"{source}: not valid TOML: {err}") from None
    except RecursionError:
        raise ParameterError(
            f"{source}: not valid TOML here: arrays or tables nested too deeply"
        ) from None


def from_data(data: dict, source: str = "<data>", default_name: str = "scenario") -> Scenario:
    """A scenario from parsed TOML (a dict of tables), validated field by field."""
    where = f"{source}: "
    unknown = sorted(set(data) - set(TABLES) - set(TEXT_KEYS))
    if unknown:
        raise ParameterError(f"{source}: unknown table(s)/key(s) {', '.join(unknown)}")
    if "object" not in data:
        raise ParameterError(f"{source}: an [object] table is required")
    for key in TEXT_KEYS:
        if key in data and not isinstance(data[key], str):
            raise ParameterError(f"{where}{key} must be a string, got {short(data[key])}")
    tables = {key: _table(data, key, where) for key in TABLES}
    hand = Hand(**_fields(Hand, tables["hand"], "[hand]"))
    physics = _fields(System, tables["physics"], "[physics]")
    for key in ("hand", "obj"):
        if key in physics:
            raise ParameterError(f"[physics]: unknown key {key}")
    system = System(hand=hand, obj=_shape(tables["object"]), **physics)
    task = Task(**_fields(Task, tables["task"], "[task]"))
    mj_fields = _fields(MujocoSettings, tables["mujoco"], "[mujoco]")
    step = mj_fields.get("timestep")
    if isinstance(step, int | float) and not isinstance(step, bool) and 0 < step <= 1:
        # A timestep of one's own brings the stiffest contact and coupling MuJoCo
        # accepts at it, unless the table sets them too (MujocoSettings' own defaults
        # are 2 × its default step); a step out of range is refused by MujocoSettings.
        for name in ("solref_contact", "solref_coupling"):
            mj_fields.setdefault(name, (2.0 * step, 1.0))
    mj = MujocoSettings(**mj_fields)
    perturb = Perturbation(**_fields(Perturbation, tables["perturb"], "[perturb]"))
    return Scenario(
        name=data.get("name", default_name),
        description=data.get("description", ""),
        system=system,
        task=task,
        source=source,
        mujoco=mj,
        perturb=perturb,
        pinned=tuple(sorted(tables["mujoco"])),
    )
