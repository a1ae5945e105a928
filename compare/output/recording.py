"""One Rerun recording per comparison run (the only module that imports rerun).

Entity layout (the y axis is flipped for Rerun's y-down 2D views):

- ``/scene/analytic/**``, ``/scene/mujoco/**``: each model's hand, object outline,
  contact points, contact-force arrows (force on the object, 20 mm per N) and the path
  of c, at 50 frames/s; ``/scene`` overlays both.
- ``/analytic/series/*``, ``/mujoco/series/*``: the compared signals (θ, ψ, c,
  contact forces, slips, τ); ``/diff/*``: their errors as the summary computes them
  (:func:`compare.analyse.comparison.error_series`: MuJoCo − analytic; c and the contact
  points as distances in object sizes, NaN where MuJoCo's contact has no point).
- ``/analytic/modes/contact{1,2}``, ``/mujoco/modes/contact{1,2}``: mode codes
  (0 none, 1 stick, 2 slide−, 3 slide+) as a timeline.
- ``/analytic/residuals/energy_residual`` (J); ``/mujoco/residuals/*``: penetration
  (m), cone violation (N), force at a distance (N) and coupling residual (rad) per
  contact / finger — the physics laws each side should keep.
- ``/events``: every event of either model (and a MuJoCo failure) as a text log.
- ``/info/*``: scenario, resolved parameters, MuJoCo manifest, status (with a failure
  and its time), the divergence summary (static).

A MuJoCo run that diverged mid-way is recorded up to its failure; its errors cover
that span.

Whole series go in with ``send_columns`` (per-step logging is ~1000× slower); the
blueprint is saved in the file, so opening it shows the divergence layout.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from analytic.geometry import rotation
from analytic.kinematics import SIDE, finger_joint, link_frames, palm_joints
from compare import io
from compare.analyse.comparison import error_series
from compare.schema import MODE_CODE

SERIES = ("theta1", "theta2", "psi", "cx", "cy", "f1m", "f2m", "f1l", "f2l", "slip1", "slip2")
FRAME_RATE = 50.0  # Hz, 2D scene
FORCE_SCALE = 0.02  # m of arrow per N of contact force, 2D scene
RESIDUALS = {
    "analytic": ("energy_residual",),
    "mujoco": tuple(
        f"{name}{n}"
        for name in ("penetration", "cone_violation", "force_at_distance", "coupling")
        for n in (1, 2)
    ),
}
COLOURS = {"analytic": (40, 110, 220), "mujoco": (230, 110, 30)}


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


def blueprint() -> rrb.Blueprint:
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                rrb.Spatial2DView(
                    origin="/scene", name="overlay: analytic (blue), MuJoCo (orange)"
                ),
                rrb.Horizontal(
                    rrb.Spatial2DView(origin="/scene/analytic", name="analytic"),
                    rrb.Spatial2DView(origin="/scene/mujoco", name="MuJoCo"),
                ),
            ),
            rrb.Vertical(
                rrb.Tabs(
                    rrb.TimeSeriesView(origin="/diff", name="errors (MuJoCo − analytic)"),
                    rrb.TimeSeriesView(
                        name="physics residuals",
                        contents=["/analytic/residuals/**", "/mujoco/residuals/**"],
                    ),
                ),
                rrb.TimeSeriesView(
                    name="ψ", contents=["/analytic/series/psi", "/mujoco/series/psi"]
                ),
                rrb.TimeSeriesView(
                    name="normal forces",
                    contents=[
                        "/analytic/series/f1m",
                        "/analytic/series/f2m",
                        "/mujoco/series/f1m",
                        "/mujoco/series/f2m",
                    ],
                ),
                rrb.TimeSeriesView(
                    name="contact modes (0 none 1 stick 2 slide− 3 slide+)",
                    contents=["/analytic/modes/**", "/mujoco/modes/**"],
                ),
                rrb.TextLogView(origin="/events", name="events"),
            ),
        ),
        collapse_panels=True,
    )


def write_recording(
    path, scn, mode: str, analytic: dict, mujoco: dict | None, summary: dict
) -> Path:
    """Write the comparison's ``.rrd`` atomically (a temporary file, then a rename)."""
    with io.atomic_path(path) as tmp:
        rec = rr.RecordingStream("twofinger", recording_id=f"{scn.name}-{mode}")
        rec.save(tmp, default_blueprint=blueprint())
        _write(rec, scn, mode, analytic, mujoco, summary)
        rec.flush()
        rec.disconnect()
    return Path(path)


def _write(rec, scn, mode, analytic, mujoco, summary) -> None:
    """Log the info documents, both runs' series, their errors, the events and the scene."""
    _info(rec, scn, mode, mujoco, summary)
    runs = {"analytic": analytic, "mujoco": mujoco}
    for name, cols in runs.items():
        if cols is not None:
            _series(rec, name, cols)
    if mujoco is not None:
        _errors(rec, scn, analytic, mujoco)
    _events(rec, summary)
    _scene(rec, scn, runs)


def _json(obj) -> str:
    """``obj`` as indented JSON text."""
    return json.dumps(io.to_jsonable(obj), indent=2)


def _info(rec, scn, mode, mujoco, summary) -> None:
    """The static ``/info/*`` documents."""
    text = _json(summary.get("parameters", {}))
    rec.log(
        "/info/scenario", rr.TextDocument(f"{scn.name} ({mode}): {scn.description}"), static=True
    )
    rec.log("/info/parameters", rr.TextDocument(text, media_type="text/markdown"), static=True)
    if mujoco is not None:
        man = _json(summary["mujoco"]["manifest"])
        rec.log("/info/mujoco_manifest", rr.TextDocument(man), static=True)
    rec.log("/info/status", rr.TextDocument(_json(summary["status"])), static=True)
    if "run_id" in summary:  # the id every file of the run's output set carries
        rec.log("/info/run_id", rr.TextDocument(summary["run_id"]), static=True)
    if "divergence" in summary:
        div = {k: summary.get(k) for k in ("divergence", "goal", "residuals", "local_error")}
        rec.log("/info/divergence", rr.TextDocument(_json(div)), static=True)


def _times(t) -> list:
    """The ``sim_time`` index of whole series."""
    return [rr.TimeColumn("sim_time", duration=np.asarray(t, dtype=float))]


def _scalars(rec, entity: str, times: list, values) -> None:
    """A whole series of scalars at ``entity``."""
    rec.send_columns(entity, indexes=times, columns=rr.Scalars.columns(scalars=values))


def _series(rec, name: str, cols: dict) -> None:
    """One run's signals, τ, physics residuals and contact-mode codes."""
    times = _times(cols["t"])
    for sig in SERIES:
        _scalars(rec, f"/{name}/series/{sig}", times, np.asarray(cols[sig], float))
    for sig in ("tau1", "tau2", *RESIDUALS[name]):
        if sig in cols:
            kind = "residuals" if sig in RESIDUALS[name] else "series"
            _scalars(rec, f"/{name}/{kind}/{sig}", times, np.asarray(cols[sig], float))
    for n in (1, 2):
        codes = np.array([MODE_CODE[str(m)] for m in cols[f"mode{n}"]], dtype=float)
        _scalars(rec, f"/{name}/modes/contact{n}", times, codes)
    rec.log(f"/{name}/series", rr.SeriesLines(colors=[COLOURS[name]]), static=True)


def _errors(rec, scn, analytic: dict, mujoco: dict) -> None:
    """``/diff/*``: MuJoCo − analytic over MuJoCo's span (a failed MuJoCo run is shorter)."""
    n = len(mujoco["t"])
    a = {k: np.asarray(v)[:n] for k, v in analytic.items()}
    times = _times(mujoco["t"])
    for sig, err in error_series(a, mujoco, scn.system.obj.size).items():
        _scalars(rec, f"/diff/{sig}", times, err)


def _events(rec, summary: dict) -> None:
    """``/events``: every event of either model, and a MuJoCo failure, as a text log."""
    events = summary.get("divergence", {}).get("events", summary["analytic"]["events"])
    failed_at = summary["status"].get("mujoco_failed_at")
    if failed_at is not None and not any(e["kind"] == "mujoco-failure" for e in events):
        events = [*events, {"t": failed_at, "kind": "mujoco-failure", "source": "mujoco"}]
    for e in events:
        rec.set_time("sim_time", duration=float(e["t"]))
        who = e.get("source", "analytic")
        c = e.get("contact")
        rec.log("/events", rr.TextLog(f"[{who}] {e['kind']}" + (f" contact {c}" if c else "")))


def _scene(rec, scn, runs) -> None:
    system = scn.system
    outline = system.obj.outline(128)
    for name, cols in runs.items():
        if cols is None:
            continue
        colour = COLOURS[name]
        t = np.asarray(cols["t"], dtype=float)
        path = _flip(np.stack([cols["cx"], cols["cy"]], axis=1))
        step = max(1, round(1.0 / (FRAME_RATE * (t[1] - t[0])))) if len(t) > 1 else 1
        for k in range(0, len(t), step):
            rec.set_time("sim_time", duration=float(t[k]))
            theta = np.array([cols["theta1"][k], cols["theta2"][k]])
            rec.log(
                f"/scene/{name}/hand",
                rr.LineStrips2D(_hand_strips(system, theta), colors=[colour], radii=0.0008),
            )
            c = np.array([cols["cx"][k], cols["cy"][k]])
            pts = outline @ rotation(cols["psi"][k]).T + c
            rec.log(
                f"/scene/{name}/object",
                rr.LineStrips2D([_flip(np.vstack([pts, pts[:1]]))], colors=[colour], radii=0.0004),
            )
            p = np.array([[cols["p1x"][k], cols["p1y"][k]], [cols["p2x"][k], cols["p2y"][k]]])
            ok = np.all(np.isfinite(p), axis=1)
            rec.log(
                f"/scene/{name}/contacts", rr.Points2D(_flip(p[ok]), colors=[colour], radii=0.0012)
            )
            f = _contact_forces(system, cols, k)
            ok &= np.all(np.isfinite(f), axis=1)
            rec.log(
                f"/scene/{name}/forces",
                rr.Arrows2D(
                    origins=_flip(p[ok]), vectors=_flip(FORCE_SCALE * f[ok]), colors=[colour]
                ),
            )
            rec.log(
                f"/scene/{name}/path",
                rr.LineStrips2D([path[: k + 1]], colors=[colour], radii=0.0002),
            )
