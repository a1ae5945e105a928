"""Same inputs, same outputs: a comparison run twice gives bitwise-identical summaries
(wall-clock timings aside) and trajectories — in one process and across processes."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from compare import io
from compare.analyse.comparison import compare
from compare.run import scenario
from compare.run.modes import MODES


def _without_timings(summary: dict) -> str:
    return json.dumps(io.to_jsonable({k: v for k, v in summary.items() if k != "timings"}))


@pytest.mark.parametrize("mode", MODES)
def test_a_comparison_twice_is_bitwise_identical(mode, tmp_path):
    scn = scenario.load("paper-disk")
    first, second = compare(scn, mode), compare(scn, mode)
    assert _without_timings(first.summary) == _without_timings(second.summary)
    for model in ("analytic", "mujoco"):
        a, b = first.table(model), second.table(model)
        assert a.keys() == b.keys()
        for key in a:
            x, y = np.asarray(a[key]), np.asarray(b[key])
            assert x.dtype == y.dtype and x.tobytes() == y.tobytes(), (model, key)
        paths = [tmp_path / f"{model}-{k}.parquet" for k in (1, 2)]
        for path, run in zip(paths, (first, second), strict=True):
            io.write_parquet(path, run.table(model), {"twofinger.model": model})
        assert paths[0].read_bytes() == paths[1].read_bytes()


@pytest.mark.slow  # two CLI runs in fresh processes, ~20 s
def test_the_cli_twice_in_fresh_processes_writes_identical_files(tmp_path):
    outs = []
    for k in (1, 2):
        d = tmp_path / str(k)
        proc = subprocess.run(
            [sys.executable, "-m", "compare.cli", "compare", "ellipse", "--mode", "closed-loop",
             "--summary", str(d / "s.json"), "--trajectories", str(d)],
            capture_output=True, text=True,
        )  # fmt: skip
        assert proc.returncode == 0, proc.stdout + proc.stderr
        outs.append(d)
    s1, s2 = (json.loads((d / "s.json").read_text()) for d in outs)
    assert s1.pop("timings").keys() == s2.pop("timings").keys()
    assert s1 == s2
    for name in ("analytic.parquet", "mujoco.parquet"):
        assert (outs[0] / name).read_bytes() == (outs[1] / name).read_bytes(), name
