"""The state vector of the hybrid system, by name.

The continuous state is ``y = (θ_1, θ_2, θ̇_1, θ̇_2, ψ, ψ̇)``:

=====  =========  ==========================================  =======
index  name       meaning                                     unit
=====  =========  ==========================================  =======
0, 1   θ          joint parameters of F_1, F_2 (eq. (1))      rad
2, 3   θ̇          their rates                                 rad/s
4      ψ          object orientation                          rad
5      ψ̇          its rate                                    rad/s
=====  =========  ==========================================  =======

The configuration ζ = (θ_1, θ_2, ψ) of eq. (7) is ``y[ZETA]`` and its rate ζ̇ is
``y[DZETA]``.  The index sets work on one state (6,) and on states as columns (6, n).
``THETA`` and ``DTHETA`` are slices (views); ``ZETA`` and ``DZETA`` pick rows (copies).

A run (:func:`analytic.simulate.simulate`) integrates the state augmented by two energy
integrals, ``(y, W, D)`` (8,): the actuator work ``W = ∫ τ·θ̇ dt`` and the friction
dissipation ``D = ∫ −Σ f_il slip_i dt``, both in J.
"""

from __future__ import annotations

import numpy as np


def _rows(*k: int) -> np.ndarray:
    idx = np.array(k)
    idx.setflags(write=False)
    return idx


THETA = slice(0, 2)  #: θ = (θ_1, θ_2), rad
DTHETA = slice(2, 4)  #: θ̇, rad/s
PSI = 4  #: ψ, rad
DPSI = 5  #: ψ̇, rad/s
ZETA = _rows(0, 1, 4)  #: ζ = (θ_1, θ_2, ψ)
DZETA = _rows(2, 3, 5)  #: ζ̇ = (θ̇_1, θ̇_2, ψ̇)

#: Column names of the state in :func:`analytic.tabulate.trajectory`.
NAMES = ("theta1", "theta2", "dtheta1", "dtheta2", "psi", "dpsi")

STATE = slice(0, 6)  #: y within the augmented state (y, W, D)
WORK = 6  #: W within the augmented state, J
DISSIPATION = 7  #: D within the augmented state, J
INTEGRALS = slice(6, 8)  #: (W, D) within the augmented state


def pack(theta, dtheta, psi: float, dpsi: float) -> np.ndarray:
    """The state y (6,) from θ (2,) rad, θ̇ (2,) rad/s, ψ rad and ψ̇ rad/s."""
    y = np.empty(6)
    y[THETA], y[DTHETA], y[PSI], y[DPSI] = theta, dtheta, psi, dpsi
    return y
