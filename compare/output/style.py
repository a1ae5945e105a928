"""The colours every view of a comparison shares — the Rerun recording and the
matplotlib figures — as 0–255 RGB (plain data: neither rerun nor matplotlib here).

- The models: analytic blue, MuJoCo orange, Drake magenta (each engine's colour is
  its registry entry's, :data:`compare.run.engines.ENGINES`), everywhere drawn.
- Per contact (or finger) within one model: contact 1 the model's colour, contact 2 a
  lighter shade of it (:func:`shade`).
- Errors (MuJoCo − analytic) belong to neither model: contact 1 purple, contact 2
  green, a whole-object signal (ψ, c) dark grey.
- Contact modes: greys, a purple and a green on their own lanes or strips.
"""

from __future__ import annotations

from compare.run.engines import ENGINES

RGB = tuple[int, int, int]

MODEL_COLOURS: dict[str, RGB] = {
    "analytic": (40, 110, 220),
    **{name: e.colour for name, e in ENGINES.items()},
}
MODEL_LABELS = {"analytic": "analytic", **{name: e.label for name, e in ENGINES.items()}}
MODEL_COLOUR_NAMES = {"analytic": "blue", **{n: e.colour_name for n, e in ENGINES.items()}}
#: Error series by contact number (None: a signal of the whole object).
ERROR_COLOURS: dict[int | None, RGB] = {1: (140, 70, 190), 2: (40, 150, 80), None: (60, 60, 60)}
ERROR_COLOUR_NAMES = {1: "purple", 2: "green", None: "grey"}
MODE_COLOURS: dict[str, RGB] = {
    "stick": (77, 77, 77),
    "slide-": (140, 107, 177),
    "slide+": (65, 171, 93),
    "none": (224, 224, 224),
}


def shade(rgb: RGB, contact: int | None) -> RGB:
    """``rgb`` for contact 1 (or a whole-object signal), 45 % towards white for 2."""
    if contact != 2:
        return rgb
    return tuple(round(c + 0.45 * (255 - c)) for c in rgb)  # type: ignore[return-value]


def unit_float(rgb: RGB) -> tuple[float, float, float]:
    """``rgb`` as matplotlib's 0–1 floats."""
    return tuple(c / 255 for c in rgb)  # type: ignore[return-value]


def mode_window_note(early: dict) -> str:
    """ " (up to the modes' horizons …)" where an early window's raw modes were compared
    over less than the window (torque-driven runs, compare.analyse.horizon); "" else."""
    w = early["window_s"][1]
    ends = [early[f"contact{n}"].get("raw_mode_window_s", early["window_s"])[1] for n in (1, 2)]
    if all(abs(x - w) < 1e-9 for x in ends):
        return ""
    return " (up to the modes' horizons, " + " / ".join(f"{x:.3f}" for x in ends) + " s)"
