"""The guards of a hybrid mode: the witness functions whose zero crossings leave it.

A guard is a function of an :class:`analytic.hybrid.Instant` that crosses zero in its
direction where the mode ends: a slip returning to zero, a sticking force reaching the
friction cone's edge, a normal force falling to zero, a contact reaching the end of its
surface, a polygon's edge coming flush, a flush edge's centre of pressure reaching one
of its ends, the links becoming parallel.  The reset each crossing takes is in
:mod:`analytic.resets`, with a table of both.

Each guard is data, a :class:`Witness`: a form and where in one evaluation's buffer
(:data:`analytic.hybrid.INSTANT`) it reads, with up to three coefficients.  Its value
is :func:`witness_value` of that buffer, which the compiled integrator
(:mod:`analytic.rk`) compiles as it stands, so the guards are written once for the
Python and the compiled run.
"""

from __future__ import annotations

import dataclasses
import math

from analytic import tolerances as tol
from analytic.contact import VELOCITY, Mode
from analytic.geometry import GEOM
from analytic.hybrid import INSTANT, HybridMode, Instant
from analytic.shapes import Polygon
from analytic.system import System

#: The forms of a witness's value v from the buffer B at offsets i, j, coefficients
#: a, b, c: B[i]; B[i] − c; a B[i] + b B[j] (b = ±1: the friction cone's edges);
#: min(B[i], B[i] + B[j]) and max(B[i], B[i] + B[j]) − c (a flush edge's two ends);
#: |B[i]| − c; a cos B[i] + b sin B[i] − c (a polygon's neighbour vertex).
VALUE, SHIFTED, CONE, EDGE_LOW, EDGE_HIGH, MAGNITUDE, VERTEX = range(7)


def witness_value(form, i, j, a, b, c, B):
    """A witness's value (see :data:`VALUE` …) from the evaluation buffer B; plain
    Python that numba compiles as it stands.  Each form is the expression it replaces,
    operation for operation: b B[j] with b = ±1 is exact, and x + (−y) is x − y."""
    if form == VALUE:
        return B[i]
    if form == SHIFTED:
        return B[i] - c
    if form == CONE:
        return a * B[i] + b * B[j]
    if form == EDGE_LOW or form == EDGE_HIGH:
        x, y = B[i], B[i] + B[j]
        if form == EDGE_LOW:
            return y if y < x else x  # Python's min(x, y)
        return (y if y > x else x) - c  # max(x, y) − c
    if form == MAGNITUDE:
        return abs(B[i]) - c
    return a * math.cos(B[i]) + b * math.sin(B[i]) - c  # VERTEX


def at_start(v, direction):
    """A guard's value v at its segment's start, counted on the side it crosses from:
    min(v, 0) rising, max(v, 0) falling (a reset may leave it at zero with a sign of
    rounding; :class:`analytic.simulate._GuardEvent`).  Plain Python that numba compiles
    as it stands (:mod:`analytic.rk`), Python's min and max operation for operation."""
    if direction > 0:
        return 0.0 if 0.0 < v else v  # min(v, 0.0)
    if direction < 0:
        return 0.0 if 0.0 > v else v  # max(v, 0.0)
    return v


@dataclasses.dataclass(frozen=True)
class Witness:
    """What a guard's value is made of: its form, offsets and coefficients."""

    form: int
    i: int
    j: int = 0
    a: float = 0.0
    b: float = 0.0
    c: float = 0.0

    def __call__(self, ins: Instant) -> float:
        return float(witness_value(self.form, self.i, self.j, self.a, self.b, self.c, ins.buf))

    def event(self, direction: float, guard: bool) -> list[float]:
        """This witness as an event of the compiled loop (:data:`analytic.rk.EVENT_SIZE`):
        a guard is terminal and counts at its segment's start as :func:`at_start` says."""
        g = 1.0 if guard else 0.0
        return [self.form, self.i, self.j, self.a, self.b, self.c, direction, g, g]


# Where the witnesses read, in the INSTANT buffer: contact i's force (f_il, f_im), slip,
# slip acceleration, d, outward normal ϑ, flush edge length and edge-end forces; l̂_1·m̂_2.
_G = INSTANT.offset["geom"]
_FL, _SA = INSTANT.offset["f_local"], INSTANT.offset["slip_accel"]
_SLIP = INSTANT.offset["vel"] + VELOCITY.offset["slip"]
_D, _VT, _L1M2 = (_G + GEOM.offset[k] for k in ("d", "vartheta", "l1m2"))
_EDGE, _ENDS = INSTANT.offset["edge"], INSTANT.offset["ends"]


def slip_accel_witness(i: int) -> Witness:
    """Contact i's slip acceleration (the slip's extrema, :mod:`analytic.simulate`)."""
    return Witness(VALUE, _SA + i)


@dataclasses.dataclass(frozen=True)
class Guard:
    """A witness function of an Instant; the mode is left where it crosses zero.

    ``direction`` follows scipy's events: +1 rising, −1 falling, 0 either.
    """

    name: str
    kind: str  # "slip", "cone", "normal", "surface", "vertex", "singular", "tip"
    contact: int | None
    direction: int
    fn: Witness
    data: object = None  # kind-specific (new σ, surface end, new vertex)


def guards(system: System, mode: HybridMode) -> list[Guard]:
    """Every guard of ``mode``."""
    out = []
    mu = system.mu
    lengths = system.hand.contact_lengths
    for i, m in enumerate(mode.modes):
        if mode.hyp.edges[i] is not None:
            out.extend(_edge_guards(system, mode, i))
            continue
        fl, fm = _FL + 2 * i, _FL + 2 * i + 1
        if m == Mode.STICK:  # μ f_im ∓ f_il
            out.append(Guard(f"cone{i + 1}+", "cone", i, -1, Witness(CONE, fm, fl, mu, -1.0), 1.0))
            out.append(Guard(f"cone{i + 1}-", "cone", i, -1, Witness(CONE, fm, fl, mu, 1.0), -1.0))
        else:  # slip of sign −σ returns to zero
            out.append(Guard(f"slip{i + 1}", "slip", i, int(m.sigma), Witness(VALUE, _SLIP + i)))
        out.append(Guard(f"normal{i + 1}", "normal", i, -1, Witness(VALUE, fm)))
        L = float(lengths[mode.hyp.links[i]])
        out.append(Guard(f"surface{i + 1}0", "surface", i, -1, Witness(VALUE, _D + i), 0))
        out.append(Guard(f"surface{i + 1}L", "surface", i, +1, Witness(SHIFTED, _D + i, c=L), 1))
        if isinstance(system.obj, Polygon):
            out.extend(_vertex_guards(system.obj, mode, i))
    out.append(
        Guard(
            "singular", "singular", None, -1, Witness(MAGNITUDE, _L1M2, c=2.0 * tol.SINGULAR_LINKS)
        )
    )
    return out


def _edge_guards(system: System, mode: HybridMode, i: int) -> list[Guard]:
    """The guards of a flush edge at contact i (docs/edge-contact.md): its slip
    returning to zero (a reversal), the normal force at either end falling to zero
    (the centre of pressure reaching the other end: the object tips onto it), and
    either end leaving the link's contact surface."""
    m, L = mode.modes[i], system.hand.contact_lengths[mode.hyp.links[i]]
    ref, far = mode.hyp.vertices[i], mode.hyp.edges[i]
    n = i + 1
    L = float(L)
    return [
        Guard(f"slip{n}", "slip", i, int(m.sigma), Witness(VALUE, _SLIP + i)),
        Guard(f"tip{n}>{far}", "tip", i, -1, Witness(VALUE, _ENDS + 2 * i), far),
        Guard(f"tip{n}>{ref}", "tip", i, -1, Witness(VALUE, _ENDS + 2 * i + 1), ref),
        Guard(f"surface{n}0", "surface", i, -1, Witness(EDGE_LOW, _D + i, _EDGE + i), 0),
        Guard(f"surface{n}L", "surface", i, +1, Witness(EDGE_HIGH, _D + i, _EDGE + i, c=L), 1),
    ]


def _vertex_guards(poly: Polygon, mode: HybridMode, i: int) -> list[Guard]:
    """A hull neighbour k' of the contact vertex k becomes supporting when
    (z_k' − z_k)·e(ϑ_i) rises through zero (through tolerances.VERTEX_SLACK): the
    edge k–k' lies along the link."""
    hull = list(poly.hull)
    k = mode.hyp.vertices[i]
    pos = hull.index(k)
    out = []
    for step, tag in ((1, "+"), (-1, "-")):
        nb = int(hull[(pos + step) % len(hull)])
        dz = poly.z[nb] - poly.z[k]  # (dz·e(ϑ_i)) − slack
        fn = Witness(VERTEX, _VT + i, a=float(dz[0]), b=float(dz[1]), c=tol.VERTEX_SLACK)
        out.append(Guard(f"vertex{i + 1}{tag}", "vertex", i, +1, fn, nb))
    return out
