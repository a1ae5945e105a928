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
import functools
import math

import numpy as np

from analytic import jit
from analytic import tolerances as tol
from analytic.errors import ContactValidityError, SingularConfigurationError
from analytic.jit import kernel
from analytic.kinematics import ROW, SIDE, Frames, Link, finger_row, frames, palm_joints
from analytic.shapes import SUPPORT, Polygon, Support
from analytic.support import support_point
from analytic.system import System


@dataclasses.dataclass(frozen=True)
class Hypothesis:
    """Which link each finger touches and, for a polygon, at which vertex (eq. (4)).

    Attributes:
        links: (link of F_1, link of F_2).
        vertices: vertex index per finger for a polygon; None for smooth shapes (or to
            take the supporting vertex at the evaluated state).
        edges: per finger, the far vertex of a polygon edge that lies flush on the
            link (the edge from ``vertices[i]`` to ``edges[i]``; docs/edge-contact.md),
            or None for a point contact.  The geometry is the vertex's: c, p_i and d_i
            are those of ``vertices[i]``, the edge's reference end.
    """

    links: tuple[Link, Link] = (Link.LOWER, Link.LOWER)
    vertices: tuple[int | None, int | None] = (None, None)
    edges: tuple[int | None, int | None] = (None, None)

    def __post_init__(self):
        object.__setattr__(self, "links", tuple(Link(k) for k in self.links))
        edges = tuple(None if e is None else int(e) for e in self.edges)
        object.__setattr__(self, "edges", edges)
        for i, e in enumerate(edges):
            if e is not None and (self.vertices[i] is None or e == self.vertices[i] or e < 0):
                raise ValueError(
                    f"Hypothesis.edges[{i}] = {e}: an edge needs its reference vertex "
                    f"(vertices[{i}] = {self.vertices[i]}) and another vertex index ≥ 0"
                )

    @property
    def flush(self) -> tuple[bool, bool]:
        """Whether each contact is a flush edge."""
        return tuple(e is not None for e in self.edges)

    @property
    def lower(self) -> np.ndarray:
        return np.array([k == Link.LOWER for k in self.links])

    def vertex_array(self):
        if any(v is None for v in self.vertices):
            return None
        return np.asarray(self.vertices, dtype=int)

    @functools.cached_property
    def codes(self) -> np.ndarray:
        """Links and vertices as the compiled code's codes (:data:`analytic.jit.CODES`;
        both vertices −1 unless both are given), the contact modes left 0."""
        v = self.vertex_array()
        if v is not None and (v < 0).any():
            raise ValueError(f"Hypothesis.vertices must be vertex indices ≥ 0 or None, got {v}")
        out = np.zeros(jit.CODES.size, dtype=np.int64)
        out[jit.C_LINKS : jit.C_LINKS + 2] = [int(k) for k in self.links]
        out[jit.C_VERTICES : jit.C_VERTICES + 2] = (-1, -1) if v is None else v
        out[jit.C_EDGES : jit.C_EDGES + 2] = [-1 if e is None else e for e in self.edges]
        return out


def rotation(psi: float) -> np.ndarray:
    """R(ψ), the body frame's orientation in the world frame."""
    c, s = np.cos(psi), np.sin(psi)
    return np.array([[c, -s], [s, c]])


# ---------------------------------------------------------------- the geometry

#: One geometry in the compiled code's buffer: ζ, the finger rows of
#: :func:`analytic.kinematics.finger_row`, the support data of both contacts
#: (:data:`analytic.shapes.SUPPORT`) and every field of :class:`Geometry`.
GEOM = jit.Layout(
    zeta=3,
    rows=(2, ROW),
    sup=(2, SUPPORT.size),
    vartheta=2,
    r_z=(2, 3),
    r_zz=(2, 3, 3),
    c=2,
    c_z=(2, 3),
    c_zz=(2, 3, 3),
    gamma_w=(2, 2),
    p=(2, 2),
    d=2,
    s_z=(2, 3),
    l1m2=1,
)
_ZETA, _ROWS, _SUP, _VT = (GEOM.offset[k] for k in ("zeta", "rows", "sup", "vartheta"))
_RZ, _RZZ, _C, _CZ, _CZZ = (GEOM.offset[k] for k in ("r_z", "r_zz", "c", "c_z", "c_zz"))
_GW, _P, _D, _SZ, _L1M2 = (GEOM.offset[k] for k in ("gamma_w", "p", "d", "s_z", "l1m2"))
_F2 = _ROWS + ROW  # finger 2's row
_SUP2 = _SUP + SUPPORT.size  # contact 2's support data
_NSUP = SUPPORT.size
_GSIZE = GEOM.size

#: Status codes of the compiled evaluation (0: fine); :func:`raise_status` turns them
#: into the errors of the Python API.
OK, SINGULAR_LINKS, SINGULAR_A, SINGULAR_L, ROLLING_PSI, ROLLING_DEN, SINGULAR_MASS = range(7)
#: Per status, where the offending value is kept in the buffer: (value, scale, contact).
ERR = 3


def _block(name: str, doc: str):
    """A :class:`Geometry` attribute: the :data:`GEOM` block ``name`` of its buffer,
    made on first use (a view)."""
    prop = functools.cached_property(lambda self: GEOM.view(self.buf, name))
    prop.__doc__ = doc
    return prop


class Geometry:
    """Contact geometry at one configuration ζ under one hypothesis.

    Index order of ζ: (θ_1, θ_2, ψ).  Arrays over contacts have the finger first.
    Every array is a view of ``buf``, the compiled code's :data:`GEOM` block, made when
    it is first read (most geometries, the IK's candidates, are read for d alone).
    """

    def __init__(self, buf: np.ndarray, hyp: Hypothesis):
        self.buf = buf  # (GEOM.size,) the compiled code's geometry buffer
        self.hyp = hyp

    @classmethod
    def view(cls, buf: np.ndarray, hyp: Hypothesis) -> Geometry:
        """The geometry held in the buffer ``buf`` (a :data:`GEOM` block)."""
        return cls(buf, hyp)

    zeta = _block("zeta", "(3,) (θ_1, θ_2, ψ), rad")
    vartheta = _block("vartheta", "(2,) body-frame angle of the object's outward normal, rad")
    r_z = _block("r_z", "(2, 3) ∂r_i/∂ζ, m/rad")
    r_zz = _block("r_zz", "(2, 3, 3) ∂²r_i/∂ζ², m/rad²")
    c = _block("c", "(2,) eq. (7), m")
    c_z = _block("c_z", "(2, 3) ∂c/∂ζ, m/rad  (eq. (8): v = c_z ζ̇)")
    c_zz = _block("c_zz", "(2, 3, 3) ∂²c/∂ζ², m/rad²  (eq. (10))")
    gamma_w = _block("gamma_w", "(2, 2) R(ψ) γ_i = p_i − c, m")
    p = _block("p", "(2, 2) contact points, eq. (5), m")
    d = _block("d", "(2,) distance from δ_i to p_i along the link, eq. (5), m")
    s_z = _block("s_z", "(2, 3) ∂s_i/∂ζ (curve parameter; NaN at a vertex)")

    @functools.cached_property
    def fr(self) -> Frames:
        """Link frames, eqs. (1)–(4)."""
        return frames(None, None, None, GEOM.view(self.buf, "rows"))

    @functools.cached_property
    def sup(self) -> Support:
        """Support data in the body frame, eqs. (11)–(12)."""
        sup = GEOM.view(self.buf, "sup")
        return Support(sup[:, 0:2], sup[:, 2], sup[:, 3], sup[:, 4], sup[:, 5], sup[:, 6])

    @property
    def r(self) -> np.ndarray:
        """(2,) eq. (12), m."""
        return self.sup.h

    @property
    def q(self) -> np.ndarray:
        """(2,) γ_i·t̂_i, the tangential lever arm of contact i, m."""
        return self.sup.h1

    @property
    def l1m2(self) -> float:
        """l̂_1·m̂_2, the determinant of eq. (7)."""
        return float(self.buf[_L1M2])


def contact_geometry(system: System, zeta, hyp: Hypothesis) -> Geometry:
    """Evaluate eqs. (4)–(12) and all first and second partials of c at ζ.

    Raises:
        SingularConfigurationError: if |l̂_1·m̂_2| < ``tolerances.SINGULAR_LINKS``
            (the links are parallel and (7) has no unique solution).
    """
    zeta = np.asarray(zeta, dtype=float)
    P = system.packed
    check_vertices(system, hyp)
    G = np.empty(GEOM.size + ERR)
    if int(P[jit.P_KIND]) != jit.GENERIC:  # one compiled call (the one evaluate_kernel makes)
        status = geometry_kernel(P, zeta, hyp.codes, G)
    else:  # the stages around the support Python computes
        status = frames_stage(P, zeta, hyp.codes, G)
        if status == OK:
            supported(system, hyp, G)
            partials_stage(P, G)
    raise_status(status, G, GEOM.size)
    return Geometry.view(G[: GEOM.size], hyp)


def check_vertices(system: System, hyp: Hypothesis) -> None:
    """A polygon hypothesis's vertices exist on the polygon (the compiled code does not
    check its indices; a smooth shape ignores vertices, as it always did).

    Raises:
        IndexError: a vertex index outside the polygon's.
    """
    codes = hyp.codes  # checks the vertex indices' form (made once per hypothesis)
    if system.obj.kind != jit.POLYGON:
        if hyp.edges != (None, None):
            raise ValueError(f"Hypothesis.edges {hyp.edges}: only a polygon has edges")
        return
    v, e = codes[jit.C_VERTICES : jit.C_VERTICES + 2].tolist(), hyp.edges
    if v[0] < 0:
        return
    n = int(system.packed[jit.P_NV])
    if not (v[0] < n and v[1] < n and all(x is None or x < n for x in e)):
        raise IndexError(
            f"Hypothesis.vertices {tuple(v)}, edges {hyp.edges}: the object has {n} vertices"
        )


def supported(system: System, hyp: Hypothesis, G: np.ndarray) -> None:
    """The support data of a shape without a compiled support (any smooth curve), from
    its Python :meth:`~analytic.shapes.Shape.support`, into the geometry buffer G."""
    vt = GEOM.view(G, "vartheta")
    sup = system.obj.support(vt.copy(), hyp.vertex_array())
    out = GEOM.view(G, "sup")
    out[:, 0:2] = sup.gamma
    for k, x in enumerate((sup.h, sup.h1, sup.h2, sup.s, sup.ds)):
        out[:, 2 + k] = x


def raise_status(status: int, buf: np.ndarray, err: int) -> None:
    """Raise the Python API's error for a compiled evaluation's status (nothing for OK);
    ``buf[err:err + 3]`` holds (value, scale, contact) of the trouble."""
    if status == OK:
        return
    x, scale, i = float(buf[err]), float(buf[err + 1]), int(buf[err + 2])
    if status == SINGULAR_LINKS:
        theta = buf[_ZETA : _ZETA + 2].tolist()
        raise SingularConfigurationError(
            f"eq. (7) is singular: l̂_1·m̂_2 = {x:.3e} (|·| < {tol.SINGULAR_LINKS:g}); the "
            f"contact links are parallel at θ = {theta} rad",
            x,
        )
    what = {
        SINGULAR_A: "A of eq. (21) (the friction-cone edges w_1, w_2 are parallel)",
        SINGULAR_L: "L of eq. (22)",
        SINGULAR_MASS: "𝓜 of eq. (48)",
    }
    if status in what:
        raise SingularConfigurationError(
            f"{what[status]} is singular: det = {x:.3e} (scale {scale:.3e})", x
        )
    what = {
        ROLLING_PSI: "the ψ̇ coefficient of the rolling condition (28)–(29)",
        ROLLING_DEN: "the denominator of eqs. (38)–(40) (rolling",
    }[status]
    where = f" at contact {i + 1}" if status == ROLLING_PSI else f" at contact {i + 1})"
    raise SingularConfigurationError(f"{what}{where} vanishes: {x:.3e} (scale {scale:.3e})", x)


@kernel
def fail(G, err, status, x, scale, contact):
    """Record a status's trouble (value, scale, contact) at ``G[err:]``; the status."""
    G[err], G[err + 1], G[err + 2] = x, scale, contact
    return status


@kernel
def frames_stage(P, zeta, codes, G):
    """ζ, the finger rows, l̂_1·m̂_2 (the determinant of eq. (7)) and the body-frame
    outward normals ϑ_i = ±φ_i + π/2 − ψ into G; SINGULAR_LINKS if
    |l̂_1·m̂_2| < ``tolerances.SINGULAR_LINKS`` (parallel links: no unique solution)."""
    G[_ZETA], G[_ZETA + 1], G[_ZETA + 2] = zeta[0], zeta[1], zeta[2]
    finger_row(P, 0, zeta[0], codes[jit.C_LINKS] == 1, G[_ROWS : _ROWS + ROW])
    finger_row(P, 1, zeta[1], codes[jit.C_LINKS + 1] == 1, G[_F2 : _F2 + ROW])
    l1m2 = G[_ROWS + 2] * G[_F2 + 4] + G[_ROWS + 3] * G[_F2 + 5]  # l̂_1·m̂_2
    G[_L1M2] = l1m2
    half = 0.5 * math.pi - zeta[2]
    G[_VT], G[_VT + 1] = G[_ROWS] + half, -G[_F2] + half
    if not abs(l1m2) >= tol.SINGULAR_LINKS:
        return fail(G, _GSIZE, SINGULAR_LINKS, l1m2, 0.0, 0)
    return OK


@kernel
def support_stage(P, codes, G):
    """The support data of both contacts (eqs. (11)–(12)) at their ϑ_i into G: at the
    hypothesis's vertices if both are given, else the supporting ones."""
    v0, v1 = codes[jit.C_VERTICES], codes[jit.C_VERTICES + 1]
    if v0 < 0 or v1 < 0:
        v0, v1 = -1, -1
    support_point(P, G[_VT], v0, G[_SUP:_SUP2])
    support_point(P, G[_VT + 1], v1, G[_SUP2 : _SUP2 + _NSUP])


@jit.inline
def _support_terms(F, i, h, h1, h2):
    """Contact i's a_i = δ_i·m̂_i + r_i of (6), (δ_i·m̂_i)' and (δ_i·m̂_i)'', and ∂r_i/∂θ_i =
    ±η_i h', ∂²r_i/∂θ_i² = η_i² h'', ∂²r_i/∂θ_i∂ψ = ∓η_i h'' from its finger row F and
    its support h, h', h''."""
    se, eta = (1.0 - 2.0 * i) * F[1], F[1]
    a = (F[20] * F[4] + F[21] * F[5]) + h
    ga1 = (F[22] * F[4] + F[23] * F[5]) + (F[20] * F[16] + F[21] * F[17])
    ga2 = (
        (F[24] * F[4] + F[25] * F[5])
        + 2.0 * (F[22] * F[16] + F[23] * F[17])
        + (F[20] * F[18] + F[21] * F[19])
    )
    return a, ga1, ga2, se * h1, eta * eta * h2, -se * h2


@jit.inline
def _second_terms(F, ga2, r_tt, r_tp, ct0, ct1, cx, cy, cpx, cpy, n0, n1):
    """∂²c/∂θ_i² and ∂²c/∂θ_i∂ψ (each x, y) from contact i's row F and terms: column i
    of N⁻¹ (n0, n1) times a scalar."""
    x = ga2 + r_tt - 2.0 * (F[16] * ct0 + F[17] * ct1) - (F[18] * cx + F[19] * cy)
    y = r_tp - (F[16] * cpx + F[17] * cpy)
    return n0 * x, n1 * x, n0 * y, n1 * y


@kernel
def partials_stage(P, G):
    """c of eq. (7), its first and second partials, r_i's, the contact points and
    ∂s_i/∂ζ (the module docstring's derivation), from the rows and the support in G."""
    l1m2 = G[_L1M2]
    F1, F2 = G[_ROWS : _ROWS + ROW], G[_F2 : _F2 + ROW]
    # Columns of N⁻¹ = (−l̂_2, l̂_1)/(l̂_1·m̂_2), eq. (7).
    n00, n01, n10, n11 = -F2[2] / l1m2, -F2[3] / l1m2, F1[2] / l1m2, F1[3] / l1m2
    h0, h1_0, h2_0 = G[_SUP + 2], G[_SUP + 3], G[_SUP + 4]
    h1, h1_1, h2_1 = G[_SUP2 + 2], G[_SUP2 + 3], G[_SUP2 + 4]

    # Per contact: a_i = δ_i·m̂_i + r_i of (6) and its θ_i-derivatives, r_i's derivatives.
    a0, ga1_0, ga2_0, rt0, rtt0, rtp0 = _support_terms(F1, 0, h0, h1_0, h2_0)
    a1, ga1_1, ga2_1, rt1, rtt1, rtp1 = _support_terms(F2, 1, h1, h1_1, h2_1)

    # N c = a (7); N c_q = a_q − N_q c, N c_qp = a_qp − N_q c_p − N_p c_q − N_qp c; row i
    # of N_θi is m̂_i', so ∂c/∂θ_i is column i of N⁻¹ times a scalar.
    cx, cy = n00 * a0 + n10 * a1, n01 * a0 + n11 * a1
    G[_C], G[_C + 1] = cx, cy
    x = ga1_0 + rt0 - (F1[16] * cx + F1[17] * cy)  # ∂c/∂θ_i (row i)
    ct00, ct01 = n00 * x, n01 * x
    x = ga1_1 + rt1 - (F2[16] * cx + F2[17] * cy)
    ct10, ct11 = n10 * x, n11 * x
    cpx, cpy = n00 * -h1_0 + n10 * -h1_1, n01 * -h1_0 + n11 * -h1_1  # ∂c/∂ψ
    ctt00, ctt01, ctp00, ctp01 = _second_terms(
        F1, ga2_0, rtt0, rtp0, ct00, ct01, cx, cy, cpx, cpy, n00, n01
    )
    ctt10, ctt11, ctp10, ctp11 = _second_terms(
        F2, ga2_1, rtt1, rtp1, ct10, ct11, cx, cy, cpx, cpy, n10, n11
    )
    w0 = -(F1[16] * ct10 + F1[17] * ct11)
    w1 = -(F2[16] * ct00 + F2[17] * ct01)
    c12x, c12y = n00 * w0 + n10 * w1, n01 * w0 + n11 * w1
    cppx, cppy = n00 * h2_0 + n10 * h2_1, n01 * h2_0 + n11 * h2_1
    comps = (
        (ct00, ct10, cpx, ctt00, c12x, ctp00, ctt10, ctp10, cppx),
        (ct01, ct11, cpy, ctt01, c12y, ctp01, ctt11, ctp11, cppy),
    )
    for k in range(2):
        t1, t2, p, tt1, t12, tp1, tt2, tp2, pp = comps[k]
        G[_CZ + 3 * k], G[_CZ + 3 * k + 1], G[_CZ + 3 * k + 2] = t1, t2, p
        z = _CZZ + 9 * k
        G[z], G[z + 1], G[z + 2] = tt1, t12, tp1
        G[z + 3], G[z + 4], G[z + 5] = t12, tt2, tp2
        G[z + 6], G[z + 7], G[z + 8] = tp1, tp2, pp

    # ∂r_i/∂ζ, ∂²r_i/∂ζ² (the module docstring).
    G[_RZ : _RZ + 6] = 0.0
    G[_RZZ : _RZZ + 18] = 0.0
    terms = ((rt0, h1_0, rtt0, rtp0, h2_0), (rt1, h1_1, rtt1, rtp1, h2_1))
    for i in range(2):
        r_t, h1s, r_tt, r_tp, h2s = terms[i]
        G[_RZ + 3 * i + i], G[_RZ + 3 * i + 2] = r_t, -h1s
        z = _RZZ + 9 * i
        G[z + 4 * i] = r_tt
        G[z + 3 * i + 2], G[z + 6 + i] = r_tp, r_tp
        G[z + 8] = h2s

    # R(ψ)γ_i = p_i − c, the contact points p_i of eq. (5), d_i = ±(p_i − δ_i)·l̂_i.
    psi = G[_ZETA + 2]
    cs, sn = math.cos(psi), math.sin(psi)
    for i in range(2):
        F = G[_ROWS + i * ROW : _ROWS + (i + 1) * ROW]
        gx, gy = G[_SUP + i * _NSUP], G[_SUP + i * _NSUP + 1]
        wx, wy = cs * gx - sn * gy, sn * gx + cs * gy
        G[_GW + 2 * i], G[_GW + 2 * i + 1] = wx, wy
        px, py = cx + wx, cy + wy
        G[_P + 2 * i], G[_P + 2 * i + 1] = px, py
        G[_D + i] = (1.0 - 2.0 * i) * ((px - F[20]) * F[2] + (py - F[21]) * F[3])
    ds0, ds1 = G[_SUP + 6], G[_SUP2 + 6]
    G[_SZ], G[_SZ + 1], G[_SZ + 2] = F1[1] * ds0, 0.0, -ds0
    G[_SZ + 3], G[_SZ + 4], G[_SZ + 5] = 0.0, -F2[1] * ds1, -ds1


@kernel
def geometry_kernel(P, zeta, codes, G):
    """Eqs. (4)–(12) and all partials of c at ζ into G, for a shape with a compiled
    support; the status (OK or SINGULAR_LINKS)."""
    status = frames_stage(P, zeta, codes, G)
    if status != OK:
        return status
    support_stage(P, codes, G)
    partials_stage(P, G)
    return OK


@kernel
def object_velocity_k(G, dz):
    """v = (∂c/∂ζ) ζ̇, eq. (8), m/s."""
    return (
        G[_CZ] * dz[0] + G[_CZ + 1] * dz[1] + G[_CZ + 2] * dz[2],
        G[_CZ + 3] * dz[0] + G[_CZ + 4] * dz[1] + G[_CZ + 5] * dz[2],
    )


@kernel
def accel_bias_k(G, dz):
    """a(ζ, ζ̇) = Σ ∂²c/∂ζ_k∂ζ_l ζ̇_k ζ̇_l, eq. (10), m/s²."""
    return _bias_row(G, _CZZ, dz), _bias_row(G, _CZZ + 9, dz)


@jit.inline
def _bias_row(G, z, dz):
    """ζ̇ᵀ (∂²c_k/∂ζ²) ζ̇ for the Hessian of c_k stored at G[z:z + 9]."""
    r0 = G[z] * dz[0] + G[z + 1] * dz[1] + G[z + 2] * dz[2]
    r1 = G[z + 3] * dz[0] + G[z + 4] * dz[1] + G[z + 5] * dz[2]
    r2 = G[z + 6] * dz[0] + G[z + 7] * dz[1] + G[z + 8] * dz[2]
    return r0 * dz[0] + r1 * dz[1] + r2 * dz[2]


@kernel
def object_energy_k(P, G, dz):
    """Kinetic + potential energy of the object, ½ m v·v + ½ ρ ψ̇² − m g·c, J."""
    m, rho = P[jit.P_M], P[jit.P_RHO]
    vx, vy = object_velocity_k(G, dz)
    gc = P[jit.P_G] * G[_C] + P[jit.P_G + 1] * G[_C + 1]
    return 0.5 * m * (vx * vx + vy * vy) + 0.5 * rho * dz[2] ** 2 - m * gc


def object_velocity(geom: Geometry, dzeta) -> np.ndarray:
    """v = (∂c/∂ζ) ζ̇, eq. (8), m/s (:func:`object_velocity_k`)."""
    return np.array(object_velocity_k(geom.buf, np.asarray(dzeta, dtype=float)))


# --------------------------------------------------------------------------- validity


@kernel
def slab_min(points, bx, by, ax, ay, nx, ny, length):
    """Least signed distance along the normal (nx, ny) of the closed polygon ``points``
    (k, 2) within the slab 0 ≤ (x − b)·a ≤ length (inf if the polygon misses the slab).

    Exact for a polygon: the minimum of a linear function over polygon ∩ slab lies at
    a vertex inside the slab or where an edge crosses the slab's sides.
    """
    best = math.inf
    k = points.shape[0]
    for v in range(k):
        w = (v + 1) % k
        ta = (points[v, 0] - bx) * ax + (points[v, 1] - by) * ay
        na = (points[v, 0] - bx) * nx + (points[v, 1] - by) * ny
        tb = (points[w, 0] - bx) * ax + (points[w, 1] - by) * ay
        nb = (points[w, 0] - bx) * nx + (points[w, 1] - by) * ny
        if 0.0 <= ta <= length:
            best = min(best, na)
        for side in (0.0, length):
            if (ta - side) * (tb - side) < 0.0:
                best = min(best, na + (side - ta) / (tb - ta) * (nb - na))
    return best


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


def check_validity(
    system: System, geom: Geometry, outline_samples: int = 720, every: bool = True
) -> Validity:
    """Check that both contacts lie on their links' contact surfaces, on the right side.

    A contact off its contact surface (d_i < 0 or d_i > contact length: the paper's
    unbounded-line links, docs/errata.md) or a link crossing the object
    is reported, with the finger and the amount.  ``every=False`` stops at the first
    kind of problem found (for a yes/no: the clearance is then NaN if not reached).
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
    if problems and not every:
        return Validity(geom.d.copy(), np.full((2, 2), np.nan), margin, tuple(problems))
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
    world = np.ascontiguousarray(world)
    for i in range(2):
        s = SIDE[i]
        for k, (base, ax, nm) in enumerate(((o[i], s * lu[i], mu[i]), (j[i], s * ll[i], ml[i]))):
            clearance[i, k] = slab_min(world, *base, *ax, *nm, lengths[k])
    return clearance


def require_valid(system: System, geom: Geometry) -> Validity:
    """:func:`check_validity`, raising :class:`ContactValidityError` on any problem."""
    v = check_validity(system, geom)
    if not v.ok:
        raise ContactValidityError(
            f"invalid contact at ζ = {geom.zeta.tolist()}: " + "; ".join(v.problems)
        )
    return v
