"""Sweep specifications (issue 15, a first slice): a base scenario, the comparison
modes, and axes over any scenario field by its dotted name; every combination is a
*member*, one comparison.

    base = "paper-disk"     # a built-in's name or a scenario file
    modes = ["kinematic"]   # comparison modes (default: ["kinematic"])
    seed = 0                # of the random axes (default 0)
    samples = 20            # joint draws of the random axes (only with random axes)
    local_error = false     # each member's local one-step error pass (default false:
                            # it costs as many MuJoCo steps again as the run)

    [map]                   # optional: draw the table as a map (compare/analyse/maps.py)
    kind = "agreement"      # gain-success, reachable-goal, robustness or agreement
    x = "physics.mu"        # two swept fields
    y = "task.kp"

    [axes]
    "physics.mu" = { grid = [0.1, 1.0, 10] }            # start, stop, count (both ends in)
    "task.kp" = { grid = [9.0, 144.0, 5], log = true }  # geometric spacing
    "task.cd" = { list = [[0.025, -0.1], [0.02, -0.11]] }
    "task.c0[1]" = { grid = [-0.135, -0.125, 5] }     # one component of a vector
    "task.psid" = { random = [-0.3, 0.0] }              # uniform in [low, high]
    "perturb.mu_scale" = { grid = [0.8, 1.2, 3] }       # the MuJoCo side alone

The members are the product of the grid and list axes (in the spec's order), crossed
with ``samples`` joint draws of the random axes (numpy's seeded generator: the same
spec and seed give the same members), for each mode.  A member's scenario is the
base's TOML with its values set, validated as a scenario file is; each axis value is
checked that way when the spec loads, so a bad spec fails with the scenario's own
field-named error before anything runs (and a perturbation a mode cannot apply:
torque delay in a kinematic mode, measurement noise outside the closed loop).  A
member's ``id`` is the content hash of its inputs (the base's data, its values, its
mode).
"""

from __future__ import annotations

import copy
import dataclasses
import itertools
import math
from pathlib import Path

import numpy as np

from analytic.errors import ParameterError
from analytic.params import short
from compare import io
from compare.run import modes as comparison_modes
from compare.run import scenario as scenarios

#: The keys a sweep file may have, and those of one axis.
SPEC_KEYS = ("base", "modes", "engine", "seed", "samples", "local_error", "axes", "map")
#: The keys of a spec's [map] table.
MAP_KEYS = ("kind", "x", "y")
#: How an axis gives its values.
AXIS_KINDS = ("grid", "list", "random")
#: The most members a spec may make (each is one comparison: 1e5 of them are ~5 days
#: on two cores).  A spec at the limit builds its members in ~7 s and ~80 MB
#: (measured); at 1e6 it took minutes and 1.5 GB before the first member ran, which
#: looked like a hang.
MAX_MEMBERS = 100_000


@dataclasses.dataclass(frozen=True)
class Axis:
    """One swept field: ``field`` as "table.key", its kind (grid, list, random) and
    its values (grid, list) or bounds (random), ``log`` for geometric spacing."""

    field: str
    kind: str
    values: tuple
    log: bool = False


@dataclasses.dataclass(frozen=True)
class Member:
    """One comparison of a sweep: its place, mode, values by field, and content id."""

    index: int
    mode: str
    values: dict
    id: str


@dataclasses.dataclass(frozen=True)
class SweepSpec:
    """A loaded, checked sweep (see the module docstring)."""

    base: str
    base_data: dict
    modes: tuple[str, ...]
    axes: tuple[Axis, ...]
    seed: int = 0
    samples: int = 1
    source: str = "<data>"
    local_error: bool = False
    map: dict | None = None  # {"kind", "x", "y"}: the map the sweep is drawn as
    engine: str = "mujoco"  # mujoco, drake or both (compare.run.engines)

    def members(self) -> list[Member]:
        """Every member, in a fixed order (mode, then the product of the grid and list
        axes, then the random draws)."""
        fixed = [a for a in self.axes if a.kind != "random"]
        drawn = [a for a in self.axes if a.kind == "random"]
        draws = _draws(drawn, self.samples if drawn else 1, self.seed)
        out = []
        for mode in self.modes:
            for combo in itertools.product(*(a.values for a in fixed)):
                for draw in draws:
                    values = {a.field: v for a, v in zip(fixed, combo, strict=True)} | draw
                    inputs = {"base": self.base_data, "values": values, "mode": mode}
                    inputs["local_error"] = self.local_error
                    if self.engine != "mujoco":  # a MuJoCo sweep's ids are as before
                        inputs["engine"] = self.engine
                    out.append(Member(len(out), mode, values, io.content_id(inputs)))
        return out

    def scenario(self, member: Member) -> scenarios.Scenario:
        """The member's scenario: the base with its values set.

        Raises:
            ParameterError: the values together make no valid scenario (each alone was
                checked when the spec loaded), naming the member and the field.
        """
        try:
            return _with(self.base_data, member.values, f"{self.base} (member {member.index})")
        except ParameterError as err:
            raise ParameterError(f"sweep member {member.index} {member.values}: {err}") from None


#: The built-in sweeps (``twofinger sweep NAME``; ``twofinger report`` draws their maps).
SWEEP_DIR = Path(__file__).resolve().parent.parent / "sweeps"


@dataclasses.dataclass(frozen=True)
class MapKind:
    """One kind of map (compare/analyse/maps.py computes it, compare/output/map_figures.py
    draws it): its name, a line for the report, and the column(s) it shows."""

    name: str
    title: str
    help: str


#: The kinds of map a spec's [map] table may name, by name.
MAP_KINDS: dict[str, MapKind] = {
    k.name: k
    for k in (
        MapKind(
            "gain-success",
            "Gain-success map",
            "does each model reach (c_d, ψ_d) within tolerance, over K_p × K_v",
        ),
        MapKind(
            "reachable-goal",
            "Reachable-goal map",
            "IK at the goal, a consistent start, success of each model, over c_d",
        ),
        MapKind(
            "robustness",
            "Robustness map",
            "closed-loop goal error in MuJoCo under plant perturbations, beside the "
            "analytic prediction",
        ),
        MapKind(
            "agreement",
            "Agreement map",
            "largest |Δc|, |Δψ| before the first mode change, against the divergence "
            "tolerances, over μ × pose",
        ),
        MapKind(
            "targets",
            "Agreement atlas",
            "the early window's targets at the automatic settings, and MuJoCo's wall time",
        ),
    )
}


def builtin_names() -> list[str]:
    """Names of the built-in sweep specs (compare/sweeps/*.toml)."""
    return sorted(p.stem for p in SWEEP_DIR.glob("*.toml"))


def load(path) -> SweepSpec:
    """A sweep spec from a TOML file, or a built-in's by name (a name that is not a
    file here).

    Raises:
        ParameterError: an unreadable file, invalid TOML, an unknown key, a bad axis or
            a value the scenario refuses — naming the key and the allowed range.
    """
    path = Path(path)
    if not path.exists() and not path.suffix and path.name in builtin_names():
        path = SWEEP_DIR / f"{path.name}.toml"
    try:
        text = path.read_bytes().decode("utf-8-sig")  # bytes: a bare CR stays visible
    except (OSError, UnicodeDecodeError) as err:
        raise ParameterError(f"cannot read sweep spec {path}: {err}") from None
    return from_data(scenarios.parse_toml(text, str(path)), str(path), relative_to=path.parent)


def from_data(data: dict, source: str = "<data>", relative_to=None) -> SweepSpec:
    """A sweep spec from parsed TOML (see :func:`load`); a ``base`` that is a path is
    taken relative to ``relative_to`` (the spec's folder) when it is not absolute."""
    unknown = sorted(set(data) - set(SPEC_KEYS))
    if unknown:
        raise ParameterError(
            f"{source}: unknown key(s) {', '.join(unknown)}; allowed: {', '.join(SPEC_KEYS)}"
        )
    base = data.get("base")
    if not isinstance(base, str):
        raise ParameterError(f"{source}: base must be a scenario name or file, got {short(base)}")
    if relative_to is not None and base.endswith(".toml") and not Path(base).is_absolute():
        base = str(Path(relative_to) / base)
    base_data, base_source, _ = scenarios.load_data(base)  # the scenario's own errors
    scenarios.from_data(copy.deepcopy(base_data), base_source)  # the base itself is valid
    names = data.get("modes", [comparison_modes.DEFAULT])
    if not isinstance(names, list) or not names or not all(isinstance(m, str) for m in names):
        raise ParameterError(f"{source}: modes must be a list of mode names, got {short(names)}")
    for name in names:
        comparison_modes.get(name)  # ParameterError naming the modes
    twice = sorted({m for m in names if names.count(m) > 1})
    if twice:  # two rows with one id
        raise ParameterError(f"{source}: modes lists {', '.join(twice)} more than once")
    seed = _integer(data.get("seed", 0), f"{source}: seed", 0)
    axes_table = data.get("axes", {})
    if not isinstance(axes_table, dict):
        raise ParameterError(f'{source}: [axes] must be a table of "table.key" = {{...}}')
    axes = tuple(_axis(field, spec, source) for field, spec in axes_table.items())
    _one_axis_per_field(axes, source)
    random = any(a.kind == "random" for a in axes)
    if random and "samples" not in data:
        raise ParameterError(f"{source}: samples (≥ 1) is needed with random axes")
    if not random and "samples" in data:
        raise ParameterError(f"{source}: samples is for random axes, and there are none")
    samples = _integer(data.get("samples", 1), f"{source}: samples", 1)
    count = math.prod(len(a.values) for a in axes if a.kind != "random") * len(names)
    if count * (samples if random else 1) > MAX_MEMBERS:
        raise ParameterError(
            f"{source}: {count * samples:,} members; at most {MAX_MEMBERS:,} (one comparison each)"
        )
    for a in axes:  # each value alone, with the scenario's own field-named errors
        for v in _checked_values(a):  # (a random axis: its bounds)
            try:
                scn = _with(base_data, {a.field: v}, source)
                for name in names:  # a perturbation each mode can apply
                    scn.perturb.check_mode(comparison_modes.get(name), scn.mujoco)
            except ParameterError as err:
                raise ParameterError(f"{source}: axis {a.field!r} = {short(v)}: {err}") from None
    engine = data.get("engine", "mujoco")
    if not isinstance(engine, str):
        raise ParameterError(f"{source}: engine must be a name, got {short(engine)}")
    from compare.run import engines

    for name in names:  # every mode the engine(s) must run, checked now
        try:
            engines.resolve(engine, name)
        except ParameterError as err:
            raise ParameterError(f"{source}: {err}") from None
    local_error = data.get("local_error", False)
    if not isinstance(local_error, bool):
        raise ParameterError(
            f"{source}: local_error must be true or false, got {short(local_error)}"
        )
    chart = _map(data.get("map"), axes, source, names)
    return SweepSpec(
        base, base_data, tuple(names), axes, seed, samples, source, local_error, chart, engine
    )


def _map(table, axes: tuple[Axis, ...], source: str, modes: list) -> dict | None:
    """The spec's [map] table, checked: one of :data:`MAP_KINDS` over two swept
    fields with numbers for values, every member on a cell of its own (one mode, one
    value of every other field, no random axes) — checked here, not after the run."""
    if table is None:
        return None
    where = f"{source}: [map]"
    if not isinstance(table, dict) or set(table) != set(MAP_KEYS):
        raise ParameterError(
            f"{where} needs exactly the keys {', '.join(MAP_KEYS)}, got {short(table)}"
        )
    if table["kind"] not in MAP_KINDS:
        raise ParameterError(
            f"{where}.kind must be one of {', '.join(MAP_KINDS)}, got {short(table['kind'])}"
        )
    numeric = {
        a.field
        for a in axes
        if all(isinstance(v, int | float) and not isinstance(v, bool) for v in a.values)
    }
    for key in ("x", "y"):
        if table[key] not in numeric:
            raise ParameterError(
                f"{where}.{key} must be a swept field with numbers for values "
                f"({', '.join(sorted(numeric)) or 'none'}), got {short(table[key])}"
            )
    if table["x"] == table["y"]:
        raise ParameterError(f"{where}: x and y must be two different fields")
    if len(modes) != 1:
        raise ParameterError(f"{where}: a map is of one mode, the spec has {len(modes)}")
    others = [a.field for a in axes if a.field not in (table["x"], table["y"])]
    shared = [
        a.field for a in axes if a.field in others and (a.kind == "random" or len(a.values) > 1)
    ]
    if shared:
        raise ParameterError(
            f"{where}: {', '.join(shared)} would put several members on one cell of the "
            f"map over {table['x']} × {table['y']}: give it one value"
        )
    return dict(table)


#: A grid axis's values checked against the scenario when the spec loads: its ends and
#: evenly spaced ones between, at most this many (a field's range is an interval, so
#: the ends bound it; a 1e6-point grid took minutes, one scenario build a value).  A
#: value that still fails is its member's row, as any member's failure is.
CHECKED_VALUES = 101


def _checked_values(a: Axis) -> tuple:
    """The values of ``a`` that :func:`from_data` checks (see CHECKED_VALUES)."""
    if a.kind != "grid" or len(a.values) <= CHECKED_VALUES:
        return a.values
    pick = np.unique(np.linspace(0, len(a.values) - 1, CHECKED_VALUES).round().astype(int))
    return tuple(a.values[k] for k in pick)


def _axis(field: str, spec, source: str) -> Axis:
    """One [axes] entry, checked (its values are checked against the scenario later)."""
    where = f"{source}: axis {field!r}"
    table, _, key = field.partition(".")
    if table not in scenarios.TABLES or not key or "." in key or _component(key) is None:
        raise ParameterError(
            f'{where}: name a scenario field as "table.key" (a vector\'s component as '
            f'"table.key[i]"), table one of {", ".join(scenarios.TABLES)}'
        )
    if not isinstance(spec, dict) or len(set(spec) & set(AXIS_KINDS)) != 1:
        raise ParameterError(
            f"{where}: give exactly one of {', '.join(AXIS_KINDS)}, got {short(spec)}"
        )
    extra = sorted(set(spec) - set(AXIS_KINDS) - {"log"})
    if extra:
        raise ParameterError(f"{where}: unknown key(s) {', '.join(extra)}; allowed: kind, log")
    kind = next(k for k in AXIS_KINDS if k in spec)
    log = spec.get("log", False)
    if not isinstance(log, bool) or (log and kind == "list"):
        raise ParameterError(f"{where}: log must be true or false, for a grid or random axis")
    raw = spec[kind]
    if kind == "list":
        if not isinstance(raw, list) or not raw:
            raise ParameterError(f"{where}: list must be a non-empty array of values")
        return Axis(field, kind, tuple(raw))
    if kind == "grid":
        if not (isinstance(raw, list) and len(raw) == 3):
            raise ParameterError(f"{where}: grid must be [start, stop, count], got {short(raw)}")
        lo, hi = _bounds(raw[:2], where, log, strict=False)
        n = _integer(raw[2], f"{where}: grid count", 1)
        if n > MAX_MEMBERS:  # before the grid is built (1e10 points: 75 GB)
            raise ParameterError(f"{where}: grid count {n:,} is above {MAX_MEMBERS:,}")
        if n == 1 and lo != hi:
            raise ParameterError(f"{where}: a grid of 1 point needs start = stop")
        values = np.geomspace(lo, hi, n) if log else np.linspace(lo, hi, n)
        return Axis(field, kind, tuple(float(v) for v in values), log)
    if not (isinstance(raw, list) and len(raw) == 2):
        raise ParameterError(f"{where}: random must be [low, high], got {short(raw)}")
    return Axis(field, kind, _bounds(raw, where, log, strict=True), log)


def _bounds(pair, where: str, log: bool, strict: bool) -> tuple[float, float]:
    """Two finite numbers, the first below (or, not strict, at) the second; positive
    for a geometric axis."""
    if not all(isinstance(x, int | float) and not isinstance(x, bool) for x in pair):
        raise ParameterError(f"{where}: bounds must be numbers, got {short(pair)}")
    try:
        lo, hi = (float(x) for x in pair)
    except OverflowError:  # a 400-digit integer
        raise ParameterError(f"{where}: bounds must be finite numbers, got {short(pair)}") from None
    if not (math.isfinite(lo) and math.isfinite(hi)) or not (lo < hi or (not strict and lo == hi)):
        raise ParameterError(f"{where}: needs finite low {'<' if strict else '≤'} high, got {pair}")
    if log and not lo > 0.0:
        raise ParameterError(f"{where}: a log axis needs positive bounds, got {pair}")
    return lo, hi


def _integer(value, where: str, lo: int) -> int:
    if not isinstance(value, int) or isinstance(value, bool) or value < lo:
        raise ParameterError(f"{where} must be an integer ≥ {lo}, got {short(value)}")
    return value


def _draws(axes: list[Axis], n: int, seed: int) -> list[dict]:
    """``n`` joint draws of the random axes (uniform, or log-uniform), seeded."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        draw = {}
        for a in axes:
            lo, hi = a.values
            u = rng.uniform(math.log(lo), math.log(hi)) if a.log else rng.uniform(lo, hi)
            draw[a.field] = float(math.exp(u) if a.log else u)
        out.append(draw)
    return out


def _component(key: str) -> tuple[str, int | None] | None:
    """``key`` as (name, component): ``"cd"`` → ("cd", None), ``"cd[1]"`` → ("cd", 1);
    None if it is neither."""
    name, bracket, rest = key.partition("[")
    if not bracket:
        return name, None
    digits = rest[:-1]
    # one spelling per component: "c0[0]", not "c0[00]" (two axes would be one field)
    if not (rest.endswith("]") and digits.isdecimal() and digits.isascii() and name):
        return None
    if digits != str(int(digits)):
        return None
    return name, int(digits)


def _one_axis_per_field(axes, source: str) -> None:
    """ParameterError where two axes set the same value: a whole vector and one of its
    components ("task.c0" and "task.c0[0]"), or the same component twice — the row
    would record both values while only the later one applied."""
    seen: dict[tuple[str, str], list[tuple[int | None, str]]] = {}
    for a in axes:
        table, _, key = a.field.partition(".")
        name, comp = _component(key)
        for prior_comp, prior in seen.get((table, name), []):
            if comp is None or prior_comp is None or comp == prior_comp:
                raise ParameterError(
                    f"{source}: axes {prior!r} and {a.field!r} set the same field; sweep it once"
                )
        seen.setdefault((table, name), []).append((comp, a.field))


def _with(base_data: dict, values: dict, source: str) -> scenarios.Scenario:
    """The scenario of ``base_data`` with the dotted fields of ``values`` set (a
    component ``key[i]`` of the base's vector, or of the field's default)."""
    data = copy.deepcopy(base_data)
    for field, value in values.items():
        table, _, key = field.partition(".")
        name, i = _component(key)
        target = data.setdefault(table, {})
        if i is None:
            target[name] = value
            continue
        vector = list(target.get(name, _default(table, name, field)))
        if i >= len(vector):
            raise ParameterError(f"axis {field!r}: {table}.{name} has {len(vector)} components")
        vector[i] = value
        target[name] = vector
    return scenarios.from_data(data, source, data.get("name", "sweep"))


def field_unit(field: str) -> str:
    """The unit of a swept field ("task.cd[0]" → "m"; "" where none is recorded)."""
    table, _, key = field.partition(".")
    name = (_component(key) or (key, None))[0]
    cls = scenarios.table_classes().get(table)
    for f in dataclasses.fields(cls) if cls else ():
        if f.name == name:
            return f.metadata.get("unit", "")
    return ""


def _default(table: str, name: str, field: str) -> list:
    """The default of a vector field the base leaves out."""
    cls = scenarios.table_classes().get(table)
    known = {f.name: f for f in dataclasses.fields(cls)} if cls else {}
    f = known.get(name)
    default = None if f is None else f.default
    if not isinstance(default, tuple | list):
        raise ParameterError(f"axis {field!r}: {table}.{name} is not a vector field with a default")
    return list(default)
