"""Inverse kinematics: the joint parameters θ that put the object at (c, ψ) in contact
with both fingers, and the contact hypothesis (link, vertex) that goes with them.

Given the object's pose, finger i's contact condition (6) involves θ_i alone:

    g_i(θ_i) = (c − δ_i(θ_i))·m̂_i(θ_i) − h(ϑ_i(θ_i, ψ)) = 0,

where h is the object's support function (the least distance from the link's line to
the object, signed: > 0 while the object is clear of the line on its m̂ side).  So
the two fingers decouple into two scalar root problems per link.  Each link's θ range
(``Hand.theta_range``) is scanned for sign changes of g_i, every root is
refined with Brent's method, and the pairs of roots are kept whose full geometry is
valid (:func:`analytic.geometry.check_validity`: contact on the contact surface, no
link crossing the object).  Exactly one valid pair is a solution; none or several is
an :class:`~analytic.errors.InverseKinematicsError` that lists what was found.
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
import math

import numpy as np

from analytic import jit
from analytic import tolerances as tol
from analytic.errors import InverseKinematicsError, SingularConfigurationError
from analytic.geometry import (
    Geometry,
    Hypothesis,
    check_validity,
    contact_geometry,
)
from analytic.jit import kernel
from analytic.kinematics import ROW, Link, finger_row
from analytic.roots import CONTINUE, FOUND, MAXITER, STATE_SIZE, brentq, failure  # scipy's
from analytic.roots import brent_begin_k as brent_begin
from analytic.roots import brent_next_k as brent_next
from analytic.shapes import SUPPORT
from analytic.support import support_point
from analytic.system import System

#: Samples of the θ range in the scan for sign changes (the range is ~π: 4.4 mrad apart;
#: two roots closer than that — a grazing tangency — are not resolved).
SCAN_SAMPLES = 721
_RTOL = 4 * np.finfo(float).eps  # Brent's relative tolerance: its least, 4 ulp


@dataclasses.dataclass(frozen=True)
class FingerRoot:
    """One root of finger i's contact condition: link, θ_i, vertex, distance d_i."""

    finger: int
    link: Link
    theta: float
    vertex: int | None
    d: float


@dataclasses.dataclass(frozen=True)
class IKSolution:
    """θ = (θ_1, θ_2), rad; the contact hypothesis; the geometry at (θ, ψ)."""

    theta: np.ndarray
    hyp: Hypothesis
    geometry: Geometry


_NSUP = SUPPORT.size


@kernel
def _gap_k(P, cx, cy, psi, finger, lower, th, row, sup):
    """g_i(θ_i) = (c − δ_i)·m̂_i − h(ϑ_i), m, with finger i's row and the support data
    at θ_i left in ``row`` and ``sup`` (eq. (6) for finger i alone)."""
    finger_row(P, finger, th, lower, row)
    vt = ((1.0 - 2.0 * finger) * row[0] + 0.5 * math.pi) - psi  # ϑ_i = ±φ_i + π/2 − ψ
    support_point(P, vt, -1, sup)
    return (cx - row[20]) * row[4] + (cy - row[21]) * row[5] - sup[2]


@kernel
def _gap_at(th, P, cx, cy, psi, finger, lower):
    """g_i(θ_i), θ_i first (as Brent's method calls it)."""
    return _gap_k(P, cx, cy, psi, finger, lower, th, np.empty(ROW), np.empty(_NSUP))


@kernel
def _roots_k(P, cx, cy, psi, finger, lower, lip, grid, vals, out):
    """Finger i's roots on one link: g_i on the θ of ``grid`` (into ``vals``), the
    brackets where it changes sign or vanishes (a run of zeros counts once), each
    refined by Brent's method (:func:`analytic.roots.brent_next`, compiled) into rows
    (θ_i, d_i, the supporting vertex or −1) of ``out``.  Returns (outcome, rows):
    FOUND, or Brent's failure (then row ``rows`` holds its θ).

    ``lip`` bounds |dg_i/dθ_i| (:func:`scan_bound`): from a scanned θ_n, g_i keeps its
    sign, nonzero, while lip·(θ − θ_n) < |g_i(θ_n)|/2, so the scan steps on to the last
    grid point within that reach and leaves the points it passes NaN (no bracket, as
    the signs it proved give none).  The brackets, and so the roots, are those of the
    scan of every point, bit for bit; ``lip = inf`` scans every point."""
    row, sup, search = np.empty(ROW), np.empty(_NSUP), np.empty(STATE_SIZE)
    n = 0
    while n < grid.size:
        g = _gap_k(P, cx, cy, psi, finger, lower, grid[n], row, sup)
        vals[n] = g
        reach = 0.5 * abs(g)  # NaN for a NaN g: no step
        m = n + 1
        while m + 1 < grid.size and lip * (grid[m + 1] - grid[n]) < reach:
            vals[m] = math.nan
            m += 1
        n = m
    n = 0
    for k in range(grid.size - 1):
        if not _bracketed(vals, k):
            continue
        outcome, th = brent_begin(search, grid[k], grid[k + 1], tol.IK_XTOL, _RTOL, MAXITER)
        while outcome == CONTINUE:
            gap = _gap_k(P, cx, cy, psi, finger, lower, th, row, sup)
            outcome, th = brent_next(search, gap)
        out[n, 0] = th
        if outcome != FOUND:
            return outcome, n
        out[n, 1], out[n, 2] = _root_at(P, cx, cy, psi, finger, lower, th)
        n += 1
    return FOUND, n


def bracketed(vals, k: int) -> bool:
    """Whether the scanned g_i changes sign or vanishes over [k, k + 1] (a run of zeros
    counts once): the product of numpy's signs (−1, 0, 1; NaN for NaN) is ≤ 0.  Plain
    Python that numba compiles as it stands (:func:`_roots_k`); the Python scan of a
    shape without a compiled support calls it as it is (:func:`_brackets`)."""
    a, b = vals[k], vals[k + 1]
    sa = 1.0 if a > 0.0 else (-1.0 if a < 0.0 else a)
    sb = 1.0 if b > 0.0 else (-1.0 if b < 0.0 else b)
    return sa * sb <= 0.0 and not (a == 0.0 and k > 0 and vals[k - 1] == 0.0)


_bracketed = jit.inline(bracketed)


@kernel
def _root_at(P, cx, cy, psi, finger, lower, th):
    """(d_i, the supporting vertex or −1) at a root θ_i: d_i = ±(p_i − δ_i)·l̂_i with
    p_i = c + R(ψ)γ_i, eq. (5)."""
    row, sup = np.empty(ROW), np.empty(_NSUP)
    _gap_k(P, cx, cy, psi, finger, lower, th, row, sup)
    cs, sn = math.cos(psi), math.sin(psi)
    px, py = cx + (cs * sup[0] - sn * sup[1]), cy + (sn * sup[0] + cs * sup[1])
    d = (1.0 - 2.0 * finger) * ((px - row[20]) * row[2] + (py - row[21]) * row[3])
    return d, int(sup[5]) if int(P[jit.P_KIND]) == jit.POLYGON else -1


def scan_bound(system: System, cx: float, cy: float, finger: int, lower: bool) -> float:
    """A bound on |dg_i/dθ_i| over the whole θ range at the object centre (cx, cy), m/rad.

    With g_i = (c − δ_i)·m̂_i − h(ϑ_i) (:func:`_gap_k`), dm̂_i/dθ_i = ∓η_i l̂_i and
    dϑ_i/dθ_i = ±η_i (eqs. (1)–(2)), dδ_i/dθ_i = ℓ_u m̂_i^(u) on a lower link and 0 on
    an upper one (eq. (3)), and |h′| = |γ·t̂| ≤ max|γ| (eq. (12); the shape's size, the
    radius about c that holds it):

        |g_i′| ≤ |δ_i′| + |η_i| (|c − o_i| + |δ_i − o_i| + max|γ|).

    Derived here, not in the paper; checked against central differences of g_i in
    tests/test_analytic/test_roots.py."""
    hand = system.hand
    lu = hand.l_u if lower else 0.0
    eta = abs(1.0 + hand.epsilon) if lower else 1.0
    ox = (2.0 * finger - 1.0) * 0.5 * hand.palm_width  # o_1 = (−w/2, 0), o_2 = (w/2, 0)
    return lu + eta * (math.hypot(cx - ox, cy) + lu + system.obj.size)


def finger_roots(system: System, c, psi: float, finger: int) -> list[FingerRoot]:
    """All roots of g_i on both links of finger ``finger`` (0 or 1), any d_i: the sign
    changes of g_i on a compiled scan of SCAN_SAMPLES points of the θ range, each
    refined by Brent's method."""
    hand, P = system.hand, system.packed
    if int(P[jit.P_KIND]) == jit.GENERIC:
        return _finger_roots_python(system, c, psi, finger)
    cx, cy = (float(x) for x in c)
    grid = _scan_grid(*hand.theta_range)
    vals, found = np.empty(SCAN_SAMPLES), np.empty((SCAN_SAMPLES, 3))
    roots = []
    for link in Link:
        lower = link == Link.LOWER
        lip = scan_bound(system, cx, cy, finger, lower)
        outcome, n = _roots_k(P, cx, cy, psi, finger, lower, lip, grid, vals, found)
        if outcome != FOUND:
            raise failure(outcome, float(found[n, 0]), MAXITER)
        for th, d, vertex in found[:n].tolist():
            roots.append(FingerRoot(finger, link, th, None if vertex < 0 else int(vertex), d))
    return roots


@functools.lru_cache(maxsize=8)
def _scan_grid(lo: float, hi: float) -> np.ndarray:
    """The SCAN_SAMPLES angles of the scan over [lo, hi], kept per range (writable: a
    read-only array would be another type to the compiled scan)."""
    return np.linspace(lo, hi, SCAN_SAMPLES)


def _brackets(vals: np.ndarray) -> list[int]:
    """Indices k of the scan where g_i changes sign or vanishes over [k, k + 1]
    (:func:`bracketed`)."""
    return [k for k in range(len(vals) - 1) if bracketed(vals, k)]


def _finger_roots_python(system: System, c, psi: float, finger: int) -> list[FingerRoot]:
    """:func:`finger_roots` for a shape whose support only Python computes."""
    from analytic.kinematics import SIDE, frames

    c = np.asarray(c, dtype=float)

    def gap(theta, link):
        th = np.array([theta, theta])
        fr = frames(system.hand, th, np.array([link == Link.LOWER] * 2))
        vartheta = SIDE * fr.phi + 0.5 * np.pi - psi
        sup = system.obj.support(vartheta, None)
        return float((c - fr.delta[finger]) @ fr.mhat[finger] - sup.h[finger]), fr, sup

    grid = np.linspace(*system.hand.theta_range, SCAN_SAMPLES)
    roots = []
    for link in Link:
        vals = np.array([gap(t, link)[0] for t in grid])
        for k in _brackets(vals):
            th = brentq(
                lambda t, link=link: gap(t, link)[0],
                grid[k],
                grid[k + 1],
                xtol=tol.IK_XTOL,
                rtol=4 * np.finfo(float).eps,
            )
            _, fr, sup = gap(th, link)
            R = np.array([[np.cos(psi), -np.sin(psi)], [np.sin(psi), np.cos(psi)]])
            p = c + R @ sup.gamma[finger]
            d = float(SIDE[finger] * (p - fr.delta[finger]) @ fr.lhat[finger])
            roots.append(FingerRoot(finger, link, float(th), None, d))
    return roots


def solve_all(
    system: System, c, psi: float, reasons: bool = True
) -> tuple[list[IKSolution], list[str]]:
    """Every valid solution, and why each rejected pair of finger roots was rejected
    (``reasons=False``: the first reason found only, which is quicker)."""
    c = np.asarray(c, dtype=float)
    per_finger = [finger_roots(system, c, psi, i) for i in range(2)]
    if not reasons:  # for a yes/no, drop first each root whose contact is off its link
        per_finger = [[r for r in roots if _on_link(system, r)] for roots in per_finger]
    valid, rejected = [], []
    for r1, r2 in itertools.product(*per_finger):
        hyp = Hypothesis((r1.link, r2.link), (r1.vertex, r2.vertex))
        theta = np.array([r1.theta, r2.theta])
        try:
            geom = contact_geometry(system, np.array([*theta, psi]), hyp)
        except SingularConfigurationError as err:
            rejected.append(f"{_label(r1, r2)}: {err}")
            continue
        v = check_validity(system, geom, every=reasons)
        if v.ok:
            valid.append(IKSolution(theta, hyp, geom))
        else:
            rejected.append(f"{_label(r1, r2)}: " + "; ".join(v.problems))
    return valid, rejected


def _on_link(system: System, root: FingerRoot) -> bool:
    """Whether a root's contact may lie on its link's contact surface: d_i within it up
    to twice the slack of :func:`~analytic.geometry.check_validity`.  The root's d_i is
    at the given c, the geometry's at the c of eq. (7) from both roots; they differ by
    the roots' tolerance (~1e-13 m), far inside the second slack, so a root dropped
    here fails that check in every pair."""
    L = system.hand.contact_lengths[root.link]
    return -2.0 * tol.GEOMETRY <= root.d <= L + 2.0 * tol.GEOMETRY


def _label(r1: FingerRoot, r2: FingerRoot) -> str:
    def one(r):
        v = f", vertex {r.vertex}" if r.vertex is not None else ""
        return f"F{r.finger + 1} {r.link.label} θ={r.theta:.6f}{v} d={r.d:.4f}"

    return f"[{one(r1)} | {one(r2)}]"


def solve(system: System, c, psi: float) -> IKSolution:
    """The unique θ and hypothesis that put the object at (c, ψ) between the fingers.

    Args:
        c: (2,) object centre of mass in the world frame, m.
        psi: object orientation, rad.

    Raises:
        InverseKinematicsError: no valid solution (the message lists the rejected
            candidates and why) or several (listed in ``candidates``).
    """
    c = np.asarray(c, dtype=float)
    if c.shape != (2,) or not np.all(np.isfinite(c)) or not np.isfinite(psi):
        raise InverseKinematicsError(f"IK needs a finite c (2,) in m and ψ in rad, got {c}, {psi}")
    valid, rejected = solve_all(system, c, psi, reasons=False)
    where = f"c = {c.tolist()} m, ψ = {psi:g} rad"
    if not valid:
        _, rejected = solve_all(system, c, psi)  # every reason, for the message
        why = "; ".join(rejected) if rejected else "a finger cannot reach the object"
        raise InverseKinematicsError(f"no IK solution at {where}: {why}")
    if len(valid) > 1:
        listing = "; ".join(
            f"θ = {s.theta.round(6).tolist()} links {[k.label for k in s.hyp.links]}"
            f" vertices {list(s.hyp.vertices)}"
            for s in valid
        )
        raise InverseKinematicsError(
            f"{len(valid)} IK solutions at {where}: {listing}", candidates=valid
        )
    return valid[0]
