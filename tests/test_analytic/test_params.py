"""Bad parameters are refused with a clear error that names the field and its range.

Every invalid value must raise :class:`analytic.errors.ParameterError` (a
``ValueError``) at construction — never a numpy traceback later, never silent
acceptance — and its message must contain the field's qualified name (e.g.
``Hand.m_u``) and what is allowed (the range of the field's metadata, the required
orientation, ...).  The Hand cases are generated from ``dataclasses.fields(Hand)``
and their metadata, so a new field is covered without editing this file.

No tolerances: every check here is exact (a message contains a string, or a value
was stored unchanged).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from analytic import Disk, Ellipse, Hand, Polygon, System
from analytic.errors import ParameterError
from analytic.params import VARIANTS, describe, range_text
from analytic.shapes import MASS_DENSITY_RTOL, SHAPES
from analytic.system import Task
from conftest import CONCAVE_HEXAGON, CONVEX_PENTAGON, SYSTEMS

HAND_FIELDS = [f for f in dataclasses.fields(Hand) if "unit" in f.metadata]
DISK = Disk(radius=0.03, density=40.0)


def raises_naming(*needles: str):
    """``pytest.raises(ParameterError)`` whose message must contain every needle."""

    class _Check:
        def __enter__(self):
            self._cm = pytest.raises(ParameterError)
            self._info = self._cm.__enter__()
            return self._info

        def __exit__(self, *exc):
            suppressed = self._cm.__exit__(*exc)
            message = str(self._info.value)
            for needle in needles:
                assert needle in message, f"{needle!r} missing from the message {message!r}"
            return suppressed

    return _Check()


def test_parameter_error_is_a_value_error():
    """Callers that catch ValueError (the generic "bad argument") also catch ours."""
    assert issubclass(ParameterError, ValueError)


# ----------------------------------------------------------------- valid defaults


def test_valid_defaults_construct():
    """The defaults are valid and resolve the optional fields as documented."""
    hand = Hand()
    assert hand.theta_range == (-hand.alpha, math.pi - hand.alpha)
    assert hand.contact_lengths == (hand.l_u, hand.l_l)
    assert hand.contact_lengths == (hand.l_u, hand.l_l)
    system = System(obj=DISK)
    assert system.mu == 0.2 and system.gravity == (0.0, -9.81) and system.variant == "exact"
    assert np.array_equal(system.g, [0.0, -9.81])
    for variant in VARIANTS:
        assert System(obj=DISK, variant=variant).variant == variant
    assert Ellipse(density=40.0).area == pytest.approx(math.pi * 0.035 * 0.025, rel=1e-15, abs=0)
    for s in SYSTEMS.values():  # the fixtures themselves went through validation
        assert s.obj.m > 0 and s.obj.rho > 0


# ----------------------------------------------------------------- Hand, per field


def _bad_values(meta: dict):
    """Values just outside a field's range, from its metadata."""
    lo, hi = meta["lo"], meta["hi"]
    if math.isfinite(lo):
        yield lo - 1.0
        if meta["lo_open"]:
            yield lo
    if math.isfinite(hi):
        yield hi + 1.0
        if meta["hi_open"]:
            yield hi


HAND_OUT_OF_RANGE = [
    pytest.param(f.name, v, id=f"{f.name}={v:g}")
    for f in HAND_FIELDS
    for v in _bad_values(f.metadata)
]


@pytest.mark.parametrize(("name", "value"), HAND_OUT_OF_RANGE)
def test_hand_out_of_range(name, value):
    """Each bound of each field (from its metadata) is enforced and reported with its range."""
    meta = Hand.__dataclass_fields__[name].metadata
    with raises_naming(f"Hand.{name}", range_text(meta)):
        Hand(**{name: value})


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf], ids=["nan", "inf", "-inf"])
@pytest.mark.parametrize("name", [f.name for f in HAND_FIELDS])
def test_hand_non_finite(name, value):
    """NaN and ±inf are refused in every float field (an infinite mass or length is
    not a hand; before, +inf passed every field whose range is unbounded above)."""
    meta = Hand.__dataclass_fields__[name].metadata
    with raises_naming(f"Hand.{name}", "finite", range_text(meta)):
        Hand(**{name: value})


@pytest.mark.parametrize(
    "value",
    ["abc", "", [0.1, 0.2], 1j, object()],
    ids=["abc", "empty", "list", "complex", "object"],
)
@pytest.mark.parametrize("name", [f.name for f in HAND_FIELDS])
def test_hand_not_a_number(name, value):
    """Non-numeric values (strings, sequences, complex) are refused with the range."""
    meta = Hand.__dataclass_fields__[name].metadata
    with raises_naming(f"Hand.{name}", "must be a number", range_text(meta)):
        Hand(**{name: value})


@pytest.mark.parametrize("name", [f.name for f in HAND_FIELDS if f.default is not None])
def test_hand_none_only_where_optional(name):
    """None means "derive it" only for the optional fields (default None); elsewhere
    it is an error, not a TypeError later (or a silently stored None)."""
    with raises_naming(f"Hand.{name}", "must be a number"):
        Hand(**{name: None})


@pytest.mark.parametrize("name", ["m_u", "m_l", "rho_u", "rho_l"])
@pytest.mark.parametrize("value", [0.0, -1e-9, -1.0])
def test_hand_mass_and_inertia_positive(name, value):
    """Zero or negative link masses and inertias would make M(θ) singular or indefinite."""
    with raises_naming(f"Hand.{name}", range_text(Hand.__dataclass_fields__[name].metadata)):
        Hand(**{name: value})


@pytest.mark.parametrize("value", [0.0, -1e-12, -0.3])
def test_hand_epsilon_positive(value):
    """ε ≤ 0 is no coupling (or a reversed one): refused, range (0, 10]."""
    with raises_naming("Hand.epsilon", "(0, 10]"):
        Hand(epsilon=value)


def test_hand_numbers_are_stored_as_float():
    """Integers and numpy scalars are accepted and normalised to float."""
    hand = Hand(m_u=1, l_l=np.float32(0.07), epsilon=np.int64(1))
    assert type(hand.m_u) is float and type(hand.l_l) is float and type(hand.epsilon) is float
    assert hand.m_u == 1.0 and hand.epsilon == 1.0


@pytest.mark.parametrize(
    ("kwargs", "needles"),
    [
        (dict(contact_length_u=0.066), ("Hand.contact_length_u", "l_u = 0.065")),
        (dict(l_u=0.05, contact_length_u=0.06), ("Hand.contact_length_u", "l_u = 0.05")),
        (dict(h_u=0.07), ("Hand.h_u", "[0, l_u = 0.065]")),
        (dict(h_l=0.07), ("Hand.h_l", "[0, l_l = 0.065]")),
        (dict(theta_min=1.0, theta_max=1.0), ("Hand.theta_min", "Hand.theta_max")),
        (dict(theta_min=3.0), ("Hand.theta_min", "Hand.theta_max")),
    ],
    ids=["contact_u>l_u", "l_u<contact_u", "h_u>l_u", "h_l>l_l", "theta_min=max", "min>max"],
)
def test_hand_cross_field(kwargs, needles):
    """Constraints between fields name both sides."""
    with raises_naming(*needles):
        Hand(**kwargs)


def test_contact_surface_may_extend_the_lower_link():
    """The lower contact surface may be longer than the link (massless extension)."""
    assert Hand(contact_length_l=0.13).contact_length_l == 0.13


# ----------------------------------------------------------------- replace, describe


@pytest.mark.parametrize(
    ("obj", "change", "needle"),
    [
        (Hand(), dict(m_u=-1.0), "Hand.m_u"),
        (Hand(), dict(epsilon=math.nan), "Hand.epsilon"),
        (System(obj=DISK), dict(mu=-0.1), "System.mu"),
        (System(obj=DISK), dict(gravity=(0.0,)), "System.gravity"),
        (DISK, dict(radius=0.0), "Disk.radius"),
        (CONVEX_PENTAGON, dict(vertices=CONVEX_PENTAGON.vertices[::-1]), "clockwise"),
    ],
    ids=["hand", "hand-nan", "system-mu", "system-g", "disk", "polygon"],
)
def test_replace_validates_again(obj, change, needle):
    """dataclasses.replace goes through __post_init__: a bad change is refused."""
    with raises_naming(needle):
        dataclasses.replace(obj, **change)


def test_replace_valid_change():
    """A valid replace changes the field and re-derives the resolved mass properties."""
    hand = dataclasses.replace(Hand(), m_u=0.07)
    assert hand.m_u == 0.07 and hand.m_l == Hand().m_l
    disk = dataclasses.replace(DISK, radius=0.04)
    assert disk.m == pytest.approx(40.0 * math.pi * 0.04**2, rel=1e-15, abs=0)
    assert disk.rho == pytest.approx(0.5 * disk.m * 0.04**2, rel=1e-15, abs=0)


def test_replace_moves_derived_defaults_along():
    """Defaults that follow other fields (θ range, contact lengths) follow them on replace."""
    hand = dataclasses.replace(Hand(), alpha=0.5, l_u=0.05)
    assert hand.theta_range == (-0.5, math.pi - 0.5)
    assert hand.contact_lengths == (0.05, hand.l_l)


def test_booleans_and_strings_are_not_numbers():
    for value in (True, "1.0"):
        with pytest.raises(ParameterError, match=r"Hand\.m_u must be a number"):
            Hand(m_u=value)


def test_describe_lists_unit_range_and_source_for_every_field():
    """Outputs are self-describing: every Hand field has value, unit, range and source."""
    hand = Hand()
    table = describe(hand)
    assert set(table) == {f.name for f in dataclasses.fields(Hand)}
    for f in dataclasses.fields(Hand):
        entry = table[f.name]
        assert entry["value"] == getattr(hand, f.name)
        assert entry["unit"] == f.metadata["unit"] and entry["unit"]
        assert entry["range"] == range_text(f.metadata)
        assert entry["source"], f"Hand.{f.name} has no source"
    nested = describe(System(obj=DISK))
    assert nested["hand"] == table
    assert nested["mu"]["range"] == "[0, 10] -"
    assert nested["obj"]["radius"]["unit"] == "m"


def test_range_text():
    """Open/closed ends as metadata say; an infinite end is always open."""
    meta = Hand.__dataclass_fields__
    assert range_text(meta["m_u"].metadata) == "[1e-06, 1000] kg"
    assert range_text(meta["h_u"].metadata) == "[0, 10] m"
    assert range_text(Task.__dataclass_fields__["kp"].metadata) == "(0, 1e+08] 1/s^2"
    assert range_text(meta["epsilon"].metadata) == "(0, 10] -"


# ----------------------------------------------------------------- System


@pytest.mark.parametrize(
    ("mu", "needles"),
    [
        (-0.01, ("System.mu", "[0, 10]")),
        (1e300, ("System.mu", "[0, 10]")),
        (math.nan, ("System.mu", "finite")),
        (math.inf, ("System.mu", "finite")),
        ("slippery", ("System.mu", "must be a number")),
        (None, ("System.mu", "must be a number")),
    ],
    ids=["negative", "huge", "nan", "inf", "string", "none"],
)
def test_system_mu(mu, needles):
    """μ ∈ [0, 10]: negative, huge, NaN, inf or non-numeric friction is refused."""
    with raises_naming(*needles):
        System(obj=DISK, mu=mu)


def test_system_mu_zero_allowed():
    """Frictionless contact (μ = 0) is a valid model."""
    assert System(obj=DISK, mu=0).mu == 0.0


@pytest.mark.parametrize(
    ("gravity", "needle"),
    [
        ((0.0, math.nan), "finite"),
        ((math.inf, 0.0), "finite"),
        ((0.0, 0.0, -9.81), "2 numbers"),
        ((-9.81,), "2 numbers"),
        ((), "2 numbers"),
        (("0", "down"), "must be a number"),
        ("down", "2 numbers"),
        (None, "2 numbers"),
    ],
    ids=["nan", "inf", "3d", "1d", "empty", "strings", "string", "none"],
)
def test_system_gravity(gravity, needle):
    """Gravity must be two finite numbers in m/s²."""
    with raises_naming("System.gravity", needle, "m/s^2"):
        System(obj=DISK, gravity=gravity)


def test_system_gravity_normalised():
    """Any two-element sequence (list, array) becomes a tuple of floats."""
    system = System(obj=DISK, gravity=np.array([0, -3]))
    assert system.gravity == (0.0, -3.0) and all(type(g) is float for g in system.gravity)


@pytest.mark.parametrize("variant", ["Exact", "paper ", "", None, ["exact"]], ids=repr)
def test_system_variant(variant):
    """Unknown variants are refused, listing the known ones."""
    with raises_naming("System.variant", *VARIANTS):
        System(obj=DISK, variant=variant)


@pytest.mark.parametrize(
    ("kwargs", "needle"),
    [
        (dict(), "System.obj"),
        (dict(obj="disk"), "System.obj"),
        (dict(hand=None, obj=DISK), "System.hand"),
        (dict(hand={"l_u": 0.065}, obj=DISK), "System.hand"),
    ],
    ids=["no-obj", "obj-string", "hand-none", "hand-dict"],
)
def test_system_components(kwargs, needle):
    """The hand must be a Hand and the object a Shape."""
    with raises_naming(needle):
        System(**kwargs)


# ----------------------------------------------------------------- shapes: sizes, masses


@pytest.mark.parametrize(
    "value", [0.0, -0.03, 1e-5, 11.0, 1e300, math.nan, math.inf, "big"], ids=repr
)
def test_disk_radius(value):
    """Disk.radius ∈ [0.1 mm, 10 m] (analytic.params.LENGTH)."""
    with raises_naming("Disk.radius", "[0.0001, 10] m"):
        Disk(radius=value, density=40.0)


@pytest.mark.parametrize("axis", ["a", "b"])
@pytest.mark.parametrize("value", [0.0, -0.02, 1e300, math.nan, math.inf], ids=repr)
def test_ellipse_axes(axis, value):
    """Ellipse.a, Ellipse.b ∈ [0.1 mm, 10 m] (analytic.params.LENGTH)."""
    with raises_naming(f"Ellipse.{axis}", "[0.0001, 10] m"):
        Ellipse(**{axis: value}, density=40.0)


#: Each registered shape's first example, built with the given mass fields only.
SHAPE_FACTORIES = {cls.__name__: next(iter(cls.examples().values())) for cls in SHAPES.values()}


def test_every_registered_shape_has_examples():
    """Each shape in SHAPES gives at least one named example, an instance of itself,
    and the example names are unique across shapes (they key the fixture systems)."""
    names = []
    for cls in SHAPES.values():
        ex = cls.examples()
        assert ex and all(type(build(density=40.0)) is cls for build in ex.values()), cls
        names += list(ex)
    assert len(names) == len(set(names))


@pytest.mark.parametrize("kind", sorted(SHAPE_FACTORIES))
def test_shape_needs_mass_or_density(kind):
    """Neither mass nor density: the error names both fields."""
    with raises_naming(f"{kind}.mass", f"{kind}.density"):
        SHAPE_FACTORIES[kind]()


@pytest.mark.parametrize("kind", sorted(SHAPE_FACTORIES))
def test_shape_mass_density_consistency(kind):
    """Both given: they must agree within MASS_DENSITY_RTOL (relative), else refused."""
    area = SHAPE_FACTORIES[kind](density=1.0).area
    ok = SHAPE_FACTORIES[kind](mass=40.0 * area, density=40.0)
    assert ok.m == 40.0 * area
    off = 40.0 * area * (1.0 + 10 * MASS_DENSITY_RTOL)
    with raises_naming(f"{kind}.mass", f"{kind}.density", "disagree"):
        SHAPE_FACTORIES[kind](mass=off, density=40.0)


@pytest.mark.parametrize("kind", sorted(SHAPE_FACTORIES))
@pytest.mark.parametrize("field", ["mass", "density", "inertia"])
@pytest.mark.parametrize("value", [0.0, -1.0, math.nan, math.inf, "heavy"], ids=repr)
def test_shape_mass_fields(kind, field, value):
    """mass, density, inertia within their bounds (analytic.params.MASS, INERTIA),
    finite and numeric."""
    kwargs = {"density": 40.0, field: value}
    rng = range_text(Disk.__dataclass_fields__[field].metadata)
    with raises_naming(f"{kind}.{field}", rng):
        SHAPE_FACTORIES[kind](**kwargs)


def test_shape_explicit_inertia_used():
    """A given inertia overrides the uniform-density one."""
    assert Disk(radius=0.03, mass=0.1, inertia=2e-5).rho == 2e-5


# ----------------------------------------------------------------- polygons

SQUARE = ((-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5))
PENTAGRAM = tuple(
    (math.cos(2 * math.pi * k / 5), math.sin(2 * math.pi * k / 5)) for k in (0, 2, 4, 1, 3)
)


@pytest.mark.parametrize(
    ("vertices", "needles"),
    [
        # bow-tie: the diagonals of the square swapped
        (((-0.5, -0.5), (0.5, 0.5), (0.5, -0.5), (-0.5, 0.5)), ("edges", "intersect", "simple")),
        # pentagram: the vertices of a regular pentagon visited in the order 0, 2, 4, 1, 3
        (PENTAGRAM, ("intersect", "simple")),
        (SQUARE[::-1], ("clockwise", "counter-clockwise")),
        (((-1.0, -1.0), (0.0, 0.0), (1.0, 1.0)), ("zero area",)),
        (((0.0, 0.0), (1.0, 1.0)), ("at least 3",)),
        (((0.0, 0.0),), ("at least 3",)),
        ((), ("at least 3",)),
        ((0.0, 0.0, 1.0, 0.0, 0.0, 1.0), ("at least 3", "(x, y) pairs")),
        (((0, 0), (1, 0, 2), (0, 1)), ("(x, y) pairs",)),
        ((("a", "b"), (1, 0), (0, 1)), ("(x, y) pairs",)),
        ("square", ("(x, y) pairs",)),
        (((math.nan, 0.0), (1.0, 0.0), (0.0, 1.0)), ("finite",)),
        (((0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)), ("centroid", "Polygon.centred")),
        (((-0.5, -0.5), (0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)), ("coincide",)),
    ],
    ids=[
        "bow-tie",
        "self-intersecting",
        "clockwise",
        "collinear",
        "2-vertices",
        "1-vertex",
        "no-vertices",
        "flat",
        "ragged",
        "strings",
        "string",
        "nan",
        "off-centroid",
        "repeated",
    ],
)
def test_polygon_vertices(vertices, needles):
    """Non-simple, clockwise, degenerate, malformed or off-centre vertex lists are refused."""
    with raises_naming("Polygon.vertices", *needles):
        Polygon(vertices=vertices, density=40.0)


def test_polygon_collinear_many():
    """Four collinear points fold back on themselves: refused (as non-simple)."""
    with raises_naming("Polygon.vertices"):
        Polygon(vertices=((-1, -1), (0, 0), (1, 1), (0.5, 0.5)), density=40.0)


@pytest.mark.parametrize(
    ("vertices", "needle"),
    [
        (((1, 1), (3, 3), (3, 1), (1, 3)), "simple"),
        (((1, 1), (1, 3), (3, 3), (3, 1)), "clockwise"),
        (((1, 1), (2, 2), (3, 3)), "zero area"),
        (((1, 1), (2, 2)), "at least 3"),
        ((("1", "x"), (2, 2), (3, 1)), "(x, y) pairs"),
        ([[1, 1], [2, 2, 2], [3, 1]], "(x, y) pairs"),
    ],
    ids=["bow-tie", "clockwise", "collinear", "2-vertices", "strings", "ragged"],
)
def test_polygon_centred_validates(vertices, needle):
    """Polygon.centred refuses the same inputs with the same clear errors."""
    with raises_naming("Polygon.vertices", needle):
        Polygon.centred(vertices, density=40.0)


def test_polygon_concave_accepted():
    """A concave simple polygon is valid; its hull drops the reflex vertex."""
    assert not CONCAVE_HEXAGON.convex and CONVEX_PENTAGON.convex
    assert 2 not in CONCAVE_HEXAGON.hull.tolist()
