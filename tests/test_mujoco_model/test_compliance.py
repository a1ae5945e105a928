"""MuJoCo's contact compliance on the kinematic drive's pads (mujoco_model/compliance.py),
checked against what MuJoCo does: its own penetration readings, and the object's place
with and without the compensated pad rest positions."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from compare.analyse.comparison import early_agreement, first_change
from compare.run import scenario
from compare.run.analytic_run import event_records, run_analytic
from compare.run.mujoco_run import run_mujoco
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
    mj, _, _ = run_mujoco(disk_ref, "kinematic", side=side)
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


def test_compensated_pads_put_the_object_where_the_rigid_contact_does(disk_ref):
    """With the pads' rest positions set forward by the law at the analytic force and
    slip, the object's centre agrees with the analytic one to well under a µm before the
    first analytic event (measured 0.09 µm), where pads on the faces leave it deeper
    between the fingers by ~3× the penetration (measured 13.9 µm); the pre-loaded start
    needs no offset then (measured 77 nm against 14 µm).  The forces stay MuJoCo's: the
    same agreement of the contact state either way."""
    a, ev, mu = disk_ref.columns, event_records(disk_ref.result), disk_ref.scenario.system.mu
    out = {}
    for rest in ("margin", "none"):
        side = _side(disk_ref, depth_compensation=rest)
        mj, _, start = run_mujoco(disk_ref, "kinematic", side=side)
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
