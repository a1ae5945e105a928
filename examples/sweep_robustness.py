"""A small robustness sweep: the PD law on a plant with a torque delay and a friction
coefficient the controller does not know.

Shows: a sweep spec built in Python (``compare.run.sweep_spec.from_data``: the same keys
as a spec file), plant-only perturbations as axes (``perturb.torque_delay``,
``perturb.mu_scale``: the MuJoCo side alone, the analytic run is the prediction),
``sweep(spec, out)`` returning the table by columns (resumable in ``out``), and the
map the spec's ``[map]`` names, with its paragraph.  Writes the table and the map.

Run (about 15 s):

    .venv/bin/python examples/sweep_robustness.py [OUT_DIR]

OUT_DIR defaults to a new temporary folder; the script never writes anywhere else.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from compare.analyse.sweep import sweep
from compare.output.map_figures import write_map
from compare.run.sweep_spec import from_data


def output_dir() -> Path:
    """The folder named on the command line, or a new temporary one."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", nargs="?", help="output folder (default: a new temporary one)")
    args = parser.parse_args()
    out = Path(args.out) if args.out else Path(tempfile.mkdtemp(prefix="twofinger-"))
    out.mkdir(parents=True, exist_ok=True)
    return out


def main() -> None:
    out = output_dir()
    spec = from_data(
        {
            "base": "paper-disk",
            "modes": ["closed-loop"],
            "map": {"kind": "robustness", "x": "perturb.torque_delay", "y": "perturb.mu_scale"},
            "axes": {
                "task.duration": {"list": [0.2]},  # s: a short run of the paper's task
                "perturb.torque_delay": {"list": [0.0, 0.005]},  # s
                "perturb.mu_scale": {"list": [1.0, 1.2]},  # the plant's μ / the model's
            },
        }
    )
    print(f"{len(spec.members())} members: {', '.join(a.field for a in spec.axes)}")

    table = sweep(spec, out / "sweep", workers=1)  # a second call would rerun nothing
    for k in range(len(table["index"])):
        print(
            f"delay {table['value:perturb.torque_delay'][k] * 1e3:.0f} ms, "
            f"μ × {table['value:perturb.mu_scale'][k]:g}: {table['status'][k]}, "
            f"goal error MuJoCo {table['goal_c_mujoco'][k] * 1e3:.2f} mm, "
            f"analytic {table['goal_c_analytic'][k] * 1e3:.2f} mm"
        )

    drawn = write_map(spec, table, out, "robustness-map")
    print(drawn["text"])
    print(f"table written to {out / 'sweep' / 'sweep.parquet'}, map to {drawn['png']}")


if __name__ == "__main__":
    main()
