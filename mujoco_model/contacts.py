"""MuJoCo's contacts read in the paper's terms: the geometric contacts, the contact
sensors decoded per finger, and their modes.

Contact forces are reported as the force *on the object* in the link's (l̂_i, m̂_i)
frame of the paper, like the analytic ``f_il, f_im``; slip is ``(v_object − v_link)·l̂_i``
at the contact point, as in the analytic (16)–(17).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from analytic.contact import MODE_NAMES
from analytic.kinematics import link_axes
from analytic.system import System
from mujoco_model.build import SENSOR_BLOCK, SENSOR_NEAR, SENSOR_NET
from mujoco_model.state import Indices


@dataclasses.dataclass(frozen=True)
class FingerContact:
    """The geometric contact of one finger (grouped over its points along z).

    Attributes:
        link: 0 upper, 1 lower, or None without contact.
        point: (2,) mean contact position in the plane, m.
        normal: (2,) unit normal from the link into the object.
        dist: signed distance (negative: penetration), m.
        count: number of MuJoCo contacts grouped.
    """

    link: int | None
    point: np.ndarray
    normal: np.ndarray
    dist: float
    count: int


def _finger_rows(model, data, ix: Indices, i: int) -> dict:
    """{link: [(contact index, dist, pos (2,), normal link→object (2,), sign)]}."""
    rows: dict = {}
    for k in range(data.ncon):
        c = data.contact[k]
        g1, g2 = int(c.geom1), int(c.geom2)
        for link, gid in enumerate(ix.link_geoms[i]):
            if gid in (g1, g2) and (g1 in ix.object_geoms or g2 in ix.object_geoms):
                sign = 1.0 if g1 == gid else -1.0  # frame normal points geom1 → geom2
                n = sign * np.array(c.frame[:2])
                # A vertex sphere touches the link its radius behind the analytic line.
                og = g2 if g1 == gid else g1
                r = model.geom_size[og][0] if og in ix.vertex_geoms else 0.0
                pos = np.array(c.pos[:2]) + r * n
                rows.setdefault(link, []).append((k, float(c.dist), pos, n, sign))
    return rows


def finger_contacts(model, data) -> list[FingerContact]:
    """Per finger, its closest link–object contact (after mj_forward or mj_step)."""
    ix = Indices.of(model)
    out = []
    for i in (0, 1):
        rows = _finger_rows(model, data, ix, i)
        if not rows:
            out.append(FingerContact(None, np.full(2, np.nan), np.full(2, np.nan), np.inf, 0))
            continue
        link = min(rows, key=lambda k: min(r[1] for r in rows[k]))
        dmin = min(r[1] for r in rows[link])
        near = [r for r in rows[link] if r[1] <= dmin + 1e-9]
        point = np.mean([r[2] for r in near], axis=0)
        normal = np.mean([r[3] for r in near], axis=0)
        out.append(FingerContact(link, point, normal / np.linalg.norm(normal), dmin, len(near)))
    return out


@dataclasses.dataclass(frozen=True)
class ModeThresholds:
    """How a MuJoCo contact reading becomes a mode (stick / slide+ / slide− / none).

    A finger is ``none`` without an active contact pushing with more than
    ``min_normal_force`` (N).  Otherwise it slides (σ = −sign(slip), or the friction's
    direction at zero slip) when its friction force is on the cone — |F_t| ≥
    (1 − ``cone_margin``) μ F_n in MuJoCo's own contact frame — or when it slips faster
    than ``stick_speed`` (m/s); else it sticks.  Saturation is what sliding *is* in
    Coulomb's law: a speed threshold alone calls a slowly decaying slide a stick
    (measured: the pentagon's contact 1 slides at < 1 mm/s from 0.78 s on, in both
    models, with MuJoCo's cone ratio 1 − 1e-8), while MuJoCo's sticking contacts stay
    well inside the cone (ratio ≤ 0.95 on the built-ins) and creep at µm/s
    (mujoco_model/README.md).  Single-step flicker is left to the comparison's filters.
    """

    stick_speed: float = 1e-3
    min_normal_force: float = 1e-6
    #: MuJoCo's elliptic-cone solve puts a sliding contact's friction on the cone to
    #: ~1e-8 relative (its solver tolerance 1e-8); 1e-4 leaves room for that and for
    #: the pyramidal cone's facets.
    cone_margin: float = 1e-4


@dataclasses.dataclass(frozen=True)
class ContactReading:
    """One finger's contact as MuJoCo solved it.

    Attributes:
        link: 0 upper, 1 lower, None.
        point: (2,) contact point (force-weighted over the finger's active contacts), m.
        normal: (2,) unit normal link → object (MuJoCo's).
        f_l, f_m: force on the object in the paper's (l̂_i, m̂_i) frame, N.
        slip: (v_object − v_link)·l̂_i at the point, m/s.
        normal_speed: the nearest contact's relative velocity along its normal (object
            w.r.t. link; + separating), m/s.
        penetration: max(0, −dist), m.
        dist: signed distance of the closest contact point, m.
        mode: "stick", "slide+", "slide-" or "none".
        cone_violation: max(0, |f_l| − μ f_m), N (the elliptic cone allows none).
        force_at_distance: normal force carried at positive distance, N.
    """

    link: int | None
    point: np.ndarray
    normal: np.ndarray
    f_l: float
    f_m: float
    slip: float
    normal_speed: float
    penetration: float
    dist: float
    mode: str
    cone_violation: float
    force_at_distance: float


def _link_readings(sensordata) -> dict:
    """The contact sensors of every link, (T, finger, link) arrays: ``found``, ``dist``
    (m, inf without contact), ``F`` (2,) the net force on the object in the world frame
    (N) and ``FN`` its part along the nearest contact's normal, ``point`` (2,) their
    force-weighted centroid (NaN without force), ``normal`` (2,) the nearest contact's
    normal, ``v_rel`` (2,) its relative velocity (object w.r.t. link) in the world and
    ``v_normal`` that along its normal (m/s; + separating)."""
    S = np.asarray(sensordata, dtype=float).reshape(-1, 2, 2, SENSOR_BLOCK)
    net, near = S[..., :7], S[..., 7:]
    found = near[..., SENSOR_NEAR["found"]] > 0  # (T, finger, link)
    n = near[..., SENSOR_NEAR["normal"]]
    t1 = near[..., SENSOR_NEAR["tangent"]]
    lv = near[..., SENSOR_NEAR["linvel"]]
    F = net[..., SENSOR_NET["force"]][..., :2]  # world frame, on the object
    # Relative velocity (object w.r.t. link) of the nearest contact, in the world.
    t2 = np.stack(
        [
            n[..., 1] * t1[..., 2] - n[..., 2] * t1[..., 1],
            n[..., 2] * t1[..., 0] - n[..., 0] * t1[..., 2],
        ],
        axis=-1,
    )
    return {
        "found": found,
        "dist": np.where(found, near[..., SENSOR_NEAR["dist"]], np.inf),
        "F": F,
        "FN": np.where(found, (F * n[..., :2]).sum(-1), 0.0),
        "point": np.where(
            (net[..., 0] > 0)[..., None], net[..., SENSOR_NET["pos"]][..., :2], np.nan
        ),
        "normal": n[..., :2],
        "v_rel": lv[..., 0:1] * n[..., :2] + lv[..., 1:2] * t1[..., :2] + lv[..., 2:3] * t2,
        "v_normal": lv[..., 0],
    }


def _finger_link(found, FN, dist) -> np.ndarray:
    """(T, 2) True where the finger's link is the lower one: more normal force wins,
    else the nearer one; a link without contact never."""
    lower = (FN[..., 1] > FN[..., 0]) | ((FN[..., 1] == FN[..., 0]) & (dist[..., 1] < dist[..., 0]))
    return (lower & found[..., 1]) | (~found[..., 0] & found[..., 1])


def _in_link_frame(hand, theta, lower, F, v_rel):
    """``f_l = F·l̂_i``, ``f_m = F·m̂_i`` and ``slip = v_rel·l̂_i`` (T, 2) in the paper's
    frame of each finger's chosen link (``lower``: (T, 2) bool) at θ (T, 2) rad: the
    link angle of eq. (1), its axes by eq. (2) (:func:`analytic.kinematics.link_axes`)."""
    phi = hand.alpha + theta + lower * (hand.beta + hand.epsilon * theta)
    lhat, mhat = (a.swapaxes(0, 1) for a in link_axes(phi.T))  # (T, finger, 2)
    f_l = F[..., 0] * lhat[..., 0] + F[..., 1] * lhat[..., 1]
    f_m = F[..., 0] * mhat[..., 0] + F[..., 1] * mhat[..., 1]
    slip = v_rel[..., 0] * lhat[..., 0] + v_rel[..., 1] * lhat[..., 1]
    return f_l, f_m, slip


def _mode_codes(f_l, f_m, slip, F, normal, has, mu: float, thresholds: ModeThresholds):
    """Mode codes (indices into ``MODE_NAMES``) of :class:`ModeThresholds`."""
    # Cone saturation in MuJoCo's own frame (its normal; the tangent in the plane).
    F_n = (F * normal).sum(-1)
    F_t = np.abs(F[..., 0] * normal[..., 1] - F[..., 1] * normal[..., 0])
    saturated = F_t >= (1.0 - thresholds.cone_margin) * mu * np.maximum(F_n, 0.0)
    sliding = saturated | (np.abs(slip) > thresholds.stick_speed)
    # slip > 0 is slide− (σ = −sign(slip)); at zero slip the friction on the object,
    # which opposes the slip, gives the direction.
    positive = np.where(slip != 0, slip > 0, f_l < 0)
    return np.where(
        ~(has & (f_m > thresholds.min_normal_force)),
        0,
        np.where(sliding, np.where(positive, 2, 3), 1),
    )


def decode_contacts(
    sensordata, theta, system: System, thresholds: ModeThresholds, margin=None, shift=0.0
) -> dict:
    """Per-finger contact readings from the contact sensors, vectorized over steps.

    Args:
        sensordata: (T, 4 · SENSOR_BLOCK) rows of ``mjData.sensordata`` (per link: the
            net-force sensor, then the nearest-contact sensor; mujoco_model.build).
        theta: (T, 2) finger joint angles of the same states, rad (for l̂_i, m̂_i).
        margin: (T, 2, 2) the link geoms' contact margins (finger, upper/lower), m, or
            None (0): MuJoCo's force law acts on the distance minus the margin, so a
            force "at a distance" is one beyond the margin (the kinematic drive's
            margins carry the law's depth), while ``dist`` and ``penetration`` stay
            the bodies' own.
        shift: the radius of the object's vertex spheres, m
            (:func:`mujoco_model.build.vertex_spheres`): their contact points lie that
            far behind the analytic link line, along the normal; the points are moved
            onto it.

    Returns (T, 2) arrays ``link`` (−1 none, 0 upper, 1 lower), ``f_l, f_m`` (net
    force on the object in the link frame, N), ``slip`` (at the nearest contact, m/s),
    ``normal_speed`` (the nearest contact's relative velocity along its normal, object
    w.r.t. link, m/s; + separating),
    ``dist`` (m), ``penetration``, ``mode`` (str), ``cone_violation``,
    ``force_at_distance`` (the net normal force when the nearest point is apart); and
    (T, 2, 2) ``point`` (the force-weighted centroid, or the nearest point),
    ``normal``.  The finger's link is the one carrying more normal force (the nearer
    one when neither pushes).
    """
    r = _link_readings(sensordata)
    # MuJoCo's force law acts on the distance minus the margin: a link's force starts
    # there (the nearer link, a force "at a distance"); the overlap is the bodies'.
    law = r["dist"] if margin is None else r["dist"] - np.asarray(margin, dtype=float)
    lower = _finger_link(r["found"], r["FN"], law)
    has = r["found"].any(-1)

    def pick(a):
        sel = lower.reshape(lower.shape + (1,) * (a.ndim - 3))
        return np.where(sel, a[:, :, 1], a[:, :, 0])

    F, FN, v_rel, d_link, normal, point = (
        pick(r[k]) for k in ("F", "FN", "v_rel", "dist", "normal", "point")
    )
    d_law = pick(law)
    f_l, f_m, slip = _in_link_frame(system.hand, theta, lower, F, v_rel)
    code = _mode_codes(f_l, f_m, slip, F, normal, has, system.mu, thresholds)
    zero = np.zeros_like(f_l)
    finite_d = np.where(np.isfinite(d_link), d_link, 0.0)
    return {
        "link": np.where(has, lower.astype(int), -1),
        "f_l": np.where(has, f_l, zero),
        "f_m": np.where(has, f_m, zero),
        "slip": np.where(has, slip, zero),
        "normal_speed": np.where(has, pick(r["v_normal"]), zero),
        "dist": np.where(has, d_link, np.inf),
        "penetration": np.where(has, np.maximum(0.0, -finite_d), zero),
        "point": np.where(has[..., None], point + shift * normal, np.nan),
        "normal": np.where(has[..., None], normal, np.nan),
        "mode": _MODE_NAMES[code],
        "cone_violation": np.where(has, np.maximum(0.0, np.abs(f_l) - system.mu * f_m), zero),
        "force_at_distance": np.where(has & (np.nan_to_num(d_law) > 0), FN, zero),
    }


#: Contact modes by code (σ = −sign(slip), §IV-A): 0 none, 1 stick, 2 slide−, 3 slide+.
_MODE_NAMES = np.array(MODE_NAMES)


def smooth_modes(modes, window: int = 11) -> np.ndarray:
    """Majority mode over a centred window of ``window`` steps (per finger).

    MuJoCo's contacts flicker within a few steps (a sliding flat face hops, a rigid
    finger rattles the object — mujoco_model/README.md); a single step's mode is not a
    mode change.  Ties keep the step's own mode.  ``modes``: (T,) or (T, k) strings.
    """
    modes = np.asarray(modes)
    if window < 1 or window % 2 == 0:
        raise ValueError(f"window must be an odd number of steps ≥ 1, got {window}")
    codes = np.searchsorted(_MODE_NAMES_SORTED, modes)
    onehot = np.eye(len(_MODE_NAMES_SORTED), dtype=int)[codes]  # (T, ..., 4)
    csum = np.concatenate([np.zeros((1, *onehot.shape[1:]), dtype=int), np.cumsum(onehot, 0)])
    T, h = len(modes), window // 2
    lo = np.clip(np.arange(T) - h, 0, T)
    hi = np.clip(np.arange(T) + h + 1, 0, T)
    counts = csum[hi] - csum[lo]
    best = counts.argmax(-1)
    own = np.take_along_axis(counts, codes[..., None], -1)[..., 0]
    keep = own == counts.max(-1)
    return np.where(keep, modes, _MODE_NAMES_SORTED[best])


_MODE_NAMES_SORTED = np.sort(_MODE_NAMES)
