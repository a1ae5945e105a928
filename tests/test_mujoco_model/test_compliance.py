"""MuJoCo's contact compliance on the kinematic drive's pads (mujoco_model/compliance.py),
checked against what MuJoCo does: its own penetration readings, and the object's place
with and without the depth carried by the link geoms' margins."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from compare.analyse.early import early_agreement
from compare.run import scenario
from compare.run.analytic_run import event_records, first_change, run_analytic
from compare.run.mujoco_run import run_mujoco
from compare.run.options import RunOptions
from mujoco_model import compliance
from mujoco_model.compliance import pad_mass_limit, pad_penetration
from mujoco_model.settings import MujocoSettings

#: Relative error of the closed-form law: it leaves out the pad's weight (g against
#: f_n/m_p: 0.5 % at paper-disk's 4.5 N on 2.5 g) and the object's share of MuJoCo's
#: diagonal Â (m_p/m = 2 %, of which the object's equilibrium takes most back).
LAW_TOL = 0.02
#: Absolute floor: MuJoCo's solver tolerance and the readings' rounding, m.
LAW_FLOOR = 2e-8


@pytest.fixture(scope="module")
def disk_ref():
    return run_analytic(scenario.load("paper-disk"))


def _side(ref, **kw):
    scn = ref.scenario
    return dataclasses.replace(scn, mujoco=dataclasses.replace(scn.mujoco, **kw))


def _early(ref, mj):
    t = np.asarray(ref.columns["t"])
    t1 = first_change(event_records(ref.result), t[-1])
    return (t >= 0.005) & (t < t1)


@pytest.mark.parametrize(
    "kw",
    [
        {},
        {"pad_mass": 0.001},
        {"timestep": 5e-5, "solref_contact": (2e-4, 1.0), "solref_coupling": (1e-4, 1.0)},
    ],
    ids=["defaults", "1-g-pad", "tc-2e-4"],
)
def test_the_law_predicts_mujocos_penetration(disk_ref, kw):
    """On pads on the link faces (no compensation), MuJoCo's penetration of every early
    sample equals the law at MuJoCo's own normal force and slip: the static part
    f t_c² d_max²/(d m_p) and the glide 2 μ |v_t| t_c d_max/d (paper-disk: both contacts
    slide, the glide is ~20 % of the penetration at 0.1 m/s).  Three settings, so that
    the law's dependence on m_p and t_c is checked, not one number."""
    side = _side(disk_ref, depth_compensation="none", **kw)
    mj, _, _ = run_mujoco(disk_ref, RunOptions(mode="kinematic", side=side), choose=False)
    w = _early(disk_ref, mj)
    mu = side.system.mu
    for n in (1, 2):
        got = mj[f"penetration{n}"][w]
        want = pad_penetration(side.mujoco, mj[f"f{n}m"][w], mj[f"slip{n}"][w], mu)
        err = np.abs(got - want)
        assert np.all(err <= LAW_TOL * got + LAW_FLOOR), (n, err.max(), got.max())
        # The glide is a measurable part of it: the static part alone misses.
        static = pad_penetration(side.mujoco, mj[f"f{n}m"][w], 0.0, mu)
        assert np.any(np.abs(got - static) > LAW_TOL * got + LAW_FLOOR)


def test_compensated_depth_puts_the_object_where_the_rigid_contact_does(disk_ref):
    """With the link geoms' margins carrying the law's depth at the analytic force and
    slip (MujocoSettings defaults, no automatic choice), the object's centre agrees with
    the analytic one to well under a µm before the first analytic event (measured
    0.09 µm), where without them it sits deeper between the fingers by ~3× the
    penetration (measured 13.9 µm); the pre-loaded start needs no offset then (measured
    77 nm against 14 µm).  The forces stay MuJoCo's: the same agreement of the contact
    state either way."""
    a, ev, mu = disk_ref.columns, event_records(disk_ref.result), disk_ref.scenario.system.mu
    out = {}
    for rest in ("margin", "none"):
        side = _side(disk_ref, depth_compensation=rest)
        mj, _, start = run_mujoco(disk_ref, RunOptions(mode="kinematic", side=side), choose=False)
        out[rest] = (early_agreement(a, mj, ev, mu, 1e-3), np.hypot(*start["offset_m"]))
    (comp, off_c), (face, off_f) = out["margin"], out["none"]
    assert comp["c_m_max"] < 1e-6 < 10e-6 < face["c_m_max"], (comp["c_m_max"], face["c_m_max"])
    assert off_c < 1e-6 < 10e-6 < off_f
    for n in (1, 2):
        assert comp[f"contact{n}"]["no_force"] == face[f"contact{n}"]["no_force"] == 0.0


def test_the_law_in_closed_form():
    """The law's own algebra: linear in the force, the glide independent of the pad and
    the force, zero depth exactly at the mass limit, no limit without slip."""
    s = MujocoSettings(pad_mass=0.002)
    f, v, mu = 3.0, 0.05, 0.3
    tc, dmin, dmax = s.solref_contact[0], *s.solimp_contact[:2]
    assert pad_penetration(s, f, 0.0, mu) == pytest.approx(f * tc**2 * dmax**2 / (dmin * 0.002))
    assert pad_penetration(s, 0.0, v, mu) == pytest.approx(-2 * mu * v * tc * dmax / dmin)
    limit = pad_mass_limit(s, f, v, mu)
    at = dataclasses.replace(s, pad_mass=float(limit))
    assert pad_penetration(at, f, v, mu) == pytest.approx(0.0, abs=1e-18)
    assert np.isinf(pad_mass_limit(s, f, 0.0, mu))


def test_the_mobility_limit_is_where_mujoco_loses_the_force(disk_ref):
    """The glide's mobility limit f_n t_c d_max/(2 μ |v_t|), at paper-disk's binding
    sample (the early window's lightest limit, 3.9 g at the defaults' t_c = 5e-5 s):
    a pad at 0.7 × it keeps every contact loaded, one at 1.5 × it leaves samples without
    force (the depth goes negative there).  Checked on MuJoCo, not on the law's algebra."""
    from compare.run.choice import task_load

    s = disk_ref.scenario.mujoco
    limit = compliance.mobile_pad_mass(s, task_load(disk_ref)) / compliance.MOBILITY_SHARE
    assert 3e-3 < limit < 5e-3  # the binding sample is paper-disk's (3.9 g)
    no_force = {}
    for factor in (0.7, 1.5):
        side = _side(disk_ref, pad_mass=factor * limit)
        mj, _, _ = run_mujoco(disk_ref, RunOptions(mode="kinematic", side=side), choose=False)
        w = _early(disk_ref, mj)
        no_force[factor] = max(np.mean(mj[f"mode{n}"][w] == "none") for n in (1, 2))
    assert no_force[0.7] == 0.0 and no_force[1.5] > 0.01, no_force


def _load(**kw):
    """A synthetic task: two contacts sliding at 0.05 m/s under 2 N for 0.3 s (1 kHz)."""
    from mujoco_model.compliance import TaskLoad

    n = 300
    base = dict(
        f_n=np.full((n, 2), 2.0),
        slip=np.full((n, 2), 0.05),
        sliding=np.ones((n, 2), bool),
        early=np.ones(n, bool),
        mu=0.3,
        mass=0.1,
        wedge=2.0,
        lever=0.0,
        dspin=1.0,
    )
    return TaskLoad(**(base | kw))


def test_the_choice_follows_its_laws():
    """choose() on synthetic tasks: t_c = 2·dt and the coupling as stiff; the pad at
    MOBILITY_SHARE of the mobility limit (or PAD_SHARE_MAX of the object when that is
    lighter); the largest timestep whose prediction meets the aimed-at share of the
    budget — a faster-turning object or a polygon's lever asks for a smaller one; the
    record names every chosen field's source."""
    s, rec = compliance.choose(MujocoSettings(), _load())
    assert s.solref_contact[0] == s.solref_coupling[0] == 2 * s.timestep
    limit = float(pad_mass_limit(s, 2.0, 0.05, 0.3))
    assert s.pad_mass == pytest.approx(
        min(compliance.MOBILITY_SHARE * limit, compliance.PAD_SHARE_MAX * 0.1)
    )
    pred = compliance.predicted_errors(s, _load())
    assert rec["predicted"] == pred and rec["meets_budget"]
    assert pred["c_m"] <= compliance.BUDGET_SHARE * compliance.BUDGET["c_m"]
    assert pred["psi_rad"] <= compliance.BUDGET_SHARE * compliance.BUDGET["psi_rad"]
    if s.timestep < compliance.TIMESTEPS[0]:  # the next larger one would not have met it
        i = compliance.TIMESTEPS.index(s.timestep)
        assert rec["tried_timesteps"] == list(compliance.TIMESTEPS[: i + 1])
    assert {f["source"] for f in rec["fields"].values()} == {"automatic"}
    fast, _ = compliance.choose(MujocoSettings(), _load(dspin=20.0))
    lever, _ = compliance.choose(MujocoSettings(), _load(lever=0.03, dspin=5.0))
    assert fast.timestep < s.timestep and lever.timestep < s.timestep


def test_pinned_fields_stay_and_the_choice_works_around_them():
    """A field the scenario sets stays its value; the others follow it (t_c = 2·dt of
    the pinned step, the pad mass at that t_c); the record says which is which."""
    base = MujocoSettings(timestep=5e-5, solref_contact=(1e-4, 1.0), solref_coupling=(1e-4, 1.0))
    s, rec = compliance.choose(base, _load(), ("timestep",))
    assert s.timestep == 5e-5 and s.solref_contact == (1e-4, 1.0)
    assert s.pad_mass == pytest.approx(compliance.mobile_pad_mass(s, _load()))
    assert rec["fields"]["timestep"]["source"] == "scenario" and rec["applied"] == "mixed"
    s2, rec2 = compliance.choose(base, _load(), compliance.CHOSEN)
    assert s2 == base and rec2["applied"] == "scenario"


def test_a_task_with_no_sliding_contact_gets_the_heaviest_pad():
    """Without a sliding sample nothing binds the pad's mobility: the pad is the
    heaviest the law allows (PAD_SHARE_MAX of the object's mass)."""
    s, _ = compliance.choose(MujocoSettings(), _load(sliding=np.zeros((300, 2), bool)))
    assert s.pad_mass == pytest.approx(compliance.PAD_SHARE_MAX * 0.1)


def test_a_scenario_s_own_mujoco_fields_are_pinned(disk_ref):
    """The [mujoco] fields a scenario file sets are its pinned ones: the comparison's
    choice keeps them and says so in the manifest; a file without the table pins
    nothing."""
    text = (scenario.SCENARIO_DIR / "paper-disk.toml").read_text()
    pinned = scenario.loads(text + "\n[mujoco]\ntimestep = 1e-4\n", "<pinned>")
    assert pinned.pinned == ("timestep",) and scenario.load("paper-disk").pinned == ()
    ref = run_analytic(pinned)
    _, plant, _ = run_mujoco(ref, "kinematic")
    fields = plant.manifest()["choice"]["fields"]
    assert plant.settings.timestep == 1e-4 and fields["timestep"]["source"] == "scenario"
    assert fields["pad_mass"]["source"] == "automatic"
    assert plant.settings.solref_contact[0] == 2e-4  # follows the pinned step


def test_the_summary_records_the_choice_beside_what_it_measured():
    """A kinematic comparison's summary: every chosen field with its value, source and
    reason, the predicted |Δc| and |Δψ|, and the measured ones of the early window."""
    from compare.analyse.comparison import compare

    s = compare(scenario.load("paper-disk"), "kinematic", local_error=False).summary
    choice = s["mujoco"]["manifest"]["choice"]
    assert set(choice["fields"]) == set(compliance.CHOSEN) and choice["applied"] == "automatic"
    assert all(f["why"] for f in choice["fields"].values())
    assert choice["measured"]["c_m"] == s["early"]["c_m_max"]
    assert choice["measured"]["targets_met"] is True
    assert {"c_m", "psi_rad", "depth_m"} <= set(choice["predicted"])
    assert s["mujoco"]["manifest"]["settings"]["timestep"] == choice["fields"]["timestep"]["value"]
