"""MuJoCo's contact compliance on the kinematic drive's pads, in closed form.

Each step the pad starts at rest on its link; MuJoCo's contact solve then accelerates
it away from the object with the contact force, ``a_pad = f_n/m_p``.  For a contact
whose force lies inside the cone, MuJoCo's constraint row gives (Computation chapter,
"Parameters": ``a = a_ref − R f`` with ``a_ref = −b v − k r``, ``R = (1 − d)/d Â``)
a separating acceleration ``f_n/m_p = k·δ − R f_n`` at penetration δ and zero normal
velocity, with ``b = 2/(d_max t_c)``, ``k = d/(d_max² t_c² ζ²)`` (solref (t_c, ζ),
solimp d).  The pad dominates ``Â`` (``Â ≈ 1/m_p``), so ``δ = f_n t_c² ζ² d_max²/(d
m_p)``.  A sliding contact sits on the cone: the cone's multiplier λ enters the friction
row as the tangential acceleration that keeps the slip, ``λ ≈ b |v_t|``, and the
normal row as ``+μλ`` (the "glide" of MuJoCo's convex contact: sliding comes with
separation); it takes ``μ b |v_t|/k = 2 μ |v_t| t_c ζ² d_max/d`` off the penetration.

Together (:func:`pad_penetration`):

    δ = (f_n t_c d_max / m_p − 2 μ |v_t|) · t_c d_max ζ² / d.

Checked against MuJoCo's own penetration (tests/test_mujoco_model/test_compliance.py):
on paper-disk at the defaults the law predicts every sample to 3e-8 m of 4.5e-6 m
(the pad's weight, ~0.5 % of f_n/m_p, is left out).

Two uses:

- **Compensation.** The kinematic drive knows the analytic normal force and slip of
  every step in advance, so each pad's rest position can be set back by the δ
  MuJoCo's contact needs for that force (``MujocoSettings.pad_rest = "compensated"``):
  the object then sits where the rigid analytic contact puts it, instead of
  ``≈ 3 δ`` deeper between the fingers.  The force itself stays MuJoCo's.
- **Mobility.** δ must stay positive for the contact to carry force at all: a
  sliding contact holds only while ``m_p < f_n t_c d_max/(2 μ |v_t|)``
  (:func:`pad_mass_limit`).  Above it MuJoCo's glide opens the contact — the measured
  loss of force of a heavy pad (paper-disk: 7 % of the samples without force at 5 g
  and t_c = 5e-5 s).
"""

from __future__ import annotations

import numpy as np

from mujoco_model.settings import MujocoSettings


def _impedance(s: MujocoSettings) -> tuple[float, float]:
    """(t_c d_max, t_c d_max ζ²/d): the contact's solref (t_c, ζ) and solimp as the law
    uses them, d at zero depth.

    solimp's d rises from d_min at zero depth towards d_max over its width (1 mm by
    default); the pads' depths are µm, where d is d_min to 1e-3 relative."""
    tc, zeta = s.solref_contact
    dmin, dmax = s.solimp_contact[:2]
    return tc * dmax, tc * dmax * zeta**2 / dmin


def pad_penetration(s: MujocoSettings, f_n, slip, mu: float) -> np.ndarray:
    """MuJoCo's penetration (m) of a contact carrying the normal force ``f_n`` (N) while
    slipping at ``slip`` (m/s) on a pad of ``s.pad_mass``; arrays broadcast.  May be
    negative: no depth carries that force (the pad cannot follow the glide)."""
    inner, outer = _impedance(s)
    f_n, slip = np.asarray(f_n, dtype=float), np.abs(np.asarray(slip, dtype=float))
    return (f_n * inner / s.pad_mass - 2.0 * mu * slip) * outer


def pad_mass_limit(s: MujocoSettings, f_n, slip, mu: float) -> np.ndarray:
    """The heaviest pad (kg) with which a contact of normal force ``f_n`` sliding at
    ``slip`` keeps its force (where the penetration of :func:`pad_penetration` is
    zero); infinite where it does not slide."""
    inner, _ = _impedance(s)
    slip = np.abs(np.asarray(slip, dtype=float))
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(slip > 0, np.asarray(f_n, dtype=float) * inner / (2.0 * mu * slip), np.inf)
