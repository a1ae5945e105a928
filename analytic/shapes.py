"""The manipulated object: its boundary γ, mass and moment of inertia (paper §III-B, §IV-C).

Every shape is given in its body frame x_B-y_B, whose origin is the object's centre
of mass c (uniform areal density, so the centroid).  What the contact geometry needs
from a shape is its *support function* in the direction of the outward normal at the
contact.  With the body-frame angle ϑ of that outward normal, ``e(ϑ) = (cos ϑ, sin ϑ)``:

    h(ϑ)   = max_x  x · e(ϑ)            the distance r_i from c to the link, eq. (12)
    h'(ϑ)  = γ_i · t̂_i                  (t̂_i = J e, the CCW tangent at the contact)
    h''(ϑ) = 1/κ_i − h                   (0 − h at a polygon vertex, κ = ∞)

where γ_i is the supporting boundary point.  At a contact the object's inward
normal is n̂_i = −e = R(ψ)ᵀ m̂_i, so r_i = −γ_i·n̂_i as in (12), and ``h'`` is the
lever arm ``γ_i·t̂_i`` that the paper's torque (14) drops (errata, item 3).

A smooth curve is given by a parametrisation ``point(u)`` (CCW, any parameter u, not
necessarily arc length) and its first two derivatives; tangent, inward normal and
curvature follow.  The paper's arc length s relates by ``ds = |γ'(u)| du``.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable
from typing import ClassVar, NamedTuple

import numpy as np

from analytic import jit
from analytic.errors import ParameterError
from analytic.params import (
    INERTIA,
    LENGTH,
    MASS,
    check_scalar,
    check_vector,
    owned,
    positive,
    short,
    spec,
    validate_fields,
)

#: Relative agreement demanded of a given mass and density with mass = density * area.
MASS_DENSITY_RTOL = 1e-6

_J = np.array([[0.0, -1.0], [1.0, 0.0]])  # rotation by +90°


class Support(NamedTuple):
    """Support data of the object at two contacts (arrays over the contact axis).

    Attributes:
        gamma: (2, 2) supporting boundary points γ_i in the body frame, m.
        h: (2,) h(ϑ_i) = r_i, m.
        h1: (2,) h'(ϑ_i) = γ_i · t̂_i, m.
        h2: (2,) h''(ϑ_i) = 1/κ_i − r_i, m.
        s: (2,) curve parameter u of the contact (smooth) or vertex index (polygon).
        ds: (2,) du/dϑ at the contact (smooth), NaN at a vertex.
    """

    gamma: np.ndarray
    h: np.ndarray
    h1: np.ndarray
    h2: np.ndarray
    s: np.ndarray
    ds: np.ndarray


_CLOSED = dict(lo_open=False, hi_open=False)
#: The fields of a shape that are not its size (mass properties).
_MASS_FIELDS = ("mass", "density", "inertia")


#: One contact's support data in the compiled code: γ (2), h, h', h'', s, ds (its
#: closed forms: :func:`analytic.support.support_point`).
SUPPORT = jit.Layout(gamma=2, h=1, h1=1, h2=1, s=1, ds=1)


#: |coordinate| of a polygon vertex, m, in any frame (``Polygon.centred`` takes vertices
#: in a drawing's frame): a bound that keeps the shoelace sums finite.
COORDINATE_MAX = 100.0


def _vertex_array(vertices) -> np.ndarray:
    """(n, 2) polygon vertices, n ≥ 3, each coordinate a finite number within
    ±COORDINATE_MAX, as an array.

    Raises:
        ParameterError: naming Polygon.vertices (and the vertex) and the expected form.
    """
    form = "Polygon.vertices must be at least 3 (x, y) pairs in m"
    if isinstance(vertices, str | bytes | dict) or not hasattr(vertices, "__len__"):
        raise ParameterError(f"{form}, got {short(vertices)}")
    if len(vertices) < 3:
        raise ParameterError(f"{form}, got {len(vertices)}: {short(vertices)}")
    hi = COORDINATE_MAX
    try:
        rows = [
            check_vector("Polygon", f"vertices[{k}]", p, 2, "m", -hi, hi)
            for k, p in enumerate(vertices)
        ]
    except ParameterError as err:
        raise ParameterError(f"{form}: {err}") from None
    return np.array(rows)


@dataclasses.dataclass(frozen=True, kw_only=True)
class Shape:
    """Base of all object shapes: mass properties, resolved on construction.

    Give ``mass`` or ``density`` (or both, if they agree); ``inertia`` is computed
    from the shape at uniform density unless given.  The resolved values are ``m``
    (kg) and ``rho`` (kg m², the paper's ρ, about c) and ``areal_density``.
    """

    mass: float | None = spec(None, **MASS, source="scenario")
    density: float | None = positive(None, unit="kg/m^2", hi=1e6, source="scenario (areal density)")
    inertia: float | None = spec(
        None,
        **INERTIA,
        source="scenario; computed from the shape at uniform density when not given",
    )

    @classmethod
    def examples(cls) -> dict[str, Callable[..., Shape]]:
        """Named examples of this shape: each builds one with the mass fields given
        (``mass``, ``density``, ``inertia``).  Every shape in :data:`SHAPES` gives at
        least one: the property tests take each example (``tests/conftest.py``), so a
        new shape is tested the moment it is registered."""
        raise NotImplementedError(f"{cls.__name__}.examples(): a registered shape gives examples")

    def __post_init__(self):
        validate_fields(self)
        self._validate_geometry()
        name = type(self).__name__
        area = self.area
        if not area > 0.0:
            raise ParameterError(f"{name} has zero area ({area!r} m^2): not a 2D object")
        if self.mass is None and self.density is None:
            raise ParameterError(
                f"{name}.mass and {name}.density are both missing: give {name}.mass (kg) or "
                f"{name}.density (kg/m^2), in (0, inf)"
            )
        m = self.mass if self.mass is not None else self.density * area
        if self.mass is not None and self.density is not None:
            if abs(self.density * area - self.mass) > MASS_DENSITY_RTOL * self.mass:
                raise ParameterError(
                    f"{name}.mass = {self.mass!r} kg and {name}.density = {self.density!r} "
                    f"kg/m^2 disagree: density * area = {self.density * area!r} kg "
                    f"(area {area!r} m^2); give one, or both within {MASS_DENSITY_RTOL:g}"
                )
        sigma = m / area
        rho = self.inertia if self.inertia is not None else sigma * self.polar_moment
        # The resolved mass and inertia, also when derived from the density: the bounds
        # the given ones have (MuJoCo rejects a body below its minimum).
        # Name the shape's own sizes too: a user changes them as much as the density.
        sizes = ", ".join(f.name for f in dataclasses.fields(self) if f.name not in _MASS_FIELDS)
        if self.mass is None:
            check_scalar(
                name, f"mass (resolved from the density and the {sizes})", m, {**MASS, **_CLOSED}
            )
        check_scalar(
            name, f"inertia (resolved from the {sizes} and the mass)", rho, {**INERTIA, **_CLOSED}
        )
        object.__setattr__(self, "m", m)
        object.__setattr__(self, "areal_density", sigma)
        object.__setattr__(self, "rho", rho)

    # -- to be provided by subclasses ------------------------------------------
    def _validate_geometry(self) -> None:
        raise NotImplementedError

    @property
    def area(self) -> float:
        """Area, m²."""
        raise NotImplementedError

    @property
    def polar_moment(self) -> float:
        """Polar second moment of area about the body origin ∫(x² + y²) dA, m⁴."""
        raise NotImplementedError

    def support(self, vartheta: np.ndarray, vertex=None) -> Support:
        """Support data at body-frame outward-normal angles ``vartheta`` (2,), rad."""
        raise NotImplementedError

    #: The compiled support's shape kind (:mod:`analytic.jit`); GENERIC: none.
    kind: ClassVar[int] = jit.GENERIC

    @functools.cached_property
    def packed(self) -> np.ndarray:
        """The shape's part of the packed system (:data:`analytic.jit.PARAMS`), the
        rest zero: what the compiled support reads."""
        P = np.zeros(jit.P_VERTICES)
        P[jit.P_KIND] = self.kind
        return P

    def _compiled_support(self, vartheta, vertex) -> Support:
        """:meth:`support` by the compiled :func:`support_point`, at angles of any shape."""
        vt = np.asarray(vartheta, dtype=float)
        flat = np.ascontiguousarray(vt.reshape(-1))
        v = np.full(flat.size, -1, dtype=np.int64)
        if vertex is not None:
            v[:] = np.broadcast_to(np.asarray(vertex, dtype=np.int64), vt.shape).reshape(-1)
            n = int(self.packed[jit.P_NV])
            if v.size and (v.min() < 0 or v.max() >= n):
                raise IndexError(f"{type(self).__name__}: vertex {vertex} of {n} vertices")
        from analytic.support import support_many  # the compiled code loads numba

        out = np.empty((flat.size, SUPPORT.size))
        support_many(self.packed, flat, v, out)
        out = out.reshape(*vt.shape, SUPPORT.size)
        return Support(out[..., 0:2], *(out[..., k] for k in range(2, 7)))

    def outline(self, n: int = 256) -> np.ndarray:
        """(k, 2) CCW boundary polygon in the body frame, m (exact for polygons)."""
        raise NotImplementedError

    @property
    def size(self) -> float:
        """Radius of the smallest circle about c that holds the object, m."""
        return float(np.max(np.linalg.norm(self.outline(512), axis=1)))

    def mark(self) -> np.ndarray:
        """Body-frame point q of the orientation vector c → q that the figures, the
        recording and the exported MJCF draw: the boundary point at polar angle π/4
        (the paper's Figs. 2–5), to 0.5° (720 outline samples), m."""
        pts = self.outline(720)
        off = np.angle(np.exp(1j * (np.arctan2(pts[:, 1], pts[:, 0]) - 0.25 * math.pi)))
        return pts[int(np.argmin(np.abs(off)))]


def _unit(vartheta: np.ndarray) -> np.ndarray:
    """(…, 2) unit vectors e(ϑ) = (cos ϑ, sin ϑ)."""
    vartheta = np.asarray(vartheta, dtype=float)
    e = np.empty((*vartheta.shape, 2))
    e[..., 0] = np.cos(vartheta)
    e[..., 1] = np.sin(vartheta)
    return e


@dataclasses.dataclass(frozen=True, kw_only=True)
class SmoothCurve(Shape):
    """A twice differentiable closed curve γ(u), CCW, of period ``period`` in u.

    Subclasses implement :meth:`point`, :meth:`d1`, :meth:`d2` (each maps an array of
    u to (..., 2) points); everything else — tangent t̂, inward normal n̂ = J t̂,
    curvature κ, area, inertia, centroid, and the support of (11)–(12) — follows
    here generically, so a new smooth shape needs only its parametrisation.
    """

    #: Samples per period for the global search of the supporting point.
    search_samples: ClassVar[int] = 512
    #: Period of the parameter u.
    period: ClassVar[float] = 2.0 * math.pi

    def point(self, u):
        raise NotImplementedError

    def d1(self, u):
        raise NotImplementedError

    def d2(self, u):
        raise NotImplementedError

    # -- Frenet data -------------------------------------------------------------
    def speed(self, u):
        """|γ'(u)| = ds/du, m per unit u."""
        return np.linalg.norm(self.d1(u), axis=-1)

    def tangent(self, u):
        """Unit tangent t̂ = γ'/|γ'| (body frame)."""
        g1 = self.d1(u)
        return g1 / np.linalg.norm(g1, axis=-1, keepdims=True)

    def normal(self, u):
        """Inward unit normal n̂ = J t̂, so that t̂ × n̂ = 1 (paper §III-B)."""
        return self.tangent(u) @ _J.T

    def curvature(self, u):
        """Signed curvature κ = (γ' × γ'')/|γ'|³, 1/m (> 0 where convex)."""
        g1, g2 = self.d1(u), self.d2(u)
        cross = g1[..., 0] * g2[..., 1] - g1[..., 1] * g2[..., 0]
        return cross / np.linalg.norm(g1, axis=-1) ** 3

    # -- mass properties by Green's theorem (periodic trapezoid: spectral) --------
    @functools.cached_property
    def _moments(self) -> tuple[float, float, float, float]:
        u = np.linspace(0.0, self.period, 4096, endpoint=False)
        (x, y), (dx, dy) = self.point(u).T, self.d1(u).T
        w = self.period / u.size
        area = 0.5 * np.sum(x * dy - y * dx) * w
        mx = 0.5 * np.sum(x * x * dy) * w
        my = -0.5 * np.sum(y * y * dx) * w
        polar = np.sum(x**3 * dy - y**3 * dx) * w / 3.0
        return float(area), float(mx), float(my), float(polar)

    @property
    def area(self) -> float:
        return self._moments[0]

    @property
    def polar_moment(self) -> float:
        return self._moments[3]

    def _validate_geometry(self) -> None:
        name = type(self).__name__
        area, mx, my, _ = self._moments
        if not area > 0.0:
            raise ParameterError(
                f"{name}: the curve has signed area {area!r} m^2; it must be closed, CCW "
                "and enclose a positive area"
            )
        size = math.sqrt(area)
        if math.hypot(mx, my) / area > 1e-9 * size:
            raise ParameterError(
                f"{name}: the centroid ({mx / area!r}, {my / area!r}) m is not at the body "
                "origin; the body frame must sit at the centre of mass (paper §III)"
            )

    # -- support: the contact of eqs. (11)–(12) ------------------------------------
    def support(self, vartheta, vertex=None) -> Support:
        """Global maximiser of γ(u)·e(ϑ): eq. (11) with the supporting root (errata 6).

        A dense search over one period picks the global maximum (so on a concave
        curve the supporting root, not another root of (11)); Newton's method on
        ``γ'(u)·e = 0`` then refines it to rounding.
        """
        e = _unit(vartheta)
        grid = np.linspace(0.0, self.period, self.search_samples, endpoint=False)
        pts = self.point(grid)
        u = grid[np.argmax(e @ pts.T, axis=1)]
        step = self.period / self.search_samples
        for _ in range(60):
            f = np.sum(self.d1(u) * e, axis=-1)
            fp = np.sum(self.d2(u) * e, axis=-1)
            du = np.clip(-f / np.where(fp < 0.0, fp, -np.abs(fp) - 1e-300), -step, step)
            u = u + du
            if np.all(np.abs(du) <= 1e-15 * self.period):
                break
        return self._support_at(u, e)

    def _support_at(self, u, e) -> Support:
        gamma = self.point(u)
        kappa = self.curvature(u)
        h = np.sum(gamma * e, axis=-1)
        h1 = np.sum(gamma * (e @ _J.T), axis=-1)
        h2 = 1.0 / kappa - h
        return Support(gamma, h, h1, h2, np.asarray(u, dtype=float), 1.0 / (kappa * self.speed(u)))

    def outline(self, n: int = 256) -> np.ndarray:
        """Made once per n and kept (read-only): the validity check asks for it at
        every candidate of the inverse kinematics and every reset."""
        kept = self.__dict__.setdefault("_outlines", {})  # not a field: eq, hash, repr ignore it
        if n not in kept:
            pts = self.point(np.linspace(0.0, self.period, n, endpoint=False))
            pts.setflags(write=False)
            kept[n] = pts
        return kept[n]


@dataclasses.dataclass(frozen=True, kw_only=True)
class Disk(SmoothCurve):
    """A disk of radius ``radius`` about its centre: γ(u) = r (cos u, sin u).

    ρ = ½ m r² (paper §IV-C).  h = r, h' = h'' = 0: the paper's torque arm and the
    exact one coincide (errata, item 3).
    """

    radius: float = spec(0.03, **LENGTH, source="paper §VII (Fig. 2)")

    @classmethod
    def examples(cls) -> dict[str, Callable[..., Shape]]:
        return {"disk": functools.partial(cls, radius=0.03)}

    def point(self, u):
        return self.radius * _unit(u)

    def d1(self, u):
        return self.radius * (_unit(u) @ _J.T)

    def d2(self, u):
        return -self.radius * _unit(u)

    @property
    def area(self) -> float:
        return math.pi * self.radius**2

    @property
    def polar_moment(self) -> float:
        return 0.5 * math.pi * self.radius**4

    def _validate_geometry(self) -> None:
        pass

    kind: ClassVar[int] = jit.DISK

    @functools.cached_property
    def packed(self) -> np.ndarray:
        P = Shape.packed.func(self)
        P[jit.P_A] = self.radius
        return P

    def support(self, vartheta, vertex=None) -> Support:
        return self._compiled_support(vartheta, None)

    @property
    def size(self) -> float:
        return self.radius


@dataclasses.dataclass(frozen=True, kw_only=True)
class Ellipse(SmoothCurve):
    """An ellipse with semi-axes ``a`` (along x_B) and ``b``: γ(u) = (a cos u, b sin u).

    ρ = m (a² + b²)/4.  Support in closed form: the outward normal of γ(u) is along
    (b cos u, a sin u), so ``u = atan2(b sin ϑ, a cos ϑ)``.
    """

    a: float = spec(0.035, **LENGTH, source="scenario")
    b: float = spec(0.025, **LENGTH, source="scenario")

    @classmethod
    def examples(cls) -> dict[str, Callable[..., Shape]]:
        return {"ellipse": functools.partial(cls, a=0.035, b=0.022)}

    def point(self, u):
        u = np.asarray(u, dtype=float)
        return np.stack([self.a * np.cos(u), self.b * np.sin(u)], axis=-1)

    def d1(self, u):
        u = np.asarray(u, dtype=float)
        return np.stack([-self.a * np.sin(u), self.b * np.cos(u)], axis=-1)

    def d2(self, u):
        return -self.point(u)

    @property
    def area(self) -> float:
        return math.pi * self.a * self.b

    @property
    def polar_moment(self) -> float:
        return 0.25 * math.pi * self.a * self.b * (self.a**2 + self.b**2)

    def _validate_geometry(self) -> None:
        pass

    kind: ClassVar[int] = jit.ELLIPSE

    @functools.cached_property
    def packed(self) -> np.ndarray:
        P = Shape.packed.func(self)
        P[jit.P_A], P[jit.P_B] = self.a, self.b
        return P

    def support(self, vartheta, vertex=None) -> Support:
        return self._compiled_support(vartheta, None)

    @property
    def size(self) -> float:
        return max(self.a, self.b)


def _segments_cross(p, q, a, b) -> bool:
    """Whether the closed segments pq and ab intersect (orientation test)."""

    def orient(o, s, t):
        return (s[0] - o[0]) * (t[1] - o[1]) - (s[1] - o[1]) * (t[0] - o[0])

    d1, d2 = orient(a, b, p), orient(a, b, q)
    d3, d4 = orient(p, q, a), orient(p, q, b)
    if ((d1 > 0) != (d2 > 0)) and ((d3 > 0) != (d4 > 0)) and d1 * d2 < 0 and d3 * d4 < 0:
        return True

    def on_segment(o, s, t):  # t collinear with os: within its box?
        return min(o[0], s[0]) <= t[0] <= max(o[0], s[0]) and min(o[1], s[1]) <= t[1] <= max(
            o[1], s[1]
        )

    return (
        (d1 == 0 and on_segment(a, b, p))
        or (d2 == 0 and on_segment(a, b, q))
        or (d3 == 0 and on_segment(p, q, a))
        or (d4 == 0 and on_segment(p, q, b))
    )


def _shoelace(z: np.ndarray) -> tuple[float, np.ndarray, float]:
    """Signed area, centroid and polar second moment about the origin of a polygon.

    The area and centroid are accumulated relative to the first vertex, so a small
    polygon far from the origin keeps its precision.
    """
    z0 = z[0]
    area, centroid = _shoelace_about_origin(z - z0)[:2]
    return area, centroid + z0, _shoelace_about_origin(z)[2]


def _shoelace_about_origin(z: np.ndarray) -> tuple[float, np.ndarray, float]:
    zn = np.roll(z, -1, axis=0)
    x0, y0, x1, y1 = z[:, 0], z[:, 1], zn[:, 0], zn[:, 1]
    cr = x0 * y1 - x1 * y0
    area = 0.5 * float(np.sum(cr))
    centroid = np.sum((z + zn) * cr[:, None], axis=0) / (6.0 * area) if area else np.zeros(2)
    polar = float(np.sum(cr * (x0**2 + x0 * x1 + x1**2 + y0**2 + y0 * y1 + y1**2)) / 12.0)
    return area, centroid, polar


class UncentredPolygonError(ParameterError):
    """A polygon's vertices whose centroid is not the body origin (the loader names the
    scenario's ``recentre`` for it)."""


@dataclasses.dataclass(frozen=True, kw_only=True)
class Polygon(Shape):
    """A simple polygon, convex or concave, vertices z_k CCW in the body frame (m).

    The body origin must be the centroid (the centre of mass at uniform density);
    :meth:`centred` builds one from vertices in any frame.  A contact is always at a
    vertex of the convex hull (paper §IV-C); area and polar moment by the shoelace
    formulas.
    """

    vertices: tuple[tuple[float, float], ...] = owned(
        (), unit="m", source="scenario (at least 3 (x, y) pairs, a simple polygon)"
    )

    @classmethod
    def centred(cls, vertices, **kwargs) -> Polygon:
        """A polygon from vertices in any frame, shifted so the centroid is the origin."""
        v = _vertex_array(vertices)
        _, centroid, _ = _shoelace(v)
        return cls(vertices=tuple(map(tuple, (v - centroid).tolist())), **kwargs)

    @classmethod
    def examples(cls) -> dict[str, Callable[..., Shape]]:
        """A convex pentagon and a concave hexagon (its supports jump between hull
        vertices across a concave notch), about 7 cm across."""
        pentagon = [(0.03, -0.01), (0.025, 0.025), (-0.01, 0.03), (-0.035, 0.0), (-0.005, -0.03)]
        hexagon = [(0.035, -0.02), (0.03, 0.03), (0.0, 0.012), (-0.03, 0.03), (-0.035, -0.02)]
        return {
            "pentagon": functools.partial(cls.centred, pentagon),
            "concave_hexagon": functools.partial(cls.centred, [*hexagon, (0.0, -0.035)]),
        }

    @functools.cached_property
    def z(self) -> np.ndarray:
        """(n, 2) vertices as a read-only array, m."""
        z = np.array(self.vertices, dtype=float).reshape(-1, 2)
        z.setflags(write=False)
        return z

    @property
    def area(self) -> float:
        return _shoelace(self.z)[0]

    @property
    def polar_moment(self) -> float:
        return _shoelace(self.z)[2]

    def _validate_geometry(self) -> None:
        z = _vertex_array(self.vertices)
        n = len(z)
        for k in range(n):
            if np.array_equal(z[k], z[(k + 1) % n]):
                raise ParameterError(f"Polygon.vertices {k} and {(k + 1) % n} coincide")
        for i in range(n):
            for j in range(i + 1, n):
                if j == i + 1 or (i == 0 and j == n - 1):
                    continue  # adjacent edges share a vertex
                if _segments_cross(z[i], z[(i + 1) % n], z[j], z[(j + 1) % n]):
                    raise ParameterError(
                        f"Polygon.vertices: edges {i}-{(i + 1) % n} and {j}-{(j + 1) % n} "
                        "intersect; the polygon must be simple"
                    )
        area = self.area
        scale = float(np.max(np.ptp(z, axis=0)))
        if abs(area) <= 1e-12 * scale**2:
            raise ParameterError(f"Polygon.vertices enclose zero area ({area!r} m^2)")
        if area < 0.0:
            raise ParameterError(
                "Polygon.vertices are clockwise; give them counter-clockwise (CCW)"
            )
        centroid = _shoelace(z)[1]
        if np.linalg.norm(centroid) > 1e-9 * scale:
            raise UncentredPolygonError(
                f"Polygon.vertices: the centroid {centroid.tolist()} m is not at the body "
                "origin (the centre of mass, paper §III); use Polygon.centred(...)"
            )

    @functools.cached_property
    def hull(self) -> np.ndarray:
        """Indices of the convex-hull vertices, CCW (the only possible contacts)."""
        from scipy.spatial import ConvexHull  # scipy.spatial costs ~0.3 s to import

        return np.asarray(ConvexHull(self.z).vertices)

    @property
    def convex(self) -> bool:
        return len(self.hull) == len(self.z)

    kind: ClassVar[int] = jit.POLYGON

    @functools.cached_property
    def packed(self) -> np.ndarray:
        """The packed shape: vertices (x_0, y_0, …), then the hull's indices."""
        P = np.concatenate([Shape.packed.func(self), self.z.reshape(-1), self.hull])
        P[jit.P_NV], P[jit.P_NH] = len(self.z), len(self.hull)
        return P

    def support(self, vartheta, vertex=None) -> Support:
        """Support at vertices: given ones (the contact hypothesis) or the supporting ones."""
        return self._compiled_support(vartheta, vertex)

    def support_margin(self, vartheta, vertex) -> np.ndarray:
        """h at the given vertices minus the true support (≤ 0; < 0: not supporting), m."""
        e = _unit(vartheta)
        best = np.max(e @ self.z[self.hull].T, axis=1)
        return np.sum(self.z[np.asarray(vertex, dtype=int)] * e, axis=-1) - best

    def outline(self, n: int = 256) -> np.ndarray:
        return np.array(self.z)

    @property
    def size(self) -> float:
        return float(np.max(np.linalg.norm(self.z, axis=1)))


#: The object shapes by the name a scenario file gives them (``[object].shape``): the
#: one registry the scenario loader reads.  To add a shape: its class above (boundary,
#: derivatives, validation), an entry here and its MuJoCo geometry in
#: ``mujoco_model/build.py``.
SHAPES: dict[str, type[Shape]] = {"disk": Disk, "ellipse": Ellipse, "polygon": Polygon}
