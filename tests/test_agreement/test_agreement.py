"""Agreement regression: every built-in scenario × comparison mode × engine (each in the
modes it runs) against its committed baseline (``compare/baselines/``, regenerated on
purpose by ``twofinger baseline update``).  An engine not installed here skips, saying
so.

A failure names each quantity that left its band, from what to what, and leaves the
run's recording in ``agreement-failures/`` (or ``$TWOFINGER_FAILURE_DIR``)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from compare.analyse import baseline, baseline_cases, baseline_check, baseline_files
from compare.analyse.comparison import compare
from compare.run import scenario
from compare.run.engines import ENGINES

FAILURE_DIR = Path(
    os.environ.get(
        "TWOFINGER_FAILURE_DIR", Path(__file__).resolve().parents[2] / "agreement-failures"
    )
)
CASES = baseline_cases.cases()
IDS = [f"{n}-{m}" + ("" if e == "mujoco" else f"-{e}") for n, m, e in CASES]


def test_every_case_has_a_baseline_and_no_baseline_is_stale():
    have = {p.name for p in baseline_files.default_dir().glob("*.json")}
    want = {baseline_files.path_for("", *case).name for case in CASES}
    assert have == want, f"missing {sorted(want - have)}, stale {sorted(have - want)}"
    # every engine in every mode it runs, every built-in scenario
    for engine in ENGINES.values():
        for mode in engine.modes:
            for name in scenario.builtin_names():
                assert (name, mode, engine.name) in CASES


@pytest.mark.agreement
@pytest.mark.parametrize(("name", "mode", "engine"), CASES, ids=IDS)
def test_agreement_with_baseline(name, mode, engine):
    why = ENGINES[engine].missing()
    if why:
        pytest.skip(why)
    path = baseline_files.path_for(baseline_files.default_dir(), name, mode, engine)
    doc = baseline_files.load(path, name, mode, engine)
    scn = scenario.load(name)
    out = compare(scn, mode, engine=engine)
    devs = baseline_check.check(doc, out)
    if devs:
        rrd = baseline_check.keep_recording(FAILURE_DIR, scn, mode, out, engine)
        pytest.fail(
            baseline_check.report(name, mode, devs, doc=doc, out=out)
            + f"\n  recording of the failing run: {rrd}",
            pytrace=False,
        )


@pytest.mark.parametrize(("name", "mode", "engine"), CASES, ids=IDS)
def test_baseline_files_are_well_formed(name, mode, engine):
    """A hand-edited or truncated baseline is caught before it is trusted: every band
    belongs to a known tier, is ≥ 0 and at least the tier's floor; every series has a
    band per point on its grid; the file is what `baseline_files.dumps` writes."""
    path = baseline_files.path_for(baseline_files.default_dir(), name, mode, engine)
    doc = baseline_files.load(path)
    assert doc["scenario"] == name and doc["mode"] == mode
    assert baseline_files.engine_of(doc) == engine
    assert path.read_text() == baseline_files.dumps(doc)
    # No host string: a file made on one machine must read the same on any other.
    assert not set(baseline.HOST_KEYS) & set(doc["generated_with"]["versions"])
    for key, m in doc["metrics"].items():
        assert m["tier"] in baseline.TIERS, key
        if m["value"] is None:
            assert m["band"] is None, key
            continue
        floor = (
            baseline.ONSET_FLOOR
            if m["tier"] == "onset"
            else baseline.TIERS[m["tier"]].floor(float(m["value"]))
        )
        assert m["band"] >= floor * (1 - 1e-12), key
    assert all(isinstance(v["stable"], bool) for v in doc["labels"].values())
    for key, ser in doc["series"].items():
        if key in ("t", "t_force"):
            continue
        grid = doc["series"]["t_force" if key.endswith(baseline.MEAN_SERIES) else "t"]
        assert len(ser["value"]) == len(ser["band"]) == len(grid), key
