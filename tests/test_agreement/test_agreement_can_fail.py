"""Proof that the agreement regression can fail: perturb one thing the agreement
depends on — in the engine's model only (MuJoCo's, or Drake's against its own
baselines), so the analytic reference stays put — and
check that the regression against the committed baseline flags it, naming the right
quantity far outside its band (≥ MIN_SEVERITY × the band)."""

from __future__ import annotations

import dataclasses

import pytest

from compare.analyse import baseline_check, baseline_files
from compare.analyse.comparison import compare
from compare.run import scenario
from compare.run.engines import ENGINES
from compare.run.options import RunOptions

#: A perturbation must move its quantity by at least this many bands: flagged
#: unmistakably, not by a hair.
MIN_SEVERITY = 10.0


def _hand(scn, **kw):
    hand = dataclasses.replace(scn.system.hand, **kw)
    return dataclasses.replace(scn, system=dataclasses.replace(scn.system, hand=hand))


def _settings(scn, **kw):
    return dataclasses.replace(scn, mujoco=dataclasses.replace(scn.mujoco, **kw))


def _heavy_pads(scn):
    """The settings the comparison chooses for the task, with the pads pinned at 4× the
    glide's mobility limit there (mujoco_model.compliance.mobility_limit)."""
    from compare.run.analytic_run import run_analytic
    from compare.run.choice import choose_settings, task_load
    from mujoco_model.compliance import CHOSEN, mobility_limit

    ref = run_analytic(scn)
    side, _ = choose_settings(ref, scn)
    heavy = 4 * mobility_limit(side.mujoco, task_load(ref))
    return dataclasses.replace(_settings(side, pad_mass=heavy), pinned=CHOSEN)


PERTURBATIONS = {
    # ε = 9/28 (Barrett's gearing) in the analytic model, 1/3 in MuJoCo's equalities:
    # MuJoCo's lower joints no longer keep the paper's coupling law.
    "epsilon-in-mujoco-only": (
        "replay",
        lambda s: _hand(s, epsilon=1.0 / 3.0),
        "residuals.mujoco.coupling_rad",
    ),
    # μ 10 % higher in MuJoCo: the contacts slip differently under the same PD law.
    "mu-plus-10-percent": (
        "closed-loop",
        lambda s: dataclasses.replace(
            s, system=dataclasses.replace(s.system, mu=1.1 * s.system.mu)
        ),
        "divergence.slip1.rms",
    ),
    # The link boxes' contact faces a box thickness towards the object (the face on
    # the wrong side of the box): the object starts 4 mm deep in both links.
    "contact-face-offset-by-thickness": (
        "kinematic",
        lambda s: _settings(s, face_offset=s.mujoco.link_thickness),
        "residuals.mujoco.penetration_m",
    ),
    # The kinematic drive's pads 4× heavier than the glide's mobility limit: they lose
    # the normal mobility MuJoCo's sliding contact needs, and the contacts separate.
    "pads-4x-heavier": ("kinematic", _heavy_pads, "early.contact1.no_force"),
    # The ε equalities 400× softer (time constant 20 ms instead of 0.05 ms).
    "soft-coupling": (
        "closed-loop",
        lambda s: _settings(s, solref_coupling=(0.02, 1.0)),
        "residuals.mujoco.coupling_rad",
    ),
}


#: The same on Drake's side, against Drake's baselines (skipped where it is absent).
DRAKE_PERTURBATIONS = {
    # μ 10 % higher in Drake's model: the contacts slip differently under the PD law.
    "mu-plus-10-percent-in-drake": (
        "closed-loop",
        lambda s: dataclasses.replace(
            s, system=dataclasses.replace(s.system, mu=1.1 * s.system.mu)
        ),
        "divergence.slip1.rms",
    ),
}
CASES = [(n, "mujoco") for n in PERTURBATIONS] + [(n, "drake") for n in DRAKE_PERTURBATIONS]


@pytest.mark.agreement
@pytest.mark.parametrize(("name", "engine"), CASES, ids=[n for n, _ in CASES])
def test_the_regression_flags_a_perturbation_naming_the_right_quantity(name, engine):
    why = ENGINES[engine].missing()
    if why:
        pytest.skip(why)
    mode, perturb, expected = (PERTURBATIONS | DRAKE_PERTURBATIONS)[name]
    scn = scenario.load("paper-disk")
    path = baseline_files.path_for(baseline_files.default_dir(), scn.name, mode, engine)
    doc = baseline_files.load(path, scn.name, mode, engine)
    devs = baseline_check.check(
        doc, compare(scn, RunOptions(mode=mode, side=perturb(scn)), engine=engine)
    )
    message = baseline_check.report(scn.name, mode, devs, limit=len(devs))
    hit = [d for d in devs if d.name == expected]
    assert hit, f"{name}: {expected} not flagged\n{message}"
    assert hit[0].severity >= MIN_SEVERITY, f"{name}: {hit[0]} only\n{message}"
    assert str(hit[0]) in message  # the failure message names it, from what to what


@pytest.mark.agreement
def test_the_unperturbed_run_passes_the_same_check():
    """The control: the same check on the unperturbed model flags nothing."""
    scn = scenario.load("paper-disk")
    doc = baseline_files.load(
        baseline_files.path_for(baseline_files.default_dir(), scn.name, "replay")
    )
    assert baseline_check.check(doc, compare(scn, RunOptions(mode="replay", side=scn))) == []
