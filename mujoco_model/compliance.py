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

Checked against MuJoCo's own penetration (tests/test_mujoco_model/test_compliance.py;
the measurements are in docs/mujoco-settings.md, "The depth law and its
compensation").

Four uses:

- **Compensation.** The kinematic drive knows the analytic normal force and slip of
  every step in advance, so each contacting link geom's contact margin is set to the
  δ MuJoCo's contact needs for that force (``MujocoSettings.depth_compensation =
  "margin"``; MuJoCo's force law acts on distance − margin): the object then sits
  where the rigid analytic contact puts it, instead of ``≈ 3 δ`` deeper between the
  fingers, and the contact point on its surface.  The force itself stays MuJoCo's.
- **Mobility.** δ must stay positive for the contact to carry force at all: a
  sliding contact holds only while ``m_p < f_n t_c d_max/(2 μ |v_t|)``
  (:func:`pad_mass_limit`).  Above it MuJoCo's glide opens the contact: a heavy pad
  loses force (measured in docs/mujoco-settings.md, "The mobility law").
- **The object damper** (:func:`object_damper`): the pads' reset leaves the object on
  the spring ``m_p k`` with the damper ``m_p b``, damped for the pad's mass, not its
  own; where a flush edge locks the grasp that rings (docs/edge-contact.md, "The
  drive's ring"), so the drive adds the damper critical for the object.
- **The choice** (:func:`choose`): the kinematic comparison's timestep, contact time
  constant and pad mass from the task's load (:class:`TaskLoad`), by these laws and
  Euler's lag, to meet :data:`BUDGET` at the least cost (docs/mujoco-settings.md).
"""

from __future__ import annotations

import dataclasses
import math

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


def object_damper(s: MujocoSettings, m_eff) -> np.ndarray:
    """The kinematic drive's contact damper (N s/m) for an object of effective normal
    mass ``m_eff`` (kg) at the contact: ``object_damping · 2 √(m_p k m_eff)``.

    The pad, reset at rest each step, makes MuJoCo's contact act on the object as a
    spring ``m_p k`` and a damper ``m_p b`` (module docstring): damping ratio
    ``(ζ/√d) √(m_p/m_eff)``, a few thousandths where the object is locked by a flush
    edge (docs/edge-contact.md, "The drive's ring").  This damper is the one that is
    critical for the object itself on that spring; it acts on the object's normal
    velocity relative to the link, which the rigid analytic contact holds at zero, so
    it does no work on the analytic motion."""
    tc, zeta = s.solref_contact
    dmin, dmax = s.solimp_contact[:2]
    k = dmin / (dmax * tc * zeta) ** 2
    return s.object_damping * 2.0 * np.sqrt(s.pad_mass * k * np.asarray(m_eff, dtype=float))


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


# --------------------------------------------------------------------- the choice
#: The error budget of the kinematic comparison before the first analytic event: the
#: object's centre and orientation (issue 10's and issue 22's acceptance numbers).
BUDGET = {"c_m": 20e-6, "psi_rad": 5e-3}
#: The timesteps the choice considers, s, each with the stiffest contact MuJoCo accepts
#: (t_c = 2·dt); the convergence study's grid (compare.analyse.converge).
TIMESTEPS = (2e-4, 1e-4, 5e-5, 2.5e-5, 1.25e-5)
#: The settings the choice makes (the rest stay the scenario's).
CHOSEN = ("timestep", "solref_contact", "solref_coupling", "pad_mass")
#: The pad's share of the mobility limit: half, so that the glide takes at most half
#: of the force's depth at the binding sample (:func:`pad_mass_limit`).
MOBILITY_SHARE = 0.5
#: The heaviest pad as a share of the object's mass: the law takes MuJoCo's diagonal
#: Â as the pad's 1/m_p alone, which leaves out the object's share m_p/m.
PAD_SHARE_MAX = 0.03
#: The deepest depth the margins may carry, as a share of solimp's width (the law takes
#: the impedance d at zero depth; at a quarter of the width it has risen by 1/8 of
#: d_max − d_min).  Measured: four untuned disks whose depths reach 380–400 µm at
#: dt = 2e-4 s miss (|Δc| 24–32 µm or raw modes 94.4 %) where 200 µm at 1e-4 s meet
#: the targets (docs/mujoco-settings.md).
DEPTH_SHARE_MAX = 0.25
#: The law's relative error on the depth (measured ≤ 0.7 % on paper-disk,
#: tests/test_mujoco_model/test_compliance.py bounds it by 2 %).
LAW_ERROR = 0.01
#: Euler's lag: MuJoCo's semi-implicit step leaves the free coordinate of a sliding
#: grasp (ψ of a disk, the rolling–sliding of a polygon) behind by about κ·dt·Δψ̇, Δψ̇
#: its rate's change since the start, and a polygon's centre by the lever times that.
#: κ measured over the built-ins and the untuned cases at dt 5e-5 … 2e-4 s: ≤ 3.8 on
#: disks, ≤ 1.8 on slide/slide polygons, 6.6 on one stick/slide square
#: (docs/mujoco-settings.md).
EULER_LAG = 4.0
#: The choice aims at this share of BUDGET: a case whose κ is twice the measured
#: bound still meets the budget.
BUDGET_SHARE = 0.5
#: The contact must stay stiff enough to measure with: a normal-force error of this
#: share of the task's peak normal force moves the centre through the contacts'
#: compliance t_c² d_max² ζ²/(d m_p) (times the wedge) by at most the aimed-at |Δc|.
#: 10 %: what a 10 % uncertain μ (paper §VIII) does to paper-disk's forces (measured
#: |Δf_m| 1.43 N of 4.6 N), which a softer contact would turn into |Δc| of 200 µm.
FORCE_ERROR_SHARE = 0.1


@dataclasses.dataclass(frozen=True)
class TaskLoad:
    """What the analytic run says about the contacts and the object, for the choice.

    Attributes:
        f_n, slip: (T, 2) normal force (N) and slip (m/s) of both contacts at the
            analytic samples; sliding: (T, 2) where a contact slides; early: (T,) the
            samples of the early window (before the first analytic event);
        mu: friction coefficient; mass: the object's, kg;
        wedge: how much a depth error at the contacts moves the object's centre
            (the norm of the inverse of the contact normals' matrix), -;
        lever: the distance from the centre at which a rotation error moves the
            contacts (0 for a disk), m;
        dspin: the object's largest change of rotation rate since the start, rad/s.
        mobility: (T, 2) the contacts' inverse effective masses A_c, 1/kg, at the
            early samples (NaN elsewhere; None: not evaluated) — for the torque drive.
    """

    f_n: np.ndarray
    slip: np.ndarray
    sliding: np.ndarray
    early: np.ndarray
    mu: float
    mass: float
    wedge: float
    lever: float
    dspin: float
    mobility: np.ndarray | None = None


def _binding(load: TaskLoad) -> tuple[np.ndarray, ...]:
    """The samples that bind the pad's mass: every sliding sample of the early window
    but its last 5 (a contact about to lose its force has none to carry); and the
    sliding samples of the rest of the run."""
    early = load.early & (np.cumsum(load.early[::-1])[::-1] > 5)
    on = load.sliding & early[:, None]
    late = load.sliding & ~load.early[:, None]
    return load.f_n[on], load.slip[on], load.f_n[late], load.slip[late]


def mobility_limit(s: MujocoSettings, load: TaskLoad) -> float:
    """The heaviest pad (kg) that keeps every binding sample of the early window
    (:func:`_binding`) loaded at ``s``'s contact; infinite without a sliding one."""
    f, v, _, _ = _binding(load)
    return float(np.min(pad_mass_limit(s, f, v, load.mu))) if f.size else np.inf


def mobile_pad_mass(s: MujocoSettings, load: TaskLoad) -> float:
    """The pad mass (kg) at ``s``'s contact: MOBILITY_SHARE of :func:`mobility_limit`,
    at most PAD_SHARE_MAX of the object's mass.  One pad mass serves the whole run; the
    early window is what must hold (after it, :func:`predicted_errors` says how many
    sliding samples the mass leaves without force)."""
    return float(min(PAD_SHARE_MAX * load.mass, MOBILITY_SHARE * mobility_limit(s, load)))


def predicted_errors(s: MujocoSettings, load: TaskLoad) -> dict:
    """The errors the choice predicts for ``s`` before the first analytic event: the
    depth the margins carry (m), the share of the later sliding samples that the pad is
    too heavy for (they would go without force), the contacts' compliance (m/N) and the
    |Δc| a force error of FORCE_ERROR_SHARE of the peak would make through it (m); |Δc|
    (m) from the law's error on the depth (moved by the wedge of the contact normals)
    and from Euler's lag of the object's rotation (times its lever); |Δψ| (rad) from
    Euler's lag."""
    depth = pad_penetration(s, load.f_n, load.slip, load.mu)
    deepest = float(np.max(depth[load.early])) if load.early.any() else 0.0
    lag = EULER_LAG * s.timestep
    _, _, f_late, v_late = _binding(load)
    lost = pad_mass_limit(s, f_late, v_late, load.mu) < s.pad_mass
    inner, outer = _impedance(s)
    peak = float(np.max(load.f_n[load.early])) if load.early.any() else 0.0
    return {
        "depth_m": deepest,
        "compliance_m_per_N": inner * outer / s.pad_mass,
        "c_per_force_error_m": load.wedge * inner * outer / s.pad_mass * FORCE_ERROR_SHARE * peak,
        "late_no_force": float(lost.mean()) if lost.size else 0.0,
        "c_m": LAW_ERROR * load.wedge * deepest + lag * load.lever * load.dspin,
        "psi_rad": lag * load.dspin,
    }


def _fields_record(s: MujocoSettings, names, pinned, reasons: dict) -> dict:
    """A choice's record of the fields ``names`` of ``s``: per field its value, its
    source (the scenario's table where ``pinned``, else automatic) and why, and which
    source applied (``mixed`` for both)."""
    fields = {
        name: {
            "value": getattr(s, name),
            "source": "scenario" if name in pinned else "automatic",
            "why": "the scenario's [mujoco] table" if name in pinned else reasons[name],
        }
        for name in names
    }
    sources = {f["source"] for f in fields.values()}
    return {"applied": sources.pop() if len(sources) == 1 else "mixed", "fields": fields}


def choose(
    base: MujocoSettings, load: TaskLoad, pinned=(), min_timestep: float = 0.0
) -> tuple[MujocoSettings, dict]:
    """The kinematic drive's settings for a task: the largest timestep of TIMESTEPS
    (each with t_c = 2·dt, the ε coupling as stiff, the pad mass that keeps the contacts
    mobile) whose predicted errors meet BUDGET_SHARE of BUDGET and whose depth stays within
    DEPTH_SHARE_MAX of solimp's width; the smallest (not below ``min_timestep``, s) if
    none does.  Fields in ``pinned`` (the scenario's own ``[mujoco]`` table) stay
    ``base``'s, and the choice works around them.

    Returns (the settings, the record: per chosen field its value, source and reason;
    the prediction; whether the budget is met)."""
    pinned = set(pinned)
    width = base.solimp_contact[2]

    def candidate(dt: float) -> MujocoSettings:
        kw = {}
        if "timestep" not in pinned:
            kw["timestep"] = dt
        step = kw.get("timestep", base.timestep)
        for name in ("solref_contact", "solref_coupling"):
            if name not in pinned:
                kw[name] = (2.0 * step, getattr(base, name)[1])
        s = dataclasses.replace(base, **kw)
        if "pad_mass" not in pinned:
            s = dataclasses.replace(s, pad_mass=mobile_pad_mass(s, load))
        return s

    # A pinned time constant t_c admits only steps with 2·dt ≤ t_c (MuJoCo's safe
    # limit): the choice looks among those (t_c/2 itself, if none of them is).
    top = min(
        [getattr(base, name)[0] / 2.0 for name in ("solref_contact", "solref_coupling")
         if name in pinned] or [math.inf]
    )  # fmt: skip
    admissible = [dt for dt in TIMESTEPS if dt <= top * (1 + 1e-12)] or [top]
    steps = [dt for dt in admissible if dt >= min_timestep] or [admissible[0]]
    steps = (base.timestep,) if "timestep" in pinned else tuple(steps)
    tried = []
    for dt in steps:
        s = candidate(dt)
        pred = predicted_errors(s, load)
        ok = (
            pred["c_m"] <= BUDGET_SHARE * BUDGET["c_m"]
            and pred["c_per_force_error_m"] <= BUDGET_SHARE * BUDGET["c_m"]
            and pred["psi_rad"] <= BUDGET_SHARE * BUDGET["psi_rad"]
            and pred["depth_m"] <= DEPTH_SHARE_MAX * width
        )
        tried.append((s, pred, ok))
        if ok:
            break
    s, pred, ok = tried[-1]
    reasons = {
        "timestep": "the largest of "
        + ", ".join(f"{x:g}" for x in steps)
        + f" s whose predicted |Δc|, |Δψ| (and the |Δc| of a force error of "
        f"{FORCE_ERROR_SHARE:g} of the peak) meet {BUDGET_SHARE:g} of the budget and whose "
        "depth stays within "
        f"{DEPTH_SHARE_MAX:g} of solimp's width",
        "solref_contact": "2·timestep, the stiffest contact MuJoCo accepts",
        "solref_coupling": "2·timestep: the ε coupling as stiff as MuJoCo accepts",
        "pad_mass": f"{MOBILITY_SHARE:g} of the lightest mobility limit f_n t_c d_max/(2 μ |v_t|) "
        f"of the sliding samples, at most {PAD_SHARE_MAX:g} of the object's mass",
    }
    return s, {
        **_fields_record(s, CHOSEN, pinned, reasons),
        "budget": dict(BUDGET),
        "aim": BUDGET_SHARE,
        "predicted": pred,
        "meets_budget": ok,
        "tried_timesteps": [t[0].timestep for t in tried],
    }


# ------------------------------------------------------------ the torque-driven contact
#: Under torque drive a sliding contact cycles: MuJoCo's glide (the cone multiplier's
#: μ b |v_t| in the normal row, b = 2/(d_max t_c)) accelerates the bodies apart
#: while the contact carries force, and only the contact's own force pulls them back
#: once it opens (at A_c f_n, A_c the closing mobility of
#: compare.run.choice.contact_mobility).  The gap's mean acceleration is zero, so the
#: contact is open for the share Λ = 2 μ |v_t| / (d_max t_c A_c f_n) of the time — no
#: timestep in it (measured: a finer step does not cure the rattle).  Checked on
#: MuJoCo over the built-ins and untuned disks at t_c 1e-3 … 1e-2 s: within ~1.5× of
#: the measured share from 0.1 % to 35 % (docs/mujoco-settings.md).  The torque
#: drive's t_c is the one at which the early window's mean Λ of the worse contact is
#: TORQUE_SHARE.
#: Half the 2 % that holding the contact allows: the law is within ~1.5× of MuJoCo.
TORQUE_SHARE = 0.01
#: The softest torque-drive contact (s), open loop and in feedback.  Open loop, from
#: about here MuJoCo's soft friction holds the sliding contacts sticking, where the
#: analytic ones slide (paper-disk replay at 1e-2 s: raw modes agree in 61–64 %, at
#: 7e-3 s in 99 %); a feedback loop drives the fingers along the planned motion and
#: keeps them sliding (closed loop at 1e-2 … 2e-2 s: paper-disk 95.7–97.3 / 99–100 %,
#: paper-hexagon 100 %; at 1e-2 s ellipse and pentagon ≥ 99 %).
TORQUE_TC_MAX = {"open loop": 7e-3, "feedback": 2e-2}
#: The smooth shapes' prism under torque drive, m: a contact sits on one of the
#: prism's vertices while the analytic contact point moves along the curve, up to half
#: a vertex spacing away — a lever-arm error f_n × offset on the object that the
#: open-loop replay integrates (ellipse at 1e-7 m: 30 µm, slip 13 % slow after 0.1 s
#: and raw modes 91 %; at 1e-8 m: 2.8 µm, 0.3 % and 97.6 %; docs/mujoco-settings.md).
TORQUE_CURVE_ERROR = 1e-8
#: The fields the torque drive sets (the rest stay the scenario's).
TORQUE_CHOSEN = ("solref_contact", "curve_error")


def torque_no_force_share(s: MujocoSettings, load: TaskLoad) -> np.ndarray:
    """Λ of each contact (:data:`TORQUE_SHARE`), the mean over the early window's
    samples (sticking samples glide not: |v_t| ≈ 0), at ``s``'s t_c and impedance."""
    tc_dmax, _ = _impedance(s)  # t_c d_max
    w = load.early & np.all(np.isfinite(load.mobility), axis=1)
    if not w.any():
        return np.zeros(2)
    f = np.maximum(load.f_n[w], 1e-9)
    lam = 2.0 * load.mu * np.abs(load.slip[w]) / (tc_dmax * load.mobility[w] * f)
    return np.mean(lam, axis=0)  # Λ ∝ 1/t_c (a share above 1: the contact never holds)


def torque_contact(
    base: MujocoSettings, load: TaskLoad, pinned=(), feedback: bool = False
) -> tuple[MujocoSettings, dict]:
    """The torque-driven modes' settings for a task: t_c at which the worse contact's
    predicted no-force share Λ is TORQUE_SHARE (:func:`torque_no_force_share`),
    within [2·timestep, TORQUE_TC_MAX] (``feedback``: a closed loop's bound, else the
    open loop's), and the smooth shapes' prism at TORQUE_CURVE_ERROR.  Fields in
    ``pinned`` stay ``base``'s.

    Returns (the settings, the record: per field its value, source and reason; the
    law's t_c; the predicted share at the chosen t_c)."""
    pinned = set(pinned)
    top = TORQUE_TC_MAX["feedback" if feedback else "open loop"]
    probe = dataclasses.replace(base, solref_contact=(top, base.solref_contact[1]))
    wanted = float(np.max(torque_no_force_share(probe, load))) * top / TORQUE_SHARE  # ∝ 1/t_c
    s = base
    if "solref_contact" not in pinned:
        tc = min(max(wanted, 2.0 * base.timestep), top)
        s = dataclasses.replace(s, solref_contact=(tc, base.solref_contact[1]))
    if "curve_error" not in pinned:
        s = dataclasses.replace(s, curve_error=min(base.curve_error, TORQUE_CURVE_ERROR))
    reasons = {
        "solref_contact": f"the time constant at which the rattle law Λ = 2μ|v_t|/(d_max t_c "
        f"A_c f_n) of the worse contact is {TORQUE_SHARE:g} over the early window, within "
        f"[2·timestep, {top:g} s] (softer, MuJoCo's friction holds sliding contacts "
        "sticking" + ("" if feedback else " open loop") + ")",
        "curve_error": "a smooth shape's prism fine enough that the contact's vertex stays "
        "within a few µm of the analytic contact point (its lever arm)",
    }
    return s, {
        "drive": "torque",
        **_fields_record(s, TORQUE_CHOSEN, pinned, reasons),
        "law_tc_s": wanted,
        "aim_no_force": TORQUE_SHARE,
        "predicted_no_force": torque_no_force_share(s, load).tolist(),
        "within_bounds": bool(2.0 * base.timestep <= wanted <= top),
    }
