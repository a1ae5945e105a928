"""MuJoCo holds the analytic flush edge after a landing (docs/edge-contact.md).

In the kinematic comparison of the drawn polygons of tests/data/edge/ (drawn by its
make_cases.py, not tuned), every analytic landing is followed by a hold in which
MuJoCo's contact has the analytic mode, its total normal force is within the f_m
tolerance and its centre of pressure within the p tolerance (compare.schema.TOLERANCES:
0.1 N, 1 % of the object's size), from ``settle_s`` after the landing to the next
analytic event.  The settling is MuJoCo's soft landing with friction, where the
analytic impact is plastic and frictionless: after a hard landing it takes a share
of the hold (measured 18–38 ms with the drive's object damper, 52–149 ms without,
with the object's rotation rate jumping by 2–5 rad/s), after a gentle one none (the
square's second landing, |Δψ̇| 0.002 rad/s).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from compare.analyse.early import landing_agreement
from compare.run import scenario
from compare.run.analytic_run import event_records, run_analytic
from compare.run.mujoco_run import run_mujoco
from compare.schema import SIGNAL
from mujoco_model.contacts import smooth_modes

EDGE = Path(__file__).resolve().parents[1] / "data" / "edge"

#: The share of each hold MuJoCo must spend settled: its landing transient must be
#: shorter than the hold it starts (measured with the drive's object damper: 0.90 on
#: square-tip's first landing, the hardest, |Δψ̇| = 5.3 rad/s in 0.29 s of hold; 0.94
#: and 0.96 on the others; without it 0.58, 0.90 and 0.67).
SETTLED_SHARE = 0.5

#: A landing that changes the rotation rate by less than this (rad/s) is gentle:
#: MuJoCo's contact follows it at once (square-tip's second landing: 0.002 rad/s,
#: settled from its first sample).  Within one sample (1 ms) is "at once".
GENTLE = 0.01
ONE_SAMPLE = 1e-3


def _landings(name: str):
    scn = scenario.load(str(EDGE / f"{name}.toml"))
    ref = run_analytic(scn)
    mj, _, _ = run_mujoco(ref, "kinematic")
    events = event_records(ref.result)
    n = len(mj["t"])
    a = {k: v[:n] for k, v in ref.columns.items()}
    modes = {k: smooth_modes(mj[f"mode{k}"]) for k in (1, 2)}
    rate = {e["t"]: abs(np.diff(e["info"]["psi_dot"])[0]) for e in events if e["kind"] == "landing"}
    return landing_agreement(a, mj, events, modes, scn.system.obj.size), rate


@pytest.mark.agreement
@pytest.mark.parametrize("name", ["edge-square-flush", "edge-square-tip", "edge-quad-flush"])
def test_mujoco_settles_on_the_analytic_flush_edge_after_each_landing(name):
    landings, rate = _landings(name)
    assert landings, "the case lands"
    for r in landings:
        assert r["settle_s"]["all"] is not None, r
        assert r["settled"]["share"] >= SETTLED_SHARE, r
        assert r["settled"]["f_m_error_N_max"] <= SIGNAL[f"f{r['contact']}m"].tolerance
        assert r["settled"]["cop_max"] <= SIGNAL[f"p{r['contact']}"].tolerance
        if rate[r["t"]] < GENTLE:
            assert r["settle_s"]["all"] <= ONE_SAMPLE, r


@pytest.mark.agreement
def test_the_landing_check_can_fail():
    """The rocking quadrilateral's MuJoCo run leaves the analytic one at the first pivot
    impact, before its landing (|Δψ| 0.52 rad): it never settles on the analytic edge."""
    landings, _ = _landings("edge-quad-rocking")
    assert [r["settle_s"]["all"] for r in landings] == [None]


def test_the_settling_time_is_where_the_last_disagreement_ends():
    """On constructed tables: the hold from 0.10 s to the next event at 0.20 s, MuJoCo's
    force off by 1 N up to 0.13 s and its centre of pressure off once at 0.15 s: it
    settles at the sample after 0.15 s."""
    t = np.round(np.arange(0.0, 0.3, 0.01), 10)
    n = len(t)
    a = {"t": t, "mode1": np.full(n, "slide+"), "f1m": np.full(n, 2.0)}
    a |= {"p1x": np.zeros(n), "p1y": np.zeros(n)}
    b = {k: np.array(v, copy=True) for k, v in a.items()}
    b["f1m"][t <= 0.13] += 1.0
    b["p1x"][t == 0.15] = 0.5
    events = [
        {"t": 0.10, "kind": "landing", "contact": 1},
        {"t": 0.20, "kind": "tip", "contact": 1},
    ]
    (r,) = landing_agreement(a, b, events, {1: b["mode1"], 2: b["mode1"]}, 1.0)
    assert r["samples"] == 10
    assert r["settle_s"]["mode"] == 0.0
    assert r["settle_s"]["f_m"] == pytest.approx(0.04)
    assert r["settle_s"]["cop"] == pytest.approx(0.06)
    assert r["settle_s"]["all"] == pytest.approx(0.06)
    assert r["settled"]["share"] == pytest.approx(0.4)
    assert r["f_m_error_N_max"] == pytest.approx(1.0)
    assert r["settled"]["f_m_error_N_max"] == 0.0
    b["f1m"][t == 0.19] += 1.0  # disagreeing at the hold's last sample: never settles
    (r,) = landing_agreement(a, b, events, {1: b["mode1"], 2: b["mode1"]}, 1.0)
    assert r["settle_s"]["all"] is None and "settled" not in r


#: The ring's frequency against √(pad mass), without the drive's object damper: the
#: two runs' ratio within 10 % of the square root of the masses' (measured 96/48 Hz =
#: 2.00 against √4: the FFT's bins are 1.3 Hz wide).  The pads are 0.1 and 0.4 g about
#: the 0.197 g the choice takes, both within the law's mobility limit (at 0.8 g
#: contact 1 loses its force before the landing).
RING_SCALING = 0.10
RING_PADS = (1e-4, 4e-4)

#: The built-in square settles, mode, centre of pressure and force, within this after
#: its landing (measured 17 ms with the object damper; the force never, without it).
SETTLE_SQUARE = 0.05
#: ... and holds the settled state for at least this share of its 0.78 s hold
#: (measured 0.98: the 17 ms of settling are 2 % of it).
HELD_SQUARE = 0.9
#: Without the damper the mode settles within this (measured 1–3 ms at 0.1, 0.197 and
#: 0.4 g).
SETTLE_MODE = 0.01


def _square(extra: str = ""):
    text = scenario.resolve("square").read_text()
    scn = scenario.loads(text.replace("[task]", extra + "[task]"))
    ref = run_analytic(scn)
    mj, _, _ = run_mujoco(ref, "kinematic")
    modes = {k: smooth_modes(mj[f"mode{k}"]) for k in (1, 2)}
    (r,) = landing_agreement(ref.columns, mj, event_records(ref.result), modes, scn.system.obj.size)
    return r


@pytest.mark.agreement
def test_the_built_in_square_settles_on_its_edge():
    """The built-in square lands hard (|Δψ̇| 2.1 rad/s) into a grasp locked by the flush
    edge and the other finger; with the drive's object damper (MujocoSettings.
    object_damping) MuJoCo's mode, centre of pressure and force all settle within
    SETTLE_SQUARE and hold for most of the 0.78 s hold."""
    r = _square()
    assert r["settle_s"]["all"] <= SETTLE_SQUARE, r
    assert r["settled"]["share"] >= HELD_SQUARE, r
    assert abs(r["f_m_error_N_mean"]) <= SIGNAL["f1m"].tolerance, r


@pytest.mark.agreement
def test_without_the_damper_the_square_rings_at_the_drive_s_pads():
    """Without the object damper the square's force error rings (it never settles)
    about a mean within the f_m tolerance, and the ring's frequency scales as
    √(pad mass): the pads' contact stiffness m_p k acting on the locked object, the
    drive's mode, not the analytic model's."""
    hz = {}
    for pad in RING_PADS:
        r = _square(f"[mujoco]\npad_mass = {pad}\nobject_damping = 0.0\n\n")
        assert r["settle_s"]["mode"] <= SETTLE_MODE, r
        assert r["settle_s"]["f_m"] is None, r
        assert abs(r["f_m_error_N_mean"]) <= SIGNAL["f1m"].tolerance, r
        hz[pad] = r["ring_hz"]
    lo, hi = RING_PADS
    assert abs(hz[hi] / hz[lo] / np.sqrt(hi / lo) - 1.0) <= RING_SCALING, hz


def test_the_damper_acts_only_on_a_locked_grasp():
    """The drive's contact damper is on only while an analytic flush edge locks the
    grasp: none on paper-disk (a free grasp, where MuJoCo's glide is in the normal
    velocity: a damper there moved paper-disk's |Δψ| from 0.23 to 13.6 mrad), on the
    square from its landing on, at both contacts."""
    from compare.run.mujoco_run import contact_dampers
    from mujoco_model.plant import Plant

    for name, lands in (("paper-disk", False), ("square", True)):
        scn = scenario.load(name)
        ref = run_analytic(scn)
        plant = Plant(scn.system, scn.mujoco, pads=True)
        tk = np.asarray(ref.columns["t"])
        d = contact_dampers(ref, plant, tk)
        if not lands:
            assert d is None
            continue
        t_land = next(e.t for e in ref.result.events if e.kind == "landing")
        on = d.coef > 0
        assert not on[tk < t_land].any()
        assert on[tk > t_land + 1e-3].all()
