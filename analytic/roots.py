"""Brent's method for a root in a bracket: a line-by-line Python port of scipy's
``scipy.optimize.brentq`` (its C routine ``brentq`` in ``scipy/optimize/Zeros/brentq.c``,
by Charles Harris, BSD licence, and the checks of its Python and C wrappers).

It exists because importing ``scipy.optimize`` costs ~0.5 s and ~50 MB on every start
of the command line (it loads scipy's linalg, sparse and special packages), for one
scalar root finder.  The port keeps scipy's iteration, stopping rule and errors, so
the roots are scipy's own, bit for bit: the same IEEE double operations in the same
order (tests/test_analytic/test_roots.py checks it against scipy on many functions
and brackets).  Pure Python, no numpy: the callers' functions dominate its cost;
compiled callers run the same iteration compiled (:func:`brent_begin`).
"""

from __future__ import annotations

import math
import operator
import sys

#: scipy's defaults (``scipy.optimize._zeros_py``): absolute and relative tolerance on
#: the root (the relative one may not be below 4 ulp: the step could not resolve it)
#: and the iteration limit.
XTOL = 2e-12
RTOL = 4 * sys.float_info.epsilon
MAXITER = 100


#: The outcomes of a search: go on (evaluate f at the x returned and pass it to
#: :func:`brent_next`), a root, f(a) and f(b) of one sign, f NaN at the x returned,
#: no convergence within the iterations.
CONTINUE, FOUND, SAME_SIGN, NAN, NOT_CONVERGED = -1, 0, 1, 2, 3


def brentq(f, a: float, b: float, args=(), xtol=XTOL, rtol=RTOL, maxiter=MAXITER) -> float:
    """A root of ``f(x, *args)`` in [a, b], where f(a) and f(b) have opposite signs:
    Brent's method (inverse quadratic extrapolation, secant, bisection), as
    ``scipy.optimize.brentq(f, a, b, args, xtol, rtol, maxiter)`` with its defaults.

    Stops when the bracket's half-width is below (xtol + rtol |x|)/2 or f(x) == 0;
    returns the end of the bracket with the smaller |f|.

    Raises:
        ValueError: f(a) and f(b) of the same sign ("f(a) and f(b) must have different
            signs"), f is NaN somewhere, xtol ≤ 0, rtol < 4 eps or maxiter < 0.
        RuntimeError: not converged in ``maxiter`` iterations.
    """
    if not isinstance(args, tuple):
        args = (args,)
    maxiter = operator.index(maxiter)
    if xtol <= 0:
        raise ValueError(f"xtol too small ({xtol:g} <= 0)")
    if rtol < RTOL:
        raise ValueError(f"rtol too small ({rtol:g} < {RTOL:g})")
    if maxiter < 0:
        raise ValueError("maxiter must be >= 0")
    state = [0.0] * STATE_SIZE
    status, x = brent_begin(state, float(a), float(b), float(xtol), float(rtol), maxiter)
    while status == CONTINUE:
        status, x = brent_next(state, float(f(x, *args)))
    if status != FOUND:
        raise failure(status, x, maxiter)
    return x


def failure(status: int, x: float, maxiter: int) -> Exception:
    """scipy's error for a search's outcome other than FOUND."""
    if status == SAME_SIGN:
        return ValueError("f(a) and f(b) must have different signs")
    if status == NAN:
        return ValueError(f"The function value at x={x} is NaN; solver cannot continue.")
    return RuntimeError(f"Failed to converge after {maxiter} iterations.")


# The search's state between evaluations, STATE_SIZE floats: brentq.c's variables, its
# tolerances, the iterations left, the phase (0: f(a) asked, 1: f(b) asked, 2: f(xcur)
# asked in the loop) and b.
_XPRE, _XCUR, _XBLK, _FPRE, _FCUR, _FBLK, _SPRE, _SCUR, _XTOL, _RTOL, _LEFT, _PHASE, _B = range(13)
STATE_SIZE = 13


def brent_begin(state, a, b, xtol, rtol, maxiter):
    """Start a search for a root in [a, b] in ``state`` (STATE_SIZE floats, a list or an
    array): (CONTINUE, a), f(a) wanted.  The caller evaluates f at each x the search
    returns and passes the value to :func:`brent_next` while it says CONTINUE.

    :func:`brentq`'s iteration as a state machine, so that a compiled caller (the
    events of :mod:`analytic.rk`, the IK's scan) runs the same source compiled,
    operation for operation, with its own compiled f."""
    state[_XPRE], state[_XCUR], state[_B] = a, a, b
    state[_XBLK] = state[_FBLK] = state[_SPRE] = state[_SCUR] = 0.0
    state[_XTOL], state[_RTOL], state[_LEFT], state[_PHASE] = xtol, rtol, maxiter, 0.0
    return CONTINUE, a


def brent_next(state, fx):
    """The search in ``state`` given fx, f at the x it returned last: (CONTINUE, the
    next x to evaluate), or its end: (FOUND, the root), (SAME_SIGN, b), (NAN, where f
    is NaN) or (NOT_CONVERGED, the last estimate)."""
    phase = state[_PHASE]
    if math.isnan(fx):
        return NAN, state[_XCUR]
    if phase == 0.0:  # f(a): now f(b)
        state[_FPRE], state[_XCUR], state[_PHASE] = fx, state[_B], 1.0
        return CONTINUE, state[_B]
    state[_FCUR] = fx
    if phase == 1.0:
        fpre, fcur = state[_FPRE], fx
        if fpre * fcur > 0:
            return SAME_SIGN, state[_XCUR]
        if fpre == 0:
            return FOUND, state[_XPRE]
        if fcur == 0:
            return FOUND, state[_XCUR]
        state[_PHASE] = 2.0
    # One pass of brentq.c's loop from its top, up to the next f it needs.

    def div(num, den):
        # num / den as C divides doubles: ±inf or NaN for a zero ``den`` (a degenerate
        # extrapolation, which then fails the step test and bisects), where Python raises.
        if den != 0:
            return num / den
        if num == 0 or math.isnan(num):
            return math.nan
        return math.copysign(math.inf, num) * math.copysign(1.0, den)

    xpre, xcur, xblk = state[_XPRE], state[_XCUR], state[_XBLK]
    fpre, fcur, fblk = state[_FPRE], state[_FCUR], state[_FBLK]
    spre, scur, xtol, rtol = state[_SPRE], state[_SCUR], state[_XTOL], state[_RTOL]
    if state[_LEFT] <= 0:
        return NOT_CONVERGED, xcur
    state[_LEFT] -= 1
    # brentq.c, statement by statement.  At the top of the loop the root is bracketed
    # by xcur (the latest estimate) and xblk, xpre is the previous estimate, and
    # |f(xcur)| ≤ |f(xblk)|.
    if fpre != 0 and fcur != 0 and math.copysign(1.0, fpre) != math.copysign(1.0, fcur):
        xblk, fblk = xpre, fpre
        spre = scur = xcur - xpre
    if abs(fblk) < abs(fcur):
        xpre, xcur, xblk = xcur, xblk, xcur
        fpre, fcur, fblk = fcur, fblk, fcur
    delta = (xtol + rtol * abs(xcur)) / 2
    sbis = (xblk - xcur) / 2
    if fcur == 0 or abs(sbis) < delta:
        return FOUND, xcur
    if abs(spre) > delta and abs(fcur) < abs(fpre):
        if xpre == xblk:  # interpolate
            stry = div(-fcur * (xcur - xpre), fcur - fpre)
        else:  # extrapolate
            dpre = div(fpre - fcur, xpre - xcur)
            dblk = div(fblk - fcur, xblk - xcur)
            stry = div(-fcur * (fblk * dblk - fpre * dpre), dblk * dpre * (fblk - fpre))
        bound = 3 * abs(sbis) - delta
        if 2 * abs(stry) < (abs(spre) if abs(spre) < bound else bound):  # C's MIN
            # a good short step
            spre, scur = scur, stry
        else:  # bisect
            spre = scur = sbis
    else:  # bisect
        spre = scur = sbis
    xpre, fpre = xcur, fcur
    if abs(scur) > delta:
        xcur += scur
    else:
        xcur += delta if sbis > 0 else -delta
    state[_XPRE], state[_XCUR], state[_XBLK] = xpre, xcur, xblk
    state[_FPRE], state[_FBLK] = fpre, fblk
    state[_SPRE], state[_SCUR] = spre, scur
    return CONTINUE, xcur


def _compiled():
    from analytic import jit

    return jit.inline(brent_begin), jit.kernel(brent_next)


#: :func:`brent_begin` and :func:`brent_next` compiled, for compiled callers (the first
#: inlined into them: a few assignments).
brent_begin_k, brent_next_k = _compiled()
