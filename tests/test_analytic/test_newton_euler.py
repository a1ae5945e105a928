"""Independent Newton–Euler check of the contact-force closed forms (paper §IV).

What is checked: :func:`analytic.contact.force_map` — sliding, eqs. (18)–(26), and
rolling, eqs. (27)–(41) as corrected — together with :func:`rolling_rate` (eq. (29))
and the object velocity of eq. (8), against a solve that shares none of their
derivation.  Nothing below uses ``c_z``, ``c_zz``, ``r_z``, ``r_zz``, ``q``,
``accel_bias`` or any internal of :mod:`analytic.contact` to *build* the system; those
are only the quantities under test.  The inputs are basic data: the hand's
parameters, θ, ψ, the contact hypothesis, the shape's ``point``/``d1``/``d2`` (smooth)
or its vertex ``z_k`` (polygon), and link frames from our own trigonometry.

Derivation ("contact coordinates", a holonomic formulation)
-----------------------------------------------------------
The object is a free planar rigid body with configuration (c, ψ); R = R(ψ), J the
rotation by +90°, so Ṙ = ψ̇ J R and J² = −I.  Finger i (S_i = ±1, the paper's ±,
+1 for F_1) touches with link angle φ_i = α + θ_i (upper) or α + β + (1+ε)θ_i (lower),
η_i = dφ_i/dθ_i, and

    l̂_i = (−cos φ_i, −S_i sin φ_i),   m̂_i = (S_i sin φ_i, −cos φ_i),
    δ_i = o_i (upper)  or  o_i + ℓ_u (−S_i cos(α+θ_i), −sin(α+θ_i)) (lower).

Primes are θ_i-derivatives, written out from the trigonometry (l̂'' = −η² l̂, etc.).
For each contact introduce the curve parameter s_i (a smooth shape γ(s); a polygon
contact is the fixed vertex γ = z_k and has no s_i) and the link distance d_i:

    C_i = c + R γ(s_i) − δ_i(θ_i) − S_i d_i l̂_i(θ_i) = 0        (the points coincide)
    T_i = m̂_i(θ_i) · R γ'(s_i) = 0                              (tangency, eq. (11))

Position: T_i(s_i) = 0 by Newton's method (seeded by the code's root, converged on
ours, with the supporting orientation R n̂ = +m̂), then C_1 = C_2 = 0 is linear in
(c, d_1, d_2).

Rolling.  With u_i = R γ'(s_i) = |γ'| l̂_i at the contact (R t̂ = l̂), Ċ_i = 0 gives the
relative velocity of the object's and the link's material points at p_i:

    (v + ψ̇ J R γ_i) − (δ_i' + S_i d_i l̂_i') θ̇_i = (S_i ḋ_i − |γ'| ṡ_i) l̂_i,

so the slip (v_obj − v_fin)·l̂_i is S_i ḋ_i − |γ'(s_i)| ṡ_i, and sticking is
``|γ'(s_i)| ṡ_i = S_i ḋ_i`` (a polygon vertex: ḋ_i = 0); differentiated once more,
``|γ'| s̈_i + (γ'·γ''/|γ'|) ṡ_i² − S_i d̈_i = 0`` (vertex: d̈_i = 0).

Velocity level (given θ̇, and ψ̇ when both contacts slide; ψ̇ is an unknown when one
contact sticks):

    Ċ_i:  v + ψ̇ J Rγ_i + Rγ_i' ṡ_i − S_i ḋ_i l̂_i = (δ_i' + S_i d_i l̂_i') θ̇_i
    Ṫ_i:  (m̂_i·Rγ_i'') ṡ_i + ψ̇ m̂_i·J Rγ_i' = −(m̂_i'·Rγ_i') θ̇_i

Acceleration level (given θ̈): one linear system in (c̈, ψ̈, s̈_i, d̈_i, f_1m, f_2m, and
f_il for a sticking contact), with f_i = f_im m̂_i + f_il l̂_i and f_jl = μσ_j f_jm at a
sliding contact:

    Newton  m c̈ − f_1 − f_2 = m g
    Euler   ρ ψ̈ − Σ_i (Rγ_i) × f_i = 0          ((p_i − c) × f_i with p_i − c = Rγ_i)
    C̈_i:  c̈ + ψ̈ JRγ_i + Rγ_i' s̈_i − S_i l̂_i d̈_i − S_i d_i l̂_i' θ̈_i − δ_i' θ̈_i
           = ψ̇² Rγ_i − 2ψ̇ JRγ_i' ṡ_i − Rγ_i'' ṡ_i² + δ_i'' θ̇_i²
             + 2 S_i ḋ_i l̂_i' θ̇_i + S_i d_i l̂_i'' θ̇_i²
    T̈_i:  (m̂_i·Rγ_i'') s̈_i + ψ̈ m̂_i·J u_i
           = −[θ̈_i m̂_i'·u_i + θ̇_i² m̂_i''·u_i + 2θ̇_i m̂_i'·u̇_i
               + m̂_i·(ψ̇ J u̇_i + ψ̇ JRγ_i'' ṡ_i + Rγ_i''' ṡ_i²)],
           u̇_i = ψ̇ J u_i + Rγ_i'' ṡ_i
    sticking at i: the differentiated rolling condition above.

That is 9 unknowns and equations for two sliding smooth contacts (10 with one
sticking), 7 (8) for a polygon.  γ''' enters only s̈_i, never the forces (s̈_i and d̈_i
reach C̈_i only along l̂_i, where the l̂ row fixes d̈_i); for the Disk and Ellipse
parametrisations γ''' = −γ', for other smooth shapes a difference of γ'' (:func:`_gamma3`).

Tolerances (relative, ``analytic.tolerances.INDEPENDENT_SOLVE``): the two sides are
different linear systems (2×2 closed forms against a 7–10 unknown dense solve); both
carry rounding of order eps × condition number.  The error of either side is set by
the largest terms in its equations, not by the result, which can pass through zero
(a normal force, ψ̈), so each comparison is relative to the result's norm *plus* a
physical scale: m|g| for forces (gravity is the load every state carries), |g| for
v̇, and m|g|·size/ρ for ψ̈ (the angular acceleration gravity's load produces at a lever
arm of the object's size).
"""

from __future__ import annotations

import dataclasses
import functools
from typing import NamedTuple

import numpy as np
import pytest

from analytic import tolerances as tol
from analytic.contact import Mode, contact_velocity, force_map, rolling_rate
from analytic.kinematics import Link
from analytic.shapes import Disk, Ellipse, Polygon
from conftest import SYSTEMS, sample_states

#: Seeded states per shape (the brief asks for at least 100).
N_STATES = 100
#: Seed of :func:`sample_states` and of the random joint accelerations.
SEED = 20240611
#: Standard deviation of the random θ̈, rad/s² (ℓ θ̈ ≈ 1 m/s², a tenth of |g|: the
#: θ̈-dependent part B θ̈ of the forces is exercised, not swamped by gravity).
DDTHETA_SCALE = 10.0
#: Relative agreement of two independently derived linear solves (see module docstring).
RTOL = tol.INDEPENDENT_SOLVE
#: Newton iterations on the tangency root; quadratic convergence reaches rounding in < 10.
NEWTON_ITERATIONS = 50
#: Step size at which the tangency Newton iteration is converged, in the curve parameter
#: (dimensionless angle-like u of Disk/Ellipse): rounding of u near 2π is ~1e-15.
NEWTON_STEP = 1e-14

SLIDING_PAIRS = [
    (Mode.SLIDE_POS, Mode.SLIDE_POS),
    (Mode.SLIDE_POS, Mode.SLIDE_NEG),
    (Mode.SLIDE_NEG, Mode.SLIDE_POS),
    (Mode.SLIDE_NEG, Mode.SLIDE_NEG),
]
ROLLING_PAIRS = [
    (Mode.STICK, Mode.SLIDE_POS),
    (Mode.STICK, Mode.SLIDE_NEG),
    (Mode.SLIDE_POS, Mode.STICK),
    (Mode.SLIDE_NEG, Mode.STICK),
]
MODE_PAIRS = SLIDING_PAIRS + ROLLING_PAIRS
SIDES = (1.0, -1.0)  # the paper's ±: +1 for F_1, −1 for F_2
_J = np.array([[0.0, -1.0], [1.0, 0.0]])


def _mode_id(modes) -> str:
    return ",".join(m.value for m in modes)


# ------------------------------------------------------------------ own kinematics


def _rot(psi: float) -> np.ndarray:
    c, s = np.cos(psi), np.sin(psi)
    return np.array([[c, -s], [s, c]])


def _cross(a, b) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


class LinkFrame(NamedTuple):
    """One finger's contact link and base point with θ_i-derivatives (own trigonometry)."""

    side: float
    lhat: np.ndarray
    dl: np.ndarray
    ddl: np.ndarray
    mhat: np.ndarray
    dm: np.ndarray
    ddm: np.ndarray
    delta: np.ndarray
    ddelta: np.ndarray
    dddelta: np.ndarray


def _link_frame(hand, i: int, link: Link, theta: float) -> LinkFrame:
    """l̂, m̂ (eq. (2)) and δ (eq. (4)) of finger i and their first two θ_i-derivatives."""
    S = SIDES[i]
    o = np.array([-S * 0.5 * hand.palm_width, 0.0])
    if link == Link.LOWER:
        eta = 1.0 + hand.epsilon
        phi = hand.alpha + hand.beta + eta * theta
        a = hand.alpha + theta
        ca, sa = np.cos(a), np.sin(a)
        delta = o + hand.l_u * np.array([-S * ca, -sa])
        ddelta = hand.l_u * np.array([S * sa, -ca])
        dddelta = hand.l_u * np.array([S * ca, sa])
    else:
        eta = 1.0
        phi = hand.alpha + theta
        delta, ddelta, dddelta = o, np.zeros(2), np.zeros(2)
    c, s = np.cos(phi), np.sin(phi)
    return LinkFrame(
        side=S,
        lhat=np.array([-c, -S * s]),
        dl=eta * np.array([s, -S * c]),
        ddl=eta**2 * np.array([c, S * s]),
        mhat=np.array([S * s, -c]),
        dm=eta * np.array([S * c, s]),
        ddm=eta**2 * np.array([-S * s, c]),
        delta=delta,
        ddelta=ddelta,
        dddelta=dddelta,
    )


#: Step in u of the five-point difference of γ'' that gives γ''' for a smooth shape
#: without a closed form: its truncation (h⁴/30 |γ⁽⁷⁾|) and rounding (ε|γ''|/h) are
#: ~1e-13 of |γ'''| on curves a few cm across, far inside RTOL.
GAMMA3_STEP = 1e-3


def _gamma3(shape, u: float) -> np.ndarray:
    """γ'''(u): for r(cos u, sin u) and (a cos u, b sin u) it is −γ'(u); for any other
    smooth shape (a newly registered one) the five-point central difference of its
    γ''(u), which shares nothing with the code under test but γ'' itself."""
    if isinstance(shape, Disk | Ellipse):
        return -np.asarray(shape.d1(u), dtype=float)
    h = GAMMA3_STEP
    d2 = [np.asarray(shape.d2(u + k * h), dtype=float) for k in (-2, -1, 1, 2)]
    return (d2[0] - 8 * d2[1] + 8 * d2[2] - d2[3]) / (12 * h)


class Contact(NamedTuple):
    """Contact i at the state: link frame, body-frame γ and its s-derivatives, s_i, d_i."""

    fr: LinkFrame
    g0: np.ndarray
    g1: np.ndarray | None  # None at a polygon vertex
    g2: np.ndarray | None
    g3: np.ndarray | None
    s: float | None
    d: float

    @property
    def smooth(self) -> bool:
        return self.g1 is not None


class Config(NamedTuple):
    """Position-level solution of C_i = 0, T_i = 0 at (θ, ψ)."""

    theta: np.ndarray
    psi: float
    R: np.ndarray
    c: np.ndarray
    contacts: tuple[Contact, Contact]


def solve_position(system, zeta, hyp, s_seed) -> Config:
    """Solve T_i(s_i) = 0 (Newton, from ``s_seed``) and then C_i = 0 for (c, d_1, d_2)."""
    obj, hand = system.obj, system.hand
    theta, psi = np.asarray(zeta[:2], dtype=float), float(zeta[2])
    R = _rot(psi)
    frames = [_link_frame(hand, i, hyp.links[i], theta[i]) for i in range(2)]
    gammas = []
    for i, fr in enumerate(frames):
        if isinstance(obj, Polygon):
            gammas.append((obj.z[hyp.vertices[i]], None, None, None, None))
            continue
        u = float(s_seed[i])
        for _ in range(NEWTON_ITERATIONS):
            du = -(fr.mhat @ R @ obj.d1(u)) / (fr.mhat @ R @ obj.d2(u))
            u += du
            if abs(du) < NEWTON_STEP:
                break
        else:
            raise AssertionError(f"tangency Newton did not converge at contact {i + 1}")
        g1 = np.asarray(obj.d1(u), dtype=float)
        # The supporting root: the inward normal J t̂ maps to +m̂ (not the far side).
        assert fr.mhat @ R @ _J @ g1 / np.linalg.norm(g1) > 0.5
        gammas.append(
            (np.asarray(obj.point(u), float), g1, np.asarray(obj.d2(u), float), _gamma3(obj, u), u)
        )
    # C_i = 0:  c − S_i d_i l̂_i = δ_i − Rγ_i, unknowns (c, d_1, d_2).
    A = np.zeros((4, 4))
    b = np.zeros(4)
    for i, fr in enumerate(frames):
        A[2 * i : 2 * i + 2, :2] = np.eye(2)
        A[2 * i : 2 * i + 2, 2 + i] = -fr.side * fr.lhat
        b[2 * i : 2 * i + 2] = fr.delta - R @ gammas[i][0]
    x = np.linalg.solve(A, b)
    contacts = tuple(
        Contact(fr, g[0], g[1], g[2], g[3], g[4], float(x[2 + i]))
        for i, (fr, g) in enumerate(zip(frames, gammas, strict=True))
    )
    return Config(theta, psi, R, x[:2], contacts)


class _Linear:
    """A dense square linear system assembled from equations over named unknown blocks."""

    def __init__(self, sizes: dict[str, int]):
        self.cols, n = {}, 0
        for name, size in sizes.items():
            self.cols[name] = slice(n, n + size)
            n += size
        self.n = n
        self.rows: list[np.ndarray] = []
        self.rhs: list[np.ndarray] = []

    def add(self, terms: dict, rhs) -> None:
        rhs = np.atleast_1d(np.asarray(rhs, dtype=float))
        row = np.zeros((rhs.size, self.n))
        for name, coef in terms.items():
            row[:, self.cols[name]] += np.asarray(coef, dtype=float).reshape(rhs.size, -1)
        self.rows.append(row)
        self.rhs.append(rhs)

    def solve(self) -> dict[str, np.ndarray]:
        A, b = np.vstack(self.rows), np.concatenate(self.rhs)
        assert A.shape == (self.n, self.n), f"{A.shape[0]} equations for {self.n} unknowns"
        x = np.linalg.solve(A, b)
        return {name: x[sl] for name, sl in self.cols.items()}


class Velocity(NamedTuple):
    v: np.ndarray
    psid: float
    sdot: np.ndarray  # NaN at a vertex
    ddot: np.ndarray


def solve_velocity(conf: Config, dtheta, psid=None, stick: int | None = None) -> Velocity:
    """The first time derivatives of C_i, T_i (and of the rolling condition at ``stick``).

    ``psid`` is given when both contacts slide; with a sticking contact it is solved.
    """
    R = conf.R
    sizes = {"v": 2, "d0": 1, "d1": 1}
    sizes.update({f"s{i}": 1 for i, ct in enumerate(conf.contacts) if ct.smooth})
    if stick is not None:
        sizes["psi"] = 1
    eqs = _Linear(sizes)
    for i, ct in enumerate(conf.contacts):
        fr, th = ct.fr, dtheta[i]
        JRg = _J @ R @ ct.g0
        terms = {"v": np.eye(2), f"d{i}": -fr.side * fr.lhat}
        rhs = (fr.ddelta + fr.side * ct.d * fr.dl) * th
        if stick is not None:
            terms["psi"] = JRg
        else:
            rhs = rhs - psid * JRg
        if ct.smooth:
            terms[f"s{i}"] = R @ ct.g1
        eqs.add(terms, rhs)
        if ct.smooth:
            terms = {f"s{i}": fr.mhat @ R @ ct.g2}
            rhs = -(fr.dm @ R @ ct.g1) * th
            if stick is not None:
                terms["psi"] = fr.mhat @ _J @ R @ ct.g1
            else:
                rhs -= psid * (fr.mhat @ _J @ R @ ct.g1)
            eqs.add(terms, rhs)
    if stick is not None:
        ct = conf.contacts[stick]
        terms = {f"d{stick}": -ct.fr.side}
        if ct.smooth:
            terms[f"s{stick}"] = np.linalg.norm(ct.g1)
        eqs.add(terms, 0.0)
    x = eqs.solve()
    sdot = np.array([x[f"s{i}"][0] if f"s{i}" in x else np.nan for i in range(2)])
    return Velocity(
        x["v"],
        float(x["psi"][0]) if stick is not None else float(psid),
        sdot,
        np.array([x["d0"][0], x["d1"][0]]),
    )


class Acceleration(NamedTuple):
    a: np.ndarray  # c̈
    psidd: float
    forces: np.ndarray  # (2, 2) world-frame force on the object from finger k


def solve_acceleration(system, conf: Config, vel: Velocity, dtheta, ddtheta, modes):
    """Newton, Euler, C̈_i = 0, T̈_i = 0, Coulomb (and rolling at a sticking contact)."""
    obj, mu, g = system.obj, system.mu, system.g
    m, rho = obj.m, obj.rho
    R, w = conf.R, vel.psid
    sizes = {"a": 2, "psi": 1, "d0": 1, "d1": 1, "fm0": 1, "fm1": 1}
    sizes.update({f"s{i}": 1 for i, ct in enumerate(conf.contacts) if ct.smooth})
    sizes.update({f"fl{i}": 1 for i in range(2) if modes[i] == Mode.STICK})
    eqs = _Linear(sizes)
    # Forces: f_i = f_im m̂_i + f_il l̂_i, f_il = μσ_i f_im when sliding.
    dirs = {}
    for i, ct in enumerate(conf.contacts):
        fr = ct.fr
        if modes[i] == Mode.STICK:
            dirs[f"fm{i}"], dirs[f"fl{i}"] = fr.mhat, fr.lhat
        else:
            dirs[f"fm{i}"] = fr.mhat + mu * modes[i].sigma * fr.lhat
    arm = {k: R @ conf.contacts[int(k[-1])].g0 for k in dirs}
    eqs.add({"a": m * np.eye(2), **{k: -u for k, u in dirs.items()}}, m * g)  # Newton
    eqs.add({"psi": rho, **{k: -_cross(arm[k], u) for k, u in dirs.items()}}, 0.0)  # Euler
    for i, ct in enumerate(conf.contacts):
        fr, th, thd = ct.fr, dtheta[i], ddtheta[i]
        S, d, dd, sd = fr.side, ct.d, vel.ddot[i], vel.sdot[i]
        Rg = R @ ct.g0
        terms = {"a": np.eye(2), "psi": _J @ Rg, f"d{i}": -S * fr.lhat}
        rhs = (
            w**2 * Rg
            + fr.dddelta * th**2
            + fr.ddelta * thd
            + 2.0 * S * dd * fr.dl * th
            + S * d * (fr.ddl * th**2 + fr.dl * thd)
        )
        if ct.smooth:
            u, Rg2 = R @ ct.g1, R @ ct.g2
            terms[f"s{i}"] = u
            rhs = rhs - 2.0 * w * (_J @ u) * sd - Rg2 * sd**2
        eqs.add(terms, rhs)  # C̈_i
        if ct.smooth:
            u_dot = w * (_J @ u) + Rg2 * sd
            rhs = -(
                thd * (fr.dm @ u)
                + th**2 * (fr.ddm @ u)
                + 2.0 * th * (fr.dm @ u_dot)
                + fr.mhat @ (w * (_J @ u_dot) + w * (_J @ Rg2) * sd + R @ ct.g3 * sd**2)
            )
            eqs.add({f"s{i}": fr.mhat @ Rg2, "psi": fr.mhat @ _J @ u}, rhs)  # T̈_i
        if modes[i] == Mode.STICK:
            if ct.smooth:
                speed = np.linalg.norm(ct.g1)
                eqs.add({f"s{i}": speed, f"d{i}": -S}, -(ct.g1 @ ct.g2) / speed * sd**2)
            else:
                eqs.add({f"d{i}": 1.0}, 0.0)
    x = eqs.solve()
    forces = np.array(
        [sum(x[k][0] * u for k, u in dirs.items() if int(k[-1]) == i) for i in range(2)]
    )
    return Acceleration(x["a"], float(x["psi"][0]), forces)


# ------------------------------------------------------------------ harness


def _rel(a, b, scale: float) -> float:
    """|a − b| relative to |b| plus a physical ``scale`` (module docstring)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.linalg.norm(a - b) / (np.linalg.norm(b) + scale))


def _scales(system) -> tuple[float, float, float]:
    """(force, ψ̈, v̇) scales: m|g|, m|g|·size/ρ, |g|."""
    obj, g = system.obj, float(np.linalg.norm(system.g))
    return obj.m * g, obj.m * g * obj.size / obj.rho, g


class Case(NamedTuple):
    """One sampled state with our own position solve and a random θ̈."""

    geom: object
    dzeta: np.ndarray
    conf: Config
    ddtheta: np.ndarray


@functools.cache
def _cases(name: str) -> tuple[Case, ...]:
    system = SYSTEMS[name]
    rng = np.random.default_rng(SEED + 1)
    out = []
    for geom, dzeta in sample_states(system, N_STATES, SEED):
        conf = solve_position(system, geom.zeta, geom.hyp, geom.sup.s)
        out.append(Case(geom, dzeta, conf, DDTHETA_SCALE * rng.normal(size=2)))
    return tuple(out)


def _system_name(system) -> str:
    return next(k for k, v in SYSTEMS.items() if v is system)


def _consistent_dzeta(case: Case, modes) -> tuple[np.ndarray, Velocity]:
    """ζ̇ for the mode pair: the sampled ψ̇ when sliding, our rolling ψ̇ when sticking."""
    th = case.dzeta[:2]
    if Mode.STICK in modes:
        vel = solve_velocity(case.conf, th, stick=modes.index(Mode.STICK))
        return np.array([th[0], th[1], vel.psid]), vel
    return case.dzeta, solve_velocity(case.conf, th, psid=case.dzeta[2])


def _exact_and_ours(system, case: Case, modes, variant_system=None):
    dzeta, vel = _consistent_dzeta(case, modes)
    fmap = force_map(variant_system or system, case.geom, dzeta, modes)
    ours = solve_acceleration(system, case.conf, vel, dzeta[:2], case.ddtheta, modes)
    return fmap, ours


# ------------------------------------------------------------------ tests


def test_position_solve_matches_geometry(system):
    """Our C_i = T_i = 0 solve reproduces eq. (7)'s c and eq. (5)'s d_i, p_i."""
    for case in _cases(_system_name(system)):
        conf, geom = case.conf, case.geom
        assert np.linalg.norm(conf.c - geom.c) <= tol.GEOMETRY, (conf.c, geom.c)
        d = np.array([ct.d for ct in conf.contacts])
        assert np.allclose(d, geom.d, rtol=0.0, atol=tol.GEOMETRY)
        p = conf.c + np.array([conf.R @ ct.g0 for ct in conf.contacts])
        assert np.allclose(p, geom.p, rtol=0.0, atol=tol.GEOMETRY)


def test_velocity_matches_eq8_and_rolling_rate(system):
    """v from the Ċ_i, Ṫ_i solve equals c_z ζ̇ (eq. (8)); its slip S ḋ − |γ'|ṡ equals
    contact_velocity's; with contact i sticking, the solved ψ̇ equals rolling_rate's
    e·θ̇ (eq. (29)) and v again equals c_z ζ̇ at that ψ̇."""
    # m/s: the speed gravity gives in 10 ms (~0.1 m/s, the order of the sampled ℓ|θ̇|),
    # a floor for velocities that pass through zero.
    v_scale = float(np.linalg.norm(system.g)) * 1e-2
    for case in _cases(_system_name(system)):
        geom, conf, th = case.geom, case.conf, case.dzeta[:2]
        vel = solve_velocity(conf, th, psid=case.dzeta[2])
        v_ref = geom.c_z @ case.dzeta
        assert _rel(vel.v, v_ref, v_scale) <= RTOL, (vel.v, v_ref)
        speed = np.array([np.linalg.norm(ct.g1) if ct.smooth else 0.0 for ct in conf.contacts])
        slip = np.array(SIDES) * vel.ddot - speed * np.nan_to_num(vel.sdot)
        cv = contact_velocity(system, geom, case.dzeta)
        assert _rel(slip, cv.slip, v_scale) <= RTOL, (slip, cv.slip)
        for i in range(2):
            rol = solve_velocity(conf, th, stick=i)
            _, e, _ = rolling_rate(geom, i)
            psid_scale = v_scale / system.obj.size
            assert _rel(rol.psid, e @ th, psid_scale) <= RTOL, (i, rol.psid, e @ th)
            dz = np.array([th[0], th[1], rol.psid])
            assert _rel(rol.v, geom.c_z @ dz, v_scale) <= RTOL
            slip_i = SIDES[i] * rol.ddot[i] - speed[i] * np.nan_to_num(rol.sdot[i])
            assert abs(slip_i) <= RTOL * v_scale


@pytest.mark.parametrize("modes", MODE_PAIRS, ids=_mode_id)
def test_force_map_matches_newton_euler(system, modes):
    """force_map (exact variant): forces B θ̈ + s + t, ψ̈ = e·θ̈ + e1 and v̇ = D θ̈ + dv
    equal the Newton–Euler solve in contact coordinates, at every sampled state."""
    f_scale, a_scale, v_scale = _scales(system)
    worst = {"force": 0.0, "psidd": 0.0, "vdot": 0.0}
    for case in _cases(_system_name(system)):
        fmap, ours = _exact_and_ours(system, case, modes)
        errs = {
            "force": _rel(fmap.forces(case.ddtheta), ours.forces, f_scale),
            "psidd": _rel(fmap.e @ case.ddtheta + fmap.e1, ours.psidd, a_scale),
            "vdot": _rel(fmap.D @ case.ddtheta + fmap.dv, ours.a, v_scale),
        }
        bad = {k: v for k, v in errs.items() if not v <= RTOL}
        assert not bad, (
            f"{_mode_id(modes)} at ζ = {case.geom.zeta.tolist()}, ζ̇ = {case.dzeta.tolist()}, "
            f"θ̈ = {case.ddtheta.tolist()}: relative errors {bad}"
        )
        worst = {k: max(worst[k], errs[k]) for k in worst}
    print(f"\n{_system_name(system)} {_mode_id(modes)} worst relative error: {worst}")


def test_disk_paper_variant_equals_exact():
    """For a disk γ_i ∥ n̂_i, so the paper's torque arm r_i l̂_i is exact: both variants agree."""
    system = SYSTEMS["disk"]
    paper = dataclasses.replace(system, variant="paper")
    f_scale, a_scale, v_scale = _scales(system)
    for modes in MODE_PAIRS:
        for case in _cases("disk"):
            dzeta, _ = _consistent_dzeta(case, modes)
            fe = force_map(system, case.geom, dzeta, modes)
            fp = force_map(paper, case.geom, dzeta, modes)
            th = case.ddtheta
            assert _rel(fp.forces(th), fe.forces(th), f_scale) <= RTOL
            assert _rel(fp.e @ th + fp.e1, fe.e @ th + fe.e1, a_scale) <= RTOL
            assert _rel(fp.D @ th + fp.dv, fe.D @ th + fe.dv, v_scale) <= RTOL


@pytest.mark.parametrize("name", ["ellipse", "pentagon", "concave_hexagon"])
def test_paper_variant_deviation(name):
    """How far the paper's torque arm (E3, E5) moves the forces and ψ̈ off the exact ones.

    Records max, 90th percentile and median over the sampled states and the mode pairs
    of each kind (print; run with -s): the plain relative difference |Δ|/|exact| and the
    scaled one |Δ|/(|exact| + scale) of the tolerances.  Asserts that they are finite;
    that the forces, and ψ̈ when sliding, differ well above the solve tolerance (the
    shape is not a disk); and that ψ̈ when rolling does not differ at all — it is fixed
    by the rolling kinematics (31), which only use the l̂ part of (17), exact in both.
    """
    system = SYSTEMS[name]
    paper = dataclasses.replace(system, variant="paper")
    f_scale, a_scale, _ = _scales(system)
    print(f"\npaper vs exact, {name} ({N_STATES} states x 4 mode pairs per kind):")
    for kind, pairs in (("sliding", SLIDING_PAIRS), ("rolling", ROLLING_PAIRS)):
        rows = {"force": [], "force_scaled": [], "psidd": [], "psidd_scaled": []}
        for modes in pairs:
            for case in _cases(name):
                dzeta, _ = _consistent_dzeta(case, modes)
                fe = force_map(system, case.geom, dzeta, modes)
                fp = force_map(paper, case.geom, dzeta, modes)
                th = case.ddtheta
                f_e, f_p = fe.forces(th), fp.forces(th)
                a_e, a_p = fe.e @ th + fe.e1, fp.e @ th + fp.e1
                rows["force"].append(_rel(f_p, f_e, 0.0))
                rows["force_scaled"].append(_rel(f_p, f_e, f_scale))
                rows["psidd"].append(_rel(a_p, a_e, 0.0))
                rows["psidd_scaled"].append(_rel(a_p, a_e, a_scale))
        for key, vals in rows.items():
            vals = np.asarray(vals)
            print(
                f"  {kind:8s} {key:13s} max {vals.max():.3e}  "
                f"p90 {np.quantile(vals, 0.9):.3e}  median {np.median(vals):.3e}"
            )
            assert np.all(np.isfinite(vals)), (kind, key)
            if kind == "rolling" and key.startswith("psidd"):
                assert vals.max() <= RTOL, (kind, key, vals.max())
            else:
                assert np.median(vals) > 1e3 * RTOL, (kind, key, np.median(vals))
