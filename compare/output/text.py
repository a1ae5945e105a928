"""A comparison's summary as the lines a person reads: the CLI prints them
(``twofinger compare``) and the recording shows them in its summary panel
(:mod:`compare.output.recording`), so that both say the same.

Quantities are printed in one unit per kind (:func:`compare.output.style.quantity`:
angles in mrad, speeds in mm/s, lengths in µm or mm, the c and contact-point errors
as lengths with the object sizes beside them); every pair of contact numbers names
its contacts.
"""

from __future__ import annotations

import math

from compare.output import style
from compare.run.engines import ENGINES
from compare.run.modes import MODES


def engines_of(s: dict) -> list[str]:
    """The engines a summary ran, the first one (whose comparison is the top level's)
    first."""
    return [name for name in ENGINES if name in s["status"]]


def summary_lines(s: dict, size: float | None = None) -> list[str]:
    """Every line of a comparison's summary ``s`` (``size``: the object's, m)."""
    return [*status_lines(s), *divergence_lines(s, size), *goal_lines(s)]


def status_lines(s: dict) -> list[str]:
    """The runs' status, MuJoCo's drive and settings, the agreement before the first
    analytic event of each engine, and the analytic ensemble's horizons."""
    ran = engines_of(s)
    st = s["status"]
    out = [
        f"analytic: {st['analytic']}; "
        + "; ".join(f"{n}: {st[n]} {st.get(f'{n}_message', '')}".rstrip() for n in ran)
    ]
    mj = s.get("mujoco") or {}
    if mj.get("drive"):
        out.append(f"drive: {mj['drive']}")
    out += _settings_lines(mj)
    out += early_lines(ENGINES[ran[0]].label if ran else "", s.get("early") or {})
    out += landing_lines(ENGINES[ran[0]].label if ran else "", s.get("landings") or [])
    for name in ran[1:]:
        out += early_lines(ENGINES[name].label, (s.get(name) or {}).get("early") or {})
    out += ensemble_lines(s)
    return out


def _settings_lines(mj: dict) -> list[str]:
    choice = (mj.get("manifest") or {}).get("choice")
    if not choice:
        return []
    f = choice["fields"]
    own = [k for k, v in f.items() if v["source"] == "scenario"]
    if choice.get("drive") == "torque":
        settings = mj["manifest"]["settings"]
        how = "the scenario's " + ", ".join(own) if own else "the torque drive's contact"
        return [
            f"MuJoCo contact: {how}, t_c {settings['solref_contact'][0]:g} s at timestep "
            f"{settings['timestep']:g} s (softer than the kinematic drive's: a stiff contact "
            "rattles under torque drive; docs/torque-driven.md)"
        ]
    p = choice["predicted"]
    how = "chosen around the scenario's " + ", ".join(own) if own else "chosen for this task"
    return [
        f"MuJoCo settings {how}: timestep {f['timestep']['value']:g} s, contact t_c "
        f"{f['solref_contact']['value'][0]:g} s, pad {1e3 * f['pad_mass']['value']:.3g} g; "
        f"predicted |Δc| ≤ {style.length(p['c_m'])}, |Δψ| ≤ "
        f"{style.quantity(p['psi_rad'], 'rad')} (docs/mujoco-settings.md)"
    ]


def early_lines(label: str, e: dict) -> list[str]:
    """An engine's agreement before the first analytic event (its ``early`` part)."""
    if not e.get("samples"):
        return []
    c1, c2 = e["contact1"], e["contact2"]
    steps = ""
    if c1.get("no_force_steps") is not None:
        steps = f" ({style.shares(c1['no_force_steps'], c2['no_force_steps'])} of {label}'s steps)"
    peak = max(c1["max_f_m_over_analytic_peak"], c2["max_f_m_over_analytic_peak"])
    return [
        f"{label} before the first analytic event ({e['window_s'][0]:.3f}–"
        f"{e['window_s'][1]:.3f} s): without force "
        f"{style.shares(c1['no_force'], c2['no_force'])} of the samples{steps}; raw modes "
        f"agree {style.shares(c1['raw_mode_agreement'], c2['raw_mode_agreement'])}"
        f"{style.mode_window_note(e)}; force peak {peak:.2f}× the analytic; penetration ≤ "
        f"{style.length(e['penetration_max_m'])}; |Δc| ≤ {style.length(e['c_m_max'])}; "
        f"|Δψ| ≤ {style.quantity(e['psi_rad_max'], 'rad')}"
    ]


def landing_lines(label: str, landings: list) -> list[str]:
    """How the engine holds each analytic flush edge (the summary's ``landings``)."""

    def when(x):
        return "never" if x is None else f"in {x:.3f} s"

    out = []
    for r in landings:
        st = r["settle_s"]
        line = (
            f"{label} after the analytic landing at {r['t']:.3f} s (contact {r['contact']}, "
            f"held to {r['until_s']:.3f} s): settles to the mode {when(st['mode'])}, the "
            f"centre of pressure {when(st['cop'])}, the normal force {when(st['f_m'])}"
        )
        if "settled" in r:
            sd = r["settled"]
            line += (
                f"; then |Δf_m| ≤ {style.quantity(sd['f_m_error_N_max'], 'N')}, centre of "
                f"pressure within {sd['cop_max']:.3g} object sizes"
            )
        elif r["f_m_error_N_mean"] is not None:
            line += (
                f"; its force error rings at {r['ring_hz']:.0f} Hz up to "
                f"{style.quantity(r['f_m_error_N_max'], 'N')} about a mean of "
                f"{style.quantity(r['f_m_error_N_mean'], 'N')}"
            )
        out.append(line)
    return out


def ensemble_lines(s: dict) -> list[str]:
    """The analytic ensemble's predictability horizons."""
    ens = s.get("ensemble")
    if not ens:
        return []
    st = ens["settings"]
    horizons = ", ".join(
        f"{k} {'—' if h is None else f'{h:.3f} s'}"
        for k, h in ens["horizon_s"].items()
        if not k.startswith("mode")
    )
    return [
        f"predictability horizon (analytic ensemble: μ × (1 ± {st['mu_rel']:g}), the start "
        f"moved by MuJoCo's pre-load offset {style.length(math.hypot(*st['start_offset_m']))}"
        + (", the τ table interpolated" if MODES[s["mode"]].open_loop else "")
        + f"): {horizons} (— : robust over the whole run)"
    ]


def divergence_lines(s: dict, size: float | None = None) -> list[str]:
    """One line per signal: its largest difference, divergence onset and mechanism — of
    the first engine against the analytic run, then of any other, then of the engines
    against each other; "no divergence" where no signal has an onset."""
    ran = engines_of(s)
    out = signal_lines(s.get("divergence", {}), size)
    for name in ran[1:]:
        out.append(f"{ENGINES[name].label} against the analytic model:")
        out += signal_lines((s.get(name) or {}).get("divergence", {}), size)
    between = s.get("engines")
    if between:
        a, b = (ENGINES[between[k]].label for k in ("reference", "other"))
        out.append(f"{b} against {a}:")
        out += signal_lines(between["divergence"], size)
    return out


def signal_lines(d: dict, size: float | None = None) -> list[str]:
    """The lines of one comparison's signals (:func:`divergence_lines`)."""
    out = []
    signals = d.get("signals", {})
    for name, v in signals.items():
        unit = v.get("unit", "")
        if v["max"] is None:
            out.append(f"{name:7s} no samples to compare (the engine's contact carried no force)")
            continue
        out.append(f"{name:7s} max {style.quantity(v['max'], unit, size)}  {onset_text(v, size)}")
    if signals and all(v["onset"] is None for v in signals.values()):
        out.append("no divergence: every signal stayed within its tolerance over the whole run")
    return out


def onset_text(v: dict, size: float | None = None) -> str:
    """A signal's onset, verdict, mechanism, last event and engine label, as text."""
    if v["onset"] is None:
        return "onset none"
    cause, mech, unit = v["cause"], v.get("mechanism"), v.get("unit", "")
    why = f": {mech['mechanism']} — {mech['text']}" if mech else ""
    if cause:
        where = f" contact {cause['contact']}," if cause.get("contact") else ""
        why += f" (last event: {cause['kind']},{where} {cause['source']}, t = {cause['t']:.3f} s)"
    eng = v.get("engines")
    if eng:
        other = ENGINES[eng["other"]].label
        at = eng["other_error_at_onset"]
        at = "no reading" if at is None else style.quantity(at, unit, size)
        tol = style.quantity(eng["tolerance"], unit, size)
        why += (
            f" [{eng['label']}: {other} there {at}, tolerance {tol}]"
            if eng["label"] == "engine-specific"
            else f" [shared: {other} too, {at} (tolerance {tol})]"
        )
    if v.get("verdict") == "unpredictable":
        why = f" — after the horizon {v['horizon']:.3f} s: unpredictable from then on" + why
    return f"onset at t = {v['onset']:.3f} s{why}"


def goal_lines(s: dict) -> list[str]:
    """Each run's final error from the goal pose (and the analytic ensemble's range)."""
    goals = dict(s.get("goal", {}))
    for name in engines_of(s)[1:]:
        goals.update(((s.get(name) or {}).get("goal") or {}).items())
    out = []
    for name, g in goals.items():
        label = style.MODEL_LABELS.get(name, name)
        if g is None:
            out.append(f"goal ({label}): not reached (the run failed)")
            continue
        out.append(
            f"goal ({label}): |c − c_d| = {style.length(g['c_error'])}, "
            f"ψ − ψ_d = {1e3 * g['psi_error']:+.3g} mrad"
        )
    eg = (s.get("ensemble") or {}).get("goal")
    if eg and eg["c_error"]["members_min"] is not None:
        c, p = eg["c_error"], eg["psi_error"]
        out.append(
            f"goal (analytic ensemble): |c − c_d| {style.length(c['members_min'])} … "
            f"{style.length(c['members_max'])}, ψ − ψ_d {1e3 * p['members_min']:+.3g} … "
            f"{1e3 * p['members_max']:+.3g} mrad"
        )
    elif eg:
        out.append("goal (analytic ensemble): not reached by every member")
    return out
