"""The scripts in examples/: each runs as a user would run it, and docs/api.md's code is theirs.

Every ``examples/*.py`` is found by glob (a new example is tested without an edit here):
run with this interpreter from an empty working folder, its outputs sent to a folder
under ``tmp_path``; it must exit 0, print its results with their units, write its
declared outputs (readable: the .rrd by rerun's reader, the MJCF by MuJoCo, the parquet
table by ``compare.io``) and nothing into the working folder.  ``EXPECT`` holds what
each known example must print and write; an example without an entry gets the generic
checks.  Each code block of docs/api.md must be copied from one example (so it runs).
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted((ROOT / "examples").glob("*.py"))
API_DOC = ROOT / "docs" / "api.md"
#: A float as the examples print it (1.25, -3e-05, +0.111, 1.32e+03).
NUM = r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?"

#: Per example: regular expressions its output must match, and the files (names in the
#: output folder) it must write, each non-empty.
EXPECT = {
    "compare_variant.py": {
        "lines": [
            r"comparison modes: kinematic, kinematic-rigid, replay, closed-loop",
            r"paper-disk \(kinematic\): analytic finished, MuJoCo finished",
            r"paper-disk-mu0\.25 \(kinematic\): analytic finished, MuJoCo finished",
            rf"theta1 +max \|error\| {NUM} rad, onset ",
            rf"c +max \|error\| {NUM} object sizes, onset ",
            rf"f1m +max \|error\| {NUM} N, onset ",
            rf"slip2 +max \|error\| {NUM} m/s, onset ",
            rf"ψ divergence: max {NUM} rad at t = {NUM} s, rms {NUM} rad, final {NUM} rad "
            rf"\(tolerance {NUM} rad\)",
            rf"goal \(mujoco\): \|c − c_d\| = {NUM} mm, ψ − ψ_d = {NUM} rad",
            rf"analytic ψ\(T\): {NUM} rad \(μ = 0\.2\), {NUM} rad \(μ = 0\.25\)",
            r"recording written to .*paper-disk-mu0\.25\.rrd",
        ],
        "files": ["paper-disk-mu0.25.json", "paper-disk-mu0.25.rrd"],
    },
    "model_mismatch.py": {
        "lines": [
            r"analytic μ = 0\.2, MuJoCo μ = 0\.22",
            r"MuJoCo's model was built with μ = 0\.22",
            rf"\|Δc\| ≤ {NUM} µm, \|Δψ\| ≤ {NUM} mrad, \|Δf_m\| ≤ {NUM} N",
            rf"psi: max {NUM} rad, onset at t = {NUM} s",
            rf"mechanism: friction-force error: {NUM} relative μ error",
        ],
        "files": ["paper-disk-mu-mismatch.json"],
    },
    "analytic_only.py": {
        "lines": [
            r"my-disk: μ = 0\.3, disk radius 0\.03 m, mass 0\.1131 kg",
            rf"θ_0 = \[{NUM} +{NUM}\] rad",
            r"run finished: reached t = 0\.8 s",
            rf"goal error: \|c − c_d\| = {NUM} mm, ψ − ψ_d = {NUM} rad",
            rf"max \|f1m\| = {NUM} N",
            rf"max \|tau1\| = {NUM} N m",
            rf"gain search converged: kp = {NUM} 1/s\^2, kv = {NUM} 1/s",
            rf"forward dynamics from τ\(t\): finished, max \|Δθ\(T\)\| = {NUM} rad",
            r"ParameterError: System\.mu = -0\.1 is outside its allowed range",
            r"ParameterError: \[task\]: unknown key\(s\) duraton",
            r"InverseKinematicsError: no IK solution",
        ],
        "files": ["my-disk.toml", "my-disk-analytic.parquet"],
    },
    "sweep_robustness.py": {
        "lines": [
            r"4 members: task\.duration, perturb\.torque_delay, perturb\.mu_scale",
            rf"delay 5 ms, μ × 1\.2: ok, goal error MuJoCo {NUM} mm, analytic {NUM} mm",
            rf"The analytic model predicts a goal error of {NUM} mm whatever the plant",
            r"map to .*robustness-map\.png",
        ],
        "files": ["sweep/sweep.parquet", "robustness-map.png", "robustness-map.rrd"],
    },
    "mujoco_alone.py": {
        "lines": [
            r"model: nq = 7, nu = 2, timestep 2\.5e-05 s",
            rf"the disk moved {NUM} nm, ψ = {NUM} rad, coupling residual {NUM} rad",
            rf"contact 1 \(lower link, stick\): f_m = {NUM} N, f_l = {NUM} N, "
            rf"slip {NUM} m/s, penetration {NUM} nm",
            rf"contact 2 \(lower link, stick\): f_m = {NUM} N",
            rf"PlantError \(t = {NUM} s\): MuJoCo warning",
            r"MuJoCo warning: Nan, Inf or huge value in QACC",
        ],
        "files": ["paper-disk.xml"],
    },
}


def _run(script: Path, tmp_path: Path, *args: str) -> subprocess.CompletedProcess:
    """Run an example as a user would, from an empty working folder."""
    cwd = tmp_path / "cwd"
    cwd.mkdir(exist_ok=True)
    env = {**os.environ, "TMPDIR": str(tmp_path / "tmp")}  # the default output folder
    (tmp_path / "tmp").mkdir(exist_ok=True)
    return subprocess.run(
        [sys.executable, str(script), *args],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )


def test_every_expectation_names_an_example():
    assert {p.name for p in EXAMPLES} >= set(EXPECT), "EXPECT names a missing example"
    assert 2 <= len(EXAMPLES)


@pytest.mark.slow
@pytest.mark.parametrize("script", EXAMPLES, ids=[p.name for p in EXAMPLES])
def test_example_runs_prints_units_and_writes_its_outputs(script, tmp_path):
    out = tmp_path / "out"
    proc = _run(script, tmp_path, str(out))
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert proc.stdout.strip(), "an example prints its results"
    assert not list((tmp_path / "cwd").iterdir()), "an example writes nothing into the cwd"
    expect = EXPECT.get(script.name, {"lines": [], "files": []})
    for pattern in expect["lines"]:
        assert re.search(pattern, proc.stdout), f"{pattern!r} not in the output:\n{proc.stdout}"
    for name in expect["files"]:
        path = out / name
        assert path.is_file() and path.stat().st_size > 0, f"{name} not written"
        _check_readable(path, out)
    assert not list(out.glob(".tf-*")), "no staged files left behind"


def _check_readable(path: Path, out: Path) -> None:
    """The output reads back with the tool that reads its kind of file."""
    if path.suffix == ".rrd" and path.stem.endswith("-map"):
        from rerun.chunk import RrdReader

        assert list(RrdReader(str(path)).stream().filter(content="/map/members"))
    elif path.suffix == ".png":
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    elif path.suffix == ".rrd":
        from rerun.chunk import RrdReader

        assert path.read_bytes()[:4] == b"RRF2"  # rerun's file magic
        chunks = list(RrdReader(str(path)).stream().filter(content="/info/run_id"))
        run_id = chunks[0].to_record_batch().column("TextDocument:text").to_pylist()[0][0]
        summary = json.loads(path.with_suffix(".json").read_text())
        assert run_id == summary["run_id"], "the .rrd and the .json are one run's set"
    elif path.suffix == ".json":
        summary = json.loads(path.read_text())
        signals = summary["divergence"]["signals"]
        assert all(sig["unit"] for sig in signals.values()), "every signal has a unit"
        assert signals["psi"]["unit"] == "rad"
        if path.name == "paper-disk-mu-mismatch.json":  # the +10 % μ put into MuJoCo
            mech = signals["psi"]["mechanism"]
            assert mech["mechanism"] == "friction-force error", mech
            assert 0.05 < mech["value"] < 0.2, mech
    elif path.suffix == ".parquet":
        from compare import io

        columns, meta = io.read_parquet(path)
        if "twofinger.sweep" in meta:  # a sweep's table: a row per member, with units
            assert (
                len(columns["id"]) == 4 and meta["twofinger.sweep"]["units"]["goal_c_mujoco"] == "m"
            )
        else:
            assert len(columns["t"]) > 100 and meta["scenario"] == "my-disk"
    elif path.suffix == ".xml":
        import mujoco

        assert mujoco.MjModel.from_xml_path(str(path)).nq == 7
    elif path.suffix == ".toml":
        from compare.run import scenario

        assert scenario.load(str(path)).name == path.stem


@pytest.mark.slow
def test_default_output_folder_is_a_new_temporary_one(tmp_path):
    """Without an argument the cheapest example writes to a new folder under $TMPDIR."""
    proc = _run(ROOT / "examples" / "mujoco_alone.py", tmp_path)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    (made,) = (tmp_path / "tmp").iterdir()
    assert (made / "paper-disk.xml").stat().st_size > 0
    assert not list((tmp_path / "cwd").iterdir())


@pytest.mark.parametrize("script", EXAMPLES, ids=[p.name for p in EXAMPLES])
def test_example_says_what_it_shows_and_how_to_run_it(script):
    text = script.read_text(encoding="utf-8")
    doc = text.split('"""')[1] if text.startswith('"""') else ""
    assert "Shows:" in doc and f"examples/{script.name}" in doc, script.name


def _code_blocks(markdown: str) -> list[str]:
    return re.findall(r"^```python\n(.*?)^```", markdown, flags=re.S | re.M)


def _lines(text: str) -> list[str]:
    return [line.strip() for line in text.splitlines() if line.strip()]


def test_api_doc_code_blocks_are_copied_from_the_examples():
    """Each ```python block of docs/api.md is consecutive lines of one example (a line
    ``...`` stands for lines left out), so that the tested examples run it."""
    blocks = _code_blocks(API_DOC.read_text(encoding="utf-8"))
    assert blocks, "docs/api.md has code blocks"
    sources = {p.name: _lines(p.read_text(encoding="utf-8")) for p in EXAMPLES}
    for block in blocks:
        runs = [_lines(part) for part in re.split(r"^\s*\.\.\.\s*$", block, flags=re.M)]
        found = [name for name, lines in sources.items() if _runs_in_order(runs, lines)]
        assert found, f"this docs/api.md block is not in any example:\n{block}"


def _runs_in_order(runs: list[list[str]], lines: list[str]) -> bool:
    """Each run of lines appears consecutively in ``lines``, the runs in their order."""
    k = 0
    for run in runs:
        if not run:
            continue
        while k + len(run) <= len(lines) and lines[k : k + len(run)] != run:
            k += 1
        if k + len(run) > len(lines):
            return False
        k += len(run)
    return True
