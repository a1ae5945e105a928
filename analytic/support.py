"""The compiled support functions of eqs. (11)–(12): a shape's support point, h, h′, h″
and its arc data at a body-frame normal angle, for every shape with a closed form.

The layout of the result is :data:`analytic.shapes.SUPPORT`.  This module imports
nothing of the model but :mod:`analytic.jit`, so that :class:`analytic.shapes.Shape`
can call it (lazily: it loads numba) and :mod:`analytic.geometry` build on it, without
the two importing each other.
"""

from __future__ import annotations

import math

from analytic import jit
from analytic.jit import kernel


@kernel
def support_point(P, vt, vertex, out):
    """Support data of the packed shape of P at the body-frame outward-normal angle
    ``vt`` (rad) into ``out`` (:data:`analytic.shapes.SUPPORT`): closed forms for the disk (h = r,
    h' = h'' = 0), the ellipse (``u = atan2(b sin ϑ, a cos ϑ)``, h'' = 1/κ − h) and the
    polygon (at ``vertex``, or the supporting hull vertex if ``vertex`` < 0; h'' = −h).
    Eqs. (11)–(12); see :mod:`analytic.shapes`."""
    kind = int(P[jit.P_KIND])
    ex, ey = math.cos(vt), math.sin(vt)
    if kind == jit.DISK:
        r = P[jit.P_A]
        out[0], out[1], out[2], out[3], out[4] = r * ex, r * ey, r, 0.0, 0.0
        out[5], out[6] = vt % (2 * math.pi), 1.0
    elif kind == jit.ELLIPSE:
        a, b = P[jit.P_A], P[jit.P_B]
        u = math.atan2(b * ey, a * ex)
        cu, su = math.cos(u), math.sin(u)
        gx, gy = a * cu, b * su  # γ(u)
        g1x, g1y = -a * su, b * cu  # γ'(u)
        speed = math.sqrt(g1x * g1x + g1y * g1y)
        kappa = (g1x * (-b * su) - g1y * (-a * cu)) / speed**3  # (γ' × γ'')/|γ'|³
        h = gx * ex + gy * ey
        out[0], out[1], out[2] = gx, gy, h
        out[3], out[4] = gx * -ey + gy * ex, 1.0 / kappa - h  # γ·t̂, 1/κ − h
        out[5], out[6] = u, 1.0 / (kappa * speed)
    else:
        n = int(P[jit.P_NV])
        k = vertex
        if k < 0:  # the supporting vertex: the first maximum over the hull
            hull0 = jit.P_VERTICES + 2 * n
            best = -math.inf
            for j in range(int(P[jit.P_NH])):
                kk = int(P[hull0 + j])
                val = ex * P[jit.P_VERTICES + 2 * kk] + ey * P[jit.P_VERTICES + 2 * kk + 1]
                if val > best:
                    best, k = val, kk
        gx, gy = P[jit.P_VERTICES + 2 * k], P[jit.P_VERTICES + 2 * k + 1]
        h = gx * ex + gy * ey
        out[0], out[1], out[2], out[3], out[4] = gx, gy, h, gx * -ey + gy * ex, -h
        out[5], out[6] = float(k), math.nan


@kernel
def support_many(P, vt, vertex, out):
    """:func:`support_point` at each angle vt[n] (vertex[n]) into out[n]."""
    for n in range(vt.size):
        support_point(P, vt[n], vertex[n], out[n])
