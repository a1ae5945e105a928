"""MuJoCo's own render of a run (``twofinger compare … --render``): the run's states
put back into the scenario's MuJoCo model and drawn offscreen from its ``grasp``
camera (:data:`mujoco_model.build.CAMERA`) at :data:`FPS`, for the recording to show
beside the analytic overlay.

Offscreen OpenGL is MuJoCo's choice at import (``MUJOCO_GL``): the CLI sets ``egl``
before anything imports MuJoCo when a render is asked for and no display is there
(:func:`prepare_gl`).  Where no GL context can be made, :class:`RenderUnavailableError`
says why, and the recording is written without the render.
"""

from __future__ import annotations

import os
import sys

import numpy as np

#: Frames per second of simulated time, and the frame's size (width, height) in px.
FPS = 25.0
SIZE = (640, 480)


class RenderUnavailableError(RuntimeError):
    """No offscreen OpenGL here (the reason in the message)."""


def prepare_gl() -> None:
    """Ask MuJoCo for EGL (headless offscreen GL) where no ``MUJOCO_GL`` is set and
    no display is there; call before anything imports MuJoCo (it reads the variable
    at import)."""
    if "MUJOCO_GL" in os.environ or "mujoco" in sys.modules:
        return
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        os.environ["MUJOCO_GL"] = "egl"


def frames(scn, cols: dict, fps: float = FPS, size=SIZE) -> tuple[np.ndarray, list]:
    """(times s, RGB frames) of MuJoCo's run ``cols`` (its table: θ, c, ψ per sample)
    rendered from the grasp camera, one frame each 1/``fps`` s of simulated time.

    Raises:
        RenderUnavailableError: no offscreen GL context could be made, with MuJoCo's reason.
    """
    import mujoco

    from mujoco_model.build import CAMERA
    from mujoco_model.plant import Plant

    plant = Plant(scn.system, scn.mujoco)
    try:
        renderer = mujoco.Renderer(plant.model, height=size[1], width=size[0])
    except Exception as err:  # MuJoCo's GL errors have no common type
        gl = os.environ.get("MUJOCO_GL", "the default (GLFW)")
        raise RenderUnavailableError(f"no offscreen OpenGL with MUJOCO_GL={gl}: {err}") from None
    t = np.asarray(cols["t"], dtype=float)
    step = max(1, round(1.0 / (fps * (t[1] - t[0])))) if len(t) > 1 else 1
    keep = np.arange(0, len(t), step)
    images = []
    try:
        for k in keep:
            plant.set_state(
                (cols["theta1"][k], cols["theta2"][k]),
                (0.0, 0.0),
                (cols["cx"][k], cols["cy"][k]),
                cols["psi"][k],
            )
            mujoco.mj_forward(plant.model, plant.data)
            renderer.update_scene(plant.data, camera=CAMERA)
            images.append(renderer.render().copy())
    finally:
        renderer.close()
    return t[keep], images
