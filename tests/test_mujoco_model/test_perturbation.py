"""Plant-only perturbations (mujoco_model.settings.Perturbation, the joint friction of
MujocoSettings): checked by name, refused by the modes that cannot apply them, and
applied as stated — each checked against what it must do, computed independently of
how the loop applies it (the record of the torques applied, the state the policy was
shown, MuJoCo's own energy)."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

from analytic.errors import ParameterError
from compare.analyse.comparison import compare
from compare.run import scenario
from compare.run.analytic_run import run_analytic
from compare.run.mujoco_run import run_mujoco
from compare.run.options import RunOptions
from compare.run.sweep_spec import from_data as sweep_from_data
from mujoco_model.plant import Plant
from mujoco_model.settings import MujocoSettings, Perturbation


def _short(name="paper-disk", duration=0.03, **perturb):
    """A built-in cut to ``duration`` s (no analytic event before 0.49 s), perturbed."""
    scn = scenario.load(name)
    task = dataclasses.replace(scn.task, duration=duration)
    return dataclasses.replace(scn, task=task, perturb=Perturbation(**perturb))


@pytest.mark.parametrize(
    ("table", "match"),
    [
        ({"torque_delay": -0.001}, r"Perturbation\.torque_delay.*\[0, 0\.1\]"),
        ({"noise_angle": float("nan")}, r"Perturbation\.noise_angle"),
        ({"seed": 1.5}, r"Perturbation\.seed"),
        ({"delay": 0.01}, r"\[perturb\]: unknown key\(s\) delay"),
        ({"mu_scale": 60.0}, r"Perturbation\.mu_scale"),
    ],
)
def test_perturbations_are_checked_by_field(table, match):
    data, source, name = scenario.load_data("paper-disk")
    data["perturb"] = table
    with pytest.raises(ParameterError, match=match):
        scenario.from_data(data, source, name)


def test_the_plant_mu_must_stay_in_the_allowed_range():
    """mu_scale = 9 is allowed on μ = 0.2 (plant μ 1.8), refused on μ = 2 (18 > 10)."""
    data, source, name = scenario.load_data("paper-disk")
    data["perturb"] = {"mu_scale": 9.0}
    assert scenario.from_data(data, source, name).plant_side().system.mu == pytest.approx(1.8)
    data["physics"]["mu"] = 2.0
    match = r"\[perturb\]\.mu_scale = 9 gives the plant μ = 18, outside .*\[0, 10\]"
    with pytest.raises(ParameterError, match=match):
        scenario.from_data(data, source, name)


@pytest.mark.parametrize(
    ("mode", "perturb", "mujoco", "field"),
    [
        ("kinematic", {"torque_delay": 0.002}, {}, r"\[perturb\]\.torque_delay"),
        ("kinematic-rigid", {"actuator_noise": 0.01}, {}, r"\[perturb\]\.actuator_noise"),
        ("kinematic", {}, {"joint_frictionloss": 0.01}, r"\[mujoco\]\.joint_frictionloss"),
        ("replay", {"measure_delay": 0.002}, {}, r"\[perturb\]\.measure_delay"),
        ("replay", {"noise_rate": 0.1}, {}, r"\[perturb\]\.noise_rate"),
    ],
)
def test_a_mode_refuses_a_perturbation_it_cannot_apply(mode, perturb, mujoco, field):
    """Torque-side perturbations and joint friction would change nothing under a drive
    that pins the fingers; measurement perturbations nothing without a loop: refused
    before anything runs, by the comparison and by a sweep spec alike."""
    scn = _short(**perturb)
    scn = dataclasses.replace(scn, mujoco=MujocoSettings(**mujoco))
    with pytest.raises(ParameterError, match=field):
        compare(scn, mode)
    key, value = next(
        iter(
            {
                **{f"perturb.{k}": v for k, v in perturb.items()},
                **{f"mujoco.{k}": v for k, v in mujoco.items()},
            }.items()
        )
    )
    spec = {"base": "paper-disk", "modes": [mode], "axes": {key: {"list": [0.0, value]}}}
    with pytest.raises(ParameterError, match=rf"axis '{key}' = .*{field}"):
        sweep_from_data(spec)


def test_feedback_loop_delays_and_noise_are_applied_as_stated():
    """run_feedback with a torque delay of D steps, a measurement delay of M steps and
    actuator noise: the policy is shown the state of M steps ago (the start's before
    it), and step j applies the command in force at step j − D (the first before it)
    plus the noise of step j — read back from the record's applied torques."""
    scn = scenario.load("paper-disk")
    p = Plant(scn.system, scn.mujoco)
    p.place(scn.task.c0, scn.task.psi0)
    dt, n, every, big_d, m = p.model.opt.timestep, 400, 40, 50, 30
    t0 = float(p.data.time)
    rng = np.random.default_rng(1)
    noise = np.repeat(rng.normal(0, 0.01, (n // every, 2)), every, axis=0)
    shown, commands = [], []

    def policy(plant, measured):
        shown.append((float(plant.data.time), measured.t, measured.theta.copy()))
        commands.append(np.array([0.3 + 0.01 * len(commands), 0.37]))
        return commands[-1]

    out = p.run_feedback(policy, n, every, torque_delay=big_d, measure_delay=m, ctrl_noise=noise)
    times = np.r_[t0, out["t"]]  # the state at times[k] is the one before step k
    thetas = np.vstack([out["qpos0"], out["qpos"]])[
        :, [p.ix.qpos["f1_upper"], p.ix.qpos["f2_upper"]]
    ]
    for k, (now, t_seen, theta_seen) in enumerate(shown):
        step = k * every
        assert now == pytest.approx(t0 + step * dt, abs=1e-12)
        j = max(step - m, 0)
        assert t_seen == pytest.approx(times[j], abs=1e-12)
        np.testing.assert_array_equal(theta_seen, thetas[j])
    in_force = np.array([commands[max(j - big_d, 0) // every] for j in range(n)])
    np.testing.assert_allclose(out["ctrl"], in_force + noise, rtol=0, atol=1e-15)


def test_replay_applies_the_torque_of_the_delay_before_plus_seeded_noise():
    """Replay with torque_delay = 2 ms: MuJoCo's applied torque column at t is the
    undelayed run's at t − 2 ms (τ(0) before), on the 1 kHz grid; actuator noise is
    constant over each control interval, has the asked standard deviation (within
    three standard errors of 40 draws per motor: ±0.34 σ), the same for the same seed
    and different for another."""
    ref = run_analytic(_short())
    nominal, _, _ = run_mujoco(ref, "replay")
    delayed, _, _ = run_mujoco(ref, RunOptions(mode="replay", side=_short(torque_delay=0.002)))
    t = np.asarray(ref.columns["t"])
    k = int(np.flatnonzero(np.isclose(t, 0.002))[0])  # 1 kHz: 2 samples
    for n in (1, 2):
        # (the end's sample reads the last step's torque, dt before it: left out)
        np.testing.assert_array_equal(delayed[f"tau{n}"][k:-1], nominal[f"tau{n}"][: -k - 1])
        np.testing.assert_array_equal(delayed[f"tau{n}"][:k], nominal[f"tau{n}"][0])
    sigma = 0.02
    noisy = [
        run_mujoco(ref, RunOptions(mode="replay", side=_short(actuator_noise=sigma, seed=s)))[0]
        for s in (3, 3, 4)
    ]
    diff = np.stack([noisy[0][f"tau{n}"] - nominal[f"tau{n}"] for n in (1, 2)], axis=1)
    np.testing.assert_array_equal(noisy[0]["tau1"], noisy[1]["tau1"])
    assert not np.array_equal(noisy[0]["tau1"], noisy[2]["tau1"])
    draws = diff[:-1]  # one sample per 1 ms control interval (the last is the end's)
    assert abs(np.std(draws) / sigma - 1) <= 3 / np.sqrt(2 * 2 * len(draws))
    assert abs(np.mean(draws)) <= 3 * sigma / np.sqrt(2 * len(draws))


def test_joint_damping_dissipates_what_mujoco_says_and_friction_holds_a_finger():
    """Joint friction on the plant: a finger swinging free (no gravity, the object out
    of reach, no torque) loses kinetic energy at b Σ q̇² over its two joints — the
    work of MuJoCo's damping, integrated by the trapezoid rule on the 25 µs steps
    (relative error ~1e-4 over 400 steps, the equality coupling's own dissipation
    smaller); under frictionloss f a motor torque of f/2 moves the finger less than
    1e-3 of what the same torque does without friction, and one of 2f moves it."""
    base = scenario.load("paper-disk")
    system = dataclasses.replace(base.system, gravity=(0.0, 0.0))

    def swing(settings, tau, theta_dot):
        p = Plant(system, settings)
        p.set_state((1.2, 1.2), (theta_dot, 0.0), (0.3, 0.3), 0.0)
        out = p.run(np.tile([tau, 0.0], (400, 1)))
        return p, out

    b = 0.002
    p, out = swing(MujocoSettings(joint_damping=b), 0.0, 2.0)
    dofs = [p.model.joint(f"f1_{part}").dofadr[0] for part in ("upper", "lower")]
    qvel = np.vstack([out["qvel0"], out["qvel"]])
    d = mujoco.MjData(p.model)

    def kinetic(k):
        d.qpos[:] = np.vstack([out["qpos0"], out["qpos"]])[k]
        d.qvel[:] = qvel[k]
        mujoco.mj_forward(p.model, d)
        full = np.zeros((p.model.nv, p.model.nv))
        mujoco.mj_fullM(p.model, d, full)
        return 0.5 * qvel[k] @ full @ qvel[k]

    power = b * np.sum(qvel[:, dofs] ** 2, axis=1)
    loss = np.trapezoid(power, dx=p.model.opt.timestep)
    assert (kinetic(0) - kinetic(len(qvel) - 1)) == pytest.approx(loss, rel=2e-3)
    assert loss > 1e-3 * kinetic(0)  # the check has something to see
    f = 0.05

    def speed(friction, tau):
        return abs(swing(MujocoSettings(joint_frictionloss=friction), tau, 0.0)[1]["qvel"][-1, 0])

    assert speed(f, 0.5 * f) < 1e-3 * speed(0.0, 0.5 * f)  # held (measured: 5.5e-4)
    assert speed(f, 2.0 * f) > 0.1 * speed(0.0, 2.0 * f)  # released (measured: 0.34)


def test_mu_scale_builds_the_plant_with_the_scaled_coefficient():
    """The plant's contact geoms carry μ · mu_scale and the summary records both μ; the
    analytic run keeps the model's μ."""
    scn = _short(mu_scale=1.5)
    out = compare(scn, "replay")
    s = out.summary
    geoms = s["mujoco"]["manifest"]["geoms"]
    assert geoms["object"]["friction"][0] == pytest.approx(0.3, rel=1e-15)
    assert s["parameters"]["mu"]["value"] == pytest.approx(0.2, rel=1e-15)
    assert s["mujoco"]["parameters"]["mu"]["value"] == pytest.approx(0.3, rel=1e-15)
    assert s["parameters"]["perturb"]["mu_scale"]["value"] == 1.5
