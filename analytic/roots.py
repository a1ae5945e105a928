"""Brent's method for a root in a bracket: a line-by-line Python port of scipy's
``scipy.optimize.brentq`` (its C routine ``brentq`` in ``scipy/optimize/Zeros/brentq.c``,
by Charles Harris, BSD licence, and the checks of its Python and C wrappers).

It exists because importing ``scipy.optimize`` costs ~0.5 s and ~50 MB on every start
of the command line (it loads scipy's linalg, sparse and special packages), for one
scalar root finder.  The port keeps scipy's iteration, stopping rule and errors, so
the roots are scipy's own, bit for bit: the same IEEE double operations in the same
order (tests/test_analytic/test_roots.py checks it against scipy on many functions
and brackets).  Pure Python, no numpy: the callers' functions dominate its cost.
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
    xtol, rtol = float(xtol), float(rtol)

    def func(x: float) -> float:
        fx = float(f(x, *args))
        if math.isnan(fx):
            raise ValueError(f"The function value at x={x} is NaN; solver cannot continue.")
        return fx

    # brentq.c, statement by statement.  At the top of the loop the root is bracketed
    # by xcur (the latest estimate) and xblk, xpre is the previous estimate, and
    # |f(xcur)| ≤ |f(xblk)|.
    xpre, xcur = float(a), float(b)
    xblk = fblk = spre = scur = 0.0
    fpre = func(xpre)
    fcur = func(xcur)
    if fpre * fcur > 0:
        raise ValueError("f(a) and f(b) must have different signs")
    if fpre == 0:
        return xpre
    if fcur == 0:
        return xcur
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
            return xcur
        if abs(spre) > delta and abs(fcur) < abs(fpre):
            if xpre == xblk:  # interpolate
                stry = _div(-fcur * (xcur - xpre), fcur - fpre)
            else:  # extrapolate
                dpre = _div(fpre - fcur, xpre - xcur)
                dblk = _div(fblk - fcur, xblk - xcur)
                stry = _div(-fcur * (fblk * dblk - fpre * dpre), dblk * dpre * (fblk - fpre))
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
        fcur = func(xcur)
    raise RuntimeError(f"Failed to converge after {maxiter} iterations.")


def _div(num: float, den: float) -> float:
    """num / den as C divides doubles: ±inf or NaN for a zero ``den`` (a degenerate
    extrapolation, which then fails the step test and bisects), where Python raises."""
    if den != 0:
        return num / den
    if num == 0 or math.isnan(num):
        return math.nan
    return math.copysign(math.inf, num) * math.copysign(1.0, den)
