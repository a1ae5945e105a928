"""Why the models part: a physical mechanism, with the number that shows it, for every
divergence onset.  Pure functions on the two tables (numpy in, dicts out), unit-tested
on constructed tables with known answers (tests/test_compare/test_explain.py).

The mechanisms, checked in this order over the LOOKBACK before an onset (the first
that holds is named):

1. ``mujoco-failure``: MuJoCo's run diverged (its time).
2. ``slip-induced separation``: MuJoCo's contact carries no force in at least
   LOST_SHARE of the samples, or at the onset, while the analytic one does, and where
   it is within reach and slides it moves apart (median normal velocity v_n above
   SEPARATION_RATIO · μ|v_t|): MuJoCo's convex soft contact ties normal motion to slip
   (its manual, "Soft contact model": "the only way to initiate slip is to generate
   some motion in the normal direction").  Number: the share without force, and
   v_n / (μ|v_t|).
3. ``contact lost``: the same share without force, without that separation.
4. ``mode mismatch``: both contacts carry force, but MuJoCo's raw mode differs from
   the analytic one in at least MISMATCH_SHARE of the samples.  Number: MuJoCo's slip
   speed against the analytic one.
5. ``mode change``: an event of the analytic run (a mode or link change, an impact)
   within the LOOKBACK.  Number: its time.
6. ``penetration``: MuJoCo's penetration above PENETRATION (the regularisation floor of
   the agreement baselines).  Number: the penetration.
7. ``coupling compliance``: MuJoCo's coupling residual q_lower − ε q_upper above
   COUPLING.  Number: the residual.
8. ``friction-force error``: ψ parting while both models' contacts slide — ψ̈ is a
   small difference of two friction torques there, so a tiny friction-force error is
   a large ψ error.  Number: the relative μ (friction-force) error that would produce
   the ψ gap under the analytic model's own sensitivity ∂ψ/∂μ.
9. ``force error``: otherwise — the normal-force error at the onset (N), the
   remaining cause for the signals of a contact and for θ in a torque-driven run.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from compare.schema import MODE_NAMES

#: Look this far back from an onset for its mechanism (s): five 1 kHz samples more
#: than the onset's own hold (compare.analyse.divergence.ONSET_HOLD).
LOOKBACK = 0.01
#: A contact is lost when MuJoCo's carries no force in this share of the samples.
LOST_SHARE = 0.2
#: Separation: median v_n above this share of μ|v_t| (a resting contact has v_n ≈ 0).
SEPARATION_RATIO = 0.05
#: Mode mismatch: MuJoCo's raw mode differs from the analytic one this often.
MISMATCH_SHARE = 0.5
#: Penetration worth naming (m): the agreement baselines' regularisation floor.
PENETRATION = 1e-5
#: Coupling residual worth naming (rad): far above the stiff equality's static error
#: (4e-9 rad at the default step, 5e-8 at 1e-4 s: mujoco_model/README.md) and far
#: below what a softened equality shows (9e-4 rad at a 20 ms time constant).
COUPLING = 1e-6


def _contacts_of(signal: str) -> tuple[int, ...]:
    """The contacts whose state can explain a signal (theta1 → both, f2m → 2)."""
    if signal[0] == "f" and signal[1:2] in ("1", "2"):  # f{n}m, f{n}l
        return (int(signal[1]),)
    if signal.startswith(("slip", "p")) and signal[-1] in "12":
        return (int(signal[-1]),)
    return (1, 2)


def _finding(name: str, value, unit: str, text: str, contact=None) -> dict:
    return {"mechanism": name, "value": value, "unit": unit, "contact": contact, "text": text}


def explain(
    signal: str,
    t_on: float | None,
    a: dict,
    b: dict,
    events: list[dict],
    mu: float,
    stick_speed: float,
    dpsi_dmu: np.ndarray | None = None,
) -> dict | None:
    """The mechanism of one onset (None when there is no onset): the first of
    :data:`MECHANISMS` that holds.

    Args:
        signal: the diverging signal's name (``theta1``, ``psi``, ``f2m``, …).
        t_on: its onset, s.
        a, b: the analytic and MuJoCo tables on one grid (``t``, ``mode{n}``,
            ``link{n}``, ``f{n}m``, ``slip{n}``, ``normal_speed{n}``,
            ``penetration{n}``, ``coupling{n}``, ``psi``).
        events: the analytic run's events and MuJoCo's failure (``t``, ``kind``,
            ``source``); MuJoCo's own mode transitions are not mechanisms.
        mu: the friction coefficient.
        stick_speed: MuJoCo's stick threshold, m/s (contacts.ModeThresholds).
        dpsi_dmu: ∂ψ/∂μ of the analytic run on the grid (rad), NaN where unknown.
    """
    if t_on is None:
        return None
    t = np.asarray(a["t"], dtype=float)
    w = (t >= t_on - LOOKBACK - 1e-12) & (t <= t_on + 1e-12)
    if not w.any():
        w = t == t[np.argmin(np.abs(t - t_on))]
    k_on = int(np.argmin(np.abs(t - t_on)))
    onset = Onset(signal, t_on, a, b, events, mu, stick_speed, dpsi_dmu, w, k_on)
    for mechanism in MECHANISMS:
        found = mechanism(onset)
        if found is not None:
            return found
    raise AssertionError("the force error always holds")  # pragma: no cover


@dataclasses.dataclass(frozen=True)
class Onset:
    """One onset and what its mechanisms read: the tables, the events, the window
    ``w`` (the LOOKBACK before the onset, a boolean mask) and the onset's sample."""

    signal: str
    t_on: float
    a: dict
    b: dict
    events: list
    mu: float
    stick_speed: float
    dpsi_dmu: np.ndarray | None
    w: np.ndarray
    k_on: int

    @property
    def contacts(self) -> tuple[int, ...]:
        return _contacts_of(self.signal)

    def window(self, table: dict, name: str, dtype=None) -> np.ndarray:
        """``table[name]`` over the window."""
        return np.asarray(table[name], dtype=dtype)[self.w]


def _failure(o: Onset) -> dict | None:
    """1. MuJoCo's run diverged."""
    for e in o.events:
        kind = e.get("kind", "")
        if kind.endswith("-failure") and e["t"] <= o.t_on + LOOKBACK:
            engine = kind.removesuffix("-failure")
            label = {"mujoco": "MuJoCo", "drake": "Drake"}.get(engine, engine)
            return _finding(kind, float(e["t"]), "s", f"{label} diverged at {e['t']:.3f} s")
    return None


def _lost(o: Onset) -> dict | None:
    """2.–3. A contact without force in MuJoCo: slip-induced separation, or lost."""
    worst = None
    for n in o.contacts:
        has_a = o.window(o.a, f"mode{n}") != "none"
        none_b = o.window(o.b, f"mode{n}") == "none"
        share = float(np.mean(none_b & has_a)) if has_a.any() else 0.0
        # Lost over the lookback, or at the onset itself (the sample that set it off).
        lost_now = str(o.b[f"mode{n}"][o.k_on]) == "none" and str(o.a[f"mode{n}"][o.k_on]) != "none"
        if (share >= LOST_SHARE or lost_now) and (worst is None or share > worst[1]):
            worst = (n, share)
    if worst is None:
        return None
    n, share = worst
    lost = f"contact {n} without force in {100 * share:.0f} % of {_span(o)}"
    ratio = _separation_ratio(o, n)
    if ratio is not None and ratio > SEPARATION_RATIO:
        return _finding(
            "slip-induced separation",
            share,
            "share of samples without force",
            f"{lost}; where it is within reach of its link and slides along it, it moves "
            f"away from the link at a median v_n = {ratio:.2f} μ|v_t|",
            n,
        )
    return _finding("contact lost", share, "share of samples without force", lost, n)


def _span(o: Onset) -> str:
    """The window read, as text: "the 10 ms before", or "the 1 ms since the start"
    where the run is younger than the LOOKBACK."""
    t0 = float(np.asarray(o.a["t"], dtype=float)[0])
    if o.t_on - LOOKBACK >= t0 - 1e-12:
        return f"the {1e3 * LOOKBACK:.0f} ms before"
    return f"the {1e3 * (o.t_on - t0):.2g} ms since the start"


def _separation_ratio(o: Onset, n: int) -> float | None:
    """Median v_n / (μ|v_t|) of contact ``n`` where it is within reach and slides."""
    slip = np.abs(o.window(o.b, f"slip{n}", float))
    vn = o.window(o.b, f"normal_speed{n}", float)
    reach = (o.window(o.b, f"link{n}") != "none") & (slip > o.stick_speed)
    ok = reach.any() and o.mu > 0  # without friction there is no cone to slide on
    return float(np.median(vn[reach] / (o.mu * slip[reach]))) if ok else None


def _mismatch(o: Onset) -> dict | None:
    """4. Both contacts carry force, in different modes."""
    for n in o.contacts:
        ma, mb = o.window(o.a, f"mode{n}"), o.window(o.b, f"mode{n}")
        both = (ma != "none") & (mb != "none")
        share = float(np.mean(ma[both] != mb[both])) if both.any() else 0.0
        if share >= MISMATCH_SHARE:
            sb = float(np.median(np.abs(o.window(o.b, f"slip{n}", float)[both])))
            sa = float(np.median(np.abs(o.window(o.a, f"slip{n}", float)[both])))
            mode_a, mode_b = _most_common(ma[both]), _most_common(mb[both])
            return _finding(
                "mode mismatch",
                sb,
                "m/s",
                f"contact {n}: MuJoCo {mode_b} at |slip| {1e3 * sb:.3g} mm/s where the "
                f"analytic contact is {mode_a} at {1e3 * sa:.3g} mm/s "
                f"({100 * share:.0f} % of the samples)",
                n,
            )
    return None


def _mode_change(o: Onset) -> dict | None:
    """5. An analytic event within the LOOKBACK."""
    lo, hi = o.t_on - LOOKBACK - 1e-12, o.t_on + 1e-12
    near = [e for e in o.events if e.get("source") == "analytic" and lo <= e["t"] <= hi]
    if not near:
        return None
    e = max(near, key=lambda e: e["t"])
    return _finding(
        "mode change",
        float(e["t"]),
        "s",
        f"the analytic {e['kind']} at {e['t']:.3f} s"
        + (f" (contact {e['contact']})" if e.get("contact") else ""),
        e.get("contact"),
    )


def _penetration(o: Onset) -> dict | None:
    """6. MuJoCo's contact penetrates beyond the regularisation floor."""
    pen, n = max((float(np.max(o.window(o.b, f"penetration{n}", float))), n) for n in o.contacts)
    if pen <= PENETRATION:
        return None
    return _finding(
        "penetration", pen, "m", f"MuJoCo's contact {n} penetrates {1e6 * pen:.1f} µm", n
    )


def _coupling(o: Onset) -> dict | None:
    """7. MuJoCo's coupling equality gives way."""
    cpl = max(float(np.max(np.abs(o.window(o.b, f"coupling{n}", float)))) for n in (1, 2))
    if cpl <= COUPLING:
        return None
    return _finding("coupling compliance", cpl, "rad", f"MuJoCo's coupling residual {cpl:.2g} rad")


def _friction(o: Onset) -> dict | None:
    """8. ψ parts while both contacts slide: the μ error that would explain it."""
    k, sens = o.k_on, o.dpsi_dmu
    sliding = all(
        str(o.a[f"mode{n}"][k]).startswith("slide") and str(o.b[f"mode{n}"][k]).startswith("slide")
        for n in (1, 2)
    )
    if not (o.signal == "psi" and sliding and sens is not None and np.isfinite(sens[k])):
        return None
    dpsi = float(o.b["psi"][k] - o.a["psi"][k])
    rel = dpsi / (o.mu * float(sens[k])) if sens[k] != 0 else np.inf
    return _finding(
        "friction-force error",
        rel,
        "relative μ error",
        f"both contacts slide: a friction-force (μ) error of {100 * rel:+.3g} % gives "
        f"this Δψ = {1e3 * dpsi:+.3g} mrad under the analytic ∂ψ/∂μ = {float(sens[k]):.3g} rad",
    )


def _force(o: Onset) -> dict:
    """9. Otherwise: the normal-force error at the onset."""
    k = o.k_on
    df, n = max((abs(float(o.b[f"f{n}m"][k] - o.a[f"f{n}m"][k])), n) for n in o.contacts)
    return _finding(
        "force error", df, "N", f"contact {n}'s normal force off by {df:.3g} N at the onset", n
    )


#: The mechanisms in the order they are checked (the module docstring): the first that
#: holds is named.  To add one: a function of an :class:`Onset` here, in its place.
MECHANISMS = (_failure, _lost, _mismatch, _mode_change, _penetration, _coupling, _friction, _force)


def psi_sensitivity(psi, psi_mu, dmu: float) -> np.ndarray:
    """∂ψ/∂μ (rad) by a forward difference of two analytic ψ series on one grid, the
    second at μ + ``dmu``; NaN where either is (after a run ends or a mode changes)."""
    return (np.asarray(psi_mu, dtype=float) - np.asarray(psi, dtype=float)) / dmu


def _most_common(modes: np.ndarray) -> str:
    """The most frequent contact mode; a tie goes to the first in MODE_NAMES order (not
    to a set's order, which changes with the process's string-hash seed)."""
    values = modes.tolist()
    return max(MODE_NAMES, key=values.count)
