"""The MuJoCo side of the comparison modes (issue 5, first slice)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from compare.run import scenario
from compare.run.analytic_run import run_analytic
from compare.run.modes import MODES
from compare.run.mujoco_run import run_mujoco
from compare.run.options import RunOptions


@pytest.fixture(scope="module")
def disk_ref():
    return run_analytic(scenario.load("paper-disk"))


@pytest.mark.parametrize("mode", ["kinematic", "replay"])
def test_mujoco_run_on_the_analytic_grid(disk_ref, mode):
    col, _plant, _start = run_mujoco(disk_ref, mode)
    assert np.array_equal(col["t"], disk_ref.columns["t"])
    for name in ("theta1", "theta2", "psi", "cx", "cy", "f1m", "f2m", "slip1", "coupling1"):
        assert np.all(np.isfinite(col[name])), name
    assert col["theta1"][0] == pytest.approx(disk_ref.columns["theta1"][0], abs=1e-12)
    if mode == "kinematic":  # the fingers follow θ_ref (pinned joints, 5e-7 rad measured)
        err = np.abs(col["theta1"] - disk_ref.columns["theta1"]).max()
        assert err < 1e-4, err
    assert np.all(np.abs(col["coupling1"]) < 1e-4)


def test_unknown_mode_is_an_error(disk_ref):
    with pytest.raises(ValueError, match=", ".join(MODES)):
        run_mujoco(disk_ref, "telepathic")


@pytest.mark.parametrize("source", ["analytic", "mujoco"])
def test_closed_loop_reaches_near_the_goal(disk_ref, source):
    """The PD law (50) on MuJoCo's state at 1 kHz brings the disk near c_d (measured:
    1.3 mm with the analytic mode prediction; MuJoCo-sensed modes do worse)."""
    col, _plant, _start = run_mujoco(disk_ref, RunOptions(mode="closed-loop", mode_source=source))
    cd = disk_ref.scenario.task.cd
    err = np.hypot(col["cx"][-1] - cd[0], col["cy"][-1] - cd[1])
    assert np.all(np.isfinite(col["theta1"]))
    if source == "analytic":
        assert err < 5e-3, err


def test_unknown_mode_source_is_an_error(disk_ref):
    with pytest.raises(ValueError, match="mode_source"):
        run_mujoco(disk_ref, RunOptions(mode="closed-loop", mode_source="oracle"))


def test_local_one_step_error_is_small_where_the_open_loop_run_drifts(disk_ref):
    """Re-seeded every 10 ms, MuJoCo under the analytic τ stays within ~1e-4 rad and
    ~0.1 mm of the analytic state over one interval (measured 7.5e-5 rad, 26 µm),
    while the open-loop replay drifts by tens of mm: the replay's divergence is
    accumulated drift, not a per-interval mismatch."""
    from compare.run.mujoco_run import local_errors

    le = local_errors(disk_ref, 0.01)
    assert le["t"].size >= 90 and np.all(np.isfinite(le["psi"]))
    assert np.max(le["theta"]) < 1e-3 and np.max(le["c"]) < 1e-3
    col, _, _ = run_mujoco(disk_ref, "replay")
    drift = np.hypot(col["cx"] - disk_ref.columns["cx"], col["cy"] - disk_ref.columns["cy"])
    assert drift.max() > 10 * np.max(le["c"])


@pytest.mark.parametrize("mode", ["kinematic", "replay"])
def test_contact_point_and_torque_errors(disk_ref, mode):
    """The error series of the contact points (defined where MuJoCo's contact carries
    force) and of τ (only when MuJoCo is torque-driven).  In replay MuJoCo applies the
    analytic τ(t) itself, linearly interpolated to its steps: the τ error is the
    interpolation's, ≤ the largest jump across one 1 ms sample interval."""
    from compare.analyse.divergence import divergence, error_series

    col, _plant, _start = run_mujoco(disk_ref, mode)
    a = disk_ref.columns
    err = error_series(a, col, 0.03)
    for n in (1, 2):
        p = err[f"p{n}"]
        has = np.isfinite(col[f"p{n}x"]) & (col[f"f{n}m"] > 0)
        assert np.array_equal(np.isfinite(p), np.isfinite(col[f"p{n}x"]))
        assert has.any() and np.all(p[has] >= 0)
    if mode == "kinematic":
        assert "tau1" not in err  # pinned fingers: no motor torque to compare
    else:
        jump = max(np.max(np.abs(np.diff(a[f"tau{n}"]))) for n in (1, 2))
        assert max(np.max(np.abs(err[f"tau{n}"])) for n in (1, 2)) <= jump + 1e-12
    div = divergence(a, col, [], {1: col["mode1"], 2: col["mode2"]}, 0.03)
    p1 = div["signals"]["p1"]
    assert 0 < p1["coverage"] <= 1 and p1["max"] == pytest.approx(np.nanmax(err["p1"]))


#: Pre-loaded start: mujoco_model.preload.preload's own convergence test (1e-7 relative, above the
#: ~1e-9 to which MuJoCo's solve of one state repeats), on forces of ~5 N.
PRELOAD_TOL = 1e-6  # N


@pytest.mark.parametrize("mode", MODES)
def test_the_start_carries_the_analytic_contact_forces(disk_ref, mode):
    """In every mode MuJoCo's first reading (the state before its first step) has the
    analytic normal forces: the object's start moved by the pre-load offset.  In the
    kinematic drives that is tens of nm (rigid faces; the pads' geoms' margins carry
    the depth their light mass needs: mujoco_model/compliance.py, the law's error ~3e-8
    m a contact, amplified ~3× by the wedge of the links).  Under torque drive each
    soft contact (t_c 7e-3 … 2e-2 s) starts at the static depth its force settles to
    (mujoco_model.preload.settle, tens of µm), carrying d_min (99 %) of the analytic force or more:
    the offset is that depth carried through the links' wedge, δc = −N⁻¹ a, with a
    MuJoCo's own penetrations at the start."""
    from analytic.kinematics import link_frames

    col, plant, start = run_mujoco(disk_ref, mode)
    a = disk_ref.columns
    assert start["converged"]
    slack = 0.0 if MODES[mode].kinematic else 1.0 - plant.settings.solimp_contact[0]
    for n in (1, 2):
        f = a[f"f{n}m"][0]
        assert col[f"f{n}m"][0] == pytest.approx(f, abs=PRELOAD_TOL + slack * f)
        assert col[f"mode{n}"][0] != "none"
    offset = np.hypot(*start["offset_m"])
    if MODES[mode].kinematic:
        assert offset < 1e-6, offset
        return
    links = [1 if a[f"link{n}"][0] == "lower" else 0 for n in (1, 2)]
    _, mhat = link_frames(disk_ref.scenario.system.hand, disk_ref.result.y[:2, 0])
    normals = np.array([mhat[0, links[0]], mhat[1, links[1]]])
    depth = np.array([col["penetration1"][0], col["penetration2"][0]])
    assert np.allclose(depth, start["depth_m"], rtol=1e-6, atol=1e-12)
    assert 1e-5 < offset == pytest.approx(np.linalg.norm(np.linalg.solve(normals, depth)), rel=1e-6)


def test_the_pad_drive_holds_contact_where_the_rigid_drive_separates(disk_ref):
    """Before the first analytic mode change (paper-disk: both contacts slide until
    0.49 s) the pad drive at the settings it chooses for the task keeps MuJoCo's
    contacts loaded and in the analytic mode, with c within 20 µm and ψ within 5 mrad
    (measured: 0 % without force, 100 % raw-mode agreement, forces ≤ 0.99 × the
    analytic peak, |Δc| 0.30 µm, |Δψ| 0.23 mrad at dt 5e-5 s); the
    rigid drive's contacts carry no force in most samples (measured 98 %), and where
    they are within reach and slide they separate at a sizeable share of μ|v_t|
    (measured median v_n ≈ 0.2 μ|v_t|).  The thresholds are issue 10's acceptance
    numbers, not fits to the measurement."""
    from compare.analyse.early import early_agreement
    from compare.run.analytic_run import event_records

    a, ev = disk_ref.columns, event_records(disk_ref.result)
    mu = disk_ref.scenario.system.mu
    pad, _, _ = run_mujoco(disk_ref, "kinematic")
    e = early_agreement(a, pad, ev, mu, 1e-3)
    for n in (1, 2):
        c = e[f"contact{n}"]
        assert c["no_force"] <= 0.01 and c["raw_mode_agreement"] >= 0.95, c
        assert c["max_f_m_over_analytic_peak"] <= 2.0, c
    assert e["psi_rad_max"] <= 5e-3 and e["c_m_max"] <= 20e-6 and e["pad_excursion_max_m"] > 0
    rigid, _, _ = run_mujoco(disk_ref, "kinematic-rigid")
    e = early_agreement(a, rigid, ev, mu, 1e-3)
    for n in (1, 2):
        c = e[f"contact{n}"]
        assert c["no_force"] > 0.5 and c["normal_speed_over_mu_slip_median"] > 0.1, c
    assert "pad_excursion_max_m" not in e


def test_a_preload_below_the_touching_force_says_it_did_not_converge(disk_ref):
    """MuJoCo's force at zero penetration is its impedance d times the rigid solve's
    (≈ 4.6 N here for light fingers under τ(0)), and apart it is 0: a target of 0.1 N
    lies in that jump.  The search must not fail (the bracket is empty) and must say
    that it did not reach the target."""
    from analytic.kinematics import link_frames
    from mujoco_model.plant import Plant
    from mujoco_model.preload import preload

    scn, a = disk_ref.scenario, disk_ref.columns
    plant = Plant(scn.system, scn.mujoco)
    y0 = disk_ref.result.y[:, 0]
    plant.set_state(y0[:2], y0[2:4], (a["cx"][0], a["cy"][0]), y0[4])
    _, mhat = link_frames(scn.system.hand, y0[:2])
    tau0 = [a["tau1"][0], a["tau2"][0]]

    def first():
        plant.data.ctrl[:] = tau0

    got = preload(plant, [0.1, 0.1], mhat[:, 1], first)
    assert not got["converged"] and np.all(np.isfinite(got["f_m"]))
    assert np.all(np.isfinite(got["offset"]))


def test_the_mujoco_mode_source_reads_a_flush_edge():
    """The closed loop's MuJoCo mode source takes its contact hypothesis from the
    vertex spheres that press on each link: the drawn square lying flush on finger 1
    (tests/data/edge, 0.1 s after its landing, the analytic state set into the plant)
    reads as the analytic edge, the other finger as its vertex; a finger whose
    spheres are not one vertex or one edge keeps the last hypothesis."""
    from pathlib import Path

    import mujoco

    from analytic.geometry import Hypothesis
    from compare.run.mujoco_run import _hypothesis
    from mujoco_model.plant import Plant

    path = Path(__file__).resolve().parents[1] / "data" / "edge" / "edge-square-flush.toml"
    scn = scenario.load(str(path))
    ref = run_analytic(scn)
    cols = ref.columns
    k = int(np.argmax(np.asarray(cols["edge1"]) >= 0)) + 100
    t = float(cols["t"][k])
    y = ref.result.sol(t)
    plant = Plant(scn.system, scn.mujoco)
    plant.set_state(y[:2], (0.0, 0.0), (cols["cx"][k], cols["cy"][k]), y[4])
    # Both links' margins at 1 µm: every touching sphere pushes (MuJoCo's law acts on
    # the distance minus the margin, as in the kinematic drive).
    plant.model.geom_margin[np.ravel(plant.ix.link_geoms)] = 1e-6
    mujoco.mj_forward(plant.model, plant.data)
    touching = plant.touching_vertices()
    want = ref.result.mode_at(t).hyp
    assert sorted(touching[0]) == sorted((want.vertices[0], want.edges[0]))
    start = Hypothesis(want.links, (want.edges[0], want.vertices[1]), (None, None))
    got = _hypothesis(start, plant.contacts(), touching, scn.system.obj)
    assert got.links == want.links
    assert {got.vertices[0], got.edges[0]} == {want.vertices[0], want.edges[0]}
    assert got.vertices[0] == want.edges[0]  # the last reference end is kept
    assert (got.vertices[1], got.edges[1]) == (want.vertices[1], None)
    odd = _hypothesis(start, plant.contacts(), [(0, 2), touching[1]], scn.system.obj)
    assert (odd.vertices[0], odd.edges[0]) == (start.vertices[0], None)  # not an edge


#: The closed loop's perturbations the compiled loop must apply as the Python path does:
#: delays of 84 and 52 steps of paper-disk's 25 µs (not whole control intervals),
#: actuator noise and measurement noise on angles and rates.
LOOP = {
    "torque_delay": 0.0021,
    "measure_delay": 0.0013,
    "actuator_noise": 0.02,
    "noise_angle": 1e-4,
    "noise_rate": 1e-3,
    "seed": 3,
}


def _closed(ref, side, compiled: bool, monkeypatch, noise=None):
    """run_mujoco's closed loop on ``side`` (the scenario MuJoCo is built from), stepped by
    the compiled loop or (``compiled`` False) by the Python policy between rollout's
    chunks: (columns or the MujocoRunError, the plant record or the PlantError's partial
    one, the plant's data after the run, whether the compiled loop ran).  ``noise(lp)``
    may change the run's loop perturbation."""
    import mujoco

    from compare.run import mujoco_run
    from mujoco_model import stepping
    from mujoco_model.plant import Plant

    records, ran = [], []
    finish, loop, perturbation = Plant._finish, stepping.feedback_loop, mujoco_run.loop_perturbation

    def spy(self, *args, **kwargs):
        records.append(finish(self, *args, **kwargs))
        return records[-1]

    def counted(*args, **kwargs):
        ran.append(True)
        return loop(*args, **kwargs)

    def perturbed(*args, **kwargs):
        lp = perturbation(*args, **kwargs)
        return lp if noise is None else noise(lp)

    with monkeypatch.context() as mp:
        mp.setattr(Plant, "_finish", spy)
        mp.setattr(stepping, "feedback_loop", counted)
        mp.setattr(mujoco_run, "loop_perturbation", perturbed)
        if not compiled:
            mp.setattr(stepping, "available", lambda: False)
        try:
            cols, plant, _ = run_mujoco(ref, RunOptions(mode="closed-loop", side=side))
            out, record = cols, records[-1]
        except mujoco_run.MujocoRunError as err:
            out, record, plant = err, err.__cause__.partial, err.plant
    d = plant.data
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    data = np.empty(mujoco.mj_stateSize(plant.model, spec))
    mujoco.mj_getState(plant.model, d, data, spec)
    data = np.r_[data, d.qacc_warmstart, d.ctrl, d.warning.number]
    return out, record, data, bool(ran)


def _same(a, b) -> None:
    """Two records (or columns) equal, key by key, bit for bit (NaN where NaN)."""
    assert set(a) == set(b)
    for key in a:
        np.testing.assert_array_equal(np.asarray(a[key]), np.asarray(b[key]), err_msg=key)


@pytest.mark.parametrize(
    ("name", "duration"), [("paper-disk", None), ("square", 0.15)], ids=["disk", "square"]
)
def test_the_compiled_closed_loop_equals_the_python_loop(name, duration, monkeypatch):
    """The closed loop's compiled stepping loop (mujoco_model.stepping.feedback_loop: the
    PD law's kernel evaluated inside it) against the Python policy called between
    rollout's chunks: the whole plant record, the columns and the plant's state after
    the run are the same, bit for bit, under the loop's delays (not whole control
    intervals), actuator noise and measurement noise.  paper-disk in full (its mode
    change at 0.49 s), and a polygon: the square up to and past the landing of its
    edge flush on finger 1 (0.056 s)."""
    from mujoco_model.settings import Perturbation

    scn = scenario.load(name)
    if duration is not None:
        scn = dataclasses.replace(scn, task=dataclasses.replace(scn.task, duration=duration))
    ref = run_analytic(scn)
    assert len(ref.result.segments) == 2  # the run changes mode
    side = dataclasses.replace(scn, perturb=Perturbation(**LOOP)).plant_side()
    cols, record, data, ran = _closed(ref, side, True, monkeypatch)
    assert ran
    py_cols, py_record, py_data, py_ran = _closed(ref, side, False, monkeypatch)
    assert not py_ran
    _same(record, py_record)
    _same(cols, py_cols)
    np.testing.assert_array_equal(data, py_data)
    assert len(record["t"]) == round((ref.result.t[-1] - ref.result.t[0]) / side.mujoco.timestep)


def _same_failure(a, b) -> None:
    """Two failed runs: the same error, time, record so far and columns."""
    (err, record, data, _), (py_err, py_record, py_data, _) = a, b
    assert str(err) == str(py_err) and err.t == py_err.t
    _same(record, py_record)
    _same(err.columns, py_err.columns)
    np.testing.assert_array_equal(data, py_data)


def test_the_compiled_closed_loop_reports_a_reset_as_the_python_loop(monkeypatch):
    """A closed loop that diverges (the pentagon started outside a friction-cone edge:
    MuJoCo resets its state): the compiled loop raises the Python path's error, at its
    time, with its record up to the reset and its columns."""
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "data" / "pentagon-cone-edge.toml"
    scn = scenario.load(str(path))
    ref = run_analytic(scn)
    side = scn.plant_side()
    got = _closed(ref, side, True, monkeypatch)
    assert got[3] and "reset a diverging state" in str(got[0])
    _same_failure(got, _closed(ref, side, False, monkeypatch))


@pytest.mark.parametrize("at", [7, 39], ids=["mid-interval", "interval-end"])
def test_the_compiled_closed_loop_reports_a_warning_as_the_python_loop(disk_ref, at, monkeypatch):
    """A NaN actuator noise in step ``at`` of the third control interval (MuJoCo's
    BADCTRL warning; within an interval rollout stops there and repeats the state, at
    its end the check after the chunk sees it): the compiled loop raises the Python
    path's error, at its time, with its record up to the warning."""

    def nan(lp):
        noise = np.zeros((37200, 2))
        noise[2 * lp.per + at, 0] = np.nan
        assert lp.per == 40  # 1 kHz at 25 µs
        return dataclasses.replace(lp, ctrl_noise=noise)

    side = disk_ref.scenario.plant_side()
    got = _closed(disk_ref, side, True, monkeypatch, nan)
    assert got[3] and "mjWARN_BADCTRL" in str(got[0])
    assert len(got[1]["t"]) == 2 * 40 + at + 1  # up to the step that warned
    _same_failure(got, _closed(disk_ref, side, False, monkeypatch, nan))


def test_the_compiled_closed_loop_holds_the_torque_where_the_law_has_no_answer(
    disk_ref, monkeypatch
):
    """Where the analytic dynamics have no answer at the measured state (here the
    measurement's noise puts the contact links parallel: eq. (7) is singular) the
    Python policy holds its last torque, zero before the first; the compiled loop does
    the same, bit for bit.  Measured 100 steps late, the first three ticks see the
    start's state: the first and the third get the singular noise.  A status the Python
    API would not hold (none does today; here all are taken as such) stops the
    compiled loop at its tick with the Python API's error."""
    from scipy.optimize import brentq

    from analytic.control import pd_instant_torque
    from analytic.errors import SingularConfigurationError
    from analytic.kinematics import link_frames
    from analytic.state import pack
    from compare.run.mujoco_run import _PDPolicy
    from mujoco_model import stepping
    from mujoco_model.plant import Plant

    scn, res = disk_ref.scenario, disk_ref.result

    def plant():
        p = Plant(scn.system, scn.mujoco)
        p.place(scn.task.c0, scn.task.psi0)
        return p

    st = plant().state()
    y = pack(st.theta, st.dtheta, st.psi, st.dpsi)

    def parallel(theta2):  # l̂_1·m̂_2 of the lower links, the determinant of eq. (7)
        lhat, mhat = link_frames(scn.system.hand, [y[0], theta2])
        return float(lhat[0, 1] @ mhat[1, 1])

    grid = y[1] + np.linspace(-np.pi, np.pi, 2001)
    f = np.array([parallel(x) for x in grid])
    k = np.flatnonzero(np.sign(f[:-1]) != np.sign(f[1:]))
    k = k[np.argmin(np.abs(grid[k] - y[1]))]
    sing = np.zeros(6)
    sing[1] = brentq(parallel, grid[k], grid[k + 1], xtol=1e-14) - y[1]
    with pytest.raises(SingularConfigurationError, match=r"eq\. \(7\) is singular"):
        pd_instant_torque(scn.system, res.driver, res.mode_at(0.0), 0.0, y + sing)
    zero = np.zeros(6)

    class Noise:  # the loop perturbation's measurement noise: these rows in turn
        def __init__(self, *rows):
            self.rows = iter([*rows, *[zero] * 10])

        def measurement_noise(self):
            return next(self.rows)

    ran = []
    loop = stepping.feedback_loop

    def counted(*args):
        ran.append(True)
        return loop(*args)

    def run(compiled: bool, p=None, *rows):
        with monkeypatch.context() as mp:
            mp.setattr(stepping, "feedback_loop", counted)
            if not compiled:
                mp.setattr(stepping, "available", lambda: False)
            policy = _PDPolicy(disk_ref, "analytic", Noise(*rows))
            return (p or plant()).run_feedback(policy, 400, 40, measure_delay=100)

    fast = run(True, None, sing, zero, sing)
    assert ran == [True]
    _same(fast, run(False, None, sing, zero, sing))
    assert ran == [True]
    ctrl = fast["ctrl"]
    assert not ctrl[:40].any() and ctrl[40:80].all()  # none yet, then the law's
    np.testing.assert_array_equal(ctrl[80:120], ctrl[40:80])  # held
    assert not np.array_equal(ctrl[120:160], ctrl[40:80])
    monkeypatch.setattr(stepping, "_held", lambda: np.zeros(64, dtype=bool))
    p = plant()
    with pytest.raises(SingularConfigurationError, match=r"eq\. \(7\) is singular"):
        run(True, p, zero, zero, sing)
    assert p.data.time == pytest.approx(80 * p.timestep, abs=1e-12)  # stopped at its tick


def test_the_mujoco_mode_source_runs_the_python_policy(disk_ref):
    """The closed loop with MuJoCo's mode source reads MuJoCo's contacts every tick: it
    has no compiled law (the Python policy runs it); the analytic source's law has the
    noise of every tick (none here)."""
    from compare.run.mujoco_run import _PDPolicy, loop_perturbation
    from mujoco_model.settings import Perturbation

    lp = loop_perturbation(Perturbation(), 2.5e-5, 400, 1000.0)
    assert _PDPolicy(disk_ref, "mujoco", lp).compiled(10) is None
    law = _PDPolicy(disk_ref, "analytic", lp).compiled(10)
    assert law.noise.shape == (10, 6) and not law.noise.any()
    np.testing.assert_array_equal(law.starts, [seg.t0 for seg in disk_ref.result.segments])
