"""Property tests (Hypothesis) of the contact geometry, inverse kinematics and shapes.

Every test runs with ``derandomize=True`` and no example database, so a run is
deterministic: the same examples, in the same order, on every machine.  The
strategies deliberately sample edge cases: ψ within 1e-6 rad of a multiple of π/2
(where the ellipse's closed-form support switches quadrant and polygon edges align
with the axes), θ within 1 mrad of ``Hand.theta_min`` (the lower end of the joint
range, upper link along the palm; no lower–lower contact is valid near the upper
end π − α), and normal angles ϑ at exact multiples of π/2 for the support tests.

Tolerance tiers (analytic.tolerances):

- lengths, m: ``GEOMETRY`` (1e-9 m).  The identities below are closed forms
  evaluated in float64 at the 0.1 m scale, so their rounding error is ~1e-16 m
  times the condition number 1/|l̂_1·m̂_2| of eq. (7), which stays below 1e3 at
  valid states — at most ~1e-13 m.  GEOMETRY is the project's slack for geometric
  contact checks (the same one check_validity uses), far below any real error
  (a wrong root of eq. (11) or a wrong vertex is off by millimetres).
- unit vectors and relative identities: ``MACHINE`` (1e-12), two closed forms of
  the same dimensionless quantity in float64.
- joint angles from IK: brentq stops within ``IK_XTOL + 4 eps |θ|`` ≈ 1.1e-13 rad
  of the root of g_i; the root itself moves by the rounding of g_i (~1e-17 m)
  over |dg_i/dθ_i| (≥ 0.03 m/rad at 800 sampled valid states): ~1e-15 rad.
  ``10 IK_XTOL`` (observed: ≤ 3e-14 rad).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from analytic import ik
from analytic import tolerances as tol
from analytic.errors import (
    InverseKinematicsError,
    SingularConfigurationError,
)
from analytic.geometry import Hypothesis, check_validity, contact_geometry, rotation
from analytic.kinematics import Link
from analytic.params import positive
from analytic.shapes import Ellipse, Polygon, SmoothCurve
from conftest import CONCAVE_HEXAGON, CONVEX_PENTAGON, HAND, SYSTEMS
from tests.profiles import examples

#: Deterministic Hypothesis runs (no randomness between runs, no example database).
DETERMINISTIC = dict(derandomize=True, database=None, deadline=None, print_blob=True)

#: Span of θ_1 + θ_2 and of |θ_2 − θ_1| that is drawn.  Measured on the conftest
#: systems over the whole joint range: valid lower–lower states have θ_1 + θ_2 in
#: [0.92, 2.2] (below 10 % valid above 1.9) and |θ_2 − θ_1| ≤ 2; ~30 % of the drawn
#: states are valid, the rest are rejected by ``assume``.
THETA_SUM = (0.9, 1.9)
THETA_DIFF = 1.9

LOWER = (Link.LOWER, Link.LOWER)


def near(values, width):
    """A float within ``width`` of one of ``values`` (exactly on it included)."""
    return st.builds(lambda v, dv: v + dv, st.sampled_from(values), st.floats(-width, width))


#: ψ: uniform, or within 1e-6 rad of a multiple of π/2.
PSI = st.one_of(
    st.floats(-math.pi, math.pi),
    near([k * math.pi / 2 for k in range(-2, 3)], 1e-6),
)
#: A body-frame normal angle ϑ: uniform, or within 1e-9 rad of a multiple of π/2.
VARTHETA = st.one_of(
    st.floats(-2 * math.pi, 2 * math.pi),
    near([k * math.pi / 2 for k in range(-4, 5)], 1e-9),
)


@st.composite
def joint_angles(draw, end_offset=0.0):
    """(θ_1, θ_2): spread over the valid band within the joint range, or one of them
    within 1 mrad above the range's lower end ``Hand.theta_min`` (at least
    ``end_offset`` above it).  The band's corners reach outside the range (θ_2 =
    −0.4375 < θ_min = −0.428 at θ_1 + θ_2 = 1, |θ_2 − θ_1| = 1.875: a valid contact
    state no finger can reach, where IK rightly finds nothing); such draws are
    rejected."""
    total = draw(st.floats(*THETA_SUM))
    where = draw(st.sampled_from(["inside", "end1", "end2"]))
    if where == "inside":
        diff = draw(st.floats(-THETA_DIFF, THETA_DIFF))
        theta = np.array([(total - diff) / 2, (total + diff) / 2])
        lo, hi = HAND.theta_range
        assume(bool(np.all((theta >= lo) & (theta <= hi))))
        return theta
    end = HAND.theta_range[0] + draw(st.floats(end_offset, 1e-3))
    return np.array([end, total - end] if where == "end1" else [total - end, end])


def forward_state(system, theta, psi):
    """Lower–lower geometry at (θ, ψ), polygons at the supporting vertices; rejected
    (Hypothesis ``assume``) if singular or not a valid contact."""
    zeta = np.array([*theta, psi])
    try:
        geom = contact_geometry(system, zeta, Hypothesis(LOWER))
    except SingularConfigurationError:
        assume(False)
    if isinstance(system.obj, Polygon):
        vertices = tuple(int(k) for k in geom.sup.s)
        geom = contact_geometry(system, zeta, Hypothesis(LOWER, vertices))
    assume(check_validity(system, geom).ok)
    return geom


# ------------------------------------------------------------------ contact geometry


@pytest.mark.parametrize("name", sorted(SYSTEMS))
@settings(max_examples=examples(150), **DETERMINISTIC)
@given(theta=joint_angles(), psi=PSI)
def test_contact_point_on_boundary_and_link(name, theta, psi):
    """At a valid state each contact point p_i is on the object's boundary, on link i's
    line, the object's inward normal there is m̂_i, and c satisfies eq. (6).

    Smooth shapes: p_i − c = R(ψ) γ(s_i) with γ recomputed from ``shape.point(s_i)``
    (and |p_i − c| = |γ(s_i)|, which holds whatever the rotation convention),
    R(ψ) n̂(s_i) = m̂_i and R(ψ) t̂(s_i) = l̂_i, r_i = −γ_i·n̂_i (eq. (12)).
    Polygons: p_i = c + R(ψ) z_k at the hypothesis vertex k.  Both: the object lies on
    the m̂_i side of the line — every outline point (exact boundary points for smooth
    shapes, all vertices for polygons) has (x − δ_i)·m̂_i ≥ −GEOMETRY, i.e. the
    contact is the supporting point (errata 6), not just a root of eq. (11).
    """
    system = SYSTEMS[name]
    obj = system.obj
    geom = forward_state(system, theta, psi)
    R = rotation(psi)
    delta, lhat, mhat = geom.fr.delta, geom.fr.lhat, geom.fr.mhat
    for i in range(2):
        p = geom.p[i]
        # on link i's line, and c at distance r_i from it (eq. (6))
        assert abs((p - delta[i]) @ mhat[i]) <= tol.GEOMETRY
        assert abs((geom.c - delta[i]) @ mhat[i] - geom.r[i]) <= tol.GEOMETRY
        if isinstance(obj, SmoothCurve):
            s = geom.sup.s[i]
            gamma = obj.point(s)
            assert np.linalg.norm(p - geom.c - R @ gamma) <= tol.GEOMETRY
            assert abs(np.linalg.norm(p - geom.c) - np.linalg.norm(gamma)) <= tol.GEOMETRY
            np.testing.assert_allclose(R @ obj.normal(s), mhat[i], rtol=0, atol=tol.MACHINE)
            np.testing.assert_allclose(R @ obj.tangent(s), lhat[i], rtol=0, atol=tol.MACHINE)
            assert abs(geom.r[i] + gamma @ obj.normal(s)) <= tol.GEOMETRY
            boundary = obj.point(np.linspace(0.0, obj.period, 2048, endpoint=False))
        else:
            k = geom.hyp.vertices[i]
            assert k == int(geom.sup.s[i])
            assert np.linalg.norm(p - (geom.c + R @ obj.z[k])) <= tol.GEOMETRY
            boundary = obj.z
        world = boundary @ R.T + geom.c
        assert np.min((world - delta[i]) @ mhat[i]) >= -tol.GEOMETRY


# ------------------------------------------------------------------ inverse kinematics

IK_THETA_TOL = 10 * tol.IK_XTOL


def _matches(sol, theta, hyp) -> bool:
    return (
        np.max(np.abs(sol.theta - theta)) <= IK_THETA_TOL
        and sol.hyp.links == hyp.links
        and sol.hyp.vertices == hyp.vertices
    )


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(SYSTEMS))
@settings(
    max_examples=examples(15),
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
    **DETERMINISTIC,
)
@given(theta=joint_angles(end_offset=1e-12), psi=PSI)
def test_ik_inverts_forward_geometry(name, theta, psi):
    """IK at the pose (c, ψ) of a valid forward state returns that state's θ and
    hypothesis (links; for polygons, vertices), and a geometry at the same c.

    θ stays at least 1e-12 rad inside the joint range: IK scans [theta_min,
    theta_max] for sign changes of g_i, and a root exactly at theta_min is found or
    missed depending on the sign g_i(theta_min) rounds to (±7e-18 m): it was missed
    for θ_1 = theta_min, θ_2 = 1.428, ψ = 0 (disk, concave hexagon) before a
    refactoring of kinematics changed the rounding.

    Several solutions are allowed (the pose may be graspable in two ways) only if one
    of the listed candidates is the drawn state; "no solution" is a failure, since
    the drawn state is a valid one.
    """
    system = SYSTEMS[name]
    geom = forward_state(system, theta, psi)
    try:
        sol = ik.solve(system, geom.c, psi)
    except InverseKinematicsError as err:
        assert err.candidates, f"IK found no solution for a valid state: {err}"
        assert any(_matches(s, geom.zeta[:2], geom.hyp) for s in err.candidates), str(err)
        return
    assert _matches(sol, geom.zeta[:2], geom.hyp), (sol.theta, sol.hyp, geom.zeta, geom.hyp)
    assert np.linalg.norm(sol.geometry.c - geom.c) <= tol.GEOMETRY


# ------------------------------------------------------------------ smooth-curve support


def _circle(u) -> np.ndarray:
    """(…, 2) points (cos u, sin u) of the unit circle."""
    u = np.asarray(u, dtype=float)
    return np.stack([np.cos(u), np.sin(u)], axis=-1)


@dataclasses.dataclass(frozen=True, kw_only=True)
class SearchedEllipse(SmoothCurve):
    """The ellipse γ(u) = (a cos u, b sin u) given only by its parametrisation: support,
    area and polar moment all come from the SmoothCurve base (search + Newton, Green's
    theorem by the periodic trapezoid rule).

    An independent oracle for :class:`analytic.shapes.Ellipse`: its parametrisation is
    written here on its own (the unit circle scaled by the semi-axes), not taken from
    the class under test, so an error in Ellipse's γ, γ' or γ'' shows up too.
    """

    a: float = positive(0.035, unit="m", source="test")
    b: float = positive(0.022, unit="m", source="test")

    def point(self, u):
        return _circle(u) * (self.a, self.b)

    def d1(self, u):  # (−a sin u, b cos u)
        return _circle(u)[..., ::-1] * (-self.a, self.b)

    def d2(self, u):
        return -self.point(u)


def test_searched_ellipse_uses_the_generic_code():
    """The comparison below is meaningful only if nothing is overridden."""
    for attr in ("support", "area", "polar_moment", "_validate_geometry", "size"):
        assert getattr(SearchedEllipse, attr) is getattr(SmoothCurve, attr), attr


#: Semi-axes: 1 to 10 cm, aspect ratio up to 4 either way.
AXES = st.tuples(st.floats(0.01, 0.1), st.floats(0.25, 4.0)).map(lambda t: (t[0], t[0] * t[1]))


@settings(max_examples=examples(200), **DETERMINISTIC)
@given(axes=AXES, vartheta=st.tuples(VARTHETA, VARTHETA))
def test_ellipse_closed_form_support_equals_search(axes, vartheta):
    """Ellipse.support (closed form u = atan2(b sin ϑ, a cos ϑ)) equals the generic
    global search + Newton of SmoothCurve.support: γ, h, h', h'', du/dϑ and u (mod 2π).

    Tolerance: MACHINE relative to the largest length involved, the largest radius of
    curvature max(a²/b, b²/a) (h'' = 1/κ − h reaches it).  Newton converges
    quadratically, so both u agree to rounding (~1e-16 rad) and so do all outputs;
    a wrong root of eq. (11) would be off by O(a).
    """
    a, b = axes
    closed = Ellipse(a=a, b=b, density=1.0)
    searched = SearchedEllipse(a=a, b=b, density=1.0)
    vt = np.array(vartheta)
    s1, s2 = closed.support(vt), searched.support(vt)
    scale = max(a * a / b, b * b / a)
    atol = tol.MACHINE * scale
    np.testing.assert_allclose(s2.gamma, s1.gamma, rtol=0, atol=atol)
    np.testing.assert_allclose(s2.h, s1.h, rtol=0, atol=atol)
    np.testing.assert_allclose(s2.h1, s1.h1, rtol=0, atol=atol)
    np.testing.assert_allclose(s2.h2, s1.h2, rtol=0, atol=atol)
    # du/dϑ = 1/(κ|γ'|) is dimensionless, up to max(a/b, b/a)²
    np.testing.assert_allclose(s2.ds, s1.ds, rtol=tol.MACHINE * scale / min(a, b), atol=0)
    du = np.angle(np.exp(1j * (s2.s - s1.s)))
    np.testing.assert_allclose(du, 0.0, rtol=0, atol=tol.MACHINE * scale / min(a, b))
    # and the supporting point really is the maximiser of γ·e
    e = np.stack([np.cos(vt), np.sin(vt)], axis=-1)
    dense = closed.point(np.linspace(0, 2 * np.pi, 4096, endpoint=False))
    assert np.all(s1.h >= np.max(e @ dense.T, axis=1) - atol)


@settings(max_examples=examples(50), **DETERMINISTIC)
@given(axes=AXES)
def test_green_theorem_mass_properties_of_ellipse(axes):
    """The base class's quadrature area and polar moment equal π a b and π a b (a²+b²)/4.

    The periodic trapezoid rule with 4096 nodes is exact for the trigonometric
    polynomials of degree ≤ 4 integrated here, so only summation rounding
    (~sqrt(4096) eps ≈ 1.4e-14) remains: MACHINE, relative.
    """
    a, b = axes
    s = SearchedEllipse(a=a, b=b, density=40.0)
    assert s.area == pytest.approx(math.pi * a * b, rel=tol.MACHINE, abs=0)
    assert s.polar_moment == pytest.approx(
        math.pi * a * b * (a * a + b * b) / 4, rel=tol.MACHINE, abs=0
    )
    closed = Ellipse(a=a, b=b, density=40.0)
    assert s.m == pytest.approx(closed.m, rel=tol.MACHINE, abs=0)
    assert s.rho == pytest.approx(closed.rho, rel=tol.MACHINE, abs=0)


def test_searched_ellipse_gives_the_same_contact_geometry():
    """Plugged into a System, the generic support gives the same c, p, r as the closed
    form at the conftest ellipse's sampled states (GEOMETRY, m)."""
    ref = SYSTEMS["ellipse"]
    obj = ref.obj
    other = dataclasses.replace(ref, obj=SearchedEllipse(a=obj.a, b=obj.b, density=40.0))
    rng = np.random.default_rng(7)
    for _ in range(40):
        total, diff = rng.uniform(*THETA_SUM), rng.uniform(-1, 1)
        zeta = np.array([(total - diff) / 2, (total + diff) / 2, rng.uniform(-np.pi, np.pi)])
        g1 = contact_geometry(ref, zeta, Hypothesis(LOWER))
        g2 = contact_geometry(other, zeta, Hypothesis(LOWER))
        for field in ("c", "p", "r", "d", "q"):
            np.testing.assert_allclose(
                getattr(g2, field), getattr(g1, field), rtol=0, atol=tol.GEOMETRY
            )


# ------------------------------------------------------------------ polygon mass properties


def rectangle(w, h, angle=0.0, offset=(0.0, 0.0)):
    """CCW rectangle w × h, rotated by ``angle`` about its centre, centre at ``offset``."""
    corners = np.array([(-w / 2, -h / 2), (w / 2, -h / 2), (w / 2, h / 2), (-w / 2, h / 2)])
    return corners @ rotation(angle).T + np.asarray(offset)


def test_unit_square():
    """Shoelace: the unit square about its centre has area 1 and polar moment 1/6."""
    sq = Polygon(vertices=tuple(map(tuple, rectangle(1.0, 1.0))), density=2.0)
    assert sq.area == 1.0
    assert sq.polar_moment == pytest.approx(1.0 / 6.0, rel=tol.MACHINE, abs=0)
    assert sq.m == 2.0 and sq.rho == pytest.approx(2.0 / 6.0, rel=tol.MACHINE, abs=0)


def test_rectangle_textbook():
    """A 0.08 × 0.03 m rectangle: A = w h, J = w h (w² + h²)/12, ρ = m (w² + h²)/12."""
    w, h = 0.08, 0.03
    rect = Polygon.centred(rectangle(w, h, offset=(0.2, -0.1)), mass=0.5)
    assert rect.area == pytest.approx(w * h, rel=tol.MACHINE, abs=0)
    assert rect.polar_moment == pytest.approx(w * h * (w * w + h * h) / 12, rel=tol.MACHINE, abs=0)
    assert rect.rho == pytest.approx(0.5 * (w * w + h * h) / 12, rel=tol.MACHINE, abs=0)


@settings(max_examples=examples(100), **DETERMINISTIC)
@given(
    w=st.floats(0.005, 0.2),
    aspect=st.floats(0.05, 20.0),
    angle=st.one_of(st.floats(-math.pi, math.pi), near([0.0, math.pi / 2], 1e-9)),
    offset=st.tuples(st.floats(-10.0, 10.0), st.floats(-10.0, 10.0)),
)
def test_centred_rectangle(w, aspect, angle, offset):
    """Polygon.centred of a rotated rectangle shifted by up to 10 sizes puts its centre
    at the origin and keeps area w h and polar moment w h (w² + h²)/12.

    Tolerance: MACHINE relative (positions relative to the size).  The shoelace
    centroid of the shifted vertices loses ~(shift/size)³ eps relative to the size
    (cross products of size shift² cancel), ≤ 2e-13 for shifts ≤ 10 sizes.
    """
    h = w * aspect
    size = math.hypot(w, h)
    shift = np.asarray(offset) * size
    poly = Polygon.centred(rectangle(w, h, angle, shift), density=1.0)
    # the centroid of a parallelogram is its vertex mean
    assert np.linalg.norm(poly.z.mean(axis=0)) <= tol.MACHINE * size
    np.testing.assert_allclose(poly.z, rectangle(w, h, angle), rtol=0, atol=tol.MACHINE * size)
    assert poly.area == pytest.approx(w * h, rel=tol.MACHINE, abs=0)
    assert poly.polar_moment == pytest.approx(w * h * (w * w + h * h) / 12, rel=tol.MACHINE, abs=0)


def test_centred_far_from_origin():
    """A 5 mm square 10 m from the origin: centred() should still succeed."""
    poly = Polygon.centred(rectangle(0.005, 0.005, 0.3, (10.0, 10.0)), density=1.0)
    np.testing.assert_allclose(poly.z, rectangle(0.005, 0.005, 0.3), rtol=0, atol=1e-12)


@pytest.mark.parametrize("poly", [CONVEX_PENTAGON, CONCAVE_HEXAGON], ids=["pentagon", "hexagon"])
def test_centred_is_idempotent_and_moves_centroid(poly):
    """centred() of a centred polygon changes nothing; of a shifted copy, it undoes the
    shift (vertices back to the original, GEOMETRY)."""
    again = Polygon.centred(poly.z, density=40.0)
    np.testing.assert_allclose(again.z, poly.z, rtol=0, atol=tol.GEOMETRY)
    shifted = Polygon.centred(poly.z + np.array([0.3, -0.7]), density=40.0)
    np.testing.assert_allclose(shifted.z, poly.z, rtol=0, atol=tol.GEOMETRY)
    assert shifted.m == pytest.approx(poly.m, rel=tol.MACHINE * 1e3, abs=0)


POLYGONS = {
    "pentagon": CONVEX_PENTAGON,
    "hexagon": CONCAVE_HEXAGON,
    "rectangle": Polygon.centred(rectangle(0.06, 0.02, angle=0.3), density=40.0),
}


@pytest.mark.parametrize("name", sorted(POLYGONS))
@settings(max_examples=examples(30), **DETERMINISTIC)
@given(vartheta=st.tuples(VARTHETA, VARTHETA))
def test_polygon_start_vertex_is_irrelevant(name, vartheta):
    """Starting the vertex list at another vertex (every other start; same polygon)
    changes nothing: area, polar moment, m, ρ, size, convexity, hull (as a point set)
    and the support data at ϑ (same points; the index follows the relabelling).
    MACHINE relative: only the order of the shoelace summation differs."""
    poly = POLYGONS[name]
    vt = np.array(vartheta)
    ref = poly.support(vt)
    for k in range(1, len(poly.z)):
        rolled = Polygon(vertices=tuple(map(tuple, np.roll(poly.z, -k, axis=0))), density=40.0)
        for attr in ("area", "polar_moment", "m", "rho", "size"):
            expected = getattr(poly, attr)
            assert getattr(rolled, attr) == pytest.approx(expected, rel=tol.MACHINE, abs=0)
        assert rolled.convex == poly.convex
        assert {tuple(v) for v in rolled.z[rolled.hull]} == {tuple(v) for v in poly.z[poly.hull]}
        sup = rolled.support(vt)
        atol = tol.MACHINE * poly.size
        np.testing.assert_allclose(sup.h, ref.h, rtol=0, atol=atol)
        # Where an edge is normal to e(ϑ) (the hexagon's top edge at ϑ = π/2) two
        # vertices tie; either is supporting, and which one is taken follows the list
        # order.  Elsewhere the supporting vertex is unique and must be the same point.
        unique = ~_tied(poly, vt)
        for field in ("gamma", "h1", "h2"):
            np.testing.assert_allclose(
                getattr(sup, field)[unique], getattr(ref, field)[unique], rtol=0, atol=atol
            )
        np.testing.assert_array_equal(
            rolled.z[sup.s.astype(int)][unique], poly.z[ref.s.astype(int)][unique]
        )


def _tied(poly, vartheta):
    """Per angle: whether two vertices are (to rounding) both supporting."""
    proj = np.sort(poly.z @ np.stack([np.cos(vartheta), np.sin(vartheta)]), axis=0)
    return proj[-1] - proj[-2] <= tol.MACHINE * poly.size


def test_polygon_tie_exists():
    """The tie branch above is exercised: the hexagon's top edge is horizontal."""
    assert _tied(CONCAVE_HEXAGON, np.array([np.pi / 2, 0.0])).tolist() == [True, False]
