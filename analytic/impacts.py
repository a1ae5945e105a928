"""The impact of a vertex change (paper §IV-C): the object's ψ̇ after it, its impulses
and the energy it loses.

The hand is taken to be much heavier than the object, so only ψ̇ jumps.  The rule is
the variant's for a pivot onto a new vertex (``paper``: §IV-C as printed; ``exact``: a
frictionless plastic impact) and a frictionless plastic one for an edge landing flush;
when a contact sticks after it, rolling (29) fixes ψ̇⁺ (the exact variant reports the
impulses that give it).  Which outcome a vertex change takes is chosen in :mod:`analytic.resets`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from analytic import geometry as gm
from analytic import tolerances as tol
from analytic.contact import Mode
from analytic.geometry import Geometry, contact_geometry, object_velocity
from analytic.hybrid import HybridMode, edge_length_k
from analytic.state import DPSI, DZETA, ZETA
from analytic.system import System


def object_energy(system: System, geom: Geometry, dzeta) -> float:
    """Kinetic + potential energy of the object, J (:func:`geometry.object_energy_k`)."""
    return gm.object_energy_k(system.packed, geom.buf, np.asarray(dzeta, dtype=float))


class Impact(NamedTuple):
    """A vertex change's impact, before the contact modes after it are chosen."""

    geom: Geometry  # after the vertex change
    v_minus: np.ndarray  # (2,) object velocity before, m/s
    dzeta: np.ndarray  # (3,) ζ̇ before
    e_minus: float  # object energy before, J
    y: np.ndarray  # (6,) the state after, ψ̇⁺ by the impact's rule
    info: dict  # rule, impulses (exact variant, flush edges), energy_lost, psi_dot
    problems: tuple[str, ...]  # why the outcome is inconsistent (an end would pull)


def impact(system, mode: HybridMode, new: HybridMode, i: int, y) -> Impact:
    """The impact (see :func:`analytic.resets._reset_vertex`) at contact i from ``mode``
    to ``new``: onto a flush edge of ``new`` by :func:`_impact_flush`, else by the
    variant's rule."""
    zeta, dzeta = y[ZETA], y[DZETA]
    g_old = contact_geometry(system, zeta, mode.hyp)
    g_new = contact_geometry(system, zeta, new.hyp)
    v_minus = object_velocity(g_old, dzeta)
    flush = [k for k in (0, 1) if new.hyp.edges[k] is not None]
    problems = ()
    if flush:
        psid_plus, info, problems = _impact_flush(system, g_new, v_minus, dzeta, flush[0])
    else:
        rule = _impact_paper if system.variant == "paper" else _impact_plastic
        psid_plus, info = rule(system, g_new, v_minus, dzeta, i)
    y_new = y.copy()
    y_new[DPSI] = psid_plus
    e_minus = object_energy(system, g_old, dzeta)
    e_plus = object_energy(system, g_new, y_new[DZETA])
    info["energy_lost"] = e_minus - e_plus
    info["psi_dot"] = (float(dzeta[2]), float(psid_plus))
    return Impact(g_new, v_minus, dzeta, e_minus, y_new, info, problems)


def _impact_flush(system, g_new: Geometry, v_minus, dzeta, k: int) -> tuple[float, dict, tuple]:
    """ψ̇⁺ and the impulses of a frictionless plastic impact that leaves contact k's
    edge flush (both variants: the paper has no edge).  The edge locks ψ̇⁺ = ±η_k θ̇_k;
    the normal impulses λ_q m̂_q at the contacts' reference points take the object to
    v⁺ = ∂c/∂ζ ζ̇⁺ (Newton, a 2×2 solve), and the edge's first impulse moment υ_k
    along the link closes Euler: ρ Δψ̇ = Σ (p_q − c) × λ_q m̂_q + κ_k υ_k.  The ends'
    impulses (λ_k − υ_k/ℓ_k, υ_k/ℓ_k), ℓ_k the edge's signed length along the link,
    must both push."""
    m, rho = system.obj.m, system.obj.rho
    fr, arms, hyp = g_new.fr, g_new.gamma_w, g_new.hyp
    psid_plus = (1.0 - 2.0 * k) * fr.eta[k] * dzeta[k]
    dz_plus = np.array([dzeta[0], dzeta[1], psid_plus])
    dv = object_velocity(g_new, dz_plus) - v_minus
    lam = np.linalg.solve(np.column_stack([fr.mhat[0], fr.mhat[1]]), m * dv)
    mom = [arms[q, 0] * fr.mhat[q, 1] - arms[q, 1] * fr.mhat[q, 0] for q in (0, 1)]
    kappa = (1.0 - 2.0 * k) * (fr.lhat[k, 0] * fr.mhat[k, 1] - fr.lhat[k, 1] * fr.mhat[k, 0])
    upsilon = (rho * (psid_plus - dzeta[2]) - lam[0] * mom[0] - lam[1] * mom[1]) / kappa
    length = edge_length_k(system.packed, g_new.buf, hyp.vertices[k], hyp.edges[k], k)
    ends = (float(lam[k] - upsilon / length), float(upsilon / length))
    scale = tol.CONSISTENCY * max(np.abs(lam).max(), abs(upsilon / length))
    problems = tuple(
        f"the impulse at contact {k + 1}'s vertex {v} would pull ({x:.3g} N s)"
        for v, x in zip((hyp.vertices[k], hyp.edges[k]), ends, strict=True)
        if not x >= -scale
    )
    info = {
        "rule": f"frictionless plastic impact, contact {k + 1}'s edge flush",
        "impulses": lam.tolist(),
        "edge_impulses": list(ends),
    }
    return float(psid_plus), info, problems


def _impact_paper(system, g_new: Geometry, v_minus, dzeta, i: int) -> tuple[float, dict]:
    """ψ̇⁺ by the paper's rule (§IV-C): v·l̂_i kept, v·m̂_i by its (27) with the new
    vertex, P = mΔv at the new vertex, Δψ̇ = (R z_new) × P / ρ."""
    m, rho = system.obj.m, system.obj.rho
    fr = g_new.fr
    lh, mh = fr.lhat[i], fr.mhat[i]
    vm = (fr.ddelta[i] @ mh + g_new.d[i] * fr.eta[i]) * dzeta[i]  # (27) as printed
    v_plus_paper = (v_minus @ lh) * lh + vm * mh
    P = m * (v_plus_paper - v_minus)
    arm = g_new.gamma_w[i]
    psid_plus = dzeta[2] + (arm[0] * P[1] - arm[1] * P[0]) / rho
    return psid_plus, {"rule": "paper §IV-C"}


def _impact_plastic(system, g_new: Geometry, v_minus, dzeta, i: int) -> tuple[float, dict]:
    """ψ̇⁺ of a frictionless plastic impact keeping both contacts (exact variant)."""
    m, rho = system.obj.m, system.obj.rho
    fr = g_new.fr
    # Unknowns (λ_i, λ_j, ψ̇⁺): m(v⁺ − v⁻) = λ_i m̂_i + λ_j m̂_j, ρ(ψ̇⁺ − ψ̇⁻) =
    # Σ (p_k − c) × λ_k m̂_k, with v⁺ = c_θ θ̇ + c_ψ ψ̇⁺ (new vertex).
    c_th, c_psi = g_new.c_z[:, :2], g_new.c_z[:, 2]
    arms = g_new.gamma_w
    mom = [arms[k, 0] * fr.mhat[k, 1] - arms[k, 1] * fr.mhat[k, 0] for k in (0, 1)]
    A = np.zeros((3, 3))
    b = np.zeros(3)
    A[:2, 0], A[:2, 1], A[:2, 2] = -fr.mhat[0], -fr.mhat[1], m * c_psi
    b[:2] = m * (v_minus - c_th @ dzeta[:2])
    A[2] = [-mom[0], -mom[1], rho]
    b[2] = rho * dzeta[2]
    sol = np.linalg.solve(A, b)
    return sol[2], {"rule": "frictionless plastic impact", "impulses": sol[:2].tolist()}


def note_rolling_impact(system, cand: HybridMode, imp: Impact, yy) -> None:
    """Update ``imp.info`` when a sticking contact's rolling (29) fixed ψ̇⁺ (state yy)."""
    info = imp.info
    k = cand.modes.index(Mode.STICK)
    sticking = f"contact {k + 1} sticking (ψ̇⁺ by rolling (29))"
    if system.variant == "paper":
        info["rule"] += f", {sticking}"
    else:
        lam = _sticking_impulses(system, imp.geom, imp.v_minus, imp.dzeta, yy[DZETA], k)
        info["rule"] = f"plastic impact, {sticking}"
        info["impulses"], info["tangential_impulse"] = lam[:2].tolist(), float(lam[2])
        info.pop("edge_impulses", None)
    info["energy_lost"] = imp.e_minus - object_energy(system, imp.geom, yy[DZETA])
    info["psi_dot"] = (float(imp.dzeta[2]), float(yy[DPSI]))


def _sticking_impulses(system, g_new, v_minus, dzeta_minus, dzeta_plus, k) -> np.ndarray:
    """(λ_1, λ_2, τ_k): normal impulses λ_j m̂_j and the tangential impulse τ_k l̂_k
    at the sticking contact k that take the object from v⁻, ψ̇⁻ to the state ζ̇⁺:
    m(v⁺ − v⁻) = Σ λ_j m̂_j + τ_k l̂_k, ρ(ψ̇⁺ − ψ̇⁻) = Σ (p_j − c) × (λ_j m̂_j) +
    (p_k − c) × τ_k l̂_k."""
    fr, arms = g_new.fr, g_new.gamma_w

    def cross(a, u):
        return a[0] * u[1] - a[1] * u[0]

    A = np.zeros((3, 3))
    A[:2, 0], A[:2, 1], A[:2, 2] = fr.mhat[0], fr.mhat[1], fr.lhat[k]
    A[2] = [cross(arms[0], fr.mhat[0]), cross(arms[1], fr.mhat[1]), cross(arms[k], fr.lhat[k])]
    b = np.zeros(3)
    b[:2] = system.obj.m * (object_velocity(g_new, dzeta_plus) - v_minus)
    b[2] = system.obj.rho * (dzeta_plus[2] - dzeta_minus[2])
    return np.linalg.solve(A, b)
