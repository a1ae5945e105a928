"""The torque drive's contact (mujoco_model/compliance.py, docs/torque-driven.md): the
closing mobility the rattle law uses, against MuJoCo's own mass matrix and constraint
Jacobian; the law's predicted share of samples without force, against MuJoCo; the
choice's bounds and its record."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

from compare.analyse.early import early_agreement
from compare.run.analytic_run import event_records, run_analytic
from compare.run.choice import contact_mobility, torque_load
from compare.run.mujoco_run import run_mujoco
from compare.run.options import RunOptions
from compare.run.scenario import load
from mujoco_model.compliance import (
    TORQUE_SHARE,
    TORQUE_TC_MAX,
    torque_contact,
    torque_no_force_share,
)
from mujoco_model.plant import Plant

#: The analytic mobility against MuJoCo's: both are exact for the same inertias and
#: geometry (the BH8-282 links, the object's prism to 1e-7 m); MuJoCo's soft coupling
#: rows are taken as rigid.  The prism's vertex is up to 1e-7 m off the curve and
#: its contact point a few µm from the analytic one at the start (its lever arm moves
#: A_c by ~1e-4 relative); 1e-3 leaves room for that.
MOBILITY_REL = 1e-3


@pytest.fixture(scope="module", params=["paper-disk", "pentagon", "ellipse"])
def ref(request):
    return run_analytic(load(request.param))


def _mujoco_closing_mobility(ref) -> np.ndarray:
    """A_c from MuJoCo at the analytic start: n_i·P·F_i, P = M⁻¹ projected onto the
    equality (coupling) rows and the other contact's normal held rigid, F_i the
    direction of contact i's force rows as MuJoCo solved them (normal + friction)."""
    scn = ref.scenario
    plant = Plant(scn.system, scn.mujoco)
    y0, c = ref.result.y[:, 0], ref.columns
    plant.set_state(y0[:2], y0[2:4], (c["cx"][0], c["cy"][0]), y0[4], v=(c["vx"][0], c["vy"][0]))
    m, d = plant.model, plant.data
    d.ctrl[:] = [c["tau1"][0], c["tau2"][0]]
    links = [1 if c[f"link{n}"][0] == "lower" else 0 for n in (1, 2)]
    from compare.run.mujoco_run import preload

    preload(ref, plant, lambda: None)  # loaded, so that the friction rows carry force
    mujoco.mj_forward(m, d)
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)
    J = np.array(d.efc_J).reshape(d.nefc, m.nv)
    eq = [r for r in range(d.nefc) if d.efc_type[r] == mujoco.mjtConstraint.mjCNSTR_EQUALITY]
    rows = {}
    for k in range(d.ncon):
        con = d.contact[k]
        for i in (0, 1):
            if con.efc_address >= 0 and plant.ix.link_geoms[i][links[i]] in (con.geom1, con.geom2):
                rows[i] = list(range(con.efc_address, con.efc_address + con.dim))
    Mi = np.linalg.inv(M)
    out = np.empty(2)
    for i in (0, 1):
        C = J[eq + rows[1 - i][:1]]
        P = Mi - Mi @ C.T @ np.linalg.solve(C @ Mi @ C.T, C @ Mi)
        n = J[rows[i][0]]
        force = J[rows[i]].T @ d.efc_force[rows[i]] / d.efc_force[rows[i][0]]
        out[i] = n @ P @ force
    return out


def test_the_closing_mobility_is_mujocos(ref):
    """The analytic A_c (eq. (45)'s inertia, eq. (44)'s Jacobian, the other contact
    held) is MuJoCo's n·P·f of its own mass matrix and constraint rows."""
    analytic = contact_mobility(ref, [0])[0]
    assert analytic == pytest.approx(_mujoco_closing_mobility(ref), rel=MOBILITY_REL)


#: The law's accuracy against MuJoCo on the analytic slips the choice feeds it
#: (docs/torque-driven.md: 0.39–2.2× over the closed loops of paper-disk, disk-05 and
#: disk-14 at t_c 2e-3 and 5e-3 s; MuJoCo's slip differs from the analytic by up to
#: ~20 % in those runs, and the 1 kHz sampling of 486 samples puts ±0.6 % on a 2 %
#: share): a factor of 2.5 either way.
LAW_FACTOR = 2.5


@pytest.mark.parametrize("tc", [2e-3, 5e-3])
def test_the_rattle_law_predicts_the_share_without_force(tc):
    """paper-disk's closed loop (whose slips follow the analytic ones) at two contact
    time constants: each contact's share of early samples without force is the law's
    mean Λ = 2μ|v_t|/(d_max t_c A_c f_n) within LAW_FACTOR (measured 4.9 / 1.4 % at
    2e-3 s against the law's 6.7 / 3.1 %)."""
    scn = load("paper-disk")
    ref = run_analytic(scn)
    s = dataclasses.replace(scn.mujoco, solref_contact=(tc, 1.0))
    side = dataclasses.replace(scn.plant_side(), mujoco=s)
    cols, plant, _ = run_mujoco(ref, RunOptions(mode="closed-loop", side=side), choose=False)
    e = early_agreement(
        ref.columns, cols, event_records(ref.result), scn.system.mu, plant.thresholds.stick_speed
    )
    predicted = torque_no_force_share(s, torque_load(ref))
    for n in (1, 2):
        measured = e[f"contact{n}"]["no_force"]
        assert predicted[n - 1] / LAW_FACTOR <= measured <= LAW_FACTOR * predicted[n - 1], (
            n,
            measured,
            predicted,
        )


def test_the_choice_aims_at_the_share_within_its_bounds():
    """The choice's t_c gives the worse contact Λ = TORQUE_SHARE unless a bound
    binds; open loop stops at TORQUE_TC_MAX's lock-in bound, feedback at its own; a
    pinned solref stays; the record says which."""
    ref = run_analytic(load("paper-disk"))
    base = ref.scenario.mujoco
    load_ = torque_load(ref)
    open_loop, rec = torque_contact(base, load_)
    feedback, rec_fb = torque_contact(base, load_, feedback=True)
    assert rec["law_tc_s"] == pytest.approx(rec_fb["law_tc_s"])
    law = rec["law_tc_s"]
    at_law = dataclasses.replace(base, solref_contact=(law, 1.0))
    assert max(torque_no_force_share(at_law, load_)) == pytest.approx(TORQUE_SHARE, rel=1e-9)
    assert open_loop.solref_contact[0] == pytest.approx(min(law, TORQUE_TC_MAX["open loop"]))
    assert feedback.solref_contact[0] == pytest.approx(min(law, TORQUE_TC_MAX["feedback"]))
    assert rec["fields"]["solref_contact"]["source"] == "automatic"
    assert open_loop.curve_error <= 1e-8
    pinned, rec_p = torque_contact(base, load_, pinned=("solref_contact",))
    assert pinned.solref_contact == base.solref_contact
    assert rec_p["fields"]["solref_contact"]["source"] == "scenario"
    assert rec_p["applied"] == "mixed"
