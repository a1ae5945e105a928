"""analytic.roots.brentq against scipy.optimize.brentq, the C routine it ports: the
same points evaluated in the same order and the same root, bit for bit, on many
functions and brackets, tolerances and iteration limits; the same errors."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq as scipy_brentq

from analytic.roots import brentq

# (name, f, a, b): smooth, steep, flat, with several roots in the bracket, a jump, a
# root at an end, a root at zero, huge and tiny scales.
FUNCTIONS = [
    ("cubic", lambda x: x**3 - 2 * x - 5, 2.0, 3.0),
    ("cos-x", lambda x: math.cos(x) - x, 0.0, 1.0),
    ("exp", lambda x: math.exp(x) - 10.0, -5.0, 5.0),
    ("steep", lambda x: math.tanh(50 * (x - 0.3)), -1.0, 1.0),
    ("flat", lambda x: (x - 1.0) ** 9, 0.0, 3.0),
    ("multiple-root", lambda x: (x - 0.5) ** 3, 0.0, 1.0),
    ("sines", lambda x: math.sin(x), 1.0, 10.0),  # three roots inside
    ("jump", lambda x: -1.0 if x < 0.2 else 1.0, -1.0, 1.0),
    ("root-at-a", lambda x: x - 1.0, 1.0, 2.0),
    ("root-at-b", lambda x: x - 2.0, 1.0, 2.0),
    ("root-at-zero", lambda x: x * (1 + x * x), -1.0, 2.0),
    ("reversed-bracket", lambda x: x * x - 2.0, 2.0, 0.0),
    ("huge", lambda x: 1e300 * (x - math.pi), 0.0, 4.0),
    ("tiny", lambda x: 1e-300 * (x - math.e), 0.0, 4.0),
    ("far-scale", lambda x: x - 1.234567e9, 1e9, 2e9),
    ("log", lambda x: math.log(x) + 3.0, 1e-6, 1.0),
    ("sqrt-kink", lambda x: math.copysign(math.sqrt(abs(x - 0.1)), x - 0.1), -1.0, 1.0),
    ("wilkinson-ish", lambda x: float(np.prod(np.arange(1, 8) - x)), 0.5, 1.7),
]
TOLERANCES = [
    {},  # scipy's defaults
    {"xtol": 1e-15, "rtol": 4 * np.finfo(float).eps},
    {"xtol": 4 * np.finfo(float).eps, "rtol": 4 * np.finfo(float).eps},
    {"xtol": 1e-6},
    {"xtol": 1e-3, "rtol": 1e-3},
]


def _traced(f):
    """f, recording every point it is evaluated at (the iteration itself)."""
    seen = []

    def g(x, *args):
        seen.append(x)
        return f(x, *args)

    return g, seen


def _both(f, a, b, **kw):
    """(root, points, error) of scipy's and of ours."""
    out = []
    for solver in (scipy_brentq, brentq):
        g, seen = _traced(f)
        try:
            root, err = solver(g, a, b, **kw), None
        except (ValueError, RuntimeError) as e:
            root, err = None, (type(e), str(e))
        out.append((root, seen, err))
    return out


@pytest.mark.parametrize(
    "tols", TOLERANCES, ids=lambda t: ",".join(f"{k}={v:g}" for k, v in t.items()) or "defaults"
)
@pytest.mark.parametrize("name,f,a,b", FUNCTIONS, ids=[c[0] for c in FUNCTIONS])
def test_same_iterates_and_root(name, f, a, b, tols):
    theirs, ours = _both(f, a, b, **tols)
    assert ours[1] == theirs[1]  # every point evaluated, in order, bit for bit
    assert ours[2] == theirs[2]  # the same error where scipy's fails (flat: no convergence)
    assert ours[0] == theirs[0]
    if theirs[0] is not None:
        assert math.copysign(1.0, ours[0]) == math.copysign(1.0, theirs[0])  # even 0.0's sign


def test_random_polynomials_and_brackets():
    """2000 random cubics and quintics on random brackets around a sign change."""
    rng = np.random.default_rng(29)
    checked = 0
    for _ in range(2000):
        coef = rng.normal(size=rng.choice([4, 6])) * 10.0 ** rng.uniform(-3, 3)

        def f(x, c=coef):
            return float(np.polyval(c, x))

        a, b = np.sort(rng.uniform(-5, 5, 2))
        if f(a) * f(b) > 0:
            continue
        theirs, ours = _both(f, float(a), float(b), xtol=10.0 ** rng.uniform(-16, -4))
        assert ours[1] == theirs[1] and ours[0] == theirs[0] and ours[2] == theirs[2]
        checked += 1
    assert checked > 500  # the draw gave enough sign changes to mean something


def test_args_are_passed_as_scipy_passes_them():
    def f(x, shift, scale):
        return scale * (x - shift)

    assert brentq(f, 0.0, 10.0, args=(3.25, 2.0)) == scipy_brentq(f, 0.0, 10.0, args=(3.25, 2.0))
    assert brentq(lambda x, s: x - s, 0.0, 1.0, args=0.5) == 0.5  # a lone arg, as scipy


@pytest.mark.parametrize(
    "call",
    [
        lambda solve: solve(lambda x: x * x + 1.0, -1.0, 1.0),  # same signs
        lambda solve: solve(lambda x: math.nan if x > 0.3 else x - 0.5, 0.0, 1.0),  # NaN
        lambda solve: solve(lambda x: x - 0.5, 0.0, 1.0, xtol=0.0),
        lambda solve: solve(lambda x: x - 0.5, 0.0, 1.0, rtol=1e-17),
        lambda solve: solve(lambda x: x - 0.5, 0.0, 1.0, maxiter=-1),
        lambda solve: solve(lambda x: math.cos(x) - x, 0.0, 1.0, maxiter=2),  # no convergence
    ],
    ids=["same-sign", "nan", "xtol", "rtol", "maxiter", "not-converged"],
)
def test_same_errors(call):
    errors = []
    for solver in (scipy_brentq, brentq):
        with pytest.raises((ValueError, RuntimeError)) as info:
            call(solver)
        errors.append((info.type, str(info.value)))
    assert errors[1] == errors[0]


def test_inverse_kinematics_finds_scipys_roots(system, monkeypatch):
    """analytic.ik finds the roots scipy's brentq finds: every root of both fingers on
    both links, bit for bit, at seeded valid states of every fixture system.  For a
    compiled shape the reference is scipy's brentq on the compiled gap g_i over the
    brackets numpy's sign rule finds in the same scan (ik finds them, and runs Brent
    from the port's source, in compiled code); for a generic curve, the Python scan
    with scipy's brentq."""
    from analytic import ik, jit
    from analytic.kinematics import Link
    from conftest import sample_states

    states = [(geom.c.copy(), float(geom.zeta[2])) for geom, _ in sample_states(system, 6, 29)]

    def roots():
        return [ik.finger_roots(system, c, psi, finger) for c, psi in states for finger in (0, 1)]

    def scipys(c, psi, finger):
        P = system.packed
        cx, cy = (float(x) for x in c)
        grid = ik._scan_grid(*system.hand.theta_range)
        out = []
        for link in Link:
            args = (P, cx, cy, psi, finger, link == Link.LOWER)
            vals = np.array([ik._gap_at(th, *args) for th in grid])
            sign_change = np.sign(vals[:-1]) * np.sign(vals[1:]) <= 0.0  # numpy's own rule
            repeat = np.r_[False, (vals[1:-1] == 0.0) & (vals[:-2] == 0.0)]  # a zero run once
            for k in np.nonzero(sign_change & ~repeat)[0]:
                th = scipy_brentq(
                    ik._gap_at, grid[k], grid[k + 1], args=args, xtol=ik.tol.IK_XTOL, rtol=ik._RTOL
                )
                d, vertex = ik._root_at(*args, th)
                out.append(ik.FingerRoot(finger, link, th, None if vertex < 0 else vertex, d))
        return out

    ours = roots()
    if int(system.packed[jit.P_KIND]) == jit.GENERIC:
        monkeypatch.setattr(ik, "brentq", scipy_brentq)
        theirs = roots()
    else:
        theirs = [scipys(c, psi, finger) for c, psi in states for finger in (0, 1)]
    assert sum(len(r) for r in theirs) >= len(states)  # roots were found to compare
    assert ours == theirs


def _far_states(system, n: int, seed: int):
    """Seeded object placements anywhere in front of the palm (most of them neither
    held nor reachable), for the scan's tests: c within 0.25 m of the palm's centre
    below it, ψ uniform.  Chosen wider than the hand's workspace so that the scan
    meets large gaps, roots on both links and ranges without any."""
    rng = np.random.default_rng(seed)
    return [
        (
            (float(rng.uniform(-0.2, 0.2)), float(rng.uniform(-0.25, 0.0))),
            float(rng.uniform(-np.pi, np.pi)),
        )
        for _ in range(n)
    ]


def test_scan_bound_bounds_the_gaps_slope(system):
    """ik.scan_bound bounds |dg_i/dθ_i| over the whole θ range: central differences of
    the compiled g_i (h = 1e-6 rad: truncation ~h²·g‴ ~ 1e-12, rounding ~1e-16/h ~
    1e-10 m/rad) at 2001 angles stay below it, at seeded placements of every fixture
    system, both fingers and links.  The bound is not vacuous: the largest slope is
    within 10× of it."""
    from analytic import ik, jit
    from analytic.kinematics import Link

    if int(system.packed[jit.P_KIND]) == jit.GENERIC:
        pytest.skip("a generic curve's scan runs in Python, every point")
    P, (lo, hi) = system.packed, system.hand.theta_range
    th, h = np.linspace(lo, hi, 2001), 1e-6
    tight = []
    for c, psi in _far_states(system, 8, 31):
        for finger in (0, 1):
            for link in Link:
                args = (P, *c, psi, finger, link == Link.LOWER)
                slope = np.array(
                    [(ik._gap_at(t + h, *args) - ik._gap_at(t - h, *args)) / (2 * h) for t in th]
                )
                lip = ik.scan_bound(system, *c, finger, link == Link.LOWER)
                assert np.abs(slope).max() <= lip, (c, psi, finger, link)
                tight.append(np.abs(slope).max() / lip)
    assert max(tight) > 0.1


def test_scan_steps_find_the_brackets_of_every_point(system):
    """The scan that steps by the slope bound finds the roots of the scan of every point
    (``lip = inf``), bit for bit, and evaluates g_i at the same angles wherever it
    evaluates it; it evaluates fewer (the point of it) — at placements anywhere in
    front of the palm, not only held ones."""
    from analytic import ik, jit

    if int(system.packed[jit.P_KIND]) == jit.GENERIC:
        pytest.skip("a generic curve's scan runs in Python, every point")
    P, grid = system.packed, ik._scan_grid(*system.hand.theta_range)
    found = 0
    evaluated = []
    for c, psi in _far_states(system, 40, 37):
        for finger in (0, 1):
            for lower in (False, True):
                runs = []
                for lip in (ik.scan_bound(system, *c, finger, lower), math.inf):
                    vals, out = np.empty(grid.size), np.empty((grid.size, 3))
                    outcome, n = ik._roots_k(P, *c, psi, finger, lower, lip, grid, vals, out)
                    runs.append((outcome, out[:n].tolist(), vals))
                (o1, r1, v1), (o2, r2, v2) = runs
                assert (o1, r1) == (o2, r2)
                seen = ~np.isnan(v1)
                assert np.array_equal(v1[seen], v2[seen])
                assert seen[0] and seen[-1]
                found += len(r1)
                evaluated.append(seen.mean())
    assert found > 40  # roots were found to compare
    assert np.median(evaluated) < 0.5


def test_the_quick_ik_keeps_every_valid_pair(system):
    """ik.solve_all's yes/no pass (``reasons=False``), which drops each root off its
    link before pairing, keeps the valid solutions of the full pass, the same ones in
    the same order — at held states (one valid pair, of many roots) and at placements
    anywhere in front of the palm (mostly none) of every fixture system."""
    from analytic import ik
    from conftest import sample_states

    states = [(geom.c.copy(), float(geom.zeta[2])) for geom, _ in sample_states(system, 4, 41)]
    states += [(np.array(c), psi) for c, psi in _far_states(system, 12, 43)]
    kept = 0
    for c, psi in states:
        quick, _ = ik.solve_all(system, c, psi, reasons=False)
        full, _ = ik.solve_all(system, c, psi, reasons=True)
        assert [(s.theta.tolist(), s.hyp) for s in quick] == [
            (s.theta.tolist(), s.hyp) for s in full
        ]
        kept += len(full)
    assert kept >= 4  # the held states' solutions were compared
