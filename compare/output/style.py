"""The colours every view of a comparison shares — the Rerun recording and the
matplotlib figures — as 0–255 RGB (plain data: neither rerun nor matplotlib here).

- The models: analytic blue, MuJoCo orange, Drake magenta (each engine's colour is
  its registry entry's, :data:`compare.run.engines.ENGINES`), everywhere drawn.
- Per contact (or finger) within one model: contact 1 the model's colour, contact 2 a
  lighter shade of it (:func:`shade`).
- Errors (MuJoCo − analytic) belong to neither model: contact 1 purple, contact 2
  green, a whole-object signal (ψ, c) dark grey.
- Contact modes: greys, a purple and a green on their own lanes or strips.
- A sweep's outcome classes: Okabe and Ito's palette, in its map
  (compare/output/map_figures.py) and in its recording (compare/output/recording/sweep.py).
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
#: The outcome classes' colours (compare.analyse.maps.OUTCOMES order), from Okabe and Ito's palette
#: for colour-blind readers (no red against green).
OUTCOME_COLOURS = (
    (0, 114, 178),  # both reach: blue
    (86, 180, 233),  # analytic only: sky blue
    (230, 159, 0),  # MuJoCo only: orange
    (213, 94, 0),  # neither reaches: vermillion
    (204, 121, 167),  # MuJoCo failed: reddish purple
    (60, 60, 60),  # analytic failed: near black
    (170, 170, 170),  # no start
    (235, 235, 235),  # no IK at goal
)
#: The per-model outcome classes' colours (compare.analyse.maps.MODEL_OUTCOMES order),
#: Okabe–Ito.
MODEL_OUTCOME_COLOURS = (
    (0, 114, 178),  # reaches c_d and ψ_d: blue
    (240, 228, 66),  # reaches c_d, not ψ_d: yellow
    (213, 94, 0),  # misses c_d: vermillion
    (60, 60, 60),  # failed: near black
    (170, 170, 170),  # no start
    (235, 235, 235),  # no IK at goal
)


def shade(rgb: RGB, contact: int | None) -> RGB:
    """``rgb`` for contact 1 (or a whole-object signal), 45 % towards white for 2."""
    if contact != 2:
        return rgb
    return tuple(round(c + 0.45 * (255 - c)) for c in rgb)  # type: ignore[return-value]


def darker(rgb: RGB) -> RGB:
    """``rgb`` 45 % towards black: a model's orientation mark, on its own outline."""
    return tuple(round(0.55 * c) for c in rgb)  # type: ignore[return-value]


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
    return f" (up to the modes' horizons: contact 1 {ends[0]:.3f} s, contact 2 {ends[1]:.3f} s)"


# ------------------------------------------------------------------ readable numbers
#: The unit each kind of quantity is printed in (one per quantity: a reader compares
#: lines at a glance), as (SI unit, printed unit, factor).  Lengths alone change unit
#: with size (µm below 1 mm, mm above): a contact's depth and a replay's drift differ
#: by five orders.
PRINTED = {
    "rad": ("mrad", 1e3),
    "m/s": ("mm/s", 1e3),
    "N": ("N", 1.0),
    "N m": ("N m", 1.0),
    "J": ("J", 1.0),
    "s": ("s", 1.0),
}


def length(metres: float) -> str:
    """A length in µm below 1 mm, in mm from there: ``30.1 µm``, ``1.39 mm``."""
    v = abs(metres)
    if v < 1e-3:
        return f"{1e6 * metres:.3g} µm"
    return f"{1e3 * metres:.3g} mm"


def quantity(value: float, unit: str, size: float | None = None) -> str:
    """``value`` in SI ``unit`` as printed (:data:`PRINTED`, three digits): an angle in
    mrad, a speed in mm/s, a length by :func:`length`.  ``object sizes`` (c and the
    contact points' errors) read as a length when the object's ``size`` (m) is given,
    the size as the second reading: ``6.06 mm (0.202 object sizes)``."""
    if unit == "object sizes":
        if size is None:
            return f"{value:.3g} object sizes"
        return f"{length(value * size)} ({value:.3g} object sizes)"
    if unit == "m":
        return length(value)
    printed, factor = PRINTED.get(unit, (unit, 1.0))
    return f"{factor * value:.3g} {printed}".rstrip()


def shares(c1: float, c2: float) -> str:
    """Two contacts' shares, each named: ``contact 1 1.2 %, contact 2 0.6 %``."""
    return f"contact 1 {100 * c1:.1f} %, contact 2 {100 * c2:.1f} %"


#: Prefixes a plot axis may use, by SI unit: (factor, printed unit), largest first.
_PREFIXES = {
    "rad": ((1.0, "rad"), (1e3, "mrad"), (1e6, "µrad"), (1e9, "nrad")),
    "m": ((1.0, "m"), (1e3, "mm"), (1e6, "µm"), (1e9, "nm")),
    "N": ((1.0, "N"), (1e3, "mN"), (1e6, "µN"), (1e9, "nN")),
    "m/s": ((1.0, "m/s"), (1e3, "mm/s"), (1e6, "µm/s")),
    "N m": ((1.0, "N m"), (1e3, "mN m"), (1e6, "µN m")),
    "J": ((1.0, "J"), (1e3, "mJ"), (1e6, "µJ"), (1e9, "nJ"), (1e12, "pJ"), (1e15, "fJ")),
}


def axis_unit(unit: str, largest: float) -> tuple[float, str]:
    """(factor, printed unit) of a plot axis in SI ``unit`` whose largest |value| is
    ``largest``: the prefix that puts it at 1 or more (so that ticks read ``3.2``, not
    ``0.000 000 000 0032``); the unit itself where none fits."""
    scales = _PREFIXES.get(unit, ((1.0, unit),))
    if not largest > 0:
        return scales[0]
    for factor, name in scales:
        if largest * factor >= 1.0:
            return factor, name
    return scales[-1]
