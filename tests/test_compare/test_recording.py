"""The comparison's Rerun recording, read back with rerun.chunk.RrdReader."""

from __future__ import annotations

import re

import numpy as np
import pytest

from compare.analyse.comparison import compare
from compare.output.recording.comparison import write_recording
from compare.run import scenario


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    scn = scenario.load("paper-disk")
    out = compare(scn, "kinematic")
    path = tmp_path_factory.mktemp("rrd") / "pd.rrd"
    write_recording(path, scn, "kinematic", out.analytic, out.mujoco, out.summary)
    return path, out


def _scalars(path, entity) -> np.ndarray:
    from rerun.chunk import RrdReader

    chunks = list(RrdReader(str(path)).stream().filter(content=entity))
    assert chunks, f"no chunk for {entity}"
    values = []
    for ch in chunks:
        rb = ch.to_record_batch()
        cols = [n for n in rb.schema.names if n.endswith("Scalars:scalars")]
        for col in cols:  # (the static SeriesLines chunk has none)
            values.extend(v[0] for v in rb.column(col).to_pylist())
    return np.array(values)


def test_recording_holds_both_models_and_the_errors(recorded):
    path, out = recorded
    assert path.stat().st_size > 0
    psi_mj = _scalars(path, "/mujoco/series/psi")
    np.testing.assert_array_equal(psi_mj, out.mujoco["psi"])  # bit-exact round trip
    psi_an = _scalars(path, "/analytic/series/psi")
    np.testing.assert_array_equal(psi_an, out.analytic["psi"])
    from compare.output.recording.errors import _errors_of, error_axes

    scn = scenario.load("paper-disk")
    errors = _errors_of(scn, out.analytic, out.mujoco)
    factor, unit = error_axes(errors, scn.system.obj.size)["psi"]
    # kinematic: Δψ ~ 2e-4 rad, 2 % of its tolerance (whose lines are left out): in µrad
    assert unit == "µrad" and factor == 1e6
    np.testing.assert_array_equal(_scalars(path, "/diff/psi"), factor * (psi_mj - psi_an))
    modes = _scalars(path, "/analytic/modes/contact1")
    assert set(np.unique(modes)) <= {0.0, 1.0, 2.0, 3.0} and 1.0 in modes  # F1 sticks


def test_recording_has_scene_events_info_and_a_blueprint(recorded):
    from rerun.chunk import RrdReader

    path, _ = recorded
    reader = RrdReader(str(path))
    for entity in (
        "/scene/analytic/hand",
        "/scene/mujoco/object",
        "/events",
        "/info/status",
        "/info/mujoco_manifest",
        "/info/divergence",
        "/scene/analytic/forces",
        "/scene/mujoco/forces",
    ):
        assert list(reader.stream().filter(content=entity)), entity
    assert reader.blueprints()  # the layout travels in the file
    # a disk has no flush edge: no (empty) edge entity is written for it
    assert not list(reader.stream().filter(content="/scene/analytic/edges"))


def test_failed_write_leaves_no_file(tmp_path):
    scn = scenario.load("paper-disk")
    target = tmp_path / "x.rrd"
    with pytest.raises(KeyError):
        write_recording(target, scn, "kinematic", {"t": [0.0, 0.1]}, None, {})
    assert not target.exists() and not list(tmp_path.glob(".*.tmp"))


def test_physics_residual_series_are_recorded(recorded):
    """Each residual in its view's unit: the values × the factor its name states
    (an energy residual of ~1e-13 J reads in fJ, not as 0.000 000 000 0001 J)."""
    from compare.output.recording.layout import residual_units

    path, out = recorded
    units = residual_units({"analytic": out.analytic, "mujoco": out.mujoco})
    factor, unit = units["analytic/energy_residual"]
    assert unit != "J" and factor > 1  # a residual this small reads in a prefix
    (name,) = _static(path, "/analytic/residuals/energy_residual", "SeriesLines:names")
    assert name.endswith(f"({unit})")
    np.testing.assert_array_equal(
        _scalars(path, "/analytic/residuals/energy_residual"),
        factor * out.analytic["energy_residual"],
    )
    for name in ("penetration1", "cone_violation2", "force_at_distance1", "coupling2"):
        factor = units[f"mujoco/{name}"][0]
        np.testing.assert_array_equal(
            _scalars(path, f"/mujoco/residuals/{name}"), factor * out.mujoco[name]
        )


def test_force_arrows_obey_newton_on_the_analytic_object():
    """The scene's arrows (f_l l̂ + f_m m̂ of the contact link, world frame) are the
    forces on the object: with gravity they equal m v̇, v̇ by central differences of
    the recorded velocity (1 ms samples; their O(h²) error is ~1e-6 of the forces,
    bound 1e-4)."""
    from compare.output.recording.scene import _contact_forces
    from compare.run.analytic_run import run_analytic

    scn = scenario.load("paper-disk")
    cols = run_analytic(scn).columns
    t, m, g = cols["t"], scn.system.obj.m, np.asarray(scn.system.g)
    worst, scale = 0.0, 0.0
    for k in range(50, 450, 10):  # inside the first segment (F1 sticks at 0.49 s)
        force = _contact_forces(scn.system, cols, k).sum(axis=0) + m * g
        dv = [(cols[v][k + 1] - cols[v][k - 1]) / (t[k + 1] - t[k - 1]) for v in ("vx", "vy")]
        worst = max(worst, float(np.max(np.abs(force - m * np.array(dv)))))
        scale = max(scale, float(np.max(np.abs(force))))
    assert worst < 1e-4 * scale, (worst, scale)


def _static(path, entity: str, component: str) -> list:
    """A static component of ``entity`` (e.g. ``SeriesLines:colors``)."""
    from rerun.chunk import RrdReader

    for ch in RrdReader(str(path)).stream().filter(content=entity):
        rb = ch.to_record_batch()
        if component in rb.schema.names:
            return rb.column(component).to_pylist()[0]
    raise AssertionError(f"no {component} at {entity}")


def _rgba(colour) -> int:
    r, g, b = colour
    return (r << 24) | (g << 16) | (b << 8) | 255


def test_every_series_has_its_models_colour_and_its_unit(recorded):
    """Analytic blue, MuJoCo orange (contact 2 lighter) and the unit in every name."""
    from compare import schema
    from compare.output import style
    from compare.output.recording.common import MODELS, RESIDUALS, SERIES
    from compare.output.recording.errors import _errors_of, error_axes
    from compare.output.recording.layout import residual_units

    path, out = recorded
    units = residual_units({m: out.table(m) for m in MODELS})
    for model in MODELS:
        for col in (*SERIES, *RESIDUALS[model]):
            kind = "residuals" if col in RESIDUALS[model] else "series"
            entity = f"/{model}/{kind}/{col}"
            # finger / contact 2 (theta2, f2m, slip2, penetration2, ...) and c_y: lighter
            second = col == "cy" or col.endswith("2") or col.startswith("f2")
            want = style.shade(style.MODEL_COLOURS[model], 2 if second else 1)
            assert _static(path, entity, "SeriesLines:colors") == [_rgba(want)], entity
            (name,) = _static(path, entity, "SeriesLines:names")
            shown = units.get(f"{model}/{col}", (1.0, schema.unit(col)))[1]
            assert name.endswith(f"({shown})"), name
    scn = scenario.load("paper-disk")
    errors = _errors_of(scn, out.analytic, out.mujoco)
    axes = error_axes(errors, scn.system.obj.size)
    for sig in out.summary["divergence"]["signals"]:
        (name,) = _static(path, f"/diff/{sig}", "SeriesLines:names")
        assert name.endswith(f"({axes[schema.SIGNAL[sig].kind][1]})"), name


def _views(container):
    """Every view of a blueprint container, depth first."""
    import rerun.blueprint as rrb

    for item in container.contents:
        if isinstance(item, rrb.View):
            yield item
        else:
            yield from _views(item)


def test_blueprint_names_units_and_colours_shares_the_scene_frame():
    import rerun.blueprint as rrb

    from compare import schema
    from compare.output.recording.layout import blueprint

    scn = scenario.load("paper-disk")
    sigs = [s.name for s in schema.SIGNALS]
    views = list(_views(blueprint(scn.system, sigs).root_container))
    series = [v for v in views if isinstance(v, rrb.TimeSeriesView)]
    errors = [v for v in series if str(v.name).startswith("error")]
    assert len(errors) == len(schema.TOLERANCES)  # one per kind: each at its own scale
    for v in series:
        name = str(v.name)
        assert re.search(r"\((rad|m|N|N m|m/s|J|object sizes)\)", name), name
        named = ("purple", "grey") if name.startswith("error") else ("blue", "orange")
        assert any(c in name for c in named), name
    scenes = [v for v in views if isinstance(v, rrb.Spatial2DView)]
    assert len(scenes) == 3
    bounds = {repr(v.properties["VisualBounds2D"]) for v in scenes}
    assert len(bounds) == 1  # one frame for the overlay and both models


def test_mode_lanes_are_the_modes_where_they_change(recorded):
    from rerun.chunk import RrdReader

    from mujoco_model.contacts import smooth_modes

    path, out = recorded
    for model, smooth in (("analytic", False), ("mujoco", True)):
        raw = out.table(model)["mode1"]
        modes = [str(m) for m in (smooth_modes(raw) if smooth else raw)]
        want = [m for k, m in enumerate(modes) if k == 0 or m != modes[k - 1]]
        got = []
        for ch in RrdReader(str(path)).stream().filter(content=f"/modes/contact1/{model}"):
            rb = ch.to_record_batch()
            if "StateChange:state" in rb.schema.names:
                got += [v[0] for v in rb.column("StateChange:state").to_pylist()]
        assert got == want, model


def test_recording_ids_differ_between_variants(tmp_path):
    """Two variants of one scenario are two recordings in the viewer."""
    import dataclasses

    from rerun.chunk import RrdReader

    scn = scenario.load("paper-disk")
    ids = set()
    other = dataclasses.replace(scn, system=dataclasses.replace(scn.system, mu=0.3))
    for k, variant in enumerate((scn, other)):
        out = compare(variant, "kinematic")
        path = tmp_path / f"{k}.rrd"
        write_recording(path, variant, "kinematic", out.analytic, out.mujoco, out.summary)
        (entry,) = RrdReader(str(path)).recordings()
        assert entry.recording_id.endswith(out.summary["run_id"])
        ids.add(entry.recording_id)
    assert len(ids) == 2


@pytest.fixture(scope="module")
def replayed(tmp_path_factory):
    """paper-disk's first 0.3 s replayed in MuJoCo: onsets to mark."""
    import dataclasses

    scn = scenario.load("paper-disk")
    scn = dataclasses.replace(scn, task=dataclasses.replace(scn.task, duration=0.3))
    out = compare(scn, "replay", local_error=False)
    path = tmp_path_factory.mktemp("rrd") / "replay.rrd"
    write_recording(path, scn, "replay", out.analytic, out.mujoco, out.summary, out.ensemble)
    return path, scn, out


def _points_at(path, entity) -> list[tuple[float, float]]:
    """(time s, value) of each scalar logged at ``entity``."""
    from rerun.chunk import RrdReader

    got = []
    for ch in RrdReader(str(path)).stream().filter(content=entity):
        rb = ch.to_record_batch()
        if "sim_time" not in rb.schema.names:
            continue
        t = [
            x.total_seconds() if hasattr(x, "total_seconds") else x / 1e9
            for x in rb.column("sim_time").to_pylist()
        ]
        cols = [n for n in rb.schema.names if n.endswith("Scalars:scalars")]
        for col in cols:
            got += [(tt, v[0]) for tt, v in zip(t, rb.column(col).to_pylist(), strict=True)]
    return got


def _texts(path, entity, component) -> list[str]:
    from rerun.chunk import RrdReader

    out = []
    for ch in RrdReader(str(path)).stream().filter(content=entity):
        rb = ch.to_record_batch()
        if component in rb.schema.names:
            out += [v[0] for v in rb.column(component).to_pylist() if v]
    return out


def test_onsets_tolerances_and_the_summary_panel_are_the_summarys(replayed):
    """Each onset of the summary is a red dot on its error (at its time, the error's
    value there) and on the engine's series, and a line of the events naming its
    mechanism; each kind's tolerance is a ± line; the summary panel names the first
    onset, and says "no divergence" where there is none."""
    from compare import schema
    from compare.output.recording.common import _PLACE
    from compare.output.recording.errors import _errors_of, error_axes, tolerance_drawn

    path, scn, out = replayed
    s = out.summary
    errors = _errors_of(scn, out.analytic, out.mujoco)
    axes = error_axes(errors, scn.system.obj.size)
    t = np.asarray(out.mujoco["t"])
    onsets = {k: v for k, v in s["divergence"]["signals"].items() if v["onset"] is not None}
    assert onsets  # the replay diverges within 0.3 s
    for sig, v in onsets.items():  # cause and mechanism name the same contact
        n = (v.get("mechanism") or {}).get("contact")
        if n is not None and v["cause"] is not None:
            assert v["cause"]["contact"] in (None, n), sig
    events = _texts(path, "/events", "TextLog:text")
    for sig, v in onsets.items():
        ((tt, value),) = _points_at(path, f"/onsets/diff/{sig}")
        k = int(np.argmin(np.abs(t - v["onset"])))
        factor = axes[schema.SIGNAL[sig].kind][0]
        assert tt == pytest.approx(v["onset"], abs=1e-9)
        assert value == pytest.approx(factor * errors[sig][k], rel=1e-12)
        line = [
            e for e in events if e.startswith(f"onset · {sig}: onset at t = {v['onset']:.3f} s")
        ]
        assert len(line) == 1, sig
        if v.get("mechanism"):
            assert v["mechanism"]["mechanism"] in line[0]
        for col in schema.SIGNAL[sig].columns:
            if col in _PLACE:
                ((tc, vc),) = _points_at(path, f"/onsets/mujoco/{col}")
                assert tc == pytest.approx(v["onset"], abs=1e-9) and vc == out.mujoco[col][k]
    drawn = [k for k in axes if tolerance_drawn(errors, k)]
    assert "psi" in drawn and len(drawn) < len(axes)  # ψ diverges; τ stays far below
    for kind in set(axes) - set(drawn):
        assert not _points_at(path, f"/tolerance/{kind}/hi")
    for kind in drawn:
        factor = axes[kind][0]
        hi, lo = (
            _points_at(path, f"/tolerance/{kind}/hi"),
            _points_at(path, f"/tolerance/{kind}/lo"),
        )
        tol = factor * schema.TOLERANCES[kind].value
        assert [v for _, v in hi] == [tol, tol] and [v for _, v in lo] == [-tol, -tol]
    (panel,) = _texts(path, "/info/summary", "TextDocument:text")
    first, v = min(onsets.items(), key=lambda kv: kv[1]["onset"])
    assert f"{len(onsets)} of {len(s['divergence']['signals'])} signals diverge" in panel
    assert f"The first: {first}, onset at t = {v['onset']:.3f} s" in panel
    assert "start ·" in " ".join(events) and "pre-load offset" in " ".join(events)


def test_the_summary_panel_says_no_divergence(recorded):
    path, out = recorded
    assert all(v["onset"] is None for v in out.summary["divergence"]["signals"].values())
    (panel,) = _texts(path, "/info/summary", "TextDocument:text")
    assert panel.startswith("**No divergence.**")
    assert "no divergence: every signal stayed within its tolerance" in panel


def test_the_exaggerated_scene_draws_k_times_the_error(recorded):
    """The exaggerated engine object's outline is the analytic pose plus k × the error
    (c and ψ), k a power of ten that draws the largest |Δc| at most a quarter of the
    object's size."""
    from rerun.chunk import RrdReader

    from analytic.geometry import rotation
    from compare.output.recording.scene import exaggeration

    path, out = recorded
    scn = scenario.load("paper-disk")
    a, b = out.analytic, out.mujoco
    k_x = exaggeration(scn.system, a, b)
    dc = np.hypot(b["cx"] - a["cx"], b["cy"] - a["cy"]).max()
    assert k_x >= 1 and np.log10(k_x) == int(np.log10(k_x))
    assert k_x * dc <= 0.25 * scn.system.obj.size < 10 * k_x * dc
    chunks = list(RrdReader(str(path)).stream().filter(content="/exaggerated/mujoco"))
    rb = next(
        c.to_record_batch()
        for c in chunks
        if "LineStrips2D:strips" in c.to_record_batch().schema.names
    )
    strips = rb.column("LineStrips2D:strips").to_pylist()[0]
    outline = np.array(strips[0])[:-1] * [1, -1]  # the first frame, y flipped back
    c = np.array([a["cx"][0], a["cy"][0]]) + k_x * np.array(
        [b["cx"][0] - a["cx"][0], b["cy"][0] - a["cy"][0]]
    )
    psi = a["psi"][0] + k_x * (b["psi"][0] - a["psi"][0])
    want = scn.system.obj.outline(128) @ rotation(psi).T + c
    np.testing.assert_allclose(outline, want, atol=1e-6)  # float32 in the recording


@pytest.mark.slow  # renders MuJoCo's frames, ~3–4 s each
@pytest.mark.parametrize("gl", [None, "osmesa"])  # the default (EGL here), and another
def test_render_adds_mujocos_frames_or_says_why_not(tmp_path, gl):
    """`compare --rrd F --render` in a fresh process (MuJoCo reads MUJOCO_GL at
    import): where offscreen GL exists the recording holds MuJoCo's own frames, one
    per 40 ms of the run; where it does not, the file says why and stderr has one note.
    Either way the command succeeds."""
    import os
    import subprocess
    import sys

    from rerun.chunk import RrdReader

    src = scenario.resolve("paper-disk").read_text()
    toml = tmp_path / "short.toml"
    toml.write_text(src.replace("duration = 0.93", "duration = 0.1"))
    rrd = tmp_path / "r.rrd"
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "DISPLAY")}
    env |= {"MUJOCO_GL": gl} if gl else {}
    proc = subprocess.run(
        [sys.executable, "-m", "compare.cli", "compare", str(toml), "--rrd", str(rrd), "--render"],
        capture_output=True, text=True, env=env, check=False,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    paths = {str(c.entity_path) for c in RrdReader(str(rrd)).stream()}
    if "/render/why" in paths:
        notes = [ln for ln in proc.stderr.splitlines() if "no MuJoCo render" in ln]
        assert len(notes) == 1 and notes[0].startswith("twofinger: note:"), proc.stderr
        return
    frames = [
        c for c in RrdReader(str(rrd)).stream().filter(content="/render/mujoco")
        if "EncodedImage:blob" in c.to_record_batch().schema.names
    ]  # fmt: skip
    n = sum(c.to_record_batch().num_rows for c in frames)
    assert n == 3  # 0.1 s at 25 frames/s: t = 0, 0.04, 0.08 s


def test_render_needs_a_recording(capsys, monkeypatch):
    from compare import cli

    monkeypatch.setenv("MUJOCO_GL", "egl")  # prepare_gl leaves a set one: nothing leaks
    assert cli.main(["compare", "paper-disk", "--render"]) == 2
    assert "--render adds to the recording" in capsys.readouterr().err


def test_a_flush_edge_is_drawn_as_its_segment(tmp_path):
    """tests/data/edge/edge-square-tip.toml (lands, tips, lands): the analytic scene
    draws the flush edge as a segment from frame to frame while the edge lies on its
    link — none between the tip and the second landing — and the contact point at its
    centre of pressure lies on that segment."""
    from pathlib import Path

    from rerun.chunk import RrdReader

    case = Path(__file__).resolve().parents[1] / "data" / "edge" / "edge-square-tip.toml"
    scn = scenario.load(str(case))
    out = compare(scn, "kinematic")
    path = tmp_path / "edge.rrd"
    write_recording(path, scn, "kinematic", out.analytic, out.mujoco, out.summary)
    times, strips = [], []
    for ch in RrdReader(str(path)).stream().filter(content="/scene/analytic/edges"):
        rb = ch.to_record_batch()
        times += [v * 1e-9 for v in rb.column("sim_time").cast("int64").to_pylist()]
        strips += rb.column("LineStrips2D:strips").to_pylist()
    assert times
    a = out.analytic
    for t, s in zip(times, strips, strict=True):
        k = int(np.argmin(np.abs(a["t"] - t)))
        flush = a["edge1"][k] >= 0 or a["edge2"][k] >= 0
        assert (len(s) == 1) == flush, (t, s)
        if flush:
            (x0, y0), (x1, y1) = s[0]
            n = 1 if a["edge1"][k] >= 0 else 2
            p = np.array([a[f"p{n}x"][k], -a[f"p{n}y"][k]])  # the scene is y-down
            u = np.array([x1 - x0, y1 - y0])
            s_along = (p - (x0, y0)) @ u / (u @ u)
            assert -1e-6 <= s_along <= 1 + 1e-6
    assert any(len(s) == 0 for s in strips) and any(len(s) == 1 for s in strips)
