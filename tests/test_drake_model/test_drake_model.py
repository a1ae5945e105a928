"""The Drake model (drake_model/), checked against oracles that do not share its
construction: MuJoCo's own inertia matrix of the same hand (built by another engine
from the same parameters), the coupling law, the static contact law f = kδ, and the
analytic run it replays.  Skipped where Drake is not installed (an optional extra)."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

from compare.run.engines import ENGINES

pytest.importorskip("pydrake", reason=ENGINES["drake"].missing())

from analytic.errors import ParameterError
from compare.run import scenario
from compare.run.analytic_run import run_analytic
from compare.run.drake_run import run_drake
from drake_model.build import build
from drake_model.settings import DrakeSettings
from mujoco_model.build import JOINTS, build_model
from tests.conftest import SYSTEMS

#: Two engines' mass matrices of the same bodies: both sum the same rigid-body
#: inertias in double precision, so they agree to rounding (measured ≤ 2e-18
#: relative); 1e-12 leaves room for another machine's BLAS.
SAME_INERTIA = 1e-12


@pytest.mark.parametrize("name", sorted(SYSTEMS))
def test_the_mass_matrix_is_mujocos(name):
    """M(q) of Drake's plant equals MuJoCo's mj_fullM at random configurations, in
    the same joint order (finger joints, then x, y, ψ)."""
    system = SYSTEMS[name]
    dm = build(system)
    ctx = dm.diagram.CreateDefaultContext()
    pc = dm.plant.GetMyMutableContextFromRoot(ctx)
    order = [dm.joints[j].position_start() for j in JOINTS[:4]]
    assert order == [0, 1, 2, 3] and dm.object_joint.position_start() == 4
    model = build_model(system)
    data = mujoco.MjData(model)
    rng = np.random.default_rng(7)
    for _ in range(5):
        q = rng.uniform(-1.0, 1.0, 7)
        data.qpos[:] = q
        mujoco.mj_forward(model, data)
        m_mj = np.zeros((7, 7))
        mujoco.mj_fullM(model, data, m_mj)
        dm.plant.SetPositions(pc, q)
        m_dr = dm.plant.CalcMassMatrix(pc)
        assert np.max(np.abs(m_dr - m_mj)) <= SAME_INERTIA * np.max(np.abs(m_mj))


def _short(name: str, duration: float):
    scn = scenario.load(name)
    return dataclasses.replace(scn, task=dataclasses.replace(scn.task, duration=duration))


@pytest.fixture(scope="module")
def replay():
    """paper-disk's first 50 ms replayed in Drake at the default settings."""
    ref = run_analytic(_short("paper-disk", 0.05))
    cols, plant, start = run_drake(ref, "replay")
    return ref, cols, plant, start


#: The replay's agreement over paper-disk's first 50 ms (before any analytic event),
#: measured at the defaults (SAP, 1e-5 s, k = 1e7 N/m): |Δψ| 1.05e-6 rad, |Δc| 1.4e-6 m,
#: both contacts carrying force at every step.  What remains is the soft contact's
#: own motion (its depth f/k ≈ 0.5 µm changes as the forces do) and SAP's O(δt)
#: glide; the bands are ten times the measured: a regression of that order fails.
REPLAY_PSI, REPLAY_C = 1e-5, 1.5e-5


@pytest.mark.slow
def test_a_replay_holds_both_contacts_and_follows_the_analytic_run(replay):
    ref, cols, _, _ = replay
    a = ref.columns
    for k in (1, 2):
        assert np.all(cols[f"mode{k}"] != "none"), k
        assert np.all(cols[f"no_force_steps{k}"] == 0.0), k
        assert np.all(cols[f"link{k}"] == a[f"link{k}"]), k
    assert np.max(np.abs(cols["psi"] - a["psi"])) <= REPLAY_PSI
    assert np.max(np.hypot(cols["cx"] - a["cx"], cols["cy"] - a["cy"])) <= REPLAY_C


#: The coupler constraint is solved by SAP to its own tolerance, far below any angle
#: the comparison reads (measured 5e-10 rad).
COUPLING = 1e-7


@pytest.mark.slow
def test_the_coupler_keeps_the_lower_joint_at_epsilon_theta(replay):
    _, cols, _, _ = replay
    assert np.max(np.abs(cols["coupling1"])) <= COUPLING
    assert np.max(np.abs(cols["coupling2"])) <= COUPLING


#: Drake's contact readout against the analytic contact forces it should carry: the
#: point contact at rest holds f = kδ, and the start sits at δ = f/k.  The soft
#: contact's normal dynamics move the force off the rigid one by ≤ 1.1e-5 relative
#: (measured over paper-disk's first 50 ms, f_l by ≤ 2.2e-6 of f_m); ten times that.
FORCE = 1e-4


@pytest.mark.slow
def test_the_contact_forces_read_out_in_the_papers_frame(replay):
    """f_m, f_l and the slip's sign in the paper's (l̂, m̂) frame, as the analytic run
    has them — a sign or frame error would flip or swap them."""
    ref, cols, _, start = replay
    a = ref.columns
    for k in (1, 2):
        fm, fa = cols[f"f{k}m"], a[f"f{k}m"]
        assert np.max(np.abs(fm / fa - 1.0)) <= FORCE, k
        fl, fla = cols[f"f{k}l"], a[f"f{k}l"]
        assert np.max(np.abs(fl - fla)) <= FORCE * np.max(np.abs(fa)), k
        slip, slip_a = cols[f"slip{k}"], a[f"slip{k}"]
        moving = np.abs(slip_a) > 1e-3
        assert np.all(np.sign(slip[moving]) == np.sign(slip_a[moving])), k
    assert np.allclose(np.asarray(start["depth_m"]) * DrakeSettings().stiffness,
                       start["target_f_m_N"])  # fmt: skip


def test_modes_drake_does_not_run_are_refused_by_name():
    ref = run_analytic(_short("paper-disk", 0.01))
    with pytest.raises(ParameterError, match="runs the modes replay, closed-loop, not 'kinematic'"):
        run_drake(ref, "kinematic")


def test_settings_are_validated_naming_the_field():
    with pytest.raises(ParameterError, match=r"DrakeSettings\.approximation"):
        DrakeSettings(approximation="tamsi")
    with pytest.raises(ParameterError, match="timestep"):
        DrakeSettings(timestep=0.0)


def test_the_glide_law_keeps_half_the_margin_and_bounds_the_depth():
    """k = GLIDE_SHARE · min(f_n/(μ|v_t|)) / δt, at most k_max; where that is softer
    than the largest force's depth allows, k sits at the depth bound and δt is cut."""
    from drake_model.compliance import DEPTH_MAX, GLIDE_SHARE, glide_stiffness

    k, dt = glide_stiffness(35.0, 1.0, 1e-5, 1e7)
    assert dt == 1e-5 and k == pytest.approx(GLIDE_SHARE * 35.0 / 1e-5)
    assert glide_stiffness(1e4, 1.0, 1e-5, 1e7) == (1e7, 1e-5)  # the cap
    assert glide_stiffness(float("inf"), 1.0, 1e-5, 1e7) == (1e7, 1e-5)  # nothing slides
    k, dt = glide_stiffness(0.01, 5.0, 1e-5, 1e7)  # a fast slide at a large force
    assert k == pytest.approx(5.0 / DEPTH_MAX) and dt == pytest.approx(GLIDE_SHARE * 0.01 / k)
    assert 0.01 / dt >= k  # the law holds at the cut step: f/(μ|v_t|) / δt ≥ k


@pytest.mark.slow
def test_the_chosen_stiffness_holds_a_light_sliding_contact():
    """paper-hexagon's contact 2 (0.9 N, sliding) opened at 0.014 s at the default
    k = 1e7 N/m (the glide takes more than the depth f/k); at the chosen stiffness it
    carries force at every step of the first 20 ms (before the analytic event)."""
    ref = run_analytic(_short("paper-hexagon", 0.02))
    cols, plant, _ = run_drake(ref, "replay")
    assert plant.settings.stiffness < DrakeSettings().stiffness
    assert np.all(cols["no_force_steps2"] == 0.0) and np.all(cols["mode2"] != "none")
    stiff, _, _ = run_drake(ref, "replay", settings=DrakeSettings())
    assert np.any(stiff["mode2"] == "none")  # the default does open it: the law matters
