"""MuJoCo runs of a scenario against its analytic run: the comparison modes.

- ``kinematic``: MuJoCo's fingers follow the analytic θ(t) (pinned upper joints,
  :meth:`mujoco_model.plant.Plant.run_prescribed`), their contact faces on normal-only
  pads that give MuJoCo's sliding contact the normal mobility it needs; the object
  answers to contact alone.
- ``kinematic-rigid``: the same with the faces fixed to the links — the rigid drive,
  under which MuJoCo's sliding contacts separate (the artefact the summary measures).
- ``replay``: the analytic τ(t) is applied open loop from the same initial state.
- ``closed-loop``: the paper's PD law (50) on MuJoCo's measured state at a control rate,
  with the analytic 𝓜, 𝒞, 𝒩 of the contact mode — the analytic run's predicted mode
  at that time, or the mode MuJoCo's contacts show (``mode_source``).

Both return the MuJoCo run as columns on the analytic run's sample times, named like
the analytic table (``analytic.tabulate.trajectory``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import mujoco
import numpy as np

import mujoco_model.preload
from analytic import jit
from analytic.contact import Mode
from analytic.control import PDDriver, pd_instant_torque
from analytic.errors import TwofingerError
from analytic.geometry import Hypothesis, check_vertices
from analytic.hybrid import HybridMode
from analytic.kinematics import Link, link_frames
from analytic.state import pack
from compare.run import modes
from compare.run.analytic_run import AnalyticRun
from compare.run.choice import choose_settings, torque_settings
from compare.run.options import RunOptions
from compare.run.scenario import Scenario
from mujoco_model.compliance import object_damper, pad_penetration
from mujoco_model.plant import Plant, PlantError
from mujoco_model.prescribe import Damper, prescribe
from mujoco_model.settings import Perturbation


class MujocoRunError(PlantError):
    """The MuJoCo side diverged mid-run.

    Attributes:
        t: when (s); columns: the run up to then on the analytic grid (or None);
        plant: the plant it ran on.
    """

    def __init__(self, message: str, t, columns: dict | None, plant: Plant):
        super().__init__(message, t)
        self.columns, self.plant = columns, plant


#: The MuJoCo drive of each comparison mode (:data:`compare.run.modes.MODES`), by name:
#: ``fn(run: Drive) -> (first, step_all)`` — ``first()`` sets the first step's drive on
#: the plant (for the pre-loaded start), ``step_all()`` steps the whole run and returns
#: the plant record.
DRIVERS: dict[str, Callable] = {}


def drive(*names: str) -> Callable:
    """Register a function as the MuJoCo drive of the comparison modes ``names``: each a
    registered mode (:data:`compare.run.modes.MODES`) without a drive yet, else an
    error at import."""

    def register(fn: Callable) -> Callable:
        for name in names:
            modes.get(name)
            if name in DRIVERS:
                raise ValueError(f"comparison mode {name!r} has two MuJoCo drives")
            DRIVERS[name] = fn
        return fn

    return register


@dataclasses.dataclass(frozen=True)
class Drive:
    """What a drive needs: the analytic run, the plant, the number of MuJoCo steps, the
    run's options (the closed loop's rate and mode source), the steps' start times
    ``tk`` (s), the analytic τ(t) at them (``ctrl``, (nstep, 2), N m) and the loop's
    perturbations."""

    ref: AnalyticRun
    plant: Plant
    nstep: int
    options: RunOptions
    tk: np.ndarray
    ctrl: np.ndarray
    loop: LoopPerturbation

    def torque0(self) -> None:
        """The first step's torque: the PD law on the analytic start is the analytic τ(0)."""
        self.plant.data.ctrl[:] = self.ctrl[0]


#: MuJoCo's state columns: (column, qpos or dof, joint).
_STATE = (
    ("theta1", "qpos", "f1_upper"),
    ("theta2", "qpos", "f2_upper"),
    ("dtheta1", "dof", "f1_upper"),
    ("dtheta2", "dof", "f2_upper"),
    ("cx", "qpos", "object_x"),
    ("cy", "qpos", "object_y"),
    ("psi", "qpos", "object_rot"),
    ("vx", "dof", "object_x"),
    ("vy", "dof", "object_y"),
    ("dpsi", "dof", "object_rot"),
)


def _columns(plant: Plant, out: dict, t_grid: np.ndarray, epsilon: float) -> dict:
    """Resample a plant record onto the analytic grid (nearest step at or before), as
    the columns :data:`compare.schema.COLUMNS` names.

    The coupling residual is q_lower − ε q_upper with the *analytic* model's ε: the
    paper's coupling law that MuJoCo's equality should keep."""
    ix = plant.ix
    dt = plant.model.opt.timestep
    # States at t_all[k]: the initial one, then the one after each step; readings k
    # describe the state at t_all[k] (MuJoCo computes them before integrating).
    t_all = np.r_[out["t0"], out["t"]]
    k_state = np.clip(np.searchsorted(t_all, t_grid - 0.5 * dt), 0, len(t_all) - 1)
    k_read = np.minimum(k_state, len(out["t"]) - 1)
    q = np.vstack([out["qpos0"], out["qpos"]])[k_state]
    v = np.vstack([out["qvel0"], out["qvel"]])[k_state]
    col = {"t": t_grid}
    for name, kind, joint in _STATE:
        col[name] = (q if kind == "qpos" else v)[:, getattr(ix, kind)[joint]]
    for i in (0, 1):
        col.update(_contact_columns(out, k_read, i))
        # every step's reading between two samples, not only the sample's: a contact
        # open for a step or two between samples is counted (a short window's shares
        # are otherwise a few samples' worth)
        none = np.r_[0, np.cumsum(np.asarray(out["mode"])[:, i] == "none")]
        prev = np.r_[-1, k_read[:-1]]
        span = np.maximum(k_read - prev, 1)
        col[f"no_force_steps{i + 1}"] = (none[k_read + 1] - none[prev + 1]) / span
    col["coupling1"] = q[:, ix.qpos["f1_lower"]] - epsilon * col["theta1"]
    col["coupling2"] = q[:, ix.qpos["f2_lower"]] - epsilon * col["theta2"]
    return col


def _contact_columns(out: dict, k: np.ndarray, i: int) -> dict:
    """Contact ``i``'s columns from the plant record's readings at steps ``k``."""
    n = i + 1
    link = out["link"][k, i]
    col = {
        f"mode{n}": out["mode"][k, i],
        f"link{n}": np.where(link == 1, "lower", np.where(link == 0, "upper", "none")),
        f"f{n}l": out["f_l"][k, i],
        f"f{n}m": out["f_m"][k, i],
        f"slip{n}": out["slip"][k, i],
        f"normal_speed{n}": out["normal_speed"][k, i],
    }
    if "pad" in out:  # the pad of the finger's contacting link (upper without one)
        on = np.clip(link, 0, 1)
        col[f"pad{n}"] = np.take_along_axis(out["pad"][k, i], on[:, None], 1)[:, 0]
    col[f"p{n}x"], col[f"p{n}y"] = out["point"][k, i, 0], out["point"][k, i, 1]
    col[f"penetration{n}"] = out["penetration"][k, i]
    col[f"cone_violation{n}"] = out["cone_violation"][k, i]
    col[f"force_at_distance{n}"] = out["force_at_distance"][k, i]
    col[f"tau{n}"] = out["ctrl"][k, i]  # the torque applied from that state on
    return col


def _closed_loop(run: Drive):
    """PD law (50) on MuJoCo's measured state every 1/rate s, zero-order hold in
    between, with the scenario's loop perturbations (:func:`loop_perturbation`)."""
    lp = run.loop
    return run.plant.run_feedback(
        _PDPolicy(run.ref, run.options.mode_source, lp),
        run.nstep,
        lp.per,
        torque_delay=lp.torque_delay,
        measure_delay=lp.measure_delay,
        ctrl_noise=lp.ctrl_noise,
    )


class _PDPolicy:
    """The analytic PD controller (:func:`analytic.control.pd_instant_torque`) on
    MuJoCo's measured state (delayed and noisy as the loop's perturbation says), at
    the controller's clock (now), in the contact mode the analytic run predicts for the
    time (``source="analytic"``) or MuJoCo's contacts show now (``"mujoco"``; the
    contact hypothesis then stays the last one).  Where the analytic dynamics have no
    answer at a state the last torque is held."""

    def __init__(self, ref: AnalyticRun, source: str, loop: LoopPerturbation):
        self.system, self.res, self.source = ref.scenario.system, ref.result, source
        self.tau = np.zeros(2)
        self.mode = ref.result.modes[0]
        self.loop = loop

    def _mode(self, plant: Plant, t: float) -> HybridMode:
        if self.source == "analytic":
            return self.res.mode_at(min(t, float(self.res.t[-1])))
        r = plant.contacts()
        modes = tuple(Mode(x.mode) if x.mode != "none" else Mode.SLIDE_POS for x in r)
        if modes == (Mode.STICK, Mode.STICK):
            modes = self.mode.modes  # both sticking is not an analytic mode
        hyp = _hypothesis(self.mode.hyp, r, plant.touching_vertices(), self.system.obj)
        if any(hyp.flush) and Mode.STICK in modes:
            # a sticking contact beside a flush edge is no analytic mode (θ-driven or
            # torque-driven, analytic.contact.check_modes): the last modes stay
            modes = self.mode.modes
        return HybridMode(modes, hyp)

    def compiled(self, ticks: int):
        """This policy as the compiled loop's data (:class:`mujoco_model.stepping.PDLaw`)
        for ``ticks`` calls, its measurement noise drawn now in the calls' order; None
        where only the Python policy can run it: MuJoCo's mode source (read from the
        contacts each tick), a shape whose support is Python's, a driver other than the
        PD law (50) itself, or an analytic mode the evaluation refuses (the Python
        policy raises that when the tick comes)."""
        from mujoco_model.stepping import PDLaw

        system, driver, res = self.system, self.res.driver, self.res
        if self.source != "analytic" or system.obj.kind == jit.GENERIC:
            return None
        if type(driver).compiled is not PDDriver.compiled:  # its t, y might matter
            return None
        drv = driver.compiled(float(res.t[0]), res.y[:, 0])
        if drv is None:
            return None
        segs = res.segments
        try:
            codes = np.array([seg.mode.codes for seg in segs])
            for seg in segs:
                check_vertices(system, seg.mode.hyp)
        except (ValueError, IndexError):
            return None
        noise = np.array([self.loop.measurement_noise() for _ in range(ticks)])
        return PDLaw(
            system.packed,
            drv,
            np.array([seg.t0 for seg in segs], dtype=float),
            codes,
            float(res.t[-1]),
            noise.reshape(ticks, 6),
        )

    def __call__(self, plant: Plant, st) -> np.ndarray:
        t = float(plant.data.time)
        mode = self._mode(plant, t)
        y = pack(st.theta, st.dtheta, st.psi, st.dpsi) + self.loop.measurement_noise()
        try:
            self.tau = pd_instant_torque(self.system, self.res.driver, mode, t, y)
            self.mode = mode
        except TwofingerError:
            pass  # no analytic dynamics at this state: hold the last torque
        return self.tau


def _hypothesis(last: Hypothesis, readings, touching, obj) -> Hypothesis:
    """The contact hypothesis MuJoCo's contacts show now: per finger the link its
    reading is on and, for a polygon with vertex spheres, the vertex it touches, or the
    edge when both ends of one press on the link (the reference end kept from ``last``
    where it is one of them).  A finger without a contact, or with a set of vertices
    that is no vertex or edge, keeps ``last``'s."""
    links, vertices, edges = list(last.links), list(last.vertices), list(last.edges)
    hull = {int(k): j for j, k in enumerate(getattr(obj, "hull", ()))}
    for i, (reading, v) in enumerate(zip(readings, touching, strict=True)):
        if reading.link is None:
            continue
        links[i] = Link(reading.link)
        if len(v) == 1:
            vertices[i], edges[i] = v[0], None
        elif len(v) == 2 and (hull[v[1]] - hull[v[0]]) % len(hull) in (1, len(hull) - 1):
            ref = vertices[i] if vertices[i] in v else v[0]
            vertices[i], edges[i] = ref, v[1] if ref == v[0] else v[0]
    return Hypothesis(tuple(links), tuple(vertices), tuple(edges))


@dataclasses.dataclass
class LoopPerturbation:
    """A scenario's loop perturbations (:class:`mujoco_model.settings.Perturbation`) on
    one MuJoCo run: the control interval ``per`` and the delays in whole steps, the
    actuator noise per step (None without), and the measured state's noise draws.

    The two noises come from separate streams of the seed (actuator, measurement), so
    turning one on does not change the other's draws."""

    per: int
    torque_delay: int
    measure_delay: int
    ctrl_noise: np.ndarray | None
    noise_angle: float
    noise_rate: float
    rng: np.random.Generator

    def measurement_noise(self) -> np.ndarray:
        """The noise on one measurement (θ_1, θ_2, θ̇_1, θ̇_2, ψ, ψ̇ in pack's order)."""
        if not (self.noise_angle or self.noise_rate):
            return np.zeros(6)
        a, r = self.noise_angle, self.noise_rate
        sd = np.array([a, a, r, r, a, r])
        return self.rng.normal(0.0, 1.0, 6) * sd

    def record(self, dt: float) -> dict:
        """What the run applied (for the summary): delays in steps and seconds."""
        return {
            "control_steps": self.per,
            "torque_delay_steps": self.torque_delay,
            "torque_delay_s": self.torque_delay * dt,
            "measure_delay_steps": self.measure_delay,
            "measure_delay_s": self.measure_delay * dt,
        }


def loop_perturbation(perturb: Perturbation, dt: float, nstep: int, rate: float):
    """The loop perturbations of ``perturb`` on a run of ``nstep`` steps of ``dt`` s at
    the control ``rate`` (Hz)."""
    per = max(1, round(1.0 / (rate * dt)))
    actuator = np.random.default_rng([perturb.seed, 0])
    noise = None
    if perturb.actuator_noise > 0:
        draws = actuator.normal(0.0, perturb.actuator_noise, (-(-nstep // per), 2))
        noise = np.repeat(draws, per, axis=0)[:nstep]
    return LoopPerturbation(
        per=per,
        torque_delay=round(perturb.torque_delay / dt),
        measure_delay=round(perturb.measure_delay / dt),
        ctrl_noise=noise,
        noise_angle=perturb.noise_angle,
        noise_rate=perturb.noise_rate,
        rng=np.random.default_rng([perturb.seed, 1]),
    )


def run_mujoco(
    ref: AnalyticRun, options: RunOptions | str, choose: bool = True
) -> tuple[dict, Plant, dict]:
    """The MuJoCo side of a comparison as ``options`` say (a
    :class:`compare.run.options.RunOptions`, or a mode's name with the default options),
    on the analytic run's time grid: (columns, the plant, its pre-loaded start —
    :func:`preload`).

    ``options.side``: the scenario MuJoCo's model is built from (system, settings and
    perturbations), when it is not the analytic run's own — a model-mismatch study;
    by default the analytic run's with the plant's μ (``Scenario.plant_side``).
    ``choose``: the settings the scenario does not pin, chosen from the task — in the
    pad drive by :func:`compare.run.choice.choose_settings`, in the torque-driven modes
    by :func:`compare.run.choice.torque_settings`; the
    plant's manifest records which applied.  False runs ``side``'s settings as they
    are (a convergence study).
    """
    options = RunOptions.of(options)
    spec, res = options.entry, ref.result
    side = options.side or ref.scenario.plant_side()
    choice = None
    if choose:
        side, choice = mode_settings(ref, side, spec)
    options.check(side)  # the chosen step bounds the control rate
    plant = Plant(side.system, side.mujoco, pads=spec.pads, choice=choice, sky=False)
    y0 = res.y[:, 0]
    plant.set_state(
        y0[:2],
        y0[2:4],
        (ref.columns["cx"][0], ref.columns["cy"][0]),
        y0[4],
        v=(ref.columns["vx"][0], ref.columns["vy"][0]),
        dpsi=y0[5],
    )
    dt = plant.model.opt.timestep
    nstep = round((float(res.t[-1]) - float(res.t[0])) / dt)
    eps = ref.scenario.system.hand.epsilon
    try:
        first, run = _drive(ref, plant, options, nstep, side.perturb)
        start = preload(ref, plant, first, settle=not spec.kinematic)
        out = run()
    except PlantError as err:
        # A diverging MuJoCo run is a finding: keep what it did up to then, on the
        # analytic grid, for the summary and the recording.
        cols = None
        if err.partial is not None and len(err.partial["t"]):
            grid = np.asarray(ref.columns["t"])
            grid = grid[grid <= float(err.partial["t"][-1]) + 0.5 * dt]
            cols = _columns(plant, err.partial, grid, eps) if grid.size else None
        raise MujocoRunError(str(err), err.t, cols, plant) from err
    return _columns(plant, out, np.asarray(ref.columns["t"]), eps), plant, start


def mode_settings(ref: AnalyticRun, side: Scenario, spec) -> tuple[Scenario, dict | None]:
    """``side`` with the settings comparison mode ``spec`` runs, and their record
    (None: ``side``'s own, as in the rigid kinematic drive)."""
    if spec.pads:
        return choose_settings(ref, side)
    if not spec.kinematic:
        return torque_settings(ref, side, spec.feedback)
    return side, None


def preload(ref: AnalyticRun, plant: Plant, first, k: int = 0, settle: bool = False) -> dict:
    """Start MuJoCo carrying the analytic contact forces: the object's centre moved by
    the offset with which MuJoCo's contact solve at the analytic sample ``k`` (the
    start by default), under the first step's drive (``first()``), gives the analytic
    normal forces (:func:`mujoco_model.preload.preload`).  Without it MuJoCo's contacts
    start a hair apart or unloaded and build their force over the first steps — a
    difference of the start, not of the models.  ``settle`` (the torque drive's soft
    contact): each contact at the static depth its analytic force settles to instead
    (:func:`mujoco_model.preload.settle`: there a touching contact carries d ≈ 99 % of
    the force at once, and the force hardly depends on the depth).

    Returns the offset (m), the forces reached and aimed at (N), ``converged`` (the
    forces matched to 1e-7 relative; settled: to the impedance's 1 − d_min) and, when
    settled, the depths (m).
    """
    from analytic.kinematics import link_frames

    cols = ref.columns
    links = [1 if cols[f"link{n}"][k] == "lower" else 0 for n in (1, 2)]
    theta = np.array([cols["theta1"][k], cols["theta2"][k]], dtype=float)
    _, mhat = link_frames(ref.scenario.system.hand, theta)
    normals = np.array([mhat[0, links[0]], mhat[1, links[1]]])
    f_m = [float(cols["f1m"][k]), float(cols["f2m"][k])]
    if settle:
        got = mujoco_model.preload.settle(plant, f_m, normals, first)
        slack = 1.0 - plant.settings.solimp_contact[0]
        ok = bool(np.all(np.abs(got["f_m"] - got["target"]) <= slack * np.abs(got["target"])))
        extra = {"depth_m": got["depth"].tolist(), "how": "settled: the static depth"}
    else:
        got = mujoco_model.preload.preload(plant, f_m, normals, first)
        ok, extra = got["converged"], {"how": "force matched"}
    return {
        "offset_m": got["offset"].tolist(),
        "f_m_N": got["f_m"].tolist(),
        "target_f_m_N": f_m,
        "converged": ok,
    } | extra


def _drive(ref: AnalyticRun, plant: Plant, options: RunOptions, nstep: int, perturb):
    """(first, step_all) of the mode's registered drive (:data:`DRIVERS`)."""
    res, dt = ref.result, plant.model.opt.timestep
    tk = float(res.t[0]) + dt * np.arange(nstep)
    ts = np.asarray(ref.columns["t"])
    # τ(t) from the analytic table (1 kHz plus every event time), linearly interpolated
    # to the MuJoCo steps: a jump at an event is spread over the preceding sample
    # interval (≤ 1 ms).
    ctrl = np.stack([np.interp(tk, ts, ref.columns[f"tau{n}"]) for n in (1, 2)], axis=1)
    loop = loop_perturbation(perturb, dt, nstep, options.control_rate)
    return DRIVERS[options.mode](Drive(ref, plant, nstep, options, tk, ctrl, loop))


@drive("replay")
def _replay(run: Drive):
    """The analytic τ(t), open loop (delayed and noisy as the loop's perturbation says:
    the torque of ``torque_delay`` steps ago, τ(0) before the start)."""
    lp, ctrl = run.loop, run.ctrl
    if lp.torque_delay:
        ctrl = ctrl[np.maximum(np.arange(run.nstep) - lp.torque_delay, 0)]
    if lp.ctrl_noise is not None:
        ctrl = ctrl + lp.ctrl_noise
    return run.torque0, lambda: run.plant.run(ctrl)


@drive("closed-loop")
def _closed(run: Drive):
    """The PD law (50) on MuJoCo's state (:func:`_closed_loop`)."""
    return run.torque0, lambda: _closed_loop(run)


@drive("kinematic", "kinematic-rigid")
def _prescribed(run: Drive):
    """The upper joints pinned to the analytic θ(t), θ̇(t), θ̈(t) (pads or not: the plant
    was built for the mode), the contact depth carried by the link geoms' margins
    (:func:`contact_margins`)."""
    res, plant = run.ref.result, run.plant
    y = res.sol(np.minimum(run.tk, float(res.t[-1])))  # (6, nstep)
    ddtheta = res.driver.accelerations(run.tk, y, None)  # the θ-driven run's (51)/(52)
    margin = contact_margins(run.ref, plant, run.tk)
    damper = contact_dampers(run.ref, plant, run.tk)
    refs = (y[:2].T, y[2:4].T, ddtheta.T)  # the plant takes one row a step
    first = tuple(r[:1] for r in refs)  # the start needs the first step's pins only
    return (
        lambda: prescribe(plant, *first, None if margin is None else margin[:1])(0),
        lambda: plant.run_prescribed(*refs, margin, damper),
    )


def contact_dampers(ref: AnalyticRun, plant: Plant, tk: np.ndarray) -> Damper | None:
    """The pad drive's contact dampers at the step times ``tk`` (:class:`Damper`), or
    None (no pads, ``object_damping`` 0, or no flush edge): while the analytic grasp is
    locked by a flush edge, at both contacts: where the analytic contact is, at its
    point (the centre of pressure of a flush edge), on the link it is on, along that
    link's normal, with the coefficient critical for the object's effective normal
    mass there, 1/m + (r × m̂)²/I (:func:`mujoco_model.compliance.object_damper`)."""
    s = plant.settings
    if not plant.ix.pad_qpos.size or s.object_damping == 0.0:
        return None
    cols, system = ref.columns, plant.system
    hand, obj = system.hand, system.obj
    ts = np.asarray(cols["t"])
    k = np.clip(np.searchsorted(ts, tk, side="right") - 1, 0, len(ts) - 1)
    # only while the analytic grasp is locked (a flush edge fixes the object's pose to
    # θ): a free grasp's normal velocity carries MuJoCo's glide, and a damper there
    # moves the normal forces (docs/edge-contact.md, "The drive's ring")
    locked = (np.asarray(cols["edge1"])[k] >= 0) | (np.asarray(cols["edge2"])[k] >= 0)
    if not locked.any():
        return None
    theta = np.stack([np.interp(tk, ts, cols[f"theta{n}"]) for n in (1, 2)])  # (2, nstep)
    _, mhat = link_frames(hand, theta)  # (2, 2, nstep, 2)
    _, mhat0 = link_frames(hand, [0.0, 0.0])  # in the links' frames (θ = 0)
    c = np.stack([np.interp(tk, ts, cols[x]) for x in ("cx", "cy")], axis=-1)
    nstep = len(tk)
    body = np.zeros((nstep, 2), dtype=int)
    point, frame = np.zeros((nstep, 2, 3)), np.zeros((nstep, 2, 3))
    coef = np.zeros((nstep, 2))
    for i in (0, 1):
        n = i + 1
        lower = (np.asarray(cols[f"link{n}"])[k] == "lower").astype(int)
        contact = np.asarray(cols[f"mode{n}"])[k] != "none"
        p = np.stack([np.interp(tk, ts, cols[f"p{n}{x}"]) for x in "xy"], axis=-1)
        m_world = np.where(lower[:, None] == 1, mhat[i, 1], mhat[i, 0])
        r = p - c
        arm = r[:, 0] * m_world[:, 1] - r[:, 1] * m_world[:, 0]
        m_eff = 1.0 / (1.0 / obj.m + arm**2 / obj.rho)
        # the link itself, not its pad: the pad is at rest on it at the step's start (the
        # same velocity), and a force on its 0.2 g would move it within the step
        pads = np.asarray(plant.ix.link_bodies[i])
        body[:, i] = plant.model.body_parentid[pads][lower]
        point[:, i, :2] = p
        frame[:, i, :2] = mhat0[i][lower]
        coef[:, i] = np.where(contact & locked, object_damper(s, m_eff), 0.0)
    return Damper(plant.ix.object_body, body, point, frame, coef)


def contact_margins(ref: AnalyticRun, plant: Plant, tk: np.ndarray) -> np.ndarray | None:
    """The link geoms' contact margins at the step times ``tk`` (nstep, 4) m, or None
    (no pads, or ``depth_compensation = "none"``): each contacting link's geom gets the
    depth of MuJoCo's contact law at the analytic normal force and slip of the step
    (:func:`mujoco_model.compliance.pad_penetration`, never below 0: where no depth
    carries the force there is none), so that the object carries that force where the
    rigid analytic contact puts it, with the contact point on its surface (a depth
    taken as overlap would put it half that depth inside: a lever-arm error on the
    friction torques).  The analytic table is linear in between its samples; a link
    gets its margin where the analytic contact is on it."""
    s = plant.settings
    if not plant.ix.pad_qpos.size or s.depth_compensation == "none":
        return None
    cols, mu = ref.columns, plant.system.mu
    ts = np.asarray(cols["t"])
    k = np.clip(np.searchsorted(ts, tk, side="right") - 1, 0, len(ts) - 1)
    margin = np.zeros((len(tk), 4))
    for i in (0, 1):
        n = i + 1
        f = np.interp(tk, ts, cols[f"f{n}m"])
        slip = np.interp(tk, ts, cols[f"slip{n}"])
        depth = np.maximum(pad_penetration(s, np.maximum(f, 0.0), slip, mu), 0.0)
        lower = np.asarray(cols[f"link{n}"])[k] == "lower"
        contact = np.asarray(cols[f"mode{n}"])[k] != "none"
        margin[:, 2 * i] = np.where(~lower & contact, depth, 0.0)
        margin[:, 2 * i + 1] = np.where(lower & contact, depth, 0.0)
    return margin


def local_errors(ref: AnalyticRun, interval: float = 0.01, side: Scenario | None = None) -> dict:
    """Local one-step error: every ``interval`` s, re-seed MuJoCo from the analytic state
    (θ, θ̇, c, v, ψ, ψ̇), apply the analytic τ(t) for one interval, and compare with
    the analytic state at its end.  This separates the models' mismatch over one
    interval from the drift that accumulates in a long open-loop run.  The plant is
    the comparison's (its μ and joint friction); the loop's delays and noises are not
    applied: they act on a run, not on one interval's model.  The contact is the
    scenario's own (MuJoCo's stiff default, t_c 5e-5 s), not the torque drive's soft
    one: a 10 ms interval is two of its time constants, and seeded from the rigid
    analytic state (or pre-loaded, its 15–50 µm depth moving c as much) it measures
    the soft contact's settling (paper-disk: |Δθ| 6.8e-5 against 1.5e-5 rad, pre-loaded
    |Δc| 54 against 6.5 µm), not the models' mismatch over the interval.

    Returns arrays over the seeds: ``t`` (seed times, s), ``theta`` (max |Δθ|, rad),
    ``psi`` (Δψ, rad), ``c`` (|Δc|, m).
    """
    res, side = ref.result, side or ref.scenario.plant_side()
    cols = ref.columns
    plant = Plant(side.system, side.mujoco, sky=False)
    # Only the states are compared: this plant's sensors (the contact readings) are not
    # computed, ~5–10 % of its steps' cost.  They are outputs of a step, never inputs of
    # the next: the states stay the same bit for bit (tested).
    plant.model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_SENSOR
    dt = plant.model.opt.timestep
    n = max(1, round(interval / dt))
    ts = np.asarray(cols["t"])
    seeds = np.arange(float(ts[0]), float(ts[-1]) - n * dt, interval)  # may be none
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    x0 = np.empty((len(seeds), mujoco.mj_stateSize(plant.model, spec)))
    ctrl = np.empty((len(seeds), n, 2))
    for s, t0 in enumerate(seeds):
        y = res.sol(t0)
        k = int(np.argmin(np.abs(ts - t0)))
        plant.set_state(
            y[:2],
            y[2:4],
            (cols["cx"][k], cols["cy"][k]),
            y[4],
            v=(cols["vx"][k], cols["vy"][k]),
            dpsi=y[5],
            t=t0,
        )
        tk = t0 + dt * np.arange(n)
        ctrl[s] = np.stack([np.interp(tk, ts, cols[f"tau{m}"]) for m in (1, 2)], axis=1)
        mujoco.mj_getState(plant.model, plant.data, x0[s], spec)
    end = plant.run_batch(x0, ctrl)  # a diverging interval is NaN
    ix = plant.ix
    qpos = end[:, 1 : 1 + plant.model.nq]
    t1 = seeds + n * dt
    y1 = res.sol(t1)
    k1 = np.argmin(np.abs(ts[None, :] - t1[:, None]), axis=1)
    theta = qpos[:, [ix.qpos["f1_upper"], ix.qpos["f2_upper"]]]
    c = qpos[:, [ix.qpos["object_x"], ix.qpos["object_y"]]]
    return {
        "t": np.asarray(seeds, dtype=float),
        "theta": np.max(np.abs(theta - y1[:2].T), axis=1),
        "psi": qpos[:, ix.qpos["object_rot"]] - y1[4],
        "c": np.hypot(c[:, 0] - cols["cx"][k1], c[:, 1] - cols["cy"][k1]),
    }


if set(DRIVERS) != set(modes.MODES):  # every registered mode has its drive
    raise ImportError(
        "comparison modes without a MuJoCo drive: "
        + ", ".join(sorted(set(modes.MODES) - set(DRIVERS)))
    )
