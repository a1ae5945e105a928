"""Compare the paper's disk scenario with a friction variant of it, both in the kinematic mode.

Shows: loading a built-in scenario; making variants with ``dataclasses.replace`` (μ, the
PD gains, the object's radius, MuJoCo's timestep: each lives in its own nested frozen
dataclass, validated again on replace); running a comparison; reading the summary's
divergence signals (each with its unit), ψ's divergence and both models' goal errors;
writing the variant's summary (.json) and Rerun recording (.rrd) as one output set.

Run (about 11 s):

    .venv/bin/python examples/compare_variant.py [OUT_DIR]

OUT_DIR defaults to a new temporary folder; the script never writes anywhere else.
"""

from __future__ import annotations

import argparse
import dataclasses
import tempfile
from pathlib import Path

from compare import io
from compare.analyse.comparison import compare
from compare.output.recording.comparison import write_recording
from compare.run import scenario
from compare.run.modes import MODES


def output_dir() -> Path:
    """The folder named on the command line, or a new temporary one."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", nargs="?", help="output folder (default: a new temporary one)")
    args = parser.parse_args()
    out = Path(args.out) if args.out else Path(tempfile.mkdtemp(prefix="twofinger-"))
    out.mkdir(parents=True, exist_ok=True)
    return out


def variants(scn: scenario.Scenario) -> dict[str, scenario.Scenario]:
    """Variants of ``scn``, one nested parameter dataclass replaced in each."""
    system, task, mj = scn.system, scn.task, scn.mujoco
    disk = system.obj  # analytic.Disk: radius (m), density (kg/m^2) or mass (kg)
    return {
        # μ (-): System.mu
        "mu": dataclasses.replace(
            scn, name=f"{scn.name}-mu0.25", system=dataclasses.replace(system, mu=0.25)
        ),
        # PD gains: Task.kp (1/s^2) and Task.kv (1/s)
        "gains": dataclasses.replace(scn, task=dataclasses.replace(task, kp=49.0, kv=14.0)),
        # the object's radius (m): System.obj, here an analytic.Disk
        "radius": dataclasses.replace(
            scn, system=dataclasses.replace(system, obj=dataclasses.replace(disk, radius=0.032))
        ),
        # MuJoCo's timestep (s): MujocoSettings.timestep (solref_* must stay >= 2 timesteps),
        # pinned so that the kinematic comparison keeps it instead of choosing its own
        "timestep": dataclasses.replace(
            scn, mujoco=dataclasses.replace(mj, timestep=1.25e-5), pinned=("timestep",)
        ),
    }


def report(summary: dict) -> None:
    """Status, every divergence signal's largest error and onset, and the goal errors."""
    st = summary["status"]
    print(
        f"{summary['scenario']} ({summary['mode']}): analytic {st['analytic']}, "
        f"MuJoCo {st['mujoco']} {st['mujoco_message']}".rstrip()
    )
    if "divergence" not in summary:  # MuJoCo never ran: nothing to compare
        return
    for name, sig in summary["divergence"]["signals"].items():
        if sig["max"] is None:
            print(f"  {name:7s} nothing to compare")
            continue
        onset = "none" if sig["onset"] is None else f"t = {sig['onset']:.3f} s"
        print(f"  {name:7s} max |error| {sig['max']:.3g} {sig['unit']}, onset {onset}")
    psi = summary["divergence"]["signals"]["psi"]
    print(
        f"  ψ divergence: max {psi['max']:.3g} {psi['unit']} at t = {psi['t_max']:.3f} s, "
        f"rms {psi['rms']:.3g} {psi['unit']}, final {psi['final']:+.3g} {psi['unit']} "
        f"(tolerance {psi['tolerance']:g} {psi['unit']})"
    )
    for model, goal in summary["goal"].items():
        if goal is None:
            print(f"  goal ({model}): not reached (the run failed)")
            continue
        print(
            f"  goal ({model}): |c − c_d| = {1e3 * goal['c_error']:.3f} mm, "
            f"ψ − ψ_d = {goal['psi_error']:+.4f} rad"
        )


def main() -> None:
    out = output_dir()
    mode = "kinematic"  # one of compare.run.modes.MODES
    print("comparison modes:", ", ".join(MODES))

    base = scenario.load("paper-disk")  # a built-in; a path to a .toml file works too
    variant = variants(base)["mu"]
    print(f"μ = {base.system.mu:g} (base) and {variant.system.mu:g} (variant)")

    # The output set: staged (and so checked) before the run, replaced together after it.
    outputs = io.OutputSet(io.new_run_id())
    try:
        json_path, rrd_path = out / f"{variant.name}.json", out / f"{variant.name}.rrd"
        staged_json, staged_rrd = outputs.stage(json_path), outputs.stage(rrd_path)

        results = {}
        for scn in (base, variant):
            results[scn.name] = compare(scn, mode)
            report(results[scn.name].summary)

        result = results[variant.name]
        summary = result.summary
        io.write_json(staged_json, summary)
        write_recording(staged_rrd, variant, mode, result.analytic, result.mujoco, summary)
        outputs.commit()
    finally:
        outputs.abort()  # removes whatever was staged and not committed

    psi_base = results[base.name].summary["analytic"]["final"]["psi"]
    psi_variant = summary["analytic"]["final"]["psi"]
    print(
        f"analytic ψ(T): {psi_base:+.4f} rad (μ = {base.system.mu:g}), {psi_variant:+.4f} rad "
        f"(μ = {variant.system.mu:g}): μ moves it by {psi_variant - psi_base:+.4f} rad"
    )
    print(f"run id {summary['run_id']}")
    print(f"summary written to {json_path} ({json_path.stat().st_size / 1e3:.1f} kB)")
    print(
        f"recording written to {rrd_path} ({rrd_path.stat().st_size / 1e6:.2f} MB); "
        f"open it with `twofinger view {rrd_path}`"
    )


if __name__ == "__main__":
    main()
