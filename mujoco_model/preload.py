"""The pre-loaded start: the object's centre moved so that MuJoCo's contacts carry the
analytic normal forces from the first step (:func:`preload`), or sit at the depth a
soft contact settles to under them (:func:`settle`)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import mujoco
import numpy as np

if TYPE_CHECKING:
    from mujoco_model.plant import Plant


def preload(plant: Plant, f_m, normals, prepare=None, tol: float = 1e-7) -> dict:
    """Move the object's centre so that MuJoCo's contact solve at the current state
    gives both fingers the normal forces ``f_m`` (2,) N — a start that carries the
    analytic contact forces instead of building them over the first steps.

    MuJoCo's soft contact force depends on the penetration (its solref/solimp law)
    and on what presses the bodies together; rather than inverting that law, the
    offset δc (2,) m solves ``f_m^MuJoCo(c + δc) = f_m``, each evaluation an
    ``mj_forward`` of the state after ``prepare()`` has set the first step's drive
    (pins or torques).  δc is written in the dual basis of the contact normals
    ``normals`` (2, 2) (m̂_i, link → object): δc = −N⁻¹ a moves the object by a_i
    into contact i alone, so each a_i starts at contact i's gap (a contact a hair
    apart carries no force and has no gradient, a prism's facet may sit 0.1 µm
    inside the curve).  First a common depth for the mean force (Brent's method on
    a bracket grown from 1 µm), then both a_i for both forces (a bounded least-squares
    solve): scipy's brentq and least_squares, ported (the same iterates, bit for bit),
    so that a run does not import ``scipy.optimize`` (~21 MB, ~0.2 s).  Only c moves:
    ψ, the velocities and the fingers stay.

    Returns ``{"offset": δc, "f_m": reached (2,), "target": f_m, "converged"}``.
    """
    target = np.asarray(f_m, dtype=float)
    reading, dual, gap = _moving_object(plant, normals, prepare)

    def forces(a):
        return reading(a)["f_m"][0]

    a0 = gap + _mean_depth(lambda s: forces(gap + s).mean() - target.mean())
    a = _plane_depths(lambda x: forces(x) - target, a0, gap)
    reached = forces(a)  # leaves the state at the solution, forwarded
    ok = bool(np.all(np.abs(reached - target) <= tol * np.maximum(1.0, np.abs(target))))
    return {"offset": dual @ a, "f_m": reached, "target": target, "converged": ok}


def _moving_object(plant: Plant, normals, prepare=None):
    """(reading, dual, gap) for moving the object's centre from where it is: the
    contacts' reading (:meth:`mujoco_model.plant.Plant.decode_now`) with c moved by
    ``dual @ a`` into contact i by a_i (``dual`` the dual basis of the contact normals
    ``normals``, link → object) after ``prepare()`` has set the first step's drive, and
    each contact's gap at a = 0 (0 where it touches or has no reading)."""
    m, d, ix = plant.model, plant.data, plant.ix
    qx, qy = ix.qpos["object_x"], ix.qpos["object_y"]
    c0 = d.qpos[[qx, qy]].copy()
    dual = -np.linalg.inv(np.asarray(normals, dtype=float))  # δc = dual @ a
    prepare = prepare or (lambda: None)

    def reading(a):
        d.qpos[[qx, qy]] = c0 + dual @ a
        prepare()
        mujoco.mj_forward(m, d)
        return plant.decode_now()

    r0 = reading(np.zeros(2))
    gap = np.where(np.isfinite(r0["dist"][0]), np.maximum(r0["dist"][0], 0.0), 0.0)
    return reading, dual, gap


def settle(plant: Plant, f_m, normals, prepare=None) -> dict:
    """Move the object's centre so that each contact sits at the depth MuJoCo's
    soft contact settles to under its analytic normal force, the static depth
    ``r_i = (1 − d)/d · Â_i f_i · (d_max t_c ζ)²`` (MuJoCo's a = a_ref − R f at
    rest: ``d k r = (1 − d) Â f``, ``k = 1/(d_max t_c ζ)²``, R = (1 − d)/d Â with Â
    MuJoCo's own diagonal ``efc_diagA`` of the contact's normal row) — the start of
    a torque-driven run on a soft contact.  There :func:`preload`'s force match is
    ill-posed: a touching soft contact already carries d times the rigid solve's
    force (paper-disk at t_c 7e-3 s: 4.598 of 4.606 N at 1 µm, 4.604 at 30 µm,
    4.618 at 100 µm), so matching the last 0.2 % costs ~100 µm of offset, and at
    t_c 1.3e-2 s the force falls with depth and the search fails.  The contact
    then sinks to this depth within ~t_c whatever the start; starting there leaves
    no such transient.  Only c moves, along the dual basis of ``normals`` (as
    :func:`preload`).

    Returns ``{"offset": δc, "f_m": reached (2,), "target": f_m, "depth": (2,)}``.
    """
    tc, zeta = plant.settings.solref_contact
    dmin, dmax = plant.settings.solimp_contact[:2]
    reading, dual, gap = _moving_object(plant, normals, prepare)
    reading(gap + 1e-9)  # touching: the contacts' rows exist, with their diagonal Â
    diag = _normal_diagonals(plant)
    depth = (1 - dmin) / dmin * diag * np.asarray(f_m, dtype=float) * (dmax * tc * zeta) ** 2
    got = reading(gap + depth)
    return {
        "offset": dual @ (gap + depth),
        "f_m": got["f_m"][0],
        "target": np.asarray(f_m),
        "depth": depth,
    }


def _normal_diagonals(plant: Plant) -> np.ndarray:
    """MuJoCo's ``efc_diagA`` of each finger's deepest object contact's normal row
    (NaN for a finger without one)."""
    d, ix = plant.data, plant.ix
    out = np.full(2, np.nan)
    best = np.full(2, np.inf)
    obj = set(int(g) for g in ix.object_geoms)
    for k in range(d.ncon):
        con = d.contact[k]
        if con.efc_address < 0:
            continue
        g1, g2 = int(con.geom1), int(con.geom2)
        for i in (0, 1):
            links = set(int(g) for g in np.ravel(ix.link_geoms[i]))
            if ((g1 in links and g2 in obj) or (g2 in links and g1 in obj)) and con.dist < best[i]:
                best[i], out[i] = con.dist, float(d.efc_diagA[con.efc_address])
    return out


def _mean_depth(mean) -> float:
    """The common depth s (m) into both contacts at which ``mean(s)``, the mean normal
    force's excess over the target, vanishes: Brent's method (scipy's brentq ported,
    :func:`analytic.roots.brentq`: the same iterates) on a bracket grown from 1 µm (×4,
    up to 1 cm); 0 when no bracket is found.

    Touching may already carry more than the target (MuJoCo's force at zero
    penetration is its impedance d times the rigid solve's): then no depth helps the
    mean, and the plane search starts at the gaps.
    """
    from analytic.roots import brentq

    s0, hi = 0.0, 1e-6
    if mean(0.0) < 0:
        while hi < 1e-2 and mean(hi) < 0:
            hi *= 4.0
        if mean(hi) >= 0:
            s0 = brentq(mean, 0.0, hi, xtol=1e-15)
    return s0


def _plane_depths(residual, a0, gap) -> np.ndarray:
    """Depths a (2,) m into each contact with ``residual(a)`` (2,) N = 0, from ``a0``:
    scipy's least_squares (its bounded TRF, ported: :func:`mujoco_model.lsq.least_squares`),
    in units of the depth, so that the finite-difference steps (diff_step, relative to
    |z|) are 1e-3 of it: pm on fixed faces, tens of nm on the pads — the force is
    smooth in penetration on that scale.  Each a_i stays at least its contact's
    ``gap`` (m): short of it the contact is open, carries no force and has no
    gradient, where a soft contact's search could stall (a torque-driven start at t_c
    1.3e-2 s did, with one contact at zero force)."""
    from mujoco_model.lsq import least_squares

    scale = max(float(np.max(a0)), 1e-12)
    lo = np.asarray(gap, dtype=float) / scale
    x0 = np.maximum(a0 / scale, lo)
    sol = least_squares(
        lambda z: residual(z * scale),
        x0,
        lo,
        np.inf,
        diff_step=1e-3,
        xtol=1e-12,
        ftol=1e-12,
        gtol=1e-12,
        max_nfev=60,
    )
    return sol.x * scale
