"""The MuJoCo side of the comparison modes (issue 5, first slice)."""

from __future__ import annotations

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
