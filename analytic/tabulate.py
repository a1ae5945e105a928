"""A finished run read through the model: its table of named columns
(:func:`trajectory`, one evaluation per sample, in the sample's mode) and its torques
as a function of time (:func:`recorded_torque`)."""

from __future__ import annotations

import functools
from collections.abc import Callable

import numpy as np

from analytic.contact import VELOCITY
from analytic.geometry import GEOM
from analytic.hybrid import INSTANT, distinct_modes, evaluate, evaluate_batch
from analytic.result import SimResult
from analytic.state import NAMES
from analytic.system import System

_SLIP = VELOCITY.offset["slip"]


def recorded_torque(system: System, result: SimResult) -> Callable[[float], np.ndarray]:
    """τ(t) of a run as a function of time (N m), evaluated from its dense output in
    the mode of the time — to drive a :class:`analytic.control.TorqueDriver` with a
    θ-driven run's torques (the forward-dynamics consistency check)."""

    def tau(t: float) -> np.ndarray:
        return evaluate(system, result.driver, result.mode_at(t), t, result.sol(t)).tau

    return tau


def trajectory(system: System, result: SimResult) -> dict[str, np.ndarray]:
    """The run as named columns (one row per sample), evaluated in each sample's mode.

    Columns: ``t, theta1, theta2, dtheta1, dtheta2, psi, dpsi, cx, cy, vx, vy`` (SI
    units), ``mode1, mode2`` (stick / slide+ / slide-), ``link1, link2`` (upper /
    lower), ``vertex1, vertex2`` (polygon vertex, −1 for smooth shapes), ``edge1,
    edge2`` (the far vertex of a flush edge, −1 for a point contact), ``p1x … p2y``
    (contact points; at a flush edge its centre of pressure), ``d1, d2`` (their
    distance along the link), ``f1l, f1m, f2l, f2m`` (contact forces on the object
    in the link frames), ``slip1, slip2``, ``tau1, tau2``, ``ddtheta1, ddtheta2,
    ddpsi``, and the energy balance ``energy, work, dissipation, impact_loss,
    energy_residual`` (J).
    """
    grouped = distinct_modes(result.modes)  # a run has a handful
    rows = evaluate_batch(system, result.driver, result.modes, result.t, result.y.T, grouped)
    view = functools.partial(INSTANT.view, rows)
    geom = functools.partial(GEOM.view, view("geom"))
    col = {"t": result.t}
    for k, name in enumerate(NAMES):
        col[name] = result.y[k]
    col["cx"], col["cy"] = geom("c").T
    col["vx"], col["vy"] = view("v").T
    # The contact point; at a flush edge its centre of pressure, moved along the link
    # from the reference vertex by d_cop − d (d grows along ±l̂_i).
    p, f, d, cop = geom("p").copy(), view("f_local"), geom("d"), view("cop")
    lhat = geom("rows")[:, :, 2:4]
    for i in (0, 1):
        p[:, i] += ((1 - 2 * i) * (cop[:, i] - d[:, i]))[:, None] * lhat[:, i]
    slip, tau, dd = view("vel")[:, _SLIP : _SLIP + 2], view("tau"), view("ddtheta")
    # The mode columns from each distinct mode once.
    distinct, which = grouped
    for i in (0, 1):
        n = i + 1
        for name, value in (
            (f"mode{n}", lambda m, i=i: m.modes[i].value),
            (f"link{n}", lambda m, i=i: m.hyp.links[i].label),
            (f"vertex{n}", lambda m, i=i: -1 if m.hyp.vertices[i] is None else m.hyp.vertices[i]),
            (f"edge{n}", lambda m, i=i: -1 if m.hyp.edges[i] is None else m.hyp.edges[i]),
        ):
            col[name] = np.array([value(m) for m in distinct])[which]
        col[f"p{n}x"], col[f"p{n}y"] = p[:, i].T
        col[f"d{n}"] = cop[:, i]
        col[f"f{n}l"], col[f"f{n}m"] = f[:, i].T
        col[f"slip{n}"], col[f"tau{n}"], col[f"ddtheta{n}"] = slip[:, i], tau[:, i], dd[:, i]
    col["ddpsi"] = view("ddpsi")[:, 0]
    col.update(_energy_columns(result, view("energy")[:, 0]))
    return col


def _energy_columns(result: SimResult, E: np.ndarray) -> dict[str, np.ndarray]:
    """The energy balance columns of :func:`trajectory` from the energies E (n,), J."""
    loss = result.impact_loss
    return {
        "energy": E,
        "work": result.work,
        "dissipation": result.dissipation,
        "impact_loss": loss,
        "energy_residual": result.work - (E - E[0]) - result.dissipation - loss,
    }
