"""Convex decomposition of a simple polygon (MuJoCo collides a mesh's convex hull, so a
concave object is built from convex prisms in one body)."""

from __future__ import annotations

import numpy as np


def _cross(o, a, b) -> float:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def _reflex(z: np.ndarray, tol: float) -> list[int]:
    n = len(z)
    return [k for k in range(n) if _cross(z[k - 1], z[k], z[(k + 1) % n]) < -tol]


def _ray_hit(z: np.ndarray, r: int) -> tuple[int, np.ndarray]:
    """Where the extension of edge (r−1 → r) beyond r first meets the boundary:
    (index k of the edge k → k+1 that it hits, the point)."""
    n = len(z)
    p, d = z[r], z[r] - z[r - 1]
    best = None
    for k in range(n):
        if k in (r, (r - 1) % n):
            continue
        a, b = z[k], z[(k + 1) % n]
        e = b - a
        den = d[0] * e[1] - d[1] * e[0]
        if abs(den) < 1e-300:
            continue
        w = a - p
        t = (w[0] * e[1] - w[1] * e[0]) / den  # along the ray
        u = (w[0] * d[1] - w[1] * d[0]) / den  # along the edge
        if t > 1e-12 and -1e-12 <= u <= 1 + 1e-12 and (best is None or t < best[0]):
            best = (t, k, p + t * d)
    if best is None:
        raise ValueError("the extension of a reflex edge never meets the boundary")
    return best[1], best[2]


def convex_pieces(z, tol: float = 1e-15) -> list[np.ndarray]:
    """Split a simple CCW polygon (n, 2) into convex CCW polygons.

    At a reflex vertex r the edge arriving at r is extended until it meets the
    boundary, and the polygon is cut there; both parts are convex at r (one has a
    straight angle, the other loses the reflex part), and the recursion continues
    until no reflex vertex is left.  The cut ends at r and at a point inside an edge,
    never at another vertex: the vertices a finger can touch (the convex hull's) stay
    in one piece each, so MuJoCo sees one contact there, not two coincident ones.
    """
    z = np.asarray(z, dtype=float)
    scale = float(np.max(np.ptp(z, axis=0))) ** 2
    reflex = _reflex(z, tol * scale)
    if not reflex:
        return [z]
    n = len(z)
    r = reflex[0]
    k, hit = _ray_hit(z, r)
    # Piece a: r, r+1, ..., k, hit.  Piece b: hit, k+1, ..., r.  (CCW both.)
    a = [z[(r + j) % n] for j in range((k - r) % n + 1)] + [hit]
    b = [hit] + [z[(k + 1 + j) % n] for j in range((r - k - 1) % n + 1)]
    pieces = []
    for piece in (np.array(a), np.array(b)):
        keep = [not np.allclose(piece[j], piece[j - 1], atol=1e-15) for j in range(len(piece))]
        pieces.extend(convex_pieces(piece[keep], tol))
    return pieces
