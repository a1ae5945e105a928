"""Control, paper §VI: the computed-torque PD law (50)."""

from __future__ import annotations

import numpy as np

from analytic.dynamics import HandDynamics


def pd_torque(dyn: HandDynamics, theta, dtheta, theta_d, kp, kv, ddtheta_d=(0.0, 0.0)):
    """τ = 𝓜(θ̈_d − K_v θ̇_e − K_p θ_e) + 𝒞 + 𝒩, eq. (50), N m.

    With θ_e = θ − θ_d and θ̇_d = 0 (the paper's set-point task), substituting into
    (48) leaves the error dynamics (51)/(52): θ̈_e + K_v θ̇_e + K_p θ_e = 0.

    Args:
        dyn: 𝓜, 𝒞, 𝒩 of the current contact mode.
        theta, dtheta: (2,) state, rad and rad/s.
        theta_d: (2,) goal joint parameters, rad.
        kp, kv: scalar gains K_p = k_p I (1/s²) and K_v = k_v I (1/s) (the paper's K_e
            in §VI means K_p, errata E7), or (2, 2) matrices.
        ddtheta_d: (2,) feed-forward acceleration, rad/s².
    """
    th_e = np.asarray(theta, dtype=float) - np.asarray(theta_d, dtype=float)
    th_e_dot = np.asarray(dtheta, dtype=float)
    Kp = np.asarray(kp, dtype=float) * (np.eye(2) if np.ndim(kp) == 0 else 1.0)
    Kv = np.asarray(kv, dtype=float) * (np.eye(2) if np.ndim(kv) == 0 else 1.0)
    return dyn.torque(np.asarray(ddtheta_d, dtype=float) - Kv @ th_e_dot - Kp @ th_e)
