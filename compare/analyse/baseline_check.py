"""A comparison checked against its agreement baseline: the quantities outside their
bands, the failure message, and the recording kept of a failing run."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np

from compare.analyse.baseline import HOST_KEYS, MEAN_SERIES, extract_output
from compare.analyse.baseline_files import engine_of, path_for
from compare.analyse.comparison import Comparison, compare
from compare.run.scenario import Scenario


@dataclasses.dataclass(frozen=True)
class Deviation:
    """One quantity outside its band: what moved, from what to what."""

    name: str
    old: object
    new: object
    band: float | None
    tier: str
    at: float | None = None  # the time of the worst point of a series, s

    @property
    def severity(self) -> float:
        """|new − old| / band (inf for a change of kind: a label, None, a failure)."""
        try:
            delta = abs(float(self.new) - float(self.old))
        except (TypeError, ValueError):
            return math.inf
        return math.inf if not self.band else delta / self.band

    def __str__(self) -> str:
        where = f" at t = {self.at:.3f} s" if self.at is not None else ""
        band = f" (band ±{self.band:.3g}, tier {self.tier})" if self.band is not None else ""
        return f"{self.name}{where}: {_fmt(self.old)} → {_fmt(self.new)}{band}"


def _fmt(v) -> str:
    return f"{v:.6g}" if isinstance(v, float) else repr(v) if isinstance(v, str) else str(v)


def check(doc: dict, out: Comparison) -> list[Deviation]:
    """Compare one comparison's output with a baseline (of the engine it names); the
    deviations, most severe first (ties in baseline order)."""
    metrics, labels, series = extract_output(out, engine_of(doc))
    devs = []
    for name, ref in doc["metrics"].items():
        new = metrics.get(name, (None, ref["tier"]))[0]
        old, band = ref["value"], ref["band"]
        if (old is None) != (new is None):
            devs.append(Deviation(name, old, new, band, ref["tier"]))
        elif old is not None and not abs(float(new) - float(old)) <= band:
            devs.append(Deviation(name, old, new, band, ref["tier"]))
    for name in metrics.keys() - doc["metrics"].keys():
        devs.append(Deviation(name, None, metrics[name][0], None, metrics[name][1]))
    for name, ref in doc["labels"].items():
        if ref["stable"] and labels.get(name) != ref["value"]:
            devs.append(Deviation(name, ref["value"], labels.get(name), None, "exact"))
    for name, ref in doc["series"].items():
        if name in ("t", "t_force"):
            continue
        t = doc["series"].get("t_force" if name.endswith(MEAN_SERIES) else "t")
        old, band = np.asarray(ref["value"], float), np.asarray(ref["band"], float)
        new = series.get(name)
        if new is None or t is None or new.shape != old.shape:
            what = "missing" if new is None else f"{new.size} points"
            devs.append(Deviation(f"series.{name}", f"{old.size} points", what, None, "exact"))
            continue
        t = np.asarray(t)
        same_nan = np.isnan(old) == np.isnan(new)
        excess = np.where(np.isfinite(old) & np.isfinite(new), np.abs(new - old) - band, -1.0)
        bad = (~same_nan) | (excess > 0)
        if bad.any():
            ratio = np.where(same_nan, np.abs(new - old) / np.where(band > 0, band, np.inf), np.inf)
            k = int(np.nanargmax(np.where(bad, ratio, -1.0)))
            dev = Deviation(
                f"series.{name}",
                float(old[k]),
                float(new[k]),
                float(band[k]),
                ref["tier"],
                float(t[k]),
            )
            devs.append(dev)
    return sorted(devs, key=lambda d: -d.severity)  # stable: ties keep baseline order


def report(
    scenario: str, mode: str, devs: list[Deviation], limit: int = 12, doc=None, out=None
) -> str:
    """A failure message: which quantities moved, from what to what (and, given the
    baseline and the run, the package versions that differ between them)."""
    engine = "" if doc is None or engine_of(doc) == "mujoco" else f" / {engine_of(doc)}"
    head = f"{scenario} / {mode}{engine}: {len(devs)} quantities moved beyond their bands"
    lines = [f"  {d}" for d in devs[:limit]]
    if len(devs) > limit:
        lines.append(f"  ... and {len(devs) - limit} more")
    if doc is not None and out is not None:
        old, new = doc["generated_with"]["versions"], out.summary["versions"]
        moved = [
            f"{k} {old.get(k)} → {new.get(k)}"
            for k in new
            if k not in HOST_KEYS and old.get(k) != new.get(k)
        ]
        if moved:
            lines.append("  versions differ from the baseline's: " + "; ".join(moved))
    return "\n".join([head, *lines])


def keep_recording(directory, scn: Scenario, mode: str, out: Comparison, engine="mujoco") -> Path:
    """Write the ``.rrd`` of a run that left its baseline, for a person to open."""
    from compare.output.recording.comparison import write_recording

    path = path_for(directory, scn.name, mode, engine).with_suffix(".rrd")
    return write_recording(
        path,
        scn,
        mode,
        out.analytic,
        out.mujoco,
        out.summary,
        out.ensemble,
        drake=out.drake,
    )


def run_check(
    scn: Scenario, mode: str, engine: str, doc: dict, rrd_dir
) -> tuple[list[Deviation], dict, Path | None]:
    """Run one comparison against its baseline ``doc``: its deviations, the comparison's
    output, and the recording kept in ``rrd_dir`` if it left its baseline (else None)."""
    out = compare(scn, mode, engine=engine)
    devs = check(doc, out)
    rrd = keep_recording(rrd_dir, scn, mode, out, engine) if devs else None
    return devs, out, rrd
