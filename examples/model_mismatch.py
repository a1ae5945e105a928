"""A deliberate model mismatch: MuJoCo's friction 10 % above the analytic model's.

Shows: ``compare(scenario, RunOptions(mode=..., side=...))`` building MuJoCo from a different
scenario than the analytic run (a model-mismatch study); reading the ψ signal's
divergence onset, the event it follows and the mechanism that explains it (a number
with its unit: here the relative μ error that produces the ψ gap, which should come
out near the +10 % put in); and the early-window agreement before the first analytic
event.  Writes the summary as JSON.

Run (about 6 s):

    .venv/bin/python examples/model_mismatch.py [OUT_DIR]

OUT_DIR defaults to a new temporary folder; the script never writes anywhere else.
"""

from __future__ import annotations

import argparse
import dataclasses
import tempfile
from pathlib import Path

from compare import io
from compare.analyse.comparison import compare
from compare.run import scenario
from compare.run.options import RunOptions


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
    scn = scenario.load("paper-disk")
    mu_mujoco = 1.1 * scn.system.mu
    mujoco_side = dataclasses.replace(scn, system=dataclasses.replace(scn.system, mu=mu_mujoco))
    print(f"analytic μ = {scn.system.mu:g}, MuJoCo μ = {mu_mujoco:g}")

    summary = compare(scn, RunOptions(mode="kinematic", side=mujoco_side)).summary
    print(f"MuJoCo's model was built with μ = {summary['mujoco']['parameters']['mu']['value']:g}")

    early = summary["early"]
    t0, t1 = early["window_s"]
    print(
        f"before the first analytic event ({t0:.3f}–{t1:.3f} s): |Δc| ≤ "
        f"{1e6 * early['c_m_max']:.1f} µm, |Δψ| ≤ {1e3 * early['psi_rad_max']:.2f} mrad, "
        f"|Δf_m| ≤ {early['f_m_error_N_max']:.3f} N, penetration ≤ "
        f"{1e6 * early['penetration_max_m']:.1f} µm"
    )
    for name, sig in summary["divergence"]["signals"].items():
        if sig["onset"] is None:
            continue
        line = f"{name}: max {sig['max']:.3g} {sig['unit']}, onset at t = {sig['onset']:.3f} s"
        if sig["cause"] is not None:
            cause = sig["cause"]
            line += f" after {cause['kind']} ({cause['source']}, t = {cause['t']:.3f} s)"
        print(line)
        mech = sig["mechanism"]  # what explains it, with its number and unit
        if mech is not None:
            print(f"  mechanism: {mech['mechanism']}: {mech['value']:+.3g} {mech['unit']}")
            print(f"  {mech['text']}")

    path = io.write_json(out / "paper-disk-mu-mismatch.json", summary)
    print(f"summary written to {path}")


if __name__ == "__main__":
    main()
