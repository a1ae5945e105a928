"""Geometry of contact, paper §III, eqs. (4)–(12), with all derivatives of c.

For a contact hypothesis (which link each finger touches; for a polygon, which
vertex), the object's centre of mass c is a function of ζ = (θ_1, θ_2, ψ) (eq. (7)).
This module evaluates c, its nine first and second partial derivatives, the contact
points p_i, their distances d_i from the joints δ_i, and r_i — all analytically.

Derivation (it differs from the paper's route through ∂²s_i, see docs/errata.md):
the two contact conditions (6) are the linear system

    N(θ) c = a(ζ),    N = (m̂_1, m̂_2)ᵀ,    a_i = δ_i·m̂_i + r_i,

whose solution is (7): ``N⁻¹ = (−l̂_2, l̂_1)/(l̂_1·m̂_2)``.  With ϑ_i the body-frame
angle of the object's outward normal at contact i, ``ϑ_i = ±φ_i + π/2 − ψ``, the
distance is the support function ``r_i = h(ϑ_i)`` (eq. (12)), so

    ∂r_i/∂θ_i = ±η_i h',   ∂r_i/∂ψ = −h',
    ∂²r_i/∂θ_i² = η_i² h'', ∂²r_i/∂θ_i∂ψ = ∓η_i h'', ∂²r_i/∂ψ² = h'',

with h' = γ_i·t̂_i and h'' = 1/κ_i − r_i (0 − r_i at a vertex).  Differentiating
N c = a once and twice gives every partial of c by one 2×2 solve with N⁻¹.  The
contact parameter follows from (11): ∂s_i/∂θ_i = ±η_i/(κ_i|γ'|), ∂s_i/∂ψ = −1/(κ_i|γ'|)
(the paper's expressions after (12), in the curve's own parameter).
"""

from __future__ import annotations

import dataclasses
import math
from typing import NamedTuple

import numpy as np

from analytic import tolerances as tol
from analytic.errors import ContactValidityError, SingularConfigurationError
from analytic.kinematics import SIDE, Frames, Link, finger_rows, frames, palm_joints
from analytic.shapes import Polygon, Support
from analytic.system import System


@dataclasses.dataclass(frozen=True)
class Hypothesis:
    """Which link each finger touches and, for a polygon, at which vertex (eq. (4)).

    Attributes:
        links: (link of F_1, link of F_2).
        vertices: vertex index per finger for a polygon; None for smooth shapes (or to
            take the supporting vertex at the evaluated state).
    """

    links: tuple[Link, Link] = (Link.LOWER, Link.LOWER)
    vertices: tuple[int | None, int | None] = (None, None)

    def __post_init__(self):
        object.__setattr__(self, "links", tuple(Link(k) for k in self.links))

    @property
    def lower(self) -> np.ndarray:
        return np.array([k == Link.LOWER for k in self.links])

    def vertex_array(self):
        if any(v is None for v in self.vertices):
            return None
        return np.asarray(self.vertices, dtype=int)


def rotation(psi: float) -> np.ndarray:
    """R(ψ), the body frame's orientation in the world frame."""
    c, s = np.cos(psi), np.sin(psi)
    return np.array([[c, -s], [s, c]])


class Geometry(NamedTuple):
    """Contact geometry at one configuration ζ under one hypothesis.

    Index order of ζ: (θ_1, θ_2, ψ).  Arrays over contacts have the finger first.
    """

    zeta: np.ndarray  # (3,) (θ_1, θ_2, ψ), rad
    hyp: Hypothesis
    fr: Frames  # link frames, eqs. (1)–(4)
    sup: Support  # support data in the body frame, eq. (11)–(12)
    vartheta: np.ndarray  # (2,) body-frame angle of the object's outward normal, rad
    r: np.ndarray  # (2,) eq. (12), m
    r_z: np.ndarray  # (2, 3) ∂r_i/∂ζ, m/rad
    r_zz: np.ndarray  # (2, 3, 3) ∂²r_i/∂ζ², m/rad²
    q: np.ndarray  # (2,) γ_i·t̂_i, the tangential lever arm of contact i, m
    c: np.ndarray  # (2,) eq. (7), m
    c_z: np.ndarray  # (2, 3) ∂c/∂ζ, m/rad  (eq. (8): v = c_z ζ̇)
    c_zz: np.ndarray  # (2, 3, 3) ∂²c/∂ζ², m/rad²  (eq. (10))
    gamma_w: np.ndarray  # (2, 2) R(ψ) γ_i = p_i − c, m
    p: np.ndarray  # (2, 2) contact points, eq. (5), m
    d: np.ndarray  # (2,) distance from δ_i to p_i along the link, eq. (5), m
    s_z: np.ndarray  # (2, 3) ∂s_i/∂ζ (curve parameter; NaN at a vertex)
    l1m2: float  # l̂_1·m̂_2, the determinant of eq. (7)


def contact_geometry(system: System, zeta, hyp: Hypothesis) -> Geometry:
    """Evaluate eqs. (4)–(12) and all first and second partials of c at ζ.

    Raises:
        SingularConfigurationError: if |l̂_1·m̂_2| < ``tolerances.SINGULAR_LINKS``
            (the links are parallel and (7) has no unique solution).
    """
    zeta = np.asarray(zeta, dtype=float)
    theta, psi = zeta[:2], float(zeta[2])
    rows = finger_rows(system.hand, theta, hyp.links)
    F1, F2 = rows
    l1m2 = _determinant(F1, F2, theta)
    # Plain floats from here on (two fingers: numpy calls would cost more than the
    # arithmetic).  Columns of N⁻¹ = (−l̂_2, l̂_1)/(l̂_1·m̂_2), eq. (7).
    col = ((-F2[2] / l1m2, -F2[3] / l1m2), (F1[2] / l1m2, F1[3] / l1m2))

    # Support data at the body-frame outward normal ϑ_i = ±φ_i + π/2 − ψ, eqs. (11)–(12).
    vartheta = np.array([F1[0], -F2[0]]) + (0.5 * math.pi - psi)
    sup = system.obj.support(vartheta, hyp.vertex_array())
    h, h1, h2 = sup.h.tolist(), sup.h1.tolist(), sup.h2.tolist()
    terms = _link_terms(rows, h, h1, h2)
    c, c_z, c_zz = _c_partials(col, terms, h1, h2)
    r_z, r_zz = _r_partials(terms, h1, h2)
    fr = frames(system.hand, theta, hyp.links, rows)
    gamma_w, p, d = _contact_points(rows, psi, sup, c)
    ds = sup.ds.tolist()
    s_z = np.array([[F1[1] * ds[0], 0.0, -ds[0]], [0.0, -F2[1] * ds[1], -ds[1]]])
    return Geometry(
        zeta,
        hyp,
        fr,
        sup,
        vartheta,
        sup.h,
        r_z,
        r_zz,
        sup.h1,
        np.array(c),
        c_z,
        c_zz,
        gamma_w,
        p,
        d,
        s_z,
        l1m2,
    )


def _determinant(F1, F2, theta) -> float:
    """l̂_1·m̂_2, the determinant of eq. (7), from the finger rows; checked."""
    l1m2 = F1[2] * F2[4] + F1[3] * F2[5]  # l̂_1·m̂_2
    if not abs(l1m2) >= tol.SINGULAR_LINKS:
        raise SingularConfigurationError(
            f"eq. (7) is singular: l̂_1·m̂_2 = {l1m2:.3e} (|·| < {tol.SINGULAR_LINKS:g}); the "
            f"contact links are parallel at θ = {theta.tolist()} rad",
            l1m2,
        )
    return l1m2


def _dot(u, v):
    return u[0] * v[0] + u[1] * v[1]


def _comb(col, w0, w1):
    """N⁻¹ (w0, w1), with ``col`` the columns of N⁻¹."""
    return (col[0][0] * w0 + col[1][0] * w1, col[0][1] * w0 + col[1][1] * w1)


def _scaled(col, i, x):
    """Column i of N⁻¹ times x."""
    return (col[i][0] * x, col[i][1] * x)


class _LinkTerms(NamedTuple):
    """Per contact i (lists over the fingers, plain floats): the right-hand side of
    N c = a (6) and its θ_i-derivatives, the derivatives of r_i, and m̂_i', m̂_i''."""

    a: list  # a_i = δ_i·m̂_i + r_i
    ga1: list  # (δ_i·m̂_i)'
    ga2: list  # (δ_i·m̂_i)''
    r_t: list  # ∂r_i/∂θ_i
    r_tt: list  # ∂²r_i/∂θ_i²
    r_tp: list  # ∂²r_i/∂θ_i∂ψ
    m1: list  # m̂_i'
    m2: list  # m̂_i''


def _link_terms(rows, r, h1, h2) -> _LinkTerms:
    """The terms of :class:`_LinkTerms` from the finger rows and the support data
    r_i = h, h', h'' (eqs. (11)–(12))."""
    out = _LinkTerms([], [], [], [], [], [], [], [])
    for i, F in enumerate(rows):
        se, eta = (1.0 - 2.0 * i) * F[1], F[1]
        m, dm, ddm, dl, d1, d2 = F[4:6], F[16:18], F[18:20], F[20:22], F[22:24], F[24:26]
        out.r_t.append(se * h1[i])  # ∂r_i/∂θ_i = ±η_i h'
        out.r_tt.append(eta * eta * h2[i])  # ∂²r_i/∂θ_i² = η_i² h''
        out.r_tp.append(-se * h2[i])  # ∂²r_i/∂θ_i∂ψ = ∓η_i h''
        out.a.append(_dot(dl, m) + r[i])  # eq. (6): a_i = δ_i·m̂_i + r_i
        out.ga1.append(_dot(d1, m) + _dot(dl, dm))  # (δ_i·m̂_i)'
        out.ga2.append(_dot(d2, m) + 2.0 * _dot(d1, dm) + _dot(dl, ddm))  # (δ_i·m̂_i)''
        out.m1.append(dm)
        out.m2.append(ddm)
    return out


def _c_partials(col, terms: _LinkTerms, h1, h2) -> tuple[tuple, np.ndarray, np.ndarray]:
    """c of eq. (7) (floats), ∂c/∂ζ (2, 3) and ∂²c/∂ζ² (2, 3, 3), eqs. (8)–(10)."""
    a, ga1, ga2, r_t, r_tt, r_tp, m1, m2 = terms
    c = _comb(col, a[0], a[1])  # eq. (7)

    # N c_q = a_q − N_q c, N c_qp = a_qp − N_q c_p − N_p c_q − N_qp c; row i of N_θi is
    # m̂_i', so ∂c/∂θ_i is column i of N⁻¹ times a scalar.
    c_t = [_scaled(col, i, ga1[i] + r_t[i] - _dot(m1[i], c)) for i in (0, 1)]
    c_p = _comb(col, -h1[0], -h1[1])
    c_tt = [
        _scaled(col, i, ga2[i] + r_tt[i] - 2.0 * _dot(m1[i], c_t[i]) - _dot(m2[i], c))
        for i in (0, 1)
    ]
    c_tp = [_scaled(col, i, r_tp[i] - _dot(m1[i], c_p)) for i in (0, 1)]
    c_12 = _comb(col, -_dot(m1[0], c_t[1]), -_dot(m1[1], c_t[0]))
    c_pp = _comb(col, h2[0], h2[1])

    c_z = np.array([[c_t[0][k], c_t[1][k], c_p[k]] for k in (0, 1)])
    c_zz = np.array(
        [
            [
                [c_tt[0][k], c_12[k], c_tp[0][k]],
                [c_12[k], c_tt[1][k], c_tp[1][k]],
                [c_tp[0][k], c_tp[1][k], c_pp[k]],
            ]
            for k in (0, 1)
        ]
    )
    return c, c_z, c_zz


def _r_partials(terms: _LinkTerms, h1, h2) -> tuple[np.ndarray, np.ndarray]:
    """∂r_i/∂ζ (2, 3) and ∂²r_i/∂ζ² (2, 3, 3) of eq. (12) (see the module docstring)."""
    r_t, r_tt, r_tp = terms.r_t, terms.r_tt, terms.r_tp
    r_z = np.array([[r_t[0], 0.0, -h1[0]], [0.0, r_t[1], -h1[1]]])
    r_zz = np.array(
        [
            [[r_tt[0], 0.0, r_tp[0]], [0.0, 0.0, 0.0], [r_tp[0], 0.0, h2[0]]],
            [[0.0, 0.0, 0.0], [0.0, r_tt[1], r_tp[1]], [0.0, r_tp[1], h2[1]]],
        ]
    )
    return r_z, r_zz


def _contact_points(rows, psi: float, sup, c) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """R(ψ)γ_i = p_i − c (2, 2), the contact points p_i (2, 2) of eq. (5) and their
    distances d_i = ±(p_i − δ_i)·l̂_i (2,) along the links."""
    cs, sn = math.cos(psi), math.sin(psi)
    gw = [(cs * x - sn * y, sn * x + cs * y) for x, y in sup.gamma.tolist()]  # R(ψ)γ_i
    p = [(c[0] + x, c[1] + y) for x, y in gw]  # eq. (5)
    # d_i = ±(p_i − δ_i)·l̂_i
    d = [
        (1.0 - 2.0 * i) * _dot((p[i][0] - F[20], p[i][1] - F[21]), F[2:4])
        for i, F in enumerate(rows)
    ]
    return np.array(gw), np.array(p), np.array(d)


def object_velocity(geom: Geometry, dzeta) -> np.ndarray:
    """v = (∂c/∂ζ) ζ̇, eq. (8), m/s."""
    return geom.c_z @ np.asarray(dzeta, dtype=float)


def accel_bias(geom: Geometry, dzeta) -> np.ndarray:
    """a(ζ, ζ̇) = Σ ∂²c/∂ζ_k∂ζ_l ζ̇_k ζ̇_l, eq. (10), m/s²."""
    dz = np.asarray(dzeta, dtype=float)
    return geom.c_zz @ dz @ dz


# --------------------------------------------------------------------------- validity


def _slab_min(points: np.ndarray, base, axis, normal, length: float) -> float:
    """Least signed distance along ``normal`` of the closed polygon ``points`` within
    the slab 0 ≤ (x − base)·axis ≤ length (inf if the polygon misses the slab).

    Exact for a polygon: the minimum of a linear function over polygon ∩ slab lies at
    a vertex inside the slab or where an edge crosses the slab's sides.
    """
    t = (points - base) @ axis
    n = (points - base) @ normal
    cands = [n[(t >= 0.0) & (t <= length)]]
    tn, nn = np.roll(t, -1), np.roll(n, -1)
    for b in (0.0, length):
        cross = (t - b) * (tn - b) < 0.0
        lam = (b - t[cross]) / (tn[cross] - t[cross])
        cands.append(n[cross] + lam * (nn[cross] - n[cross]))
    allc = np.concatenate(cands)
    return float(np.min(allc)) if allc.size else np.inf


@dataclasses.dataclass(frozen=True)
class Validity:
    """Whether a geometry is a physical contact of its hypothesis.

    Attributes:
        d: (2,) contact distance along the link, m; valid in [0, contact length].
        clearance: (2, 2) least signed distance of the object from each link segment
            of each finger (row finger, column upper/lower), m; negative means the
            object crosses that link (or lies on its far side).  The object's outline
            is exact for polygons and inscribed (error ≤ r(1 − cos(π/n))) for curves.
        support_margin: (2,) for polygons: h at the hypothesis vertex minus the true
            support, m (< 0: other vertices cross the link); 0 for smooth shapes.
        problems: human-readable list of violations; empty when valid.
    """

    d: np.ndarray
    clearance: np.ndarray
    support_margin: np.ndarray
    problems: tuple[str, ...]

    @property
    def ok(self) -> bool:
        return not self.problems


def check_validity(system: System, geom: Geometry, outline_samples: int = 720) -> Validity:
    """Check that both contacts lie on their links' contact surfaces, on the right side.

    A contact off its contact surface (d_i < 0 or d_i > contact length: the paper's
    unbounded-line links, docs/errata.md) or a link crossing the object
    is reported, with the finger and the amount.
    """
    lengths = system.hand.contact_lengths
    problems = []
    for i in range(2):
        link = geom.hyp.links[i]
        L = lengths[link]
        if geom.d[i] < -tol.GEOMETRY or geom.d[i] > L + tol.GEOMETRY:
            problems.append(
                f"contact {i + 1} lies off the {link.label} link's contact surface: "
                f"d_{i + 1} = {geom.d[i]:.6g} m, allowed [0, {L:.6g}] m"
            )
    margin = np.zeros(2)
    if isinstance(system.obj, Polygon) and geom.hyp.vertex_array() is not None:
        margin = system.obj.support_margin(geom.vartheta, geom.hyp.vertex_array())
        for i in np.nonzero(margin < -tol.GEOMETRY)[0]:
            problems.append(
                f"contact {i + 1}: vertex {geom.hyp.vertices[i]} is not the supporting vertex; "
                f"the object crosses finger {i + 1}'s link by {-margin[i]:.3g} m"
            )
    clearance = _clearance(system, geom, outline_samples)
    # An inscribed outline lies inside the curve: it can only under-report a crossing.
    for i in range(2):
        for k in Link:
            if clearance[i, k] < -tol.GEOMETRY:
                problems.append(
                    f"finger {i + 1}'s {k.label} link crosses the object by "
                    f"{-clearance[i, k]:.3g} m"
                )
    return Validity(geom.d.copy(), clearance, margin, tuple(problems))


def _clearance(system: System, geom: Geometry, outline_samples: int) -> np.ndarray:
    """:attr:`Validity.clearance`: (2, 2) least signed distance of the object's outline
    from each link's contact surface (finger, upper/lower), m."""
    hand = system.hand
    lengths = hand.contact_lengths
    world = system.obj.outline(outline_samples) @ rotation(geom.zeta[2]).T + geom.c
    clearance = np.empty((2, 2))
    o = palm_joints(hand)
    lu, ll = geom.fr.lhat_links[:, 0], geom.fr.lhat_links[:, 1]
    mu, ml = geom.fr.mhat_links[:, 0], geom.fr.mhat_links[:, 1]
    j = o + SIDE[:, None] * hand.l_u * lu
    for i in range(2):
        s = SIDE[i]
        clearance[i, 0] = _slab_min(world, o[i], s * lu[i], mu[i], lengths[0])
        clearance[i, 1] = _slab_min(world, j[i], s * ll[i], ml[i], lengths[1])
    return clearance


def require_valid(system: System, geom: Geometry) -> Validity:
    """:func:`check_validity`, raising :class:`ContactValidityError` on any problem."""
    v = check_validity(system, geom)
    if not v.ok:
        raise ContactValidityError(
            f"invalid contact at ζ = {geom.zeta.tolist()}: " + "; ".join(v.problems)
        )
    return v
