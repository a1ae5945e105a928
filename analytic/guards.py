"""The guards of a hybrid mode: the witness functions whose zero crossings leave it.

A guard is a function of an :class:`analytic.hybrid.Instant` that crosses zero in its
direction where the mode ends: a slip returning to zero, a sticking force reaching the
friction cone's edge, a normal force falling to zero, a contact reaching the end of its
surface, a polygon's edge coming flush, a flush edge's centre of pressure reaching one
of its ends, the links becoming parallel.  The reset each crossing takes is in
:mod:`analytic.resets`, with a table of both.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

from analytic import tolerances as tol
from analytic.contact import Mode
from analytic.hybrid import HybridMode, Instant
from analytic.shapes import Polygon
from analytic.system import System


@dataclasses.dataclass(frozen=True)
class Guard:
    """A witness function of an Instant; the mode is left where it crosses zero.

    ``direction`` follows scipy's events: +1 rising, −1 falling, 0 either.
    """

    name: str
    kind: str  # "slip", "cone", "normal", "surface", "vertex", "singular"
    contact: int | None
    direction: int
    fn: Callable[[Instant], float]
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
        if m == Mode.STICK:
            out.append(
                Guard(
                    f"cone{i + 1}+",
                    "cone",
                    i,
                    -1,
                    lambda s, i=i: mu * s.f_local[i, 1] - s.f_local[i, 0],
                    1.0,
                )
            )
            out.append(
                Guard(
                    f"cone{i + 1}-",
                    "cone",
                    i,
                    -1,
                    lambda s, i=i: mu * s.f_local[i, 1] + s.f_local[i, 0],
                    -1.0,
                )
            )
        else:  # slip of sign −σ returns to zero
            out.append(Guard(f"slip{i + 1}", "slip", i, int(m.sigma), lambda s, i=i: s.slip[i]))
        out.append(Guard(f"normal{i + 1}", "normal", i, -1, lambda s, i=i: s.f_local[i, 1]))
        L = lengths[mode.hyp.links[i]]
        out.append(Guard(f"surface{i + 1}0", "surface", i, -1, lambda s, i=i: s.d[i], 0))
        out.append(Guard(f"surface{i + 1}L", "surface", i, +1, lambda s, i=i, L=L: s.d[i] - L, 1))
        if isinstance(system.obj, Polygon):
            out.extend(_vertex_guards(system.obj, mode, i))
    out.append(
        Guard("singular", "singular", None, -1, lambda s: abs(s.l1m2) - 2.0 * tol.SINGULAR_LINKS)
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
    return [
        Guard(f"slip{n}", "slip", i, int(m.sigma), lambda s, i=i: s.slip[i]),
        Guard(f"tip{n}>{far}", "tip", i, -1, lambda s, i=i: s.ends[i, 0], far),
        Guard(f"tip{n}>{ref}", "tip", i, -1, lambda s, i=i: s.ends[i, 1], ref),
        Guard(f"surface{n}0", "surface", i, -1, lambda s, i=i: min(s.d[i], s.d[i] + s.edge[i]), 0),
        Guard(
            f"surface{n}L",
            "surface",
            i,
            +1,
            lambda s, i=i, L=L: max(s.d[i], s.d[i] + s.edge[i]) - L,
            1,
        ),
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
        dz = poly.z[nb] - poly.z[k]

        def fn(s, i=i, dz=dz):
            th = s.vartheta[i]
            return dz[0] * math.cos(th) + dz[1] * math.sin(th) - tol.VERTEX_SLACK

        out.append(Guard(f"vertex{i + 1}{tag}", "vertex", i, +1, fn, nb))
    return out
