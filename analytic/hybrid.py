"""The hybrid system of paper §IV–V as data: modes, guards, reset maps, initial modes.

A *hybrid mode* is the pair of contact modes (stick / slide+ / slide−) together with
the contact hypothesis (which link each finger touches; for a polygon, which vertex).
Within a mode the state ``y = (θ_1, θ_2, θ̇_1, θ̇_2, ψ, ψ̇)`` flows under the driver's
θ̈ (:mod:`analytic.simulate`) and the object's ψ̈ from :func:`analytic.contact.force_map`.
A mode is left when one of its :class:`Guard` functions crosses zero in its direction;
the crossing is resolved by a *reset map* — a pure function of (mode, state) returning
the next mode and state, or ``None`` to end the run with a status:

=================  ===============================  ==============================
guard              crossing                          reset
=================  ===============================  ==============================
slip_i             slip of a sliding contact → 0     stick if consistent, else
                                                      reversed sliding if consistent
cone_i±            μ f_im ∓ f_il → 0 (sticking)      slide in the direction of f_il
normal_i           f_im → 0                          contact loss: end (status)
surface_i0/_iL     d_i → 0 or → contact length       link transition if the contact
                                                      continues on the other link,
                                                      else end (status)
vertex_i±          a neighbouring polygon vertex     impact at the new vertex
                   becomes supporting (an edge        (paper §IV-C), energy loss
                   aligns with the link)              reported
singular           |l̂_1·m̂_2| → SINGULAR_LINKS        end (status)
=================  ===============================  ==============================

Consistency of a mode at an instant (used by the resets and by the initial-mode
selection of §V-B): every normal force pushes (f_im > 0); a sticking contact's force
lies inside the friction cone (|f_il| ≤ μ f_im); a sliding contact slides the way
its σ says — its slip is of sign −σ_i, or, when the slip is zero, its slip
*acceleration* is.  The exception is the onset of sliding at the cone's edge (the
cone reset): there the sticking and the sliding forces coincide, so the slip
acceleration vanishes (its sign is rounding) and the direction is that of f_il.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from analytic import tolerances as tol
from analytic.contact import (
    ForceMap,
    Mode,
    contact_velocity,
    force_map,
    slip_acceleration,
)
from analytic.dynamics import HandDynamics, hand_dynamics
from analytic.errors import SingularConfigurationError, TwofingerError
from analytic.geometry import Geometry, Hypothesis, contact_geometry, object_velocity
from analytic.kinematics import Link
from analytic.shapes import Polygon
from analytic.state import DPSI, DTHETA, DZETA, ZETA
from analytic.system import System

#: The mode pairs of §V-B: both sliding (each sign pair) or exactly one sticking.
MODE_PAIRS = (
    (Mode.SLIDE_POS, Mode.SLIDE_POS),
    (Mode.SLIDE_POS, Mode.SLIDE_NEG),
    (Mode.SLIDE_NEG, Mode.SLIDE_POS),
    (Mode.SLIDE_NEG, Mode.SLIDE_NEG),
    (Mode.STICK, Mode.SLIDE_POS),
    (Mode.STICK, Mode.SLIDE_NEG),
    (Mode.SLIDE_POS, Mode.STICK),
    (Mode.SLIDE_NEG, Mode.STICK),
)


class InitialModeError(TwofingerError):
    """No, or more than one, contact-mode hypothesis is consistent at the start."""

    def __init__(self, message: str, verdicts=()):
        super().__init__(message)
        self.verdicts = tuple(verdicts)


@dataclasses.dataclass(frozen=True)
class HybridMode:
    """Contact modes and hypothesis: the discrete state of the hybrid system."""

    modes: tuple[Mode, Mode]
    hyp: Hypothesis

    def replace(self, i: int, mode: Mode | None = None, link=None, vertex=None) -> HybridMode:
        """This mode with contact i's mode, link or vertex changed."""
        modes, links, verts = list(self.modes), list(self.hyp.links), list(self.hyp.vertices)
        if mode is not None:
            modes[i] = mode
        if link is not None:
            links[i] = Link(link)
        if vertex is not None:
            verts[i] = int(vertex)
        return HybridMode(tuple(modes), Hypothesis(tuple(links), tuple(verts)))

    @property
    def label(self) -> str:
        def one(i):
            v = self.hyp.vertices[i]
            return f"{self.modes[i].value}@{self.hyp.links[i].label}" + (
                f"#{v}" if v is not None else ""
            )

        return f"<{one(0)}, {one(1)}>"


class Driver:
    """What moves the fingers: gives θ̈ (rad/s²) and τ (N m) at an instant."""

    def accelerations(self, t: float, y: np.ndarray, dyn: HandDynamics) -> np.ndarray:
        raise NotImplementedError

    def torques(self, t: float, y: np.ndarray, dyn: HandDynamics, ddtheta) -> np.ndarray:
        return dyn.torque(ddtheta)  # eq. (48)


class Instant(NamedTuple):
    """Everything the model says at (t, y) in one hybrid mode."""

    t: float
    y: np.ndarray  # (6,) (θ_1, θ_2, θ̇_1, θ̇_2, ψ, ψ̇), see analytic.state
    mode: HybridMode
    geom: Geometry
    fmap: ForceMap
    dyn: HandDynamics
    ddtheta: np.ndarray  # (2,) rad/s²
    ddpsi: float  # rad/s²
    tau: np.ndarray  # (2,) N m
    f_local: np.ndarray  # (2, 2) rows (f_il, f_im), N
    slip: np.ndarray  # (2,) (v_o − v_f)·l̂_i, m/s
    v: np.ndarray  # (2,) object velocity, m/s


def evaluate(system: System, driver: Driver, mode: HybridMode, t: float, y) -> Instant:
    """Geometry, forces, 𝓜𝒞𝒩, θ̈, ψ̈, τ and slips at (t, y) in ``mode``."""
    y = np.asarray(y, dtype=float)
    zeta = y[ZETA]
    dzeta = y[DZETA]
    geom = contact_geometry(system, zeta, mode.hyp)
    fmap = force_map(system, geom, dzeta, mode.modes)
    dyn = hand_dynamics(system.hand, system.g, geom, fmap, dzeta[:2])
    ddtheta = driver.accelerations(t, y, dyn)
    tau = driver.torques(t, y, dyn, ddtheta)
    ddpsi = float(fmap.e @ ddtheta + fmap.e1)
    slip = contact_velocity(system, geom, dzeta).slip
    return Instant(
        t,
        y,
        mode,
        geom,
        fmap,
        dyn,
        ddtheta,
        ddpsi,
        tau,
        fmap.local(geom, ddtheta),
        slip,
        object_velocity(geom, dzeta),
    )


# ----------------------------------------------------------------------- consistency


@dataclasses.dataclass(frozen=True)
class Verdict:
    """Whether a mode pair is consistent at an instant, and why not."""

    modes: tuple[Mode, Mode]
    ok: bool
    reasons: tuple[str, ...]
    f_local: np.ndarray | None = None
    slip_accel: np.ndarray | None = None

    def text(self) -> str:
        names = ",".join(m.value for m in self.modes)
        return f"<{names}>: " + ("consistent" if self.ok else "; ".join(self.reasons))


def check_consistency(
    system: System,
    driver: Driver,
    mode: HybridMode,
    t: float,
    y,
    slip_tol: float,
    onset: int | None = None,
) -> Verdict:
    """Is ``mode`` consistent at (t, y)?  See the module docstring for the rules.

    ``slip_tol`` (m/s) is the slip speed below which a contact counts as not slipping,
    so that its sliding direction is read from the slip acceleration.  ``onset``: a
    contact that starts sliding at its friction cone's edge; its slip acceleration is
    zero up to rounding there, so its direction is not read from it.
    """
    try:
        ins = evaluate(system, driver, mode, t, y)
    except SingularConfigurationError as err:
        return Verdict(mode.modes, False, (str(err),))
    reasons = []
    mu = system.mu
    acc = slip_acceleration(ins.geom, ins.y[DZETA], ins.ddtheta, ins.ddpsi)
    scale = tol.CONSISTENCY * (np.abs(ins.f_local).max() + system.obj.m * np.linalg.norm(system.g))
    for i, m in enumerate(mode.modes):
        fl, fm = ins.f_local[i]
        if not fm > scale:
            reasons.append(f"contact {i + 1} would pull (f_{i + 1}m = {fm:.4g} N)")
        if m == Mode.STICK:
            if abs(fl) > mu * fm + scale:
                reasons.append(
                    f"contact {i + 1} sticks outside the cone (|f_l| = {abs(fl):.4g} N > "
                    f"μ f_m = {mu * fm:.4g} N)"
                )
        else:
            direction = -m.sigma  # σ = +1: the object point moves against l̂
            if abs(ins.slip[i]) > slip_tol:
                if np.sign(ins.slip[i]) != direction:
                    reasons.append(f"contact {i + 1} slips the other way ({ins.slip[i]:.3g} m/s)")
            elif i != onset and not acc[i] * direction > 0.0:
                reasons.append(
                    f"contact {i + 1} would not start sliding that way (slip acceleration "
                    f"{acc[i]:.4g} m/s²)"
                )
    return Verdict(mode.modes, not reasons, tuple(reasons), ins.f_local, acc)


def select_initial_mode(
    system: System, driver: Driver, hyp: Hypothesis, t: float, y, slip_tol: float
) -> tuple[HybridMode, list[Verdict]]:
    """The unique consistent mode pair at (t, y) (paper §V-B: "hypothesize three
    possibilities"; with both sliding directions there are eight).

    Raises:
        InitialModeError: none or several are consistent; lists every verdict.
    """
    verdicts = [
        check_consistency(system, driver, HybridMode(mp, hyp), t, y, slip_tol) for mp in MODE_PAIRS
    ]
    good = [v for v in verdicts if v.ok]
    listing = "\n  ".join(v.text() for v in verdicts)
    if len(good) != 1:
        what = "no" if not good else f"{len(good)}"
        raise InitialModeError(
            f"{what} consistent initial contact modes at t = {t:g} s:\n  {listing}", verdicts
        )
    return HybridMode(good[0].modes, hyp), verdicts


# ------------------------------------------------------------------------------ guards


@dataclasses.dataclass(frozen=True)
class Guard:
    """A witness function of an Instant; the mode is left where it crosses zero.

    ``direction`` follows scipy's events: +1 rising, −1 falling, 0 either.
    """

    name: str
    kind: str  # "slip", "cone", "normal", "surface", "vertex", "singular"
    contact: int | None
    direction: int
    fn: Callable[[Instant], float]
    data: object = None  # kind-specific (new σ, surface end, new vertex)


def guards(system: System, mode: HybridMode) -> list[Guard]:
    """Every guard of ``mode``."""
    out = []
    mu = system.mu
    lengths = system.hand.contact_lengths
    for i, m in enumerate(mode.modes):
        if m == Mode.STICK:
            out.append(
                Guard(
                    f"cone{i + 1}+",
                    "cone",
                    i,
                    -1,
                    lambda s, i=i: mu * s.f_local[i, 1] - s.f_local[i, 0],
                    1.0,
                )
            )
            out.append(
                Guard(
                    f"cone{i + 1}-",
                    "cone",
                    i,
                    -1,
                    lambda s, i=i: mu * s.f_local[i, 1] + s.f_local[i, 0],
                    -1.0,
                )
            )
        else:  # slip of sign −σ returns to zero
            out.append(Guard(f"slip{i + 1}", "slip", i, int(m.sigma), lambda s, i=i: s.slip[i]))
        out.append(Guard(f"normal{i + 1}", "normal", i, -1, lambda s, i=i: s.f_local[i, 1]))
        L = lengths[mode.hyp.links[i]]
        out.append(Guard(f"surface{i + 1}0", "surface", i, -1, lambda s, i=i: s.geom.d[i], 0))
        out.append(
            Guard(f"surface{i + 1}L", "surface", i, +1, lambda s, i=i, L=L: s.geom.d[i] - L, 1)
        )
        if isinstance(system.obj, Polygon):
            out.extend(_vertex_guards(system.obj, mode, i))
    out.append(
        Guard(
            "singular", "singular", None, -1, lambda s: abs(s.geom.l1m2) - 2.0 * tol.SINGULAR_LINKS
        )
    )
    return out


def _vertex_guards(poly: Polygon, mode: HybridMode, i: int) -> list[Guard]:
    """A hull neighbour k' of the contact vertex k becomes supporting when
    (z_k' − z_k)·e(ϑ_i) rises through zero: the edge k–k' lies along the link."""
    hull = list(poly.hull)
    k = mode.hyp.vertices[i]
    pos = hull.index(k)
    out = []
    for step, tag in ((1, "+"), (-1, "-")):
        nb = int(hull[(pos + step) % len(hull)])
        dz = poly.z[nb] - poly.z[k]

        def fn(s, i=i, dz=dz):
            th = s.geom.vartheta[i]
            return dz[0] * np.cos(th) + dz[1] * np.sin(th)

        out.append(Guard(f"vertex{i + 1}{tag}", "vertex", i, +1, fn, nb))
    return out


# -------------------------------------------------------------------------- resets


class Reset(NamedTuple):
    """Outcome of a guard crossing: the next mode and state, or an end of the run."""

    mode: HybridMode | None  # None: the run ends
    y: np.ndarray
    event: str  # what happened, e.g. "stick", "reverse", "slip", "impact", "contact-loss"
    message: str
    info: dict


def resolve(
    system: System, driver: Driver, mode: HybridMode, guard: Guard, t: float, y, slip_tol: float
) -> Reset:
    """The reset map of ``guard``'s crossing at (t, y) (pure: returns a new state)."""
    y = np.array(y, dtype=float)
    i = guard.contact
    if guard.kind == "slip":
        return _reset_slip(system, driver, mode, i, t, y, slip_tol)
    if guard.kind == "cone":
        new = mode.replace(i, Mode.SLIDE_POS if guard.data > 0 else Mode.SLIDE_NEG)
        v = check_consistency(system, driver, new, t, y, slip_tol, onset=i)
        if not v.ok:
            return Reset(
                None,
                y,
                "no-mode",
                f"contact {i + 1} reached the friction cone's "
                f"edge but sliding is inconsistent: {v.text()}",
                {},
            )
        return Reset(new, y, "slip", f"contact {i + 1} starts to slide ({new.modes[i].value})", {})
    if guard.kind == "normal":
        return Reset(
            None,
            y,
            "contact-loss",
            f"contact {i + 1} would pull (f_{i + 1}m → 0): contact lost",
            {},
        )
    if guard.kind == "surface":
        return _reset_surface(system, driver, mode, i, guard.data, t, y, slip_tol)
    if guard.kind == "vertex":
        return _reset_vertex(system, driver, mode, i, guard.data, t, y, slip_tol)
    if guard.kind == "singular":
        return Reset(None, y, "singular", "the contact links became parallel (eq. (7))", {})
    raise ValueError(f"unknown guard kind {guard.kind!r}")


def _project_stick(system: System, mode: HybridMode, i: int, y: np.ndarray) -> np.ndarray:
    """Set ψ̇ so that contact i's slip is exactly zero (eq. (29))."""
    from analytic.contact import rolling_rate

    geom = contact_geometry(system, y[ZETA], mode.hyp)
    y = y.copy()
    y[DPSI] = float(rolling_rate(geom, i)[1] @ y[DTHETA])
    return y


def _reset_slip(system, driver, mode, i, t, y, slip_tol) -> Reset:
    j = 1 - i
    candidates = []
    if mode.modes[j] != Mode.STICK:  # both sticking is not a mode
        candidates.append(mode.replace(i, Mode.STICK))
    flipped = Mode.SLIDE_NEG if mode.modes[i] == Mode.SLIDE_POS else Mode.SLIDE_POS
    candidates.append(mode.replace(i, flipped))
    verdicts = []
    for new in candidates:
        y_new = _project_stick(system, new, i, y) if new.modes[i] == Mode.STICK else y
        v = check_consistency(system, driver, new, t, y_new, slip_tol)
        verdicts.append(v)
        if v.ok:
            event = "stick" if new.modes[i] == Mode.STICK else "reverse"
            return Reset(
                new,
                y_new,
                event,
                f"contact {i + 1}: {event} ({new.label})",
                {"dpsi_projection": float(y_new[DPSI] - y[DPSI])},
            )
    listing = "; ".join(v.text() for v in verdicts)
    return Reset(
        None,
        y,
        "no-mode",
        f"contact {i + 1}'s slip reached zero and no mode is consistent: {listing}",
        {},
    )


def _reset_surface(system, driver, mode, i, end, t, y, slip_tol) -> Reset:
    """At d_i = 0 on a lower link or d_i = ℓ_u on an upper one the contact is at the
    joint j_i; it continues on the other link only if the object then touches that
    link at the same configuration (same c, so the state is continuous)."""
    hyp = mode.hyp
    link = hyp.links[i]
    L = system.hand.contact_lengths[link]
    at_joint = (link == Link.LOWER and end == 0) or (
        link == Link.UPPER and end == 1 and L >= system.hand.l_u
    )
    where = "its joint" if at_joint else "the end of its contact surface"
    if at_joint:
        other = mode.replace(i, link=Link.UPPER if link == Link.LOWER else Link.LOWER)
        try:
            g_old = contact_geometry(system, y[ZETA], hyp)
            g_new = contact_geometry(system, y[ZETA], other.hyp)
        except SingularConfigurationError as err:
            return Reset(None, y, "surface-end", f"contact {i + 1} reached {where}: {err}", {})
        if np.linalg.norm(g_new.c - g_old.c) <= 1e3 * tol.GEOMETRY:
            v = check_consistency(system, driver, other, t, y, slip_tol)
            if v.ok:
                return Reset(
                    other,
                    y,
                    "link-transition",
                    f"contact {i + 1} crosses j_{i + 1} to the {other.hyp.links[i].label} link",
                    {},
                )
    return Reset(
        None,
        y,
        "surface-end",
        f"contact {i + 1} reached {where} (d_{i + 1} = {'0' if end == 0 else L} m) on "
        f"the {link.label} link; the paper's links are unbounded lines",
        {},
    )


def object_energy(system: System, geom: Geometry, dzeta) -> float:
    """Kinetic + potential energy of the object, J."""
    m, rho = system.obj.m, system.obj.rho
    v = object_velocity(geom, dzeta)
    return 0.5 * m * float(v @ v) + 0.5 * rho * float(dzeta[2]) ** 2 - m * float(system.g @ geom.c)


def _reset_vertex(system, driver, mode, i, new_vertex, t, y, slip_tol) -> Reset:
    """Vertex change at contact i: an impact (paper §IV-C).

    The hand is taken to be much heavier than the object, so θ and θ̇ do not jump;
    only ψ̇ does.  ``paper`` variant — the paper's rule: v·l̂_i is kept, v·m̂_i is set
    by its (27) with the new vertex, the impulse is P = mΔv at the new vertex and
    Δψ̇ = (R z_new) × P / ρ.  ``exact`` variant — a frictionless plastic impact:
    impulses λ_i m̂_i and λ_j m̂_j at the two contacts, the post-impact velocity
    keeping both contacts (v⁺ = ∂c/∂ζ ζ̇⁺ under the new vertex), which is one linear
    3×3 solve for (λ_i, λ_j, ψ̇⁺).  Both report the kinetic energy lost.

    If a contact sticks after the impact, rolling (29) fixes ψ̇⁺ instead: the impact
    then has a tangential impulse at that contact too, and the exact variant reports
    the impulses (normal ones, and ``tangential_impulse``) of that solve.  The energy
    lost and ``psi_dot`` are those of the state the run continues from.
    """
    new = mode.replace(i, vertex=new_vertex)
    imp = _impact(system, mode, new, i, y)
    info = imp.info
    # The contact modes after the impact: keep them if consistent, else reselect.
    for cand in [new] + [HybridMode(mp, new.hyp) for mp in MODE_PAIRS if mp != new.modes]:
        yy = imp.y
        for k, mk in enumerate(cand.modes):
            if mk == Mode.STICK:
                yy = _project_stick(system, cand, k, imp.y)
        if check_consistency(system, driver, cand, t, yy, slip_tol).ok:
            if yy[DPSI] != imp.y[DPSI]:
                _note_rolling_impact(system, cand, imp, yy)
            return Reset(
                cand,
                yy,
                "impact",
                f"contact {i + 1}: vertex {mode.hyp.vertices[i]} → {new_vertex}, "
                f"impact loses {info['energy_lost']:.3g} J ({cand.label})",
                info,
            )
    return Reset(
        None,
        imp.y,
        "no-mode",
        f"contact {i + 1}: after the impact at vertex {new_vertex} no contact mode is consistent",
        info,
    )


class _Impact(NamedTuple):
    """A vertex change's impact, before the contact modes after it are chosen."""

    geom: Geometry  # after the vertex change
    v_minus: np.ndarray  # (2,) object velocity before, m/s
    dzeta: np.ndarray  # (3,) ζ̇ before
    e_minus: float  # object energy before, J
    y: np.ndarray  # (6,) the state after, ψ̇⁺ by the variant's impact rule
    info: dict  # rule, impulses (exact variant), energy_lost, psi_dot


def _impact(system, mode: HybridMode, new: HybridMode, i: int, y) -> _Impact:
    """The impact of the variant's rule (see :func:`_reset_vertex`) at contact i's
    vertex change from ``mode`` to ``new``."""
    zeta, dzeta = y[ZETA], y[DZETA]
    g_old = contact_geometry(system, zeta, mode.hyp)
    g_new = contact_geometry(system, zeta, new.hyp)
    v_minus = object_velocity(g_old, dzeta)
    rule = _impact_paper if system.variant == "paper" else _impact_plastic
    psid_plus, info = rule(system, g_new, v_minus, dzeta, i)
    y_new = y.copy()
    y_new[DPSI] = psid_plus
    e_minus = object_energy(system, g_old, dzeta)
    e_plus = object_energy(system, g_new, y_new[DZETA])
    info["energy_lost"] = e_minus - e_plus
    info["psi_dot"] = (float(dzeta[2]), float(psid_plus))
    return _Impact(g_new, v_minus, dzeta, e_minus, y_new, info)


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


def _note_rolling_impact(system, cand: HybridMode, imp: _Impact, yy) -> None:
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
