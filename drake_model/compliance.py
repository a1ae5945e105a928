"""Drake's point contact under a sliding load: the stiffness a task needs (plain
numbers, no pydrake).

SAP solves each step's friction as a convex problem. Its sliding solution "glides":
the contact is pushed apart at a normal velocity of order μ|v_t| per unit of step,
and it stays closed only while the depth the force holds exceeds what one step's glide
takes away — measured (docs/engines.md): a contact holds while

    μ |v_t| δt < f_n / k.

(The measurements behind the rule, and the case that opened: docs/engines.md.)

The choice (:func:`glide_stiffness`): the stiffness at which the worst sliding sample
keeps :data:`GLIDE_SHARE` of that margin, k = GLIDE_SHARE · min(f_n / (μ|v_t|)) / δt,
no stiffer than the default, and no softer than the largest force's depth allows
(:data:`DEPTH_MAX`); where the two bounds cross, the timestep is cut instead.
"""

from __future__ import annotations

import math

#: The share of the glide limit the chosen stiffness keeps: half.
GLIDE_SHARE = 0.5
#: The deepest static depth f/k the choice accepts, m: 10 µm at the largest analytic
#: force (the object sits that much deeper between the fingers than the rigid
#: contact; the c error it gives is that depth along the normals).
DEPTH_MAX = 1e-5


def glide_stiffness(
    f_over_mu_slip: float, f_max: float, timestep: float, k_max: float
) -> tuple[float, float]:
    """(stiffness N/m, timestep s) that hold a sliding contact.

    Args:
        f_over_mu_slip: the smallest f_n / (μ |v_t|) over the task's sliding samples,
            N s/m (inf where nothing slides).
        f_max: the largest normal force, N.
        timestep: the step asked for, s; ``k_max``: the stiffest contact, N/m.
    """
    k = min(k_max, GLIDE_SHARE * f_over_mu_slip / timestep)
    k_min = f_max / DEPTH_MAX
    if k >= k_min or not math.isfinite(f_over_mu_slip):
        return k, timestep
    # Too soft for the deepest force: keep k at the depth bound, shorten the step.
    return k_min, GLIDE_SHARE * f_over_mu_slip / k_min
