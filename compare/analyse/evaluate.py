"""Evaluate the analytic equations at a scenario's start and goal poses.

The most complete job available before the simulator: inverse kinematics at
(c_0, ψ_0) and (c_d, ψ_d), the contact geometry and its validity, and — at rest at
the start — the contact forces, 𝓜, 𝒞, 𝒩 and the PD torque of (50) under every
contact-mode hypothesis of §V-B, in both model variants.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from analytic import dynamics, ik
from analytic.contact import force_map
from analytic.control import pd_torque
from analytic.errors import TwofingerError
from analytic.geometry import check_validity
from analytic.hybrid import MODE_PAIRS
from compare.run.analytic_run import resolved_parameters
from compare.run.scenario import Scenario


def _pose(system, c, psi):
    sol = ik.solve(system, c, psi)
    g = sol.geometry
    v = check_validity(system, g)
    return sol, {
        "c": list(c),
        "psi": psi,
        "theta": sol.theta,
        "links": [k.label for k in sol.hyp.links],
        "vertices": list(sol.hyp.vertices),
        "p": g.p,
        "d": g.d,
        "r": g.r,
        "l1_dot_m2": g.l1m2,
        "clearance": v.clearance,
        "valid": v.ok,
        "problems": list(v.problems),
    }


def _at_rest(system, sol, theta_d, task):
    g = sol.geometry
    rest = np.zeros(3)
    out = []
    for modes in MODE_PAIRS:  # the hypotheses of §V-B
        fmap = force_map(system, g, rest, modes)
        dyn = dynamics.hand_dynamics(system.hand, system.g, g, fmap, rest[:2])
        tau = pd_torque(dyn, sol.theta, rest[:2], theta_d, task.kp, task.kv)
        ddth = dyn.acceleration(tau)
        fl = fmap.local(g, ddth)
        out.append(
            {
                "modes": [m.value for m in modes],
                "tau_pd": tau,
                "ddtheta": ddth,
                "f_l": fl[:, 0],
                "f_m": fl[:, 1],
                "ddpsi": fmap.e @ ddth + fmap.e1,
                "pushes": bool(np.all(fl[:, 1] > 0)),
                "Mc": dyn.Mc,
                "Cc": dyn.Cc,
                "Nc": dyn.Nc,
            }
        )
    return out


def evaluate(scn: Scenario) -> dict:
    """A JSON-ready summary of the equations at the scenario's start and goal."""
    system, task = scn.system, scn.task
    t0 = time.perf_counter()
    result = {
        "scenario": scn.name,
        "description": scn.description,
        "source": scn.source,
        "status": "ok",
        "message": "",
    }
    result["parameters"] = resolved_parameters(scn)
    try:
        sol0, result["start"] = _pose(system, task.c0, task.psi0)
        sold, result["goal"] = _pose(system, task.cd, task.psid)
        variants = {}
        for variant in ("exact", "paper"):
            sysv = dataclasses.replace(system, variant=variant)
            variants[variant] = _at_rest(sysv, sol0, sold.theta, task)
        result["at_rest_start"] = variants
        pairs = list(zip(variants["exact"], variants["paper"], strict=True))
        for key, unit in (("tau_pd", "N_m"), ("f_m", "N")):  # one unit per number
            result[f"paper_minus_exact_{key}_max_{unit}"] = max(
                float(np.max(np.abs(np.subtract(a[key], b[key])))) for a, b in pairs
            )
    except TwofingerError as err:
        result["status"] = "failed"
        result["message"] = f"{type(err).__name__}: {err}"
    result["timing_s"] = time.perf_counter() - t0
    return result
