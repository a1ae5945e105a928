"""Parameters of the hand and of the manipulation problem: the single source of truth.

Both models — the analytic one in this package and the MuJoCo one in
``mujoco_model`` — read only these frozen dataclasses, never literals.  Every field
carries its unit, its allowed range and its source in the field's ``metadata``;
``__post_init__`` validates every field against them and raises
:class:`~analytic.errors.ParameterError` naming the field and the range.  Vary a
parameter with :func:`dataclasses.replace`, which validates again.

Reference: the paper ("Dexterous Manipulation by Two Fingers
with Coupled Joints"), Fig. 1–2 and §II, §V-A, §VII.  Notation table:

=========== ================ ======================================================
paper       field            meaning
=========== ================ ======================================================
‖o1 − o2‖   palm_width       distance between the two palm joints o_1, o_2 (m)
ℓ^(u), ℓ^(l) l_u, l_l        upper / lower link lengths (m)
α, β        alpha, beta      joint angles at θ = 0 (rad)
ε           epsilon          coupling: the lower joint turns by εθ (-)
m^(u), m^(l) m_u, m_l        link masses (kg)
h^(u), h^(l) h_u, h_l        joint → link centre of mass, along the link (m)
ρ^(u), ρ^(l) rho_u, rho_l    link inertias about their centres of mass (kg m²)
μ           mu               Coulomb friction coefficient, both contacts (-)
g           gravity          gravitational acceleration in the hand's plane (m/s²)
=========== ================ ======================================================
"""

from __future__ import annotations

import dataclasses
import functools
import math
import reprlib
from typing import Any, Literal

import numpy as np

from analytic import jit
from analytic.errors import ParameterError

INF = math.inf


def spec(
    default: Any,
    *,
    unit: str,
    lo: float = -INF,
    hi: float = INF,
    lo_open: bool = False,
    hi_open: bool = False,
    source: str = "",
    integer: bool = False,
    length: int = 0,
) -> Any:
    """A dataclass field with unit, allowed range ``[lo, hi]`` and source metadata
    (``integer``: a whole number; ``length``: a tuple of that many numbers, each in the
    range)."""
    meta = dict(unit=unit, lo=lo, hi=hi, lo_open=lo_open, hi_open=hi_open, source=source)
    if integer:
        meta["integer"] = True
    if length:
        meta["length"] = length
    return dataclasses.field(default=default, metadata=meta)


def owned(default: Any, *, unit: str, source: str = "") -> Any:
    """A dataclass field with a unit whose form its owner's ``__post_init__`` checks
    (e.g. polygon vertices), not :func:`validate_fields`."""
    return dataclasses.field(default=default, metadata=dict(unit=unit, source=source))


def positive(default: Any, *, unit: str, source: str = "", hi: float = INF) -> Any:
    """:func:`spec` of a quantity in ``(0, hi]``."""
    return spec(default, unit=unit, lo=0.0, lo_open=True, hi=hi, source=source)


#: Physical bounds of lengths, masses and inertias.  They keep every product downstream
#: finite (forces ~ m ℓ θ̇², energies, MuJoCo's mass matrix) and the MuJoCo compiler's
#: minimum mass and inertia (mjMINVAL = 1e-15) far away.  A hand or object outside
#: them is not a two-fingered hand in this sense.
LENGTH = dict(unit="m", lo=1e-4, hi=10.0)  # 0.1 mm … 10 m
MASS = dict(unit="kg", lo=1e-6, hi=1e3)  # 1 mg … 1 t
INERTIA = dict(unit="kg m^2", lo=1e-12, hi=1e3)


def range_text(meta: dict) -> str:
    """The allowed range of a field as text, e.g. ``(0, inf) kg``."""
    left = "(" if meta["lo_open"] or meta["lo"] == -INF else "["
    right = ")" if meta["hi_open"] or meta["hi"] == INF else "]"
    return f"{left}{meta['lo']:g}, {meta['hi']:g}{right} {meta['unit']}".rstrip()


def check_scalar(owner: str, name: str, value: Any, meta: dict) -> float:
    """Validate one scalar against its metadata; return it as a float.

    Raises:
        ParameterError: naming ``owner.name``, the value and the allowed range.
    """
    where = f"{owner}.{name}"
    if isinstance(value, bool | str | bytes):  # float() would accept True and "1.0"
        raise ParameterError(f"{where} must be a number in {range_text(meta)}, got {short(value)}")
    try:
        x = float(value)
    except OverflowError:  # an integer literal beyond the float range
        raise ParameterError(
            f"{where} is too large a number: it must be in {range_text(meta)}"
        ) from None
    except (TypeError, ValueError):
        raise ParameterError(
            f"{where} must be a number in {range_text(meta)}, got {short(value)}"
        ) from None
    bad_lo = x <= meta["lo"] if meta["lo_open"] else x < meta["lo"]
    bad_hi = x >= meta["hi"] if meta["hi_open"] else x > meta["hi"]
    if not math.isfinite(x):
        raise ParameterError(f"{where} must be finite and in {range_text(meta)}, got {x!r}")
    if bad_lo or bad_hi:
        raise ParameterError(f"{where} = {x!r} is outside its allowed range {range_text(meta)}")
    if meta.get("integer") and not x.is_integer():
        raise ParameterError(f"{where} must be a whole number in {range_text(meta)}, got {x!r}")
    return x


_REPR = reprlib.Repr()  # keyword arguments only from Python 3.12
_REPR.maxlevel, _REPR.maxlist, _REPR.maxstring, _REPR.maxother, _REPR.maxlong = 3, 6, 40, 40, 40


def short(value: Any) -> str:
    """A value for a message, cut to a readable length and depth (a deeply nested
    list or a 300-digit integer included)."""
    return _REPR.repr(value)


def validate_fields(obj: Any) -> None:
    """Validate every field of a dataclass that carries range metadata (in place): a
    number becomes a float, an ``integer`` field's an int."""
    owner = type(obj).__name__
    for f in dataclasses.fields(obj):
        if "lo" not in f.metadata:  # no range: not a spec field (or an owned one)
            continue
        value = getattr(obj, f.name)
        if value is None and f.default is None:
            continue  # optional field: resolved by the owner's __post_init__
        meta = f.metadata
        if "length" in meta:
            v = check_vector(
                owner, f.name, value, meta["length"], meta["unit"], meta["lo"], meta["hi"]
            )
            object.__setattr__(obj, f.name, tuple(float(x) for x in v))
            continue
        x = check_scalar(owner, f.name, value, meta)
        object.__setattr__(obj, f.name, int(x) if meta.get("integer") else x)


def describe(obj: Any) -> dict[str, dict[str, Any]]:
    """Every field with its value, unit, allowed range and source (for outputs)."""
    out = {}
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        if dataclasses.is_dataclass(value):
            out[f.name] = describe(value)
            continue
        if isinstance(value, np.ndarray):
            value = value.tolist()
        entry: dict[str, Any] = {"value": value}
        if "unit" in f.metadata:
            entry["unit"] = f.metadata["unit"]
            if "lo" in f.metadata:
                entry["range"] = range_text(f.metadata)
            entry["source"] = f.metadata["source"]
        out[f.name] = entry
    return out


_BH = "Barrett BH8-282 SolidWorks mass properties (docs/bh8-282.md)"
_FIG2 = "paper, Fig. 2 caption"
_PALM = "model choice: upper link not above the palm, "
_THETA = dict(unit="rad", lo=-2 * math.pi, hi=2 * math.pi)


@dataclasses.dataclass(frozen=True)
class Hand:
    """The planar two-fingered hand with coupled joints (paper §II, §V-A).

    Finger i has an upper link (palm joint o_i → joint j_i) and a lower link; the two
    joint angles are α + θ_i and β + εθ_i.  Finger 2 is the mirror image of finger 1
    about the y axis.  Defaults: the paper's Fig. 2 geometry (ℓ_u = ℓ_l = 0.065 m,
    ‖o1 − o2‖ = 0.05 m, α = 0.428, β = 0.656), ε = 9/28 (paper, footnote 1), and
    the BH8-282 link masses and inertias of ``docs/bh8-282.md`` (the paper's
    §VII names the BH8-282 without numbers; the inertia is about the link's centre
    of mass, about the curl axis — Barrett's ``Lzz``).

    The paper's links are unbounded lines; a physical link is not.  The *contact
    surface* of a link is the segment from its joint δ_i (o_i or j_i) along the link
    that contacts may occupy, ``0 ≤ d_i ≤ contact_length``.  It may be longer than
    the link (a massless extension: the link's inertia is unchanged) — the paper's
    disk scenario needs d ≈ 0.095 m on 0.065 m lower links.  The upper link's
    contact surface cannot extend past j_i, where the lower link begins.
    """

    palm_width: float = spec(0.05, **LENGTH, source=_FIG2)
    l_u: float = spec(0.065, **LENGTH, source=_FIG2)
    l_l: float = spec(0.065, **LENGTH, source=_FIG2)
    alpha: float = spec(0.428, unit="rad", lo=-math.pi, hi=math.pi, source=_FIG2)
    beta: float = spec(0.656, unit="rad", lo=-math.pi, hi=math.pi, source=_FIG2)
    epsilon: float = spec(
        9.0 / 28.0,
        unit="-",
        lo=0.0,
        hi=10.0,
        lo_open=True,
        source="paper, footnote 1 (45°/140° joint-range ratio; Barrett gearing gives 1/3)",
    )
    m_u: float = spec(0.062139, **MASS, source=_BH)
    m_l: float = spec(0.04166, **MASS, source=_BH)
    h_u: float = spec(0.023133, unit="m", lo=0.0, hi=LENGTH["hi"], source=_BH)
    h_l: float = spec(0.02295, unit="m", lo=0.0, hi=LENGTH["hi"], source=_BH)
    rho_u: float = spec(4.4441e-5, **INERTIA, source=_BH)
    rho_l: float = spec(1.5809e-5, **INERTIA, source=_BH)
    contact_length_u: float | None = spec(
        None, **LENGTH, source="model choice: the whole upper link (None means l_u)"
    )
    contact_length_l: float | None = spec(
        None,
        **LENGTH,
        source="model choice: the whole lower link (None means l_l); scenarios extend it",
    )
    theta_min: float | None = spec(None, **_THETA, source=_PALM + "α + θ ≥ 0 (None means −α)")
    theta_max: float | None = spec(None, **_THETA, source=_PALM + "α + θ ≤ π (None means π − α)")

    def __post_init__(self):
        validate_fields(self)
        # Defaults that follow other fields are resolved here, not written back, so that
        # dataclasses.replace(hand, alpha=...) moves them along.
        lo, hi = self.theta_range
        cu, _ = self.contact_lengths
        if cu > self.l_u:
            raise ParameterError(
                f"Hand.contact_length_u = {cu!r} must be in (0, l_u = "
                f"{self.l_u!r}] m: past j_i the lower link begins"
            )
        if self.h_u > self.l_u:
            raise ParameterError(f"Hand.h_u = {self.h_u!r} must be in [0, l_u = {self.l_u!r}] m")
        if self.h_l > self.l_l:
            raise ParameterError(f"Hand.h_l = {self.h_l!r} must be in [0, l_l = {self.l_l!r}] m")
        if not lo < hi:
            raise ParameterError(
                f"Hand.theta_min = {lo!r} must be below Hand.theta_max = {hi!r} rad"
            )

    @functools.cached_property
    def packed(self) -> np.ndarray:
        """The hand's part of the packed system (:data:`analytic.jit.PARAMS`; the rest
        zero): what the compiled kinematics and dynamics read."""
        P = np.zeros(jit.P_VERTICES)
        for name in ("alpha", "beta", "l_u", "rho_u", "rho_l", "m_u", "m_l", "h_u", "h_l"):
            P[jit.PARAMS.offset[name]] = getattr(self, name)
        P[jit.P_EPS] = self.epsilon
        P[jit.P_HALF_PALM] = 0.5 * self.palm_width
        return P

    @property
    def contact_lengths(self) -> tuple[float, float]:
        """(upper, lower) contact-surface lengths, m (None fields resolved to the links)."""
        cu, cl = self.contact_length_u, self.contact_length_l
        return (self.l_u if cu is None else cu, self.l_l if cl is None else cl)

    @property
    def theta_range(self) -> tuple[float, float]:
        """(θ_min, θ_max), rad (None fields resolved to (−α, π − α))."""
        lo, hi = self.theta_min, self.theta_max
        return (-self.alpha if lo is None else lo, math.pi - self.alpha if hi is None else hi)


Variant = Literal["exact", "paper"]
VARIANTS = ("exact", "paper")


def check_vector(
    owner: str, name: str, value: Any, length: int, unit: str, lo: float = -INF, hi: float = INF
) -> np.ndarray:
    """A flat vector of ``length`` finite numbers in ``[lo, hi]``, as a read-only array.

    Raises:
        ParameterError: naming ``owner.name`` (and the element), the length, unit and
            range — for a string, a nested list, a boolean or a non-finite element too.
    """
    where = f"{owner}.{name}"
    if isinstance(value, str | bytes | dict) or not hasattr(value, "__len__"):
        raise ParameterError(f"{where} must be {length} numbers ({unit}), got {short(value)}")
    if len(value) != length:
        raise ParameterError(
            f"{where} must be {length} numbers ({unit}), got {len(value)}: {short(value)}"
        )
    meta = dict(unit=unit, lo=lo, hi=hi, lo_open=False, hi_open=False)
    arr = np.array([check_scalar(owner, f"{name}[{k}]", x, meta) for k, x in enumerate(value)])
    arr.setflags(write=False)
    return arr
