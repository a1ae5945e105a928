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
import itertools

import numpy as np
from scipy.optimize import brentq

from analytic import tolerances as tol
from analytic.errors import InverseKinematicsError, SingularConfigurationError
from analytic.geometry import Geometry, Hypothesis, check_validity, contact_geometry
from analytic.kinematics import SIDE, Link, frames
from analytic.shapes import Polygon
from analytic.system import System

#: Samples of the θ range in the scan for sign changes (the range is ~π: 4.4 mrad apart;
#: two roots closer than that — a grazing tangency — are not resolved).
SCAN_SAMPLES = 721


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


def _gap(system: System, c, psi: float, finger: int, link: Link, theta: float):
    th = np.array([theta, theta])
    lower = np.array([link == Link.LOWER] * 2)
    fr = frames(system.hand, th, lower)
    vartheta = SIDE * fr.phi + 0.5 * np.pi - psi
    sup = system.obj.support(vartheta, None)
    i = finger
    return float((c - fr.delta[i]) @ fr.mhat[i] - sup.h[i]), fr, sup


def finger_roots(system: System, c, psi: float, finger: int) -> list[FingerRoot]:
    """All roots of g_i on both links of finger ``finger`` (0 or 1), any d_i."""
    hand = system.hand
    c = np.asarray(c, dtype=float)
    grid = np.linspace(*hand.theta_range, SCAN_SAMPLES)
    roots = []
    for link in Link:
        vals = np.array([_gap(system, c, psi, finger, link, t)[0] for t in grid])
        for k in np.nonzero(np.sign(vals[:-1]) * np.sign(vals[1:]) <= 0.0)[0]:
            if vals[k] == 0.0 and k > 0 and vals[k - 1] == 0.0:
                continue
            th = brentq(
                lambda t, link=link: _gap(system, c, psi, finger, link, t)[0],
                grid[k],
                grid[k + 1],
                xtol=tol.IK_XTOL,
                rtol=4 * np.finfo(float).eps,
            )
            _, fr, sup = _gap(system, c, psi, finger, link, th)
            p = (
                c
                + np.array([[np.cos(psi), -np.sin(psi)], [np.sin(psi), np.cos(psi)]])
                @ (sup.gamma[finger])
            )
            d = float(SIDE[finger] * (p - fr.delta[finger]) @ fr.lhat[finger])
            vertex = int(sup.s[finger]) if isinstance(system.obj, Polygon) else None
            roots.append(FingerRoot(finger, link, float(th), vertex, d))
    return roots


def solve_all(system: System, c, psi: float) -> tuple[list[IKSolution], list[str]]:
    """Every valid solution, and why each rejected pair of finger roots was rejected."""
    c = np.asarray(c, dtype=float)
    per_finger = [finger_roots(system, c, psi, i) for i in range(2)]
    valid, rejected = [], []
    for r1, r2 in itertools.product(*per_finger):
        hyp = Hypothesis((r1.link, r2.link), (r1.vertex, r2.vertex))
        theta = np.array([r1.theta, r2.theta])
        try:
            geom = contact_geometry(system, np.array([*theta, psi]), hyp)
        except SingularConfigurationError as err:
            rejected.append(f"{_label(r1, r2)}: {err}")
            continue
        v = check_validity(system, geom)
        if v.ok:
            valid.append(IKSolution(theta, hyp, geom))
        else:
            rejected.append(f"{_label(r1, r2)}: " + "; ".join(v.problems))
    return valid, rejected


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
    valid, rejected = solve_all(system, c, psi)
    where = f"c = {c.tolist()} m, ψ = {psi:g} rad"
    if not valid:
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
