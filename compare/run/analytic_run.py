"""Runs of a scenario through a model, with everything needed to reproduce them."""

from __future__ import annotations

import dataclasses
import time

from analytic.params import describe
from analytic.planning import run_task
from analytic.result import SimResult
from analytic.simulate import SimOptions
from analytic.tabulate import trajectory
from compare import io
from compare.run.scenario import Scenario


@dataclasses.dataclass
class AnalyticRun:
    """A θ-driven analytic run of a scenario (paper §VII) and its table."""

    scenario: Scenario
    result: SimResult
    columns: dict
    metadata: dict
    wall_time: float


def resolved_parameters(scn: Scenario) -> dict:
    """The scenario's fully resolved parameters, with units, ranges and sources."""
    s = scn.system

    def q(value, unit: str) -> dict:
        return {"value": value, "unit": unit}

    return {
        "hand": describe(s.hand),
        "hand_resolved": {
            "theta_range": q(s.hand.theta_range, "rad"),
            "contact_lengths": q(s.hand.contact_lengths, "m"),
        },
        "object": {"type": type(s.obj).__name__, **describe(s.obj)},
        "object_resolved": {
            "m": q(s.obj.m, "kg"),
            "rho": q(s.obj.rho, "kg m^2"),
            "area": q(s.obj.area, "m^2"),
        },
        "mu": describe(s)["mu"],
        "gravity": q(s.gravity, "m/s^2"),
        "variant": s.variant,
        "task": describe(scn.task),
        "perturb": describe(scn.perturb),  # the MuJoCo side's alone
    }


def event_records(result: SimResult) -> list[dict]:
    return [
        {
            "t": e.t,
            "kind": e.kind,
            "contact": None if e.contact is None else e.contact + 1,
            "guard": e.guard,
            "before": e.before,
            "after": e.after,
            "message": e.message,
            "info": e.info,
        }
        for e in result.events
    ]


def first_change(a_events: list, t_end: float) -> float:
    """Time of the analytic run's first event (its run's end when there is none)."""
    return min([float(e["t"]) for e in a_events] + [float(t_end)])


def run_analytic(scn: Scenario, options: SimOptions | None = None) -> AnalyticRun:
    """Plan (IK at start and goal), run the θ-driven simulation, tabulate it.

    Raises:
        InverseKinematicsError, InitialModeError, ContactValidityError: an infeasible
            start, before any simulation.
    """
    t0 = time.perf_counter()
    plan, result = run_task(scn.system, scn.task, options)
    wall = time.perf_counter() - t0
    columns = trajectory(scn.system, result)
    metadata = {
        "twofinger.scenario": {
            "name": scn.name,
            "source": scn.source,
            "description": scn.description,
        },
        "twofinger.model": "analytic",
        "twofinger.variant": scn.system.variant,
        "twofinger.parameters": resolved_parameters(scn),
        "twofinger.plan": {
            "theta0": plan.start.theta,
            "theta_d": plan.goal.theta,
            "links0": [k.label for k in plan.start.hyp.links],
            "vertices0": list(plan.start.hyp.vertices),
        },
        "twofinger.status": {
            "status": result.status,
            "message": result.message,
            "nfev": result.nfev,
        },
        "twofinger.events": event_records(result),
        "twofinger.initial_modes": [v.text() for v in result.initial_verdicts],
        "twofinger.options": dataclasses.asdict(result.options),
        "twofinger.versions": io.versions(),
    }
    return AnalyticRun(scn, result, columns, metadata, wall)
