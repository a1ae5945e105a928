"""The reset maps of the hybrid system (paper §IV–V): what follows a guard crossing.

A mode is left when one of its guards (:mod:`analytic.guards`) crosses zero in its
direction; the crossing is resolved by a *reset map* — a pure function of (mode, state)
returning the next mode and state, or ``None`` to end the run with a status:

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

The impact of a vertex change itself (ψ̇'s jump, its impulses and the energy it
loses) is in :mod:`analytic.impacts`.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from analytic import tolerances as tol
from analytic.consistency import check_consistency
from analytic.contact import Mode
from analytic.errors import SingularConfigurationError
from analytic.geometry import Hypothesis, contact_geometry
from analytic.guards import Guard
from analytic.hybrid import MODE_PAIRS, Driver, HybridMode, evaluate
from analytic.impacts import impact, note_rolling_impact
from analytic.kinematics import Link
from analytic.state import DPSI, DTHETA, ZETA
from analytic.system import System


class Reset(NamedTuple):
    """Outcome of a guard crossing: the next mode and state, or an end of the run."""

    mode: HybridMode | None  # None: the run ends
    y: np.ndarray
    event: str  # what happened, e.g. "stick", "reverse", "slip", "impact", "contact-loss"
    message: str
    info: dict


def resolve(
    system: System,
    driver: Driver,
    mode: HybridMode,
    guard: Guard,
    t: float,
    y,
    slip_tol: float,
    bounce_window: float = 0.0,
) -> Reset:
    """The reset map of ``guard``'s crossing at (t, y) (pure: returns a new state).

    ``bounce_window`` (s): a vertex change whose old vertex would fall back onto the
    link within it is taken to its limit, the edge flush (:func:`_reset_vertex`)."""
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
        return _reset_vertex(system, driver, mode, i, guard.data, t, y, slip_tol, bounce_window)
    if guard.kind == "tip":
        return _reset_tip(system, driver, mode, i, guard.data, t, y, slip_tol)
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
    if mode.modes[j] != Mode.STICK and not any(mode.hyp.flush):
        # both sticking is not a mode, nor is sticking beside a flush edge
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
            return _slip_reset(i, new, y, y_new, event)
    # Both slips at zero at once (beside a flush edge both are θ̇'s, which a PD law
    # can bring to rest): any consistent pair, a contact sticking only where it does
    # not slip.
    cand, y_new = _choose_modes(system, driver, mode.hyp, mode.modes, t, y, slip_tol, slip_tol)
    if cand is not None:
        event = "stick" if Mode.STICK in cand.modes else "reverse"
        return _slip_reset(i, cand, y, y_new, event, f", with contact {j + 1}")
    listing = "; ".join(v.text() for v in verdicts)
    return Reset(
        None,
        y,
        "no-mode",
        f"contact {i + 1}'s slip reached zero and no mode is consistent: {listing}",
        {},
    )


def _slip_reset(i, new: HybridMode, y, y_new, event: str, also: str = "") -> Reset:
    """The Reset of contact i's slip reaching zero, into ``new`` at the state y_new."""
    return Reset(
        new,
        y_new,
        event,
        f"contact {i + 1}: {event}{also} ({new.label})",
        {"dpsi_projection": float(y_new[DPSI] - y[DPSI])},
    )


def _reset_surface(system, driver, mode, i, end, t, y, slip_tol) -> Reset:
    """At d_i = 0 on a lower link or d_i = ℓ_u on an upper one the contact is at the
    joint j_i; it continues on the other link only if the object then touches that
    link at the same configuration (same c, so the state is continuous)."""
    hyp = mode.hyp
    link = hyp.links[i]
    L = system.hand.contact_lengths[link]
    if hyp.edges[i] is not None:
        return Reset(
            None,
            y,
            "surface-end",
            f"contact {i + 1}'s flush edge reached the {'joint' if end == 0 else 'end'} of "
            f"the {link.label} link's contact surface (a clipped edge contact is not modelled)",
            {},
        )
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


def _reset_vertex(system, driver, mode, i, new_vertex, t, y, slip_tol, bounce_window=0.0) -> Reset:
    """An edge of contact i comes flush with its link (the hull neighbour ``new_vertex``
    of its vertex becomes supporting): an impact, paper §IV-C, on the edge's two ends
    (docs/edge-contact.md).

    The hand is taken to be much heavier than the object, so θ and θ̇ do not jump;
    only ψ̇ does.  The impact is the plastic one on the contacts after it, whose
    outcome is one of (tried in order; the first consistent one is kept — a
    frictionless plastic impact on a rigid body has one):

    1. **landing**: the edge lands flush, ψ̇⁺ = ±η_i θ̇_i (locked to link i); it
       is consistent if the impulses at both ends of the edge push and a mode of the
       flush edge (both sliding) is consistent after it;
    2. **landing, then tipping at once** onto either end, from the same impact: if at
       zero relative rotation the other end accelerates away from the link;
    3. **pivot**: the object turns onto the new vertex, ψ̇⁺ by the variant's rule —
       ``paper``: v·l̂_i kept, v·m̂_i by its (27) with the new vertex, P = mΔv at the
       new vertex, Δψ̇ = (R z_new) × P / ρ; ``exact``: frictionless plastic, impulses
       λ_i m̂_i and λ_j m̂_j, v⁺ = ∂c/∂ζ ζ̇⁺ under the new vertex (one 3×3 solve) —
       consistent if the old vertex then leaves the link.

    Beside a flush edge at the other contact j the run stops (two flush edges would
    lock the object to both links; which gives way is not modelled).

    A pivot whose old vertex would fall back onto the link within ``bounce_window``
    (from its lift-off speed and the acceleration pulling it back) starts a rocking
    sequence whose impacts accumulate (Zeno, like a bouncing ball coming to rest): the
    reset takes its limit at once — the edge flush, ψ̇⁺ = ±η_i θ̇_i, with the energy
    lost from the state difference (``info["rule"]`` says so; the end impulses of a
    single flush impact are then not both pushing, as finite forces act during the
    bounces).

    If a contact sticks after a pivot, rolling (29) fixes ψ̇⁺ instead: the impact
    then has a tangential impulse at that contact too, and the exact variant reports
    the impulses (normal ones, and ``tangential_impulse``) of that solve.  The energy
    lost and ``psi_dot`` are those of the state the run continues from.
    """
    hyp, j = mode.hyp, 1 - i
    k, n = hyp.vertices[i], new_vertex
    lands = mode.replace(i, vertex=k, edge=n).hyp
    pivots = mode.replace(i, vertex=n, edge=None).hyp
    if hyp.edges[j] is not None:
        return Reset(
            None,
            y,
            "no-mode",
            f"contact {i + 1}'s edge {k}–{n} lands while contact {j + 1}'s edge is flush: "
            "two flush edges would lock the object to both links, and which one gives way "
            "is not modelled",
            {},
        )
    # (hypothesis of the impact, hypothesis after it, watched vertices: (contact,
    # vertex it rests on, vertex that must leave the link))
    cands = [
        (lands, lands, []),
        (lands, pivots, [(i, n, k)]),  # lands, and tips onto n at once
        (lands, hyp, [(i, k, n)]),  # … or back onto k
        (pivots, pivots, [(i, n, k)]),
    ]
    tried, impacts, rocking = [], {}, None
    passes = [cands, [c for c in cands if c[0].edges[i] is not None]]
    for limit, pass_ in enumerate(passes):
        if limit and rocking is None:
            break
        for at, after, watch in pass_:
            if at not in impacts:
                impacts[at] = impact(system, mode, HybridMode(mode.modes, at), i, y)
            imp = impacts[at]
            if imp.problems and not limit:
                tried.append(f"{_hyp_text(after)}: " + "; ".join(imp.problems))
                continue
            # After a flush impact the state is set by the links (ψ̇ locked): a contact
            # may only stick where it does not slip, rolling may not move ψ̇ again.
            below = slip_tol if at.edges[i] is not None else None
            cand, yy = _choose_modes(system, driver, after, mode.modes, t, imp.y, slip_tol, below)
            if cand is None:
                tried.append(f"{_hyp_text(after)}: no contact mode is consistent after it")
                continue
            staying = [w for w in watch if _approaches(system, driver, cand, t, yy, *w)]
            pivot = not limit and at.edges[i] is None
            if staying:
                c, _, w = staying[0]
                tried.append(f"{_hyp_text(after)}: contact {c + 1}'s vertex {w} would not leave")
                if pivot and bounce_window > 0.0:  # it falls straight back: a rocking limit
                    rocking = 0.0
                    break
                continue
            if pivot:
                back = _return_time(system, driver, cand, t, yy, i, n, k)
                if back < bounce_window:
                    rocking = back
                    tried.append(f"{_hyp_text(after)}: vertex {k} falls back in {back:.3g} s")
                    break
            return _vertex_reset(system, cand, yy, imp, i, k, n, at, after, rocking)
    return Reset(
        None,
        y,
        "no-mode",
        f"contact {i + 1}: at vertex {new_vertex} no impact outcome is consistent: "
        + " | ".join(tried),
        {},
    )


def _return_time(system, driver, mode: HybridMode, t, y, i: int, vertex: int, other: int) -> float:
    """After a pivot onto ``vertex`` at contact i: the time until ``other``, lifting off
    at the witness rate g' < 0 and pulled back at g'' > 0 (:func:`_witness`), would
    land again (2|g'|/g'', s); inf if it is not pulled back."""
    rate, accel, _, _ = _witness(system, driver, mode, t, y, i, vertex, other)
    return 2.0 * -rate / accel if accel > 0.0 and rate < 0.0 else math.inf


def _vertex_reset(system, cand, yy, imp, i, k, n, at, after, rocking) -> Reset:
    """The Reset of a vertex change's chosen outcome (:func:`_reset_vertex`)."""
    if yy[DPSI] != imp.y[DPSI]:
        note_rolling_impact(system, cand, imp, yy)
    info = imp.info
    if rocking is not None:
        info = {
            **info,
            "rule": f"limit of the rocking impacts (the pivot's vertex {k} would fall back "
            f"within {rocking:.3g} s): the edge flush",
        }
    if at.edges[i] is None:
        kind, what = "impact", f"vertex {k} → {n}"
    else:
        kind, what = "landing", f"edge {k}–{n} lands flush"
        if after.edges[i] is None:
            what += f" and tips onto vertex {after.vertices[i]}"
    return Reset(
        cand,
        yy,
        kind,
        f"contact {i + 1}: {what}, impact loses {info['energy_lost']:.3g} J ({cand.label})",
        info,
    )


def _hyp_text(hyp: Hypothesis) -> str:
    return ", ".join(
        f"contact {i + 1} " + (f"edge {v}–{e}" if e is not None else f"vertex {v}")
        for i, (v, e) in enumerate(zip(hyp.vertices, hyp.edges, strict=True))
    )


def _choose_modes(system, driver, hyp, first, t, y, slip_tol, stick_below=None):
    """The first consistent contact-mode pair for ``hyp`` at (t, y) — ``first``, then
    the others of MODE_PAIRS (both sliding only beside a flush edge) — and the state
    (a sticking contact's ψ̇ projected by rolling (29)); (None, None) if none is.

    ``stick_below``: if given (m/s), a contact may only stick where its slip is below
    it (a reset without an impulse cannot stop a slipping contact)."""
    pairs = [tuple(first)] + [mp for mp in MODE_PAIRS if mp != tuple(first)]
    if any(hyp.flush):
        pairs = [mp for mp in pairs if Mode.STICK not in mp]
    pairs = [mp for mp in pairs if mp != (Mode.STICK, Mode.STICK)]
    slips = None
    for mp in pairs:
        cand, yy = HybridMode(mp, hyp), y
        if stick_below is not None and Mode.STICK in mp:
            if slips is None:
                slips = evaluate(system, driver, HybridMode(first, hyp), t, y).slip
            if any(mk == Mode.STICK and abs(slips[k]) > stick_below for k, mk in enumerate(mp)):
                continue
        for k, mk in enumerate(mp):
            if mk == Mode.STICK:
                yy = _project_stick(system, cand, k, y)
        if check_consistency(system, driver, cand, t, yy, slip_tol).ok:
            return cand, yy
    return None, None


def _witness(system, driver, mode: HybridMode, t, y, i: int, vertex: int, other: int):
    """At contact i resting on ``vertex``: the rate and acceleration of the vertex
    guard's witness g = (z_other − z_vertex)·e(ϑ_i) of ``other`` (0 while the edge
    between them is flush; rising when ``other`` moves towards link i), m/s and
    m/s², from ϑ_i = ±φ_i + π/2 − ψ (g' = ∂g/∂ϑ ϑ̇; g'' = ∂g/∂ϑ ϑ̈ where ϑ̇ = 0), and
    the rate's scale |η_i θ̇_i| + |ψ̇| (rad/s)."""
    ins = evaluate(system, driver, mode, t, y)
    dz = system.obj.z[other] - system.obj.z[vertex]
    th, eta, side = ins.vartheta[i], ins.geom.fr.eta[i], 1.0 - 2.0 * i
    lever = -dz[0] * math.sin(th) + dz[1] * math.cos(th)  # ∂g/∂ϑ
    rate = side * eta * y[DTHETA][i] - y[DPSI]  # ϑ̇_i
    accel = side * eta * ins.ddtheta[i] - ins.ddpsi  # ϑ̈_i
    return lever * rate, lever * accel, abs(eta * y[DTHETA][i]) + abs(y[DPSI]), lever


def _approaches(system, driver, mode: HybridMode, t, y, i: int, vertex: int, other: int) -> bool:
    """Whether, at contact i resting on ``vertex``, the vertex ``other`` moves towards
    link i (:func:`_witness` rising), or, at rest relative to the link, accelerates
    towards it."""
    rate, accel, scale, lever = _witness(system, driver, mode, t, y, i, vertex, other)
    if abs(rate) > tol.CONSISTENCY * scale * abs(lever):
        return rate > 0.0
    return accel > 0.0


def _reset_tip(system, driver, mode, i, pivot, t, y, slip_tol) -> Reset:
    """The normal force at one end of contact i's flush edge falls to zero: its centre
    of pressure has reached the other end, ``pivot``, and the object tips onto that
    vertex — a point contact there, the state continuous (no impulse: the edge's
    relative rotation starts from rest)."""
    after = mode.replace(i, vertex=pivot, edge=None).hyp
    cand, yy = _choose_modes(
        system, driver, after, mode.modes, t, y, slip_tol, stick_below=slip_tol
    )
    if cand is None:
        return Reset(
            None,
            y,
            "no-mode",
            f"contact {i + 1}'s flush edge tips onto vertex {pivot} and no contact mode is "
            "consistent there",
            {},
        )
    return Reset(cand, yy, "tip", f"contact {i + 1} tips onto vertex {pivot} ({cand.label})", {})
