"""The manifest of a compiled MuJoCo model: every option and contact parameter in effect."""

from __future__ import annotations

import dataclasses

import mujoco

from mujoco_model.build import JOINTS
from mujoco_model.settings import MujocoSettings


def _contact_geoms(model: mujoco.MjModel) -> dict:
    """Contact parameters of every named geom that collides."""
    geoms = {}
    for g in range(model.ngeom):
        name = model.geom(g).name
        if not name or model.geom_contype[g] == model.geom_conaffinity[g] == 0:
            continue
        geoms[name] = {
            "type": mujoco.mjtGeom(int(model.geom_type[g])).name,
            "friction": model.geom_friction[g].tolist(),
            "solref": model.geom_solref[g].tolist(),
            "solimp": model.geom_solimp[g].tolist(),
            "margin": float(model.geom_margin[g]),
            "gap": float(model.geom_gap[g]),
            "condim": int(model.geom_condim[g]),
            "contype": int(model.geom_contype[g]),
            "conaffinity": int(model.geom_conaffinity[g]),
        }
    return geoms


def _options(opt) -> dict:
    """The solver options of ``model.opt``."""
    return {
        "timestep": opt.timestep,
        "integrator": mujoco.mjtIntegrator(opt.integrator).name,
        "cone": mujoco.mjtCone(opt.cone).name,
        "solver": mujoco.mjtSolver(opt.solver).name,
        "impratio": opt.impratio,
        "iterations": opt.iterations,
        "tolerance": opt.tolerance,
        "noslip_iterations": opt.noslip_iterations,
        "noslip_tolerance": opt.noslip_tolerance,
        "ccd_tolerance": opt.ccd_tolerance,
        "ccd_iterations": opt.ccd_iterations,
        "gravity": opt.gravity.tolist(),
        "disableflags": int(opt.disableflags),
        "enableflags": int(opt.enableflags),
    }


def manifest(model: mujoco.MjModel, settings: MujocoSettings) -> dict:
    """Options, per-geom contact parameters, equalities and versions of a compiled model."""
    eqs = {
        model.eq(k).name: {
            "polycoef": model.eq_data[k][:5].tolist(),
            "solref": model.eq_solref[k].tolist(),
            "solimp": model.eq_solimp[k].tolist(),
        }
        for k in range(model.neq)
    }
    return {
        "mujoco_version": mujoco.__version__,
        "settings": dataclasses.asdict(settings),
        "option": _options(model.opt),
        "geoms": _contact_geoms(model),
        "equalities": eqs,
        **{
            key: {n: float(getattr(model, key)[model.joint(n).dofadr[0]]) for n in JOINTS[:4]}
            for key in ("dof_armature", "dof_frictionloss", "dof_damping")
        },
    }
