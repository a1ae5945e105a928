"""A seeded fuzzer of the validation layer: 10,000 mutated scenario files (written as
TOML, read by ``scenario.loads``) and 2,000 CLI option sets.  Every input either
loads — and then an independent oracle confirms each mutated value is one its field
allows, stored as given — or is refused with a ParameterError that names the mutated
field.  Any other exception fails the test.

The oracle (:func:`_allowed`) does not call the validators: it reads each field's
annotation and range metadata and decides by itself.  Cross-field rules (a contact
length within its link, a time constant above 2·dt, a duration of enough steps) may
refuse a value the oracle allows; a refusal is always fine as long as it names the
field.
"""

from __future__ import annotations

import copy
import dataclasses
import datetime
import math
import tomllib

import pytest
import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from analytic import Disk, Ellipse, Hand, Polygon, System
from analytic.errors import ParameterError
from analytic.system import Task
from compare.cli.parser import build_parser
from compare.run import scenario
from compare.run.options import check_control_rate
from mujoco_model.settings import MujocoSettings
from tests.profiles import examples

BASES = {
    name: tomllib.loads((scenario.SCENARIO_DIR / f"{name}.toml").read_text())
    for name in scenario.builtin_names()
}
SHAPE_CLASSES = {"disk": Disk, "ellipse": Ellipse, "polygon": Polygon}
TABLE_CLASSES = {"hand": Hand, "physics": System, "task": Task, "mujoco": MujocoSettings}
#: Vector fields and their lengths (the annotations say tuple[...]).
LENGTHS = {"gravity": 2, "c0": 2, "cd": 2, "solref_contact": 2, "solref_coupling": 2,
           "solimp_contact": 5, "solimp_coupling": 5}  # fmt: skip
FUZZ = settings(
    max_examples=examples(10_000),
    derandomize=True,  # seeded: the same 10,000 inputs on every machine
    deadline=None,
    suppress_health_check=list(HealthCheck),
    database=None,
)

# --------------------------------------------------------------------- strategies
numbers = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(-3.0, 3.0),  # plausible magnitudes: fractions where a whole number is due
    st.integers(-(10**400), 10**400),
    st.sampled_from([0, 1, 3, -1, 1e-300, 1e300, 1e-6, 0.5, 1.5, 2.0, 1e4]),
)
scalars = st.one_of(numbers, st.booleans(), st.text(max_size=4),
                    st.just(datetime.date(2026, 12, 15)))  # fmt: skip
values = st.recursive(
    scalars,
    lambda inner: st.one_of(
        st.lists(inner, max_size=6), st.dictionaries(st.text(max_size=3), inner, max_size=3)
    ),
    max_leaves=12,
)


def _table_class(data: dict, table: str):
    if table == "object":
        shape = (
            data.get("object", {}).get("shape") if isinstance(data.get("object"), dict) else None
        )
        return SHAPE_CLASSES.get(shape) if isinstance(shape, str) else None
    return TABLE_CLASSES.get(table)


@st.composite
def mutations(draw):
    """A built-in scenario with one to three fields (or tables) replaced."""
    data = copy.deepcopy(BASES[draw(st.sampled_from(sorted(BASES)))])
    done = {}  # (table, key) → value: the last mutation of a field is the one that counts
    for _ in range(draw(st.integers(1, 3))):
        table = draw(st.sampled_from(["hand", "object", "physics", "task", "mujoco", None]))
        if table is None:  # a top-level key or a whole table
            key = draw(st.sampled_from(["hand", "object", "task", "mujoco", "name", "extra"]))
            data[key] = draw(values)
            done = {k: v for k, v in done.items() if k[0] != key}  # the table is replaced
            done[(None, key)] = data[key]
            continue
        if not isinstance(data.get(table, {}), dict):
            continue
        cls = _table_class(data, table)
        fields = [f.name for f in dataclasses.fields(cls)] if cls else []
        key = draw(st.sampled_from([*fields, "recentre", "shape", "typo"]))
        old = data.get(table, {}).get(key)
        if _number(old) is not None and draw(st.booleans()):  # the old value, rescaled
            value = _number(old) * draw(
                st.sampled_from([-1.0, 0.0, 1e-300, 1e-9, 0.5, 2.0, 1e9, 1e300])
            )
        elif isinstance(old, list) and old and draw(st.booleans()):
            value = list(old)
            value[draw(st.integers(0, len(old) - 1))] = draw(scalars)
        else:
            value = draw(values)
        data.setdefault(table, {})[key] = value
        done[(table, key)] = value
    return data, [(t, k, v) for (t, k), v in done.items()]


# ------------------------------------------------------------------------- oracle
def _number(x) -> float | None:
    """x as a finite float if it is a real number (not a boolean), else None."""
    if isinstance(x, bool) or not isinstance(x, int | float):
        return None
    try:
        f = float(x)
    except OverflowError:
        return None
    return f if math.isfinite(f) else None


def _in_range(x: float, meta: dict) -> bool:
    lo_ok = x > meta["lo"] if meta["lo_open"] else x >= meta["lo"]
    hi_ok = x < meta["hi"] if meta["hi_open"] else x <= meta["hi"]
    return lo_ok and hi_ok and (not meta.get("integer") or x.is_integer())


def _allowed(cls, key: str, value) -> bool:
    """Whether ``cls``'s field ``key`` allows ``value``, decided from its annotation and
    metadata alone."""
    if key == "recentre":
        return isinstance(value, bool)
    fields = {f.name: f for f in dataclasses.fields(cls)} if cls else {}
    if key not in fields:
        return False
    f = fields[key]
    meta = f.metadata
    if "length" in meta:  # a vector spec: that many numbers, each in the range
        return (
            isinstance(value, list)
            and len(value) == meta["length"]
            and all(_number(v) is not None and _in_range(_number(v), meta) for v in value)
        )
    if "lo" in meta:  # a scalar spec (an owned field has a unit but no range)
        x = _number(value)
        return x is not None and _in_range(x, meta)
    if key in LENGTHS:
        return (
            isinstance(value, list)
            and len(value) == LENGTHS[key]
            and all(_number(v) is not None for v in value)
        )
    if key == "vertices":
        return (
            isinstance(value, list)
            and len(value) >= 3
            and all(
                isinstance(p, list) and len(p) == 2 and all(_number(v) is not None for v in p)
                for p in value
            )
        )
    if f.type == "bool":  # multiccd
        return isinstance(value, bool)
    return isinstance(value, str)  # variant, integrator, cone, depth_compensation


def _allowed_top(data: dict, key: str, value) -> bool:
    """A top-level key: a string name, or a whole table whose every entry is allowed."""
    if key == "name":
        return isinstance(value, str)
    if key not in ("hand", "object", "task", "mujoco") or not isinstance(value, dict):
        return False
    cls = _table_class(data, key)
    return all(k == "shape" or _allowed(cls, k, v) for k, v in value.items())


def _stored(scn, table: str, key: str):
    obj = {"hand": scn.system.hand, "physics": scn.system, "task": scn.task,
           "mujoco": scn.mujoco, "object": scn.system.obj}[table]  # fmt: skip
    return getattr(obj, key, None)


@pytest.mark.slow  # 10,000 examples: 230–450 s under load
@FUZZ
@given(mutations())
def test_mutated_scenarios_load_or_are_refused_naming_the_field(case):
    data, done = case
    text = tomli_w.dumps(data)  # a scenario file, parsed as `twofinger` would
    try:
        scn = scenario.loads(text, "<fuzz>")
    except ParameterError as err:
        text = str(err).lower()  # a replaced [hand] table is named as its class, Hand.…
        assert any(key.lower() in text for _, key, _ in done), (text, done)
        return
    for table, key, value in done:  # accepted: every mutation was legitimate
        if table is None:
            assert _allowed_top(data, key, value), (key, value)
            continue
        assert key != "typo", (table, key, value)
        cls = _table_class(data, table)
        assert key == "shape" or _allowed(cls, key, value), (table, key, value)
        stored = _stored(scn, table, key)
        meta = getattr(cls.__dataclass_fields__.get(key), "metadata", {})
        if "length" in meta:  # as given, element by element, no coercion
            assert stored == tuple(float(v) for v in value), (key, value, stored)
        elif "lo" in meta:
            assert stored == float(value), (key, value, stored)  # as given, no coercion


rates = st.one_of(numbers.map(str), st.text(max_size=6), st.sampled_from(["nan", "-inf", "1e400"]))


@settings(max_examples=examples(2_000), derandomize=True, deadline=None, database=None,
          suppress_health_check=list(HealthCheck))  # fmt: skip
@given(
    command=st.sampled_from(["compare", "simulate", "converge", "baseline"]),
    mode=st.one_of(st.sampled_from(["kinematic", "closed-loop", "replay"]), st.text(max_size=5)),
    rate=rates,
)
@pytest.mark.slow  # Hypothesis over the CLI's options, ~16 s in the ci profile
def test_cli_option_sets_parse_or_exit_2(command, mode, rate):
    """argparse refuses a malformed option with exit 2; a parsed control rate passes
    the rate check or is refused naming control_rate — never an exception."""
    argv = {
        "compare": ["compare", "paper-disk", "--mode", mode, f"--control-rate={rate}"],
        "simulate": ["simulate", "paper-disk", f"--rate={rate}"],
        "converge": ["converge", "paper-disk", "--mode", mode],
        "baseline": ["baseline", "check", "--mode", mode],
    }[command]
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exit_:
        assert exit_.code == 2
        return
    if command == "compare":
        try:
            got = check_control_rate(args.control_rate, 2.5e-5)
        except ParameterError as err:
            assert "control_rate" in str(err)
        else:
            assert 0 < got <= 4e4
