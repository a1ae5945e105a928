"""Brent's method for a root in a bracket: a line-by-line Python port of scipy's
``scipy.optimize.brentq`` (its C routine ``brentq`` in ``scipy/optimize/Zeros/brentq.c``,
by Charles Harris, BSD licence, and the checks of its Python and C wrappers).

It exists because importing ``scipy.optimize`` costs ~0.5 s and ~50 MB on every start
of the command line (it loads scipy's linalg, sparse and special packages), for one
scalar root finder.  The port keeps scipy's iteration, stopping rule and errors, so
the roots are scipy's own, bit for bit: the same IEEE double operations in the same
order (tests/test_analytic/test_roots.py checks it against scipy on many functions
and brackets).  Pure Python, no numpy: the callers' functions dominate its cost;
the compiled integrator compiles the same iteration (:func:`brent`).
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


#: :func:`brent`'s outcomes: a root; f(a) and f(b) of one sign; f NaN at the point
#: returned; no convergence within the iterations.
FOUND, SAME_SIGN, NAN, NOT_CONVERGED = 0, 1, 2, 3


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
    status, x = brent(f, args, float(a), float(b), float(xtol), float(rtol), maxiter)
    if status != FOUND:
        raise failure(status, x, maxiter)
    return x


def failure(status: int, x: float, maxiter: int) -> Exception:
    """scipy's error for a :func:`brent` outcome other than FOUND."""
    if status == SAME_SIGN:
        return ValueError("f(a) and f(b) must have different signs")
    if status == NAN:
        return ValueError(f"The function value at x={x} is NaN; solver cannot continue.")
    return RuntimeError(f"Failed to converge after {maxiter} iterations.")


def brent(f, args, a, b, xtol, rtol, maxiter):
    """:func:`brentq`'s iteration on checked floats: (outcome, x), the outcome one of
    FOUND (x the root), SAME_SIGN, NAN (x where f is NaN) or NOT_CONVERGED.

    Plain Python that numba compiles as it stands: :mod:`analytic.rk` compiles it with
    a compiled ``f`` (the events on a step's dense output), so both locate roots by
    this one source, operation for operation."""

    def value(x):
        return float(f(x, *args))

    def div(num, den):
        # num / den as C divides doubles: ±inf or NaN for a zero ``den`` (a degenerate
        # extrapolation, which then fails the step test and bisects), where Python raises.
        if den != 0:
            return num / den
        if num == 0 or math.isnan(num):
            return math.nan
        return math.copysign(math.inf, num) * math.copysign(1.0, den)

    # brentq.c, statement by statement.  At the top of the loop the root is bracketed
    # by xcur (the latest estimate) and xblk, xpre is the previous estimate, and
    # |f(xcur)| ≤ |f(xblk)|.
    xpre, xcur = a, b
    xblk = fblk = spre = scur = 0.0
    fpre = value(xpre)
    if math.isnan(fpre):
        return NAN, xpre
    fcur = value(xcur)
    if math.isnan(fcur):
        return NAN, xcur
    if fpre * fcur > 0:
        return SAME_SIGN, xcur
    if fpre == 0:
        return FOUND, xpre
    if fcur == 0:
        return FOUND, xcur
    for _ in range(maxiter):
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
        fcur = value(xcur)
        if math.isnan(fcur):
            return NAN, xcur
    return NOT_CONVERGED, xcur
