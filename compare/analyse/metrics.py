"""Divergence metrics between two runs sampled on a common time grid.  Pure functions
(numpy in, numbers out), each unit-tested on inputs with known answers
(tests/test_compare/test_metrics.py).
"""

from __future__ import annotations

import numpy as np

from analytic.contact import Mode
from compare.schema import ErrorSummary

#: The contact modes, in the order a confusion matrix lists them (the enum's order).
CONTACT_MODES = tuple(m.value for m in Mode)


#: The statistics of an error series: defined once, in compare.schema.
Summary = ErrorSummary


def summarize(t, e) -> Summary:
    """Max, RMS, integral and final value of an error series (NaNs are an error)."""
    t, e = np.asarray(t, dtype=float), np.asarray(e, dtype=float)
    if t.shape != e.shape or t.ndim != 1 or t.size < 2:
        raise ValueError(
            f"summarize needs two equal 1-D arrays of ≥ 2 samples, got {t.shape}, {e.shape}"
        )
    if not np.all(np.isfinite(e)):
        raise ValueError("the error series contains NaN or inf")
    a = np.abs(e)
    T = t[-1] - t[0]
    k = int(np.argmax(a))
    return Summary(
        max=float(a[k]),
        rms=float(np.sqrt(np.trapezoid(e * e, t) / T)) if T > 0 else float(a[0]),
        integral=float(np.trapezoid(a, t)),
        final=float(e[-1]),
        t_max=float(t[k]),
    )


def onset(t, e, tol: float, hold: float = 0.0) -> float | None:
    """First time |e| exceeds ``tol`` and stays above it for at least ``hold`` seconds
    (None if it never does).  ``hold`` rejects single-sample spikes."""
    t, e = np.asarray(t, dtype=float), np.abs(np.asarray(e, dtype=float))
    above = e > tol
    if not above.any():
        return None
    n = len(t)
    k = 0
    while k < n:
        if not above[k]:
            k += 1
            continue
        j = k
        while j + 1 < n and above[j + 1]:
            j += 1
        if t[j] - t[k] >= hold or j == n - 1:
            return float(t[k])
        k = j + 1
    return None


def attribute(t_onset: float | None, events: list[dict], window: float = np.inf) -> dict | None:
    """The latest event at or before ``t_onset`` (within ``window`` s): its cause.

    ``events``: dicts with at least ``t`` and ``kind`` (and ``source``: which model).
    """
    if t_onset is None:
        return None
    before = [e for e in events if e["t"] <= t_onset + 1e-12 and t_onset - e["t"] <= window]
    return max(before, key=lambda e: e["t"]) if before else None


def confusion(modes_a, modes_b) -> dict[str, dict[str, int]]:
    """Counts of (mode in run a, mode in run b) over the common samples."""
    out = {ma: {mb: 0 for mb in CONTACT_MODES} for ma in CONTACT_MODES}
    for ma, mb in zip(modes_a, modes_b, strict=True):
        out[str(ma)][str(mb)] += 1
    return out


def transitions(t, modes) -> list[tuple[float, str, str]]:
    """(time, from, to) of every change in a mode series."""
    modes = np.asarray(modes)
    k = np.nonzero(modes[1:] != modes[:-1])[0] + 1
    return [(float(t[i]), str(modes[i - 1]), str(modes[i])) for i in k]


def match_transitions(ta: list, tb: list, window: float) -> list[dict]:
    """Pair each transition of run a with the nearest unmatched transition of run b of
    the same (from, to) within ``window`` s; report the time offset b − a."""
    used = set()
    out = []
    for t, fr, to in ta:
        best = None
        for k, (u, fr2, to2) in enumerate(tb):
            if k in used or (fr2, to2) != (fr, to) or abs(u - t) > window:
                continue
            if best is None or abs(u - t) < abs(tb[best][0] - t):
                best = k
        if best is None:
            out.append({"t": t, "from": fr, "to": to, "matched": False, "offset": None})
        else:
            used.add(best)
            out.append({"t": t, "from": fr, "to": to, "matched": True, "offset": tb[best][0] - t})
    return out
