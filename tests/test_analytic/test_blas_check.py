"""numba's BLAS check is answered without importing scipy.linalg (analytic.jit's
``_blas_check_deferred``: ~13 MB and ~0.1 s a run), and BLAS still works where a
kernel uses it: numba's own check runs then."""

from __future__ import annotations

import json
import subprocess
import sys

_PROBE = r"""
import json, sys
import numpy as np
from analytic import kinematics
from analytic.params import Hand
kinematics.finger_rows(Hand(), np.array([0.1, 0.2]), np.array([True, False]))  # a kernel runs
before = "scipy.linalg" in sys.modules
import numba
a, b = np.arange(3.0), np.arange(3.0, 6.0)
dot = numba.njit(lambda x, y: np.dot(x, y))(a, b)  # numba's BLAS path, its check included
print(json.dumps({"linalg_before": before, "dot": dot, "want": float(a @ b),
                  "linalg_after": "scipy.linalg" in sys.modules}))
"""


def test_running_a_kernel_does_not_import_scipy_linalg(tmp_path):
    env = {"XDG_CACHE_HOME": str(tmp_path), "PATH": ""}
    out = subprocess.run(
        [sys.executable, "-c", _PROBE], capture_output=True, text=True, env=env, check=True
    ).stdout
    got = json.loads(out.strip().splitlines()[-1])
    assert got["linalg_before"] is False
    assert got["dot"] == got["want"]
    assert got["linalg_after"] is True  # the kernel that uses BLAS checked for it
