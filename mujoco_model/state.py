"""The paper's state in MuJoCo's joints: their addresses, the state written, and read back.

The finger joints are ``(θ_i, εθ_i)`` and their rates; the object's joints are
``(c_x, c_y, ψ)`` and ``(v_x, v_y, ψ̇)``.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from mujoco_model.build import JOINTS, LINK_GEOMS, PAD_JOINTS, VERTEX_GEOM


@dataclasses.dataclass(frozen=True)
class Indices:
    """qpos / qvel addresses of the public joints, and geom ids."""

    qpos: dict
    dof: dict
    link_geoms: tuple  # ((f1 upper, f1 lower), (f2 upper, f2 lower)) geom ids
    object_geoms: frozenset
    vertex_geoms: frozenset  # the object's vertex spheres (a polygon's), or none
    link_bodies: tuple  # ((f1 upper, f1 lower), (f2 upper, f2 lower)) body ids
    object_body: int
    pad_qpos: np.ndarray  # (4,) qpos of the pad slides (f1 upper … f2 lower), or (0,)
    pad_dof: np.ndarray

    @classmethod
    def of(cls, model: mujoco.MjModel) -> Indices:
        qpos = {n: int(model.joint(n).qposadr[0]) for n in JOINTS}
        dof = {n: int(model.joint(n).dofadr[0]) for n in JOINTS}
        links = tuple(tuple(model.geom(n).id for n in pair) for pair in LINK_GEOMS)
        bodies = tuple(tuple(int(model.geom_bodyid[g]) for g in pair) for pair in links)
        obj = frozenset(
            g for g in range(model.ngeom) if (model.geom(g).name or "").startswith("object")
        )
        vertex = frozenset(g for g in obj if model.geom(g).name.startswith(VERTEX_GEOM))
        names = [
            n for n in PAD_JOINTS if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n) >= 0
        ]
        pad_q = np.array([int(model.joint(n).qposadr[0]) for n in names], dtype=int)
        pad_v = np.array([int(model.joint(n).dofadr[0]) for n in names], dtype=int)
        body = int(model.body("object").id)
        return cls(qpos, dof, links, obj, vertex, bodies, body, pad_q, pad_v)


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


def start_qpos(model, epsilon: float, theta, c, psi: float) -> np.ndarray:
    """qpos of the paper's pose (θ, c, ψ) at rest, e.g. for a ``start`` keyframe."""
    data = mujoco.MjData(model)
    set_state(model, data, epsilon, theta, (0.0, 0.0), c, psi)
    return data.qpos.copy()


@dataclasses.dataclass(frozen=True)
class PlantState:
    """The paper's state read from MuJoCo, plus the coupling residuals."""

    t: float
    theta: np.ndarray  # (2,) upper joint angles, rad
    dtheta: np.ndarray  # (2,) rad/s
    c: np.ndarray  # (2,) m
    v: np.ndarray  # (2,) m/s
    psi: float
    dpsi: float
    coupling: np.ndarray  # (2,) q_lower − ε q_upper, rad
