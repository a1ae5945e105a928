"""Out-of-sample check of the agreement bands: are they wide enough for rounding-level
differences they were not fitted to, and how wide are they?  Not a test.

For every scenario × mode (or those given), runs probes *outside* the baseline's
ensemble — the start moved by 3× PROBE_SHIFT at angles half-way between the
ensemble's — and checks each against the committed baseline.  A band that is too
narrow shows up as a deviation here (a false alarm a platform change could raise).

    python tests/benchmarks/band_study.py [SCENARIO ...] [--nominal]

``--nominal`` checks the nominal run only: run it so under a platform the ensemble did
not include, e.g. ``NPY_DISABLE_CPU_FEATURES=AVX512_SPR OPENBLAS_CORETYPE=SkylakeX``.
"""

from __future__ import annotations

import argparse
import sys


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenarios", nargs="*")
    ap.add_argument("--nominal", action="store_true", help="the nominal run only")
    args = ap.parse_args(argv)
    from compare.analyse import baseline, baseline_build, baseline_check, baseline_files
    from compare.analyse.comparison import compare
    from compare.run import scenario
    from compare.run.modes import MODES

    total, alarms = 0, 0
    for name in args.scenarios or scenario.builtin_names():
        scn = scenario.load(name)
        for mode in MODES:
            doc = baseline_files.load(
                baseline_files.path_for(baseline_files.default_dir(), name, mode)
            )
            found = []
            # Held out: 3× the smallest shift, directions half-way between the ensemble's.
            probes = (
                [scn]
                if args.nominal
                else baseline_build.probe_scenarios(
                    scn, 3 * baseline.PROBE_SHIFT, scales=1, turn=0.5
                )
            )
            for probe in probes:
                devs = baseline_check.check(doc, compare(probe, mode))
                found += [str(d) for d in devs]
                total += 1
                alarms += bool(devs)
            wide = [
                (n, m["band"] / abs(m["value"]))
                for n, m in doc["metrics"].items()
                if m["tier"] == "mujoco" and m["value"] and m["band"] is not None
            ]
            loose = sum(r > 0.1 for _, r in wide)
            unstable = sum(not v["stable"] for v in doc["labels"].values())
            print(
                f"{name:14s} {mode:12s} out-of-sample deviations {len(found):3d}; MuJoCo "
                f"metrics with band > 10 % of value {loose}/{len(wide)}; unstable labels "
                f"{unstable}/{len(doc['labels'])}"
            )
            for line in found[:5]:
                print(f"    {line}")
    print(f"{alarms} of {total} out-of-sample probes raised a deviation")
    return 0


if __name__ == "__main__":
    sys.exit(main())
