"""Control, paper §VI: the computed-torque PD law (50), and the drivers of a run.

The law is written once, :func:`pd_acceleration`; it serves

- :class:`PDDriver` — the θ-driven run of §VII (:func:`analytic.simulate.simulate`):
  θ follows the error dynamics (51)/(52) and τ is (50) in the current hybrid mode;
- :func:`pd_torque` — (50) for given 𝓜, 𝒞, 𝒩 (with an optional feed-forward θ̈_d);
- :func:`pd_instant_torque` — (50) at a state in a hybrid mode, the torque a closed
  loop applies (the same τ as the θ-driven run at that state).

:class:`TorqueDriver` drives a run by given torques τ(t) instead: the forward dynamics
of (48), the check that the computed torques reproduce θ(t).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from analytic.dynamics import HandDynamics
from analytic.hybrid import DRIVER_SIZE, PD, TORQUE, Driver, HybridMode, evaluate
from analytic.state import DTHETA, THETA
from analytic.system import System


def gain_matrix(k) -> np.ndarray:
    """K = k I for a scalar gain k, else the (2, 2) matrix k itself."""
    return np.asarray(k, dtype=float) * (np.eye(2) if np.ndim(k) == 0 else 1.0)


def pd_acceleration(theta, dtheta, theta_d, Kp, Kv, ddtheta_d=None):
    """θ̈ = θ̈_d − K_v θ̇_e − K_p θ_e, the bracket of eq. (50), rad/s².

    With θ_e = θ − θ_d and θ̇_d = 0 (the paper's set-point task), θ̇_e = θ̇ and this is
    the error dynamics (51)/(52): θ̈_e + K_v θ̇_e + K_p θ_e = 0.  Arrays of states as
    columns (2, n) work too.  ``ddtheta_d`` None means no feed-forward term at all
    (not a zero one added).
    """
    damping = -Kv @ dtheta if ddtheta_d is None else ddtheta_d - Kv @ dtheta
    return damping - Kp @ (theta - theta_d)


class PDDriver(Driver):
    """θ̈ from the error dynamics (51)/(52); τ by the PD law (50) of the current mode."""

    def __init__(self, theta_d, kp, kv):
        self._theta_d = np.asarray(theta_d, dtype=float)
        self._Kp, self._Kv = gain_matrix(kp), gain_matrix(kv)
        for a in (self._theta_d, self._Kp, self._Kv):
            a.setflags(write=False)
        self._compiled = np.concatenate([[PD], self._theta_d, self._Kp.ravel(), self._Kv.ravel()])

    # Read-only: the compiled law is packed once, at construction.
    theta_d = property(lambda self: self._theta_d, doc="θ_d (2,), rad")
    Kp = property(lambda self: self._Kp, doc="K_p (2, 2), 1/s²")
    Kv = property(lambda self: self._Kv, doc="K_v (2, 2), 1/s")

    def compiled(self, t, y):
        """The law's parameters for the compiled evaluation (which writes (51)/(52) and
        (50) out on floats); None for a subclass that changes the law."""
        if type(self).accelerations is not PDDriver.accelerations or (
            type(self).torques is not Driver.torques
        ):
            return None
        return self._compiled

    def law(self):
        """The packed law: θ_d, K_p and K_v do not change over a run."""
        return self.compiled(0.0, None)

    def accelerations(self, t, y, dyn):
        """θ̈ of (51)/(52); ``y`` is one state (6,) or states as columns (6, n)."""
        y = np.asarray(y)
        theta_d = self.theta_d.reshape((2,) + (1,) * (y.ndim - 1))
        return pd_acceleration(y[THETA], y[DTHETA], theta_d, self.Kp, self.Kv)


class TorqueDriver(Driver):
    """Given joint torques τ(t) (N m): the forward dynamics of (48)."""

    def __init__(self, tau: Callable[[float], np.ndarray]):
        self.tau = tau

    def accelerations(self, t, y, dyn: HandDynamics):
        return dyn.acceleration(self.tau(t))

    def torques(self, t, y, dyn, ddtheta):
        return np.asarray(self.tau(t), dtype=float)

    def compiled(self, t, y):
        cls = type(self)
        if cls.accelerations is not TorqueDriver.accelerations or (
            cls.torques is not TorqueDriver.torques
        ):
            return None
        drv = np.zeros(DRIVER_SIZE)
        drv[0], drv[1:3] = TORQUE, self.torques(t, y, None, None)
        return drv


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
    ddtheta = pd_acceleration(
        np.asarray(theta, dtype=float),
        np.asarray(dtheta, dtype=float),
        np.asarray(theta_d, dtype=float),
        gain_matrix(kp),
        gain_matrix(kv),
        np.asarray(ddtheta_d, dtype=float),
    )
    return dyn.torque(ddtheta)


def pd_instant_torque(system: System, driver: PDDriver, mode: HybridMode, t, y) -> np.ndarray:
    """τ of (50) at the state ``y`` (6,) at time t in ``mode``, N m: the torque of the
    θ-driven run there (𝓜, 𝒞, 𝒩 of the mode at y, θ̈ of (51)/(52))."""
    return evaluate(system, driver, mode, t, y).tau
