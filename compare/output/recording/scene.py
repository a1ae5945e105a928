"""The 2D scenes (``/scene/**``, ``/exaggerated/**``): each model's hand, object with
its orientation mark, contact points, force arrows and path of c at
:data:`FRAME_RATE`, the scale bar and the finger labels, and the exaggerated-error
scene (y flipped for Rerun's y-down 2D views)."""

from __future__ import annotations

import numpy as np
import rerun as rr

from analytic.geometry import rotation
from analytic.kinematics import SIDE, finger_joint, link_frames, palm_joints, view_box
from compare.output import style

FRAME_RATE = 50.0  # Hz, 2D scene
FORCE_SCALE = 0.02  # m of arrow per N of contact force, 2D scene


#: Scene line radii (m): the analytic band under MuJoCo's line, and the object's.
_BAND, _LINE = 0.0024, 0.0007
#: Force arrows' radius, m: thick enough that the heads show at the hand's scale.
ARROW_RADIUS = 0.0008


def _flip(xy) -> np.ndarray:
    xy = np.asarray(xy, dtype=float)
    return np.stack([xy[..., 0], -xy[..., 1]], axis=-1)


def _hand_strips(system, theta) -> list[np.ndarray]:
    hand = system.hand
    o = palm_joints(hand)
    j = finger_joint(hand, theta)
    l_all, _ = link_frames(hand, theta)
    strips = [o]
    for i in (0, 1):
        tip = j[i] + SIDE[i] * hand.contact_lengths[1] * l_all[i, 1]
        strips.append(np.array([o[i], j[i], tip]))
    return [_flip(s) for s in strips]


def _contact_forces(system, cols, k: int) -> np.ndarray:
    """(2, 2) world-frame forces on the object at sample ``k``: f_l l̂ + f_m m̂ in the
    contact link's frame (l̂, m̂ of eq. (2); the components of §IV), NaN where a
    contact has no link."""
    theta = np.array([cols["theta1"][k], cols["theta2"][k]])
    lhat, mhat = link_frames(system.hand, theta)
    f = np.full((2, 2), np.nan)
    for i in (0, 1):
        link = {"upper": 0, "lower": 1}.get(str(cols[f"link{i + 1}"][k]))
        if link is not None:
            fl, fm = cols[f"f{i + 1}l"][k], cols[f"f{i + 1}m"][k]
            f[i] = fl * lhat[i, link] + fm * mhat[i, link]
    return f


def _scale_bar(rec, system) -> None:
    """``/scene/scale``: a 10 mm bar at the lower left of the scene's frame."""
    centre, half = view_box(system.hand)
    start = centre + np.array([-0.9 * half, -0.9 * half])
    bar = np.array([start, start + np.array([0.01, 0.0])])
    rec.log(
        "/scene/scale",
        rr.LineStrips2D([_flip(bar)], colors=[(60, 60, 60)], radii=0.0006, labels=["10 mm"]),
        static=True,
    )


def _scene(rec, scn, runs) -> None:
    system = scn.system
    _scale_bar(rec, system)
    _finger_labels(rec, system)
    outline = system.obj.outline(128)
    mark = system.obj.mark()
    cap = force_cap(system, runs["analytic"])
    for name, cols in runs.items():
        if cols is None:
            continue
        _scene_of(rec, system, name, cols, outline, mark, cap)
    engines = [k for k in runs if k != "analytic"]
    if engines:
        _exaggerated(rec, system, runs["analytic"], engines[0], runs[engines[0]], outline, mark)


#: Force arrows are capped at this many times the analytic run's largest contact force
#: (a rattling engine's 170 N impulse would otherwise draw a line across the hand); a
#: capped arrow is labelled with its force.
FORCE_CAP = 2.0


def force_cap(system, analytic: dict) -> float:
    """The largest force an arrow is drawn at full length, N (:data:`FORCE_CAP`)."""
    f = np.hypot(np.asarray(analytic["f1m"], float), np.asarray(analytic["f1l"], float))
    g = np.hypot(np.asarray(analytic["f2m"], float), np.asarray(analytic["f2l"], float))
    return FORCE_CAP * max(float(np.max(f, initial=0.0)), float(np.max(g, initial=0.0)), 1e-3)


def _finger_labels(rec, system) -> None:
    """``/scene/fingers``: each finger's number at its palm joint (static)."""
    o = palm_joints(system.hand)
    rec.log(
        "/scene/fingers",
        rr.Points2D(_flip(o), radii=0.001, colors=[(60, 60, 60)], labels=["finger 1", "finger 2"]),
        static=True,
    )


def exaggeration(system, analytic: dict, engine: dict) -> float:
    """The exaggerated view's factor k: a power of ten that draws the largest |Δc| as
    at most a quarter of the object's size (1 where the error is already that big)."""
    n = len(engine["t"])
    dc = np.hypot(
        np.asarray(engine["cx"], float) - np.asarray(analytic["cx"], float)[:n],
        np.asarray(engine["cy"], float) - np.asarray(analytic["cy"], float)[:n],
    )
    largest = float(np.nanmax(dc, initial=0.0))
    if not largest > 0:
        return 1.0
    return float(10.0 ** max(0, np.floor(np.log10(0.25 * system.obj.size / largest))))


def _exaggerated(rec, system, analytic: dict, name: str, cols: dict, outline, mark) -> None:
    """``/exaggerated/**``: the analytic object, and the engine's at the analytic pose
    plus k × its error in c and ψ (:func:`exaggeration`), so that a µm difference
    shows at the hand's scale; k is stated in the view's title and here."""
    k_x = exaggeration(system, analytic, cols)
    t = np.asarray(cols["t"], dtype=float)
    step = max(1, round(1.0 / (FRAME_RATE * (t[1] - t[0])))) if len(t) > 1 else 1
    rec.log("/exaggerated/k", rr.TextDocument(f"k = {k_x:g}"), static=True)
    for k in range(0, len(t), step):
        rec.set_time("sim_time", duration=float(t[k]))
        ca = np.array([analytic["cx"][k], analytic["cy"][k]])
        cb = np.array([cols["cx"][k], cols["cy"][k]])
        pa, pb = float(analytic["psi"][k]), float(cols["psi"][k])
        for who, c, psi in (
            ("analytic", ca, pa),
            (name, ca + k_x * (cb - ca), pa + k_x * (pb - pa)),
        ):
            R = rotation(psi)
            pts = outline @ R.T + c
            band = who == "analytic"
            rgb = style.MODEL_COLOURS[who]
            rec.log(
                f"/exaggerated/{who}",
                rr.LineStrips2D(
                    [_flip(np.vstack([pts, pts[:1]])), _flip(np.array([c, c + R @ mark]))],
                    colors=[(*rgb, 110) if band else rgb],
                    radii=0.6 * (_BAND if band else _LINE),
                    draw_order=10.0 if band else 20.0,
                ),
            )


def _scene_of(rec, system, name: str, cols: dict, outline, mark, cap: float = np.inf) -> None:
    """One model's scene frames at :data:`FRAME_RATE`: the hand, the object with its
    orientation mark (a darker shade), the contact points (a flush edge's centre of
    pressure, its edge drawn as a thick segment), the force arrows (capped at ``cap``
    N, a capped one labelled) and the path of c."""
    band = name == "analytic"
    rgb = style.MODEL_COLOURS[name]
    colour = (*rgb, 110) if band else rgb  # the band translucent, the line opaque
    radius, order = (_BAND, 10.0) if band else (_LINE, 20.0)
    t = np.asarray(cols["t"], dtype=float)
    path = _flip(np.stack([cols["cx"], cols["cy"]], axis=1))
    step = max(1, round(1.0 / (FRAME_RATE * (t[1] - t[0])))) if len(t) > 1 else 1
    # Flush edges exist only in the analytic table, and only some runs have one.
    edges = "edge1" in cols and any((np.asarray(cols[f"edge{n}"]) >= 0).any() for n in (1, 2))
    for k in range(0, len(t), step):
        rec.set_time("sim_time", duration=float(t[k]))
        theta = np.array([cols["theta1"][k], cols["theta2"][k]])
        rec.log(
            f"/scene/{name}/hand",
            rr.LineStrips2D(
                _hand_strips(system, theta), colors=[colour], radii=radius, draw_order=order
            ),
        )
        c = np.array([cols["cx"][k], cols["cy"][k]])
        R = rotation(cols["psi"][k])
        pts = outline @ R.T + c
        rec.log(
            f"/scene/{name}/object",
            rr.LineStrips2D(
                [_flip(np.vstack([pts, pts[:1]])), _flip(np.array([c, c + R @ mark]))],
                colors=[colour, style.darker(rgb)],
                radii=[0.6 * radius, 0.6 * radius],
                draw_order=order + 1,
            ),
        )
        p = np.array([[cols["p1x"][k], cols["p1y"][k]], [cols["p2x"][k], cols["p2y"][k]]])
        ok = np.all(np.isfinite(p), axis=1)
        rec.log(
            f"/scene/{name}/contacts",
            rr.Points2D(_flip(p[ok]), colors=[rgb], radii=1.5 * radius, draw_order=order + 2),
        )
        if edges:  # a flush edge: the segment it lies on, p its centre of pressure
            ends = [
                _flip(c + np.array([R @ system.obj.z[int(cols[f"vertex{n}"][k])],
                                    R @ system.obj.z[int(cols[f"edge{n}"][k])]]))
                for n in (1, 2)
                if int(cols[f"edge{n}"][k]) >= 0
            ]  # fmt: skip
            rec.log(
                f"/scene/{name}/edges",
                rr.LineStrips2D(ends, colors=[rgb], radii=2.0 * radius, draw_order=order + 2),
            )
        f = _contact_forces(system, cols, k)
        ok &= np.all(np.isfinite(f), axis=1)
        size = np.linalg.norm(f[ok], axis=1)
        drawn = f[ok] * np.minimum(1.0, cap / np.where(size > 0, size, 1.0))[:, None]
        rec.log(
            f"/scene/{name}/forces",
            rr.Arrows2D(
                origins=_flip(p[ok]),
                vectors=_flip(FORCE_SCALE * drawn),
                colors=[colour],
                radii=ARROW_RADIUS,
                labels=[f"{x:.3g} N (capped)" if x > cap else "" for x in size],
                draw_order=order + 3,
            ),
        )
        rec.log(
            f"/scene/{name}/path",
            rr.LineStrips2D([path[: k + 1]], colors=[colour], radii=0.3 * radius),
        )
