"""The exported MJCF opens ready to view: a ``start`` keyframe at the IK start in which
both fingers touch the object, a camera on the grasp looking along −z, a light, and an
offscreen buffer for a 1280×960 render (Menagerie's conventions)."""

from __future__ import annotations

import math
import os
import subprocess
import sys

import mujoco
import numpy as np
import pytest

from compare.run import scenario
from mujoco_model.build import CAMERA, LINK_GEOMS, OFFSCREEN

#: |distance| between a finger and the object at the keyframe, m.  The IK start has
#: zero gap to ~1e-12 m; MuJoCo's XML writer keeps 6 significant digits of qpos, and a
#: 1e-6 relative change of θ ≈ 0.5 rad moves a point 0.1 m out by ≤ 1e-7 m.
KEYFRAME_GAP = 1e-6


def _export(name: str, tmp_path) -> mujoco.MjModel:
    out = tmp_path / f"{name}.xml"
    proc = subprocess.run(
        [sys.executable, "-m", "compare.cli", "export-mjcf", name, "--out", str(out)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "keyframe 'start'" in proc.stdout
    return mujoco.MjModel.from_xml_path(str(out))


def _finger_gaps(model, data) -> list[float]:
    """Per finger, the smallest |dist| of its links' contacts with the object, m."""
    gaps = [math.inf, math.inf]
    for c in data.contact[: data.ncon]:
        names = {model.geom(c.geom1).name, model.geom(c.geom2).name}
        for i in (0, 1):
            if names & set(LINK_GEOMS[i]) and any(n.startswith("object") for n in names):
                gaps[i] = min(gaps[i], abs(float(c.dist)))
    return gaps


@pytest.mark.slow  # steps each built-in's exported model, ~2 s each
@pytest.mark.parametrize("name", scenario.builtin_names())
def test_start_keyframe_holds_the_object(name, tmp_path):
    model = _export(name, tmp_path)
    scn = scenario.load(name)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("start").id)
    mujoco.mj_forward(model, data)
    assert max(_finger_gaps(model, data)) <= KEYFRAME_GAP
    xy = data.qpos[[model.joint(j).qposadr[0] for j in ("object_x", "object_y")]]
    np.testing.assert_allclose(xy, scn.task.c0, atol=1e-6)  # 6 digits of 0.1 m


@pytest.mark.slow  # renders each built-in, ~2–3 s each
@pytest.mark.parametrize("name", scenario.builtin_names())
def test_camera_light_and_buffer(name, tmp_path):
    model = _export(name, tmp_path)
    assert (model.vis.global_.offwidth, model.vis.global_.offheight) >= OFFSCREEN
    assert model.nlight >= 1
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("start").id)
    mujoco.mj_forward(model, data)
    cam = data.cam(CAMERA)
    # A camera looks along its own −z: its frame's z column must be world +z, x right
    # (an identity orientation: exact up to rounding, hence 1e-12).
    np.testing.assert_allclose(cam.xmat.reshape(3, 3)[:, 2], [0, 0, 1], atol=1e-12)
    np.testing.assert_allclose(cam.xmat.reshape(3, 3)[:, 0], [1, 0, 0], atol=1e-12)
    # The object's centre and every finger joint fall inside the camera's square view.
    half = cam.xpos[2] * math.tan(math.radians(0.5 * model.cam_fovy[model.camera(CAMERA).id]))
    for body in ("object", "f1_lower", "f2_lower", "f1_upper", "f2_upper"):
        assert np.all(np.abs(data.body(body).xpos[:2] - cam.xpos[:2]) < half), body


_RENDER = """
import sys, numpy as np
try:  # with MUJOCO_GL=egl, importing mujoco already loads the EGL context module
    import mujoco
    m = mujoco.MjModel.from_xml_path(sys.argv[1]); d = mujoco.MjData(m)
    r = mujoco.Renderer(m, 960, 1280)
except Exception as err:  # no offscreen OpenGL on this machine
    print("NO-GL", type(err).__name__, err); sys.exit(0)
mujoco.mj_resetDataKeyframe(m, d, m.key("start").id); mujoco.mj_forward(m, d)
r.update_scene(d, camera="grasp"); px = r.render()
np.save(sys.argv[2], px)
"""


@pytest.mark.slow  # renders, ~3 s
def test_render_at_the_keyframe_shows_the_object(tmp_path):
    """A 1280×960 offscreen render from the grasp camera: the object's blue is at the
    pixel of its centre (skipped where the machine has no OpenGL for MuJoCo)."""
    _export("paper-disk", tmp_path)
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    out = tmp_path / "px.npy"
    proc = subprocess.run(
        [sys.executable, "-c", _RENDER, str(tmp_path / "paper-disk.xml"), str(out)],
        capture_output=True,
        text=True,
        env=env,
        check=False,
    )
    if "NO-GL" in proc.stdout:
        pytest.skip(f"no offscreen OpenGL: {proc.stdout.strip()}")
    assert proc.returncode == 0, proc.stderr
    px = np.load(out).astype(float)
    assert px.shape == (960, 1280, 3)
    model = mujoco.MjModel.from_xml_path(str(tmp_path / "paper-disk.xml"))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("start").id)
    mujoco.mj_forward(model, data)
    cam = data.cam(CAMERA)
    half = cam.xpos[2] * math.tan(math.radians(0.5 * model.cam_fovy[0]))
    # pixel of a point 40 % of the radius off the centre (the orientation bar is on +x)
    size = scenario.load("paper-disk").system.obj.size
    p = data.body("object").xpos[:2] - np.array([0.0, 0.4 * size])
    u = 640 + (p[0] - cam.xpos[0]) / half * 480  # fovy spans the 960 px height
    v = 480 - (p[1] - cam.xpos[1]) / half * 480
    r, g, b = px[round(v), round(u)]
    assert b > r + 60 and b > g, (r, g, b)  # the object's blue, not the grey backdrop
