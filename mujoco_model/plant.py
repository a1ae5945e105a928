"""The MuJoCo plant: map the paper's state to qpos/qvel and read the contacts back.

State mapping: the finger joints are ``(θ_i, εθ_i)`` and their rates; the object's
joints are ``(c_x, c_y, ψ)`` and ``(v_x, v_y, ψ̇)``.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from mujoco_model.build import JOINTS, LINK_GEOMS


@dataclasses.dataclass(frozen=True)
class Indices:
    """qpos / qvel addresses of the public joints, and geom ids."""

    qpos: dict
    dof: dict
    link_geoms: tuple  # ((f1 upper, f1 lower), (f2 upper, f2 lower)) geom ids
    object_geoms: frozenset

    @classmethod
    def of(cls, model: mujoco.MjModel) -> Indices:
        qpos = {n: int(model.joint(n).qposadr[0]) for n in JOINTS}
        dof = {n: int(model.joint(n).dofadr[0]) for n in JOINTS}
        links = tuple(tuple(model.geom(n).id for n in pair) for pair in LINK_GEOMS)
        obj = frozenset(
            g for g in range(model.ngeom) if (model.geom(g).name or "").startswith("object")
        )
        return cls(qpos, dof, links, obj)


def set_state(model, data, epsilon: float, theta, dtheta, c, psi, v=(0.0, 0.0), dpsi=0.0):
    """Write the paper's state into ``data`` (then call mj_forward for derived data)."""
    ix = Indices.of(model)
    for i, f in enumerate(("f1", "f2")):
        data.qpos[ix.qpos[f"{f}_upper"]] = theta[i]
        data.qpos[ix.qpos[f"{f}_lower"]] = epsilon * theta[i]
        data.qvel[ix.dof[f"{f}_upper"]] = dtheta[i]
        data.qvel[ix.dof[f"{f}_lower"]] = epsilon * dtheta[i]
    for name, q, dq in (
        ("object_x", c[0], v[0]),
        ("object_y", c[1], v[1]),
        ("object_rot", psi, dpsi),
    ):
        data.qpos[ix.qpos[name]] = q
        data.qvel[ix.dof[name]] = dq


@dataclasses.dataclass(frozen=True)
class FingerContact:
    """The contact of one finger as MuJoCo sees it (grouped over its z points).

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


def finger_contacts(model, data) -> list[FingerContact]:
    """Per finger, its closest link–object contact (after mj_forward or mj_step)."""
    ix = Indices.of(model)
    out = []
    for i in (0, 1):
        best = {}
        for c in data.contact[: data.ncon]:
            g1, g2 = int(c.geom1), int(c.geom2)
            for link, gid in enumerate(ix.link_geoms[i]):
                if {g1, g2} & {gid} and {g1, g2} & ix.object_geoms:
                    n = np.array(c.frame[:2])  # geom1 → geom2
                    if g1 != gid:
                        n = -n
                    best.setdefault(link, []).append((float(c.dist), np.array(c.pos[:2]), n))
        if not best:
            out.append(FingerContact(None, np.full(2, np.nan), np.full(2, np.nan), np.inf, 0))
            continue
        link = min(best, key=lambda k: min(d for d, _, _ in best[k]))
        rows = best[link]
        dmin = min(d for d, _, _ in rows)
        near = [r for r in rows if r[0] <= dmin + 1e-9]
        point = np.mean([p for _, p, _ in near], axis=0)
        normal = np.mean([n for _, _, n in near], axis=0)
        out.append(FingerContact(link, point, normal / np.linalg.norm(normal), dmin, len(near)))
    return out
