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
from analytic.jit import kernel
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


#: Where a link's readings sit in its block of :data:`SENSOR_BLOCK` sensor numbers (the
#: net-force sensor's, then the nearest contact's): the block's length, the net force's
#: found flag, force and centroid, the nearest contact's found flag, distance, normal,
#: tangent and relative velocity.  The kernels take it as an argument: a constant would
#: be compiled in, and numba's cache checks a kernel against its own file only (an edit
#: of mujoco_model/build.py would leave the cached copy's layout in use).
_NEAR = SENSOR_NET["pos"].stop
_AT = np.array(
    [
        SENSOR_BLOCK,
        SENSOR_NET["found"],
        SENSOR_NET["force"].start,
        SENSOR_NET["pos"].start,
        _NEAR + SENSOR_NEAR["found"],
        _NEAR + SENSOR_NEAR["dist"],
        _NEAR + SENSOR_NEAR["normal"].start,
        _NEAR + SENSOR_NEAR["tangent"].start,
        _NEAR + SENSOR_NEAR["linvel"].start,
    ],
    dtype=np.int64,
)


@kernel
def _choose(S, margin, at, lower, has, FN, law):
    """Each finger's link, from the contact sensors of both its links (a link's net
    force on the object and its nearest contact): more normal force wins, else the
    nearer one by the distance MuJoCo's force law acts on (``dist − margin``); a link
    without contact never.  ``S`` (T, 4 · block) sensor rows, ``margin`` (T, 2, 2) m,
    ``at``: :data:`_AT`.

    Fills (T, 2) arrays: ``lower`` (True: the lower link), ``has`` (a link of the
    finger has a contact), and the chosen link's ``FN`` (the net force along its
    nearest contact's normal, N; 0 without contact) and ``law`` distance (m; inf
    without contact)."""
    nb, found, dist, force, normal = at[0], at[4], at[5], at[2], at[6]
    for t in range(S.shape[0]):
        r = S[t]
        for i in range(2):
            b0, b1 = 2 * i * nb, (2 * i + 1) * nb
            f0, f1 = r[b0 + found] > 0, r[b1 + found] > 0
            # F·n over (x, y), + 0.0 as in a sum: its zero is +0 even of two −0 terms
            n0 = r[b0 + force] * r[b0 + normal] + r[b0 + force + 1] * r[b0 + normal + 1]
            n1 = r[b1 + force] * r[b1 + normal] + r[b1 + force + 1] * r[b1 + normal + 1]
            n0, n1 = (n0 + 0.0 if f0 else 0.0), (n1 + 0.0 if f1 else 0.0)
            d0 = (r[b0 + dist] if f0 else np.inf) - margin[t, i, 0]
            d1 = (r[b1 + dist] if f1 else np.inf) - margin[t, i, 1]
            low = f1 and (not f0 or n1 > n0 or (n1 == n0 and d1 < d0))
            lower[t, i], has[t, i] = low, f0 or f1
            FN[t, i] = n1 if low else n0
            law[t, i] = d1 if low else d0


@kernel
def _link_readings(S, at, lower, has, FN, law, lhat, mhat, prm, R, P, K):
    """The readings of each finger's chosen link (:func:`_choose`: ``lower``, ``has``,
    ``FN``, ``law`` (T, 2)) from its contact sensors: the net force on the object and
    the force-weighted centroid of the link's contacts, the nearest contact's distance,
    normal and relative velocity; in the paper's frame of the link (``lhat``, ``mhat``
    (finger, T, 2): :func:`_link_axes`); ``prm``: μ, the :class:`ModeThresholds`
    (stick speed, min normal force, cone margin) and the shift of the points along the
    normal (m).

    Fills :func:`decode_contacts`' arrays: ``R`` (8, T, 2) f_l, f_m, slip,
    normal_speed, dist, penetration, cone_violation, force_at_distance; ``P`` (2, T, 2,
    2) point, normal; ``K`` (2, T, 2) link, mode code."""
    nb, net, force, pos = at[0], at[1], at[2], at[3]
    dist, normal, tangent, linvel = at[5], at[6], at[7], at[8]
    mu, shift = prm[0], prm[4]
    for t in range(S.shape[0]):
        for i in range(2):
            if not has[t, i]:
                for k in range(8):
                    R[k, t, i] = 0.0
                R[4, t, i] = np.inf
                P[0, t, i, 0], P[0, t, i, 1] = np.nan, np.nan
                P[1, t, i, 0], P[1, t, i, 1] = np.nan, np.nan
                K[0, t, i], K[1, t, i] = -1, 0
                continue
            j = 1 if lower[t, i] else 0
            r = S[t, (2 * i + j) * nb : (2 * i + j + 1) * nb]
            Fx, Fy = r[force], r[force + 1]
            nx, ny, nz = r[normal], r[normal + 1], r[normal + 2]
            t1x, t1y, t1z = r[tangent], r[tangent + 1], r[tangent + 2]
            w0, w1, w2 = r[linvel], r[linvel + 1], r[linvel + 2]
            # The nearest contact's relative velocity (object w.r.t. link) in the world:
            # its frame (normal, tangent, normal × tangent) times its components.
            t2x, t2y = ny * t1z - nz * t1y, nz * t1x - nx * t1z
            vx = w0 * nx + w1 * t1x + w2 * t2x
            vy = w0 * ny + w1 * t1y + w2 * t2y
            lx, ly, mx, my = lhat[i, t, 0], lhat[i, t, 1], mhat[i, t, 0], mhat[i, t, 1]
            fl, fm = Fx * lx + Fy * ly, Fx * mx + Fy * my
            sl = vx * lx + vy * ly
            d = r[dist]
            # penetration max(0, −d) (−d taken as −0 where d is not finite) and the cone
            # violation max(0, |f_l| − μ f_m), as numpy's maximum gives them: the
            # second argument unless 0 is greater (so a −0 or a NaN stays)
            x, c = (-d if np.isfinite(d) else -0.0), abs(fl) - mu * fm
            R[0, t, i], R[1, t, i], R[2, t, i], R[3, t, i] = fl, fm, sl, w0
            R[4, t, i], R[5, t, i] = d, 0.0 if 0.0 > x else x
            R[6, t, i] = 0.0 if 0.0 > c else c
            R[7, t, i] = FN[t, i] if law[t, i] > 0 else 0.0
            found = r[net] > 0
            P[0, t, i, 0] = (r[pos] if found else np.nan) + shift * nx
            P[0, t, i, 1] = (r[pos + 1] if found else np.nan) + shift * ny
            P[1, t, i, 0], P[1, t, i, 1] = nx, ny
            F_n, F_t = Fx * nx + Fy * ny, abs(Fx * ny - Fy * nx)
            K[0, t, i] = j
            K[1, t, i] = _mode_code(fl, fm, sl, F_n, F_t, True, mu, prm[1], prm[2], prm[3])


def _link_axes(hand, theta, lower):
    """l̂_i, m̂_i (finger, T, 2) of each finger's chosen link (``lower``: (T, 2) bool) at
    θ (T, 2) rad: the link angle of eq. (1), its axes by eq. (2)
    (:func:`analytic.kinematics.link_axes`)."""
    phi = hand.alpha + theta + lower * (hand.beta + hand.epsilon * theta)
    return link_axes(phi.T)


def _in_link_frame(hand, theta, lower, F, v_rel):
    """``f_l = F·l̂_i``, ``f_m = F·m̂_i`` and ``slip = v_rel·l̂_i`` (T, 2) in the paper's
    frame of each finger's chosen link (``lower``: (T, 2) bool) at θ (T, 2) rad
    (:func:`_link_axes`)."""
    lhat, mhat = (a.swapaxes(0, 1) for a in _link_axes(hand, theta, lower))  # (T, finger, 2)
    f_l = F[..., 0] * lhat[..., 0] + F[..., 1] * lhat[..., 1]
    f_m = F[..., 0] * mhat[..., 0] + F[..., 1] * mhat[..., 1]
    slip = v_rel[..., 0] * lhat[..., 0] + v_rel[..., 1] * lhat[..., 1]
    return f_l, f_m, slip


@kernel
def _mode_code(f_l, f_m, slip, F_n, F_t, has, mu, stick_speed, min_normal_force, cone_margin):
    """The mode code (an index into ``MODE_NAMES``) of :class:`ModeThresholds`, from the
    reading's f_l, f_m, slip, its force's normal and tangential parts ``F_n``, ``F_t``
    in MuJoCo's own frame (N) and ``has`` (a contact); on floats in
    :func:`_link_readings`, on arrays in :func:`_mode_codes` (``_mode_code.py_func``:
    no branch, so the same source serves both)."""
    saturated = F_t >= (1.0 - cone_margin) * mu * np.maximum(F_n, 0.0)
    sliding = saturated | (np.abs(slip) > stick_speed)
    # slip > 0 is slide− (σ = −sign(slip)); at zero slip the friction on the object,
    # which opposes the slip, gives the direction.
    positive = (slip > 0) | ((slip == 0) & (f_l < 0))
    return (has & (f_m > min_normal_force)) * (1 + sliding * (2 - positive))


def _mode_codes(f_l, f_m, slip, F, normal, has, mu: float, thresholds: ModeThresholds):
    """Mode codes (indices into ``MODE_NAMES``) of :class:`ModeThresholds`, on arrays:
    ``F``, ``normal`` (…, 2) the force on the object and the contact normal in the world
    (the cone's saturation is read in MuJoCo's own frame: its normal, the tangent in the
    plane)."""
    F_n = F[..., 0] * normal[..., 0] + F[..., 1] * normal[..., 1]
    F_t = np.abs(F[..., 0] * normal[..., 1] - F[..., 1] * normal[..., 0])
    th = thresholds
    return _mode_code.py_func(
        f_l, f_m, slip, F_n, F_t, has, mu, th.stick_speed, th.min_normal_force, th.cone_margin
    )


def decode_contacts(
    sensordata, theta, system: System, thresholds: ModeThresholds, margin=None, shift=0.0
) -> dict:
    """Per-finger contact readings from the contact sensors, over steps (compiled:
    :func:`_choose` and :func:`_link_readings`, one pass each).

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
    S = _plain(np.asarray(sensordata, dtype=float).reshape(-1, 4 * SENSOR_BLOCK))
    T = len(S)
    margin = np.zeros((T, 2, 2)) if margin is None else np.asarray(margin, dtype=float)
    if margin.shape != (T, 2, 2):
        margin = np.broadcast_to(margin, (T, 2, 2))
    margin = _plain(margin)
    lower, has = np.empty((T, 2), dtype=bool), np.empty((T, 2), dtype=bool)
    FN, law = np.empty((T, 2)), np.empty((T, 2))
    _choose(S, margin, _AT, lower, has, FN, law)
    lhat, mhat = _link_axes(system.hand, theta, lower)
    th = thresholds
    prm = np.array([system.mu, th.stick_speed, th.min_normal_force, th.cone_margin, shift])
    R, P, K = np.empty((8, T, 2)), np.empty((2, T, 2, 2)), np.empty((2, T, 2), dtype=np.int64)
    _link_readings(S, _AT, lower, has, FN, law, _plain(lhat), _plain(mhat), prm, R, P, K)
    return {
        "link": K[0],
        "f_l": R[0],
        "f_m": R[1],
        "slip": R[2],
        "normal_speed": R[3],
        "dist": R[4],
        "penetration": R[5],
        "point": P[0],
        "normal": P[1],
        "mode": _MODE_NAMES[K[1]],
        "cone_violation": R[6],
        "force_at_distance": R[7],
    }


def _plain(a) -> np.ndarray:
    """``a`` as a C-contiguous, writeable float64 array (a copy only where it is not
    one): the one array type the kernels are compiled for (each other layout, or a
    read-only array, would compile them again)."""
    a = np.ascontiguousarray(a, dtype=float)
    return a if a.flags.writeable else a.copy()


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
