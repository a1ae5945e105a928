"""The compiled contact decoding (mujoco_model.contacts.decode_contacts) against the
numpy decoding it replaced, kept here as the reference: the same record, bit for bit
(every field, its dtype and shape; floats by their bit patterns, ±0 and NaN's
included), on the sensors of real runs — paper-disk kinematic and closed-loop, the
square's vertex contacts and flush edge, the ellipse — and on made-up sensor rows
with the cases a run seldom meets (ties, zeros of either sign, non-finite numbers;
there which NaN survives a sum of two is left open, see :func:`_assert_same`)."""

from __future__ import annotations

import numpy as np
import pytest

import mujoco_model.plant
from analytic.kinematics import link_axes
from compare.run.analytic_run import run_analytic
from compare.run.mujoco_run import run_mujoco
from compare.run.scenario import load
from mujoco_model import contacts
from mujoco_model.build import SENSOR_BLOCK, SENSOR_NEAR, SENSOR_NET
from mujoco_model.contacts import (
    _MODE_NAMES,
    ModeThresholds,
    _in_link_frame,
    _mode_codes,
    decode_contacts,
)


# ----------------------------------------------------------------- the reference
def _ref_link_readings(sensordata) -> dict:
    S = np.asarray(sensordata, dtype=float).reshape(-1, 2, 2, SENSOR_BLOCK)
    net, near = S[..., :7], S[..., 7:]
    found = near[..., SENSOR_NEAR["found"]] > 0
    n = near[..., SENSOR_NEAR["normal"]]
    t1 = near[..., SENSOR_NEAR["tangent"]]
    lv = near[..., SENSOR_NEAR["linvel"]]
    F = net[..., SENSOR_NET["force"]][..., :2]
    t2 = np.stack(
        [
            n[..., 1] * t1[..., 2] - n[..., 2] * t1[..., 1],
            n[..., 2] * t1[..., 0] - n[..., 0] * t1[..., 2],
        ],
        axis=-1,
    )
    return {
        "found": found,
        "dist": np.where(found, near[..., SENSOR_NEAR["dist"]], np.inf),
        "F": F,
        "FN": np.where(found, (F * n[..., :2]).sum(-1), 0.0),
        "point": np.where(
            (net[..., 0] > 0)[..., None], net[..., SENSOR_NET["pos"]][..., :2], np.nan
        ),
        "normal": n[..., :2],
        "v_rel": lv[..., 0:1] * n[..., :2] + lv[..., 1:2] * t1[..., :2] + lv[..., 2:3] * t2,
        "v_normal": lv[..., 0],
    }


def _ref_in_link_frame(hand, theta, lower, F, v_rel):
    phi = hand.alpha + theta + lower * (hand.beta + hand.epsilon * theta)
    lhat, mhat = (a.swapaxes(0, 1) for a in link_axes(phi.T))
    f_l = F[..., 0] * lhat[..., 0] + F[..., 1] * lhat[..., 1]
    f_m = F[..., 0] * mhat[..., 0] + F[..., 1] * mhat[..., 1]
    slip = v_rel[..., 0] * lhat[..., 0] + v_rel[..., 1] * lhat[..., 1]
    return f_l, f_m, slip


def _ref_mode_codes(f_l, f_m, slip, F, normal, has, mu, thresholds):
    F_n = (F * normal).sum(-1)
    F_t = np.abs(F[..., 0] * normal[..., 1] - F[..., 1] * normal[..., 0])
    saturated = F_t >= (1.0 - thresholds.cone_margin) * mu * np.maximum(F_n, 0.0)
    sliding = saturated | (np.abs(slip) > thresholds.stick_speed)
    positive = np.where(slip != 0, slip > 0, f_l < 0)
    return np.where(
        ~(has & (f_m > thresholds.min_normal_force)),
        0,
        np.where(sliding, np.where(positive, 2, 3), 1),
    )


def _reference(sensordata, theta, system, thresholds, margin=None, shift=0.0) -> dict:
    """The numpy decoding over steps that the compiled one replaced, as it was."""
    r = _ref_link_readings(sensordata)
    law = r["dist"] if margin is None else r["dist"] - np.asarray(margin, dtype=float)
    found, FN = r["found"], r["FN"]
    lower = (FN[..., 1] > FN[..., 0]) | ((FN[..., 1] == FN[..., 0]) & (law[..., 1] < law[..., 0]))
    lower = (lower & found[..., 1]) | (~found[..., 0] & found[..., 1])
    has = found.any(-1)

    def pick(a):
        sel = lower.reshape(lower.shape + (1,) * (a.ndim - 3))
        return np.where(sel, a[:, :, 1], a[:, :, 0])

    F, FN, v_rel, d_link, normal, point = (
        pick(r[k]) for k in ("F", "FN", "v_rel", "dist", "normal", "point")
    )
    d_law = pick(law)
    f_l, f_m, slip = _ref_in_link_frame(system.hand, theta, lower, F, v_rel)
    code = _ref_mode_codes(f_l, f_m, slip, F, normal, has, system.mu, thresholds)
    zero = np.zeros_like(f_l)
    finite_d = np.where(np.isfinite(d_link), d_link, 0.0)
    return {
        "link": np.where(has, lower.astype(int), -1),
        "f_l": np.where(has, f_l, zero),
        "f_m": np.where(has, f_m, zero),
        "slip": np.where(has, slip, zero),
        "normal_speed": np.where(has, pick(r["v_normal"]), zero),
        "dist": np.where(has, d_link, np.inf),
        "penetration": np.where(has, np.maximum(0.0, -finite_d), zero),
        "point": np.where(has[..., None], point + shift * normal, np.nan),
        "normal": np.where(has[..., None], normal, np.nan),
        "mode": _MODE_NAMES[code],
        "cone_violation": np.where(has, np.maximum(0.0, np.abs(f_l) - system.mu * f_m), zero),
        "force_at_distance": np.where(has & (np.nan_to_num(d_law) > 0), FN, zero),
    }


# ----------------------------------------------------------------- the checks
def _assert_same(got, want, what: str = "", nan_bits: bool = True) -> None:
    """Same dtype, shape and values; floats also bit for bit (±0; NaN's bits too unless
    ``nan_bits`` is False: which of two NaNs meeting in a sum survives is the
    compiler's choice of operand order, IEEE 754 leaves it open)."""
    got, want = np.asarray(got), np.asarray(want)
    assert got.dtype == want.dtype and got.shape == want.shape, (what, got.dtype, want.dtype)
    assert np.array_equal(got, want, equal_nan=got.dtype.kind == "f"), what
    if got.dtype.kind == "f":
        keep = np.ones(got.shape, dtype=bool) if nan_bits else ~np.isnan(want)
        assert np.array_equal(got.view(np.int64)[keep], want.view(np.int64)[keep]), what


def _assert_same_record(got: dict, want: dict, nan_bits: bool = True) -> None:
    assert list(got) == list(want)
    for key in want:
        _assert_same(got[key], want[key], key, nan_bits)


@pytest.fixture(scope="module")
def refs():
    return {name: run_analytic(load(name)) for name in ("paper-disk", "square", "ellipse")}


@pytest.mark.parametrize(
    "name, mode",
    [
        ("paper-disk", "kinematic"),
        ("paper-disk", "closed-loop"),
        ("square", "kinematic"),
        ("square", "closed-loop"),
        ("ellipse", "kinematic"),
    ],
)
def test_a_run_decodes_as_the_numpy_decoding_did(refs, name, mode, monkeypatch):
    """Every decoding of a comparison's MuJoCo run (the pre-load's single steps and the
    whole record, in the chunks the kinematic drive decodes it in) gives the
    reference's record, bit for bit."""
    calls = []

    def spy(*args):  # (the single steps' sensors are views of MuJoCo's live data)
        out = decode_contacts(*args)
        calls.append((args, out, _reference(*args)))
        return out

    monkeypatch.setattr(mujoco_model.plant, "decode_contacts", spy)
    run_mujoco(refs[name], mode)
    record = [c for c in calls if len(c[1]["link"]) > 1]  # the record, chunk by chunk
    whole = record[0]
    assert sum(len(c[1]["link"]) for c in record) > 1000 and len(calls) > len(record)
    for _, out, want in calls:
        _assert_same_record(out, want)
    # the run reached what the decoding distinguishes: both links or fingers in
    # contact, several modes; the square's vertex spheres (points moved by their radius)
    rec = {key: np.concatenate([c[1][key] for c in record]) for key in ("link", "mode")}
    assert (rec["link"] >= 0).any() and len(set(rec["mode"].ravel())) >= 2
    if name == "square":
        assert whole[0][5] > 0


def _made_up(T: int, seed: int):
    """Sensor rows (T, 4 · SENSOR_BLOCK) with found flags on and off, exact ties of
    force and distance between a finger's links, zeros of either sign, and a few
    non-finite numbers; θ (T, 2); margins (T, 2, 2)."""
    rng = np.random.default_rng(seed)
    S = rng.normal(size=(T, 4, SENSOR_BLOCK))
    pick = rng.integers(0, 6, size=S.shape)
    S = np.where(pick == 0, 0.0, np.where(pick == 1, -0.0, S))
    S[..., SENSOR_NET["found"]] = rng.integers(0, 2, size=(T, 4))
    S[..., 7 + SENSOR_NEAR["found"]] = rng.integers(0, 2, size=(T, 4))
    tie = rng.random(T) < 0.3  # finger 1's lower link a copy of its upper one
    S[tie, 1] = S[tie, 0]
    bad = rng.random(S.shape) < 0.01
    S[bad] = rng.choice([np.nan, np.inf, -np.inf], size=bad.sum())
    theta = rng.uniform(-1.0, 1.0, size=(T, 2))
    margin = np.where(rng.random((T, 2, 2)) < 0.5, 0.0, rng.uniform(0, 1e-3, (T, 2, 2)))
    return S.reshape(T, 4 * SENSOR_BLOCK), theta, margin


@pytest.mark.parametrize("T", [0, 1, 5000])
@pytest.mark.parametrize("margin_on", [False, True])
def test_made_up_sensors_decode_as_the_numpy_decoding_did(T, margin_on):
    system = load("square").system
    S, theta, margin = _made_up(T, seed=T)
    th = ModeThresholds()
    for shift in (0.0, 1e-3):
        args = (S, theta, system, th, margin if margin_on else None, shift)
        with np.errstate(invalid="ignore", over="ignore"):  # the non-finite rows
            want = _reference(*args)
        _assert_same_record(decode_contacts(*args), want, nan_bits=False)  # NaN + NaN
    if T > 1:  # every link choice and mode was met
        assert set(want["link"].ravel()) == {-1, 0, 1}
        assert set(want["mode"].ravel()) == set(_MODE_NAMES)


def test_the_kernels_source_run_as_python_decodes_the_same(monkeypatch):
    """``NUMBA_DISABLE_JIT=1`` runs the kernels' source as Python (for a debugger): the
    same record (no libm in them: LLVM's float operations are CPython's)."""
    system, th = load("square").system, ModeThresholds()
    S, theta, margin = _made_up(400, seed=3)
    compiled = decode_contacts(S, theta, system, th, margin, 1e-3)
    for name in ("_choose", "_link_readings"):
        monkeypatch.setattr(contacts, name, getattr(contacts, name).py_func)
    with np.errstate(invalid="ignore", over="ignore"):  # numpy's scalars warn
        plain = decode_contacts(S, theta, system, th, margin, 1e-3)
    _assert_same_record(plain, compiled, nan_bits=False)


def test_the_frame_and_the_modes_drake_reads_are_the_numpy_ones():
    """Drake's plant decodes with ``_in_link_frame`` and ``_mode_codes`` on its own
    arrays: the same as the reference's, ties, zeros and non-finite numbers included."""
    rng = np.random.default_rng(7)
    system, th = load("paper-disk").system, ModeThresholds()
    n = 4000
    F, normal, v_rel = (rng.normal(size=(n, 2, 2)) for _ in range(3))
    for a in (F, normal, v_rel):
        a[rng.random(a.shape) < 0.1] = 0.0
        a[rng.random(a.shape) < 0.1] = -0.0
        a[rng.random(a.shape) < 0.01] = np.nan
    theta, lower = rng.uniform(-1, 1, (n, 2)), rng.random((n, 2)) < 0.5
    got, want = (
        _in_link_frame(system.hand, theta, lower, F, v_rel),
        _ref_in_link_frame(system.hand, theta, lower, F, v_rel),
    )
    for g, w in zip(got, want, strict=True):
        _assert_same(g, w)
    f_l, f_m, slip = want
    f_l[rng.random(f_l.shape) < 0.1] = 0.0
    slip[rng.random(slip.shape) < 0.2] = 0.0  # zero slip: the direction from f_l
    f_m[rng.random(f_m.shape) < 0.1] = th.min_normal_force
    has = rng.random((n, 2)) < 0.8
    codes = _mode_codes(f_l, f_m, slip, F, normal, has, system.mu, th)
    with np.errstate(invalid="ignore"):  # the NaN rows
        _assert_same(codes, _ref_mode_codes(f_l, f_m, slip, F, normal, has, system.mu, th))
    assert set(np.unique(codes)) == {0, 1, 2, 3}  # every mode was met
