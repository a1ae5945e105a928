"""The static ``/info/*`` documents: the scenario, the key to the colours and units,
the summary panel, the parameters, the engines' manifests, the status, the run id
and the divergence summary."""

from __future__ import annotations

import rerun as rr

from compare.output import style
from compare.output import text as text_lines
from compare.output.recording.common import MODELS, _colour_key, _json, _signals
from compare.output.recording.scene import FORCE_CAP, FORCE_SCALE

_KEY = """\
**Colours.** {models} (in the overlay: a wide translucent blue band under each
engine's thin line). Contact / finger 2 is the lighter shade of its model's colour.
Errors ({first} − analytic): contact 1 purple, contact 2 green, the object (ψ, c)
grey. Contact modes: stick dark grey, slide− purple, slide+ green,
none light grey.

**Units.** Every view's title names its unit: the signals in SI (angles rad,
positions m, forces N, slips m/s, torques N m); each error view in the prefix its
size reads in (µrad, µm, mN, …), the c and contact-point errors as lengths (the
object's size is {size:.4g} m); time is the simulated time in s. Scene: force arrows
{scale:g} mm per N, capped at {cap} (a capped arrow is labelled with its force); the
bar at the lower left is 10 mm; the line from the object's centre, in a darker shade
of its model's colour, is its orientation mark. The exaggerated scene draws the
engine's object at the analytic pose plus k × its error (k in its title).

**Why and where.** The summary tab gives the verdict; each error view draws its
tolerance (± dark grey, where the error comes near it) and each divergence onset as a
red dot, also on the signal's own series and as a line in the events.

**Run.** {name} in mode {mode}; run id `{run_id}`.
"""


def _info(rec, scn, mode, runs: dict, summary) -> None:
    """The static ``/info/*`` documents."""
    text = _json(summary.get("parameters", {}))
    rec.log(
        "/info/scenario", rr.TextDocument(f"{scn.name} ({mode}): {scn.description}"), static=True
    )
    key = _KEY.format(
        models=_colour_key(runs if len(runs) > 1 else MODELS),
        first=style.MODEL_LABELS[next((k for k in runs if k != "analytic"), "mujoco")],
        size=scn.system.obj.size,
        scale=1e3 * FORCE_SCALE,
        cap=f"{FORCE_CAP:g}× the analytic run's largest contact force",
        name=scn.name,
        mode=mode,
        run_id=summary.get("run_id", "—"),
    )
    rec.log("/info/key", rr.TextDocument(key, media_type="text/markdown"), static=True)
    panel = summary_panel(summary, scn.system.obj.size)
    rec.log("/info/summary", rr.TextDocument(panel, media_type="text/markdown"), static=True)
    rec.log("/info/parameters", rr.TextDocument(text, media_type="text/markdown"), static=True)
    for name in runs:
        block = summary.get(name) if name != "analytic" else None
        if block and "manifest" in block:
            man = _json(block["manifest"])
            rec.log(f"/info/{name}_manifest", rr.TextDocument(man), static=True)
    rec.log("/info/status", rr.TextDocument(_json(summary["status"])), static=True)
    if "run_id" in summary:  # the id every file of the run's output set carries
        rec.log("/info/run_id", rr.TextDocument(summary["run_id"]), static=True)
    if "divergence" in summary:
        div = {k: summary.get(k) for k in ("divergence", "goal", "residuals", "local_error")}
        rec.log("/info/divergence", rr.TextDocument(_json(div)), static=True)


def summary_panel(summary: dict, size: float) -> str:
    """The summary panel (markdown): the verdict — "no divergence", or the first onset
    and its mechanism — then the lines the CLI prints (:mod:`compare.output.text`)."""
    onsets = {k: v for k, v in _signals(summary).items() if v.get("onset") is not None}
    if not _signals(summary):
        verdict = "No comparison: no engine ran to the end of a sample."
    elif not onsets:
        verdict = (
            "**No divergence.** Every signal stayed within its tolerance over the whole "
            "run (the tolerances are the dark grey lines of the error views)."
        )
    else:
        sig, v = min(onsets.items(), key=lambda kv: kv[1]["onset"])
        verdict = (
            f"**{len(onsets)} of {len(_signals(summary))} signals diverge.** The first: "
            f"{sig}, {text_lines.onset_text(v, size)}. The time around it is selected "
            "in the time panel; each onset is a red dot on its error and its series, and "
            "a line in the events."
        )
    body = "\n".join(f"- {line}" for line in text_lines.summary_lines(summary, size))
    return f"{verdict}\n\n{body}\n"
