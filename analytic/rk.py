"""The analytic run's integrator compiled: Dormand and Prince's explicit Runge–Kutta
method of order 8 with its 5th- and 3rd-order error estimates and 7th-order dense
output (DOP853; Hairer, Nørsett and Wanner, *Solving Ordinary Differential Equations I*,
§II.10), with scipy's event location, all in compiled code.

It is the algorithm of scipy's ``solve_ivp(method="DOP853", dense_output=True,
events=...)`` step for step: the same initial step (Hairer's §II.4 rule), the same
error norm, step-size factor bounds (0.2–10, safety 0.9) and rejection rule, the same
dense output, the same test for an event at each step's end (a sign change in the
event's direction, :func:`_active`) and the same root on the step's dense output
(Brent's method to 4 ulp, :mod:`analytic.roots`' state machine).  What differs is
where it runs: one compiled call (:func:`advance`) takes step after step
(:func:`step`: twelve stages, the error estimate, any rejections, the three extra
stages of the dense output) on the model's compiled evaluation
(:func:`analytic.hybrid.evaluate_kernel`), tests the events (their values from the
evaluation at each step's end: :class:`analytic.guards.Witness`) and locates their
roots, where scipy made twelve to fifteen Python calls of the right-hand side a step
and its own Python arithmetic and event handling between them.  So the run's cost is
the model's, not the integrator's (``tests/benchmarks/bench_speed.py``).  The results
agree with scipy's to rounding: sums are taken in loop order where scipy calls BLAS
(``tests/test_analytic/test_rk.py`` compares whole runs).

It serves a run whose right-hand side compiles: a shape with a compiled support and a
driver whose compiled law does not change with time (:meth:`Driver.law`).  Anything
else (a Python support, a torque table given as a Python function, another
``SimOptions.method``) is integrated by scipy's ``solve_ivp``, imported only then.

The coefficients are Hairer's (his ``dop853.f``, as scipy's ``dop853_coefficients``
has them, to the last bit); the test checks them against scipy's and against the
method's order conditions.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from analytic import geometry as gm
from analytic import jit
from analytic.guards import at_start, witness_value
from analytic.hybrid import INSTANT, evaluate_at, evaluation_address
from analytic.jit import kernel
from analytic.roots import CONTINUE, FOUND, MAXITER, STATE_SIZE, failure
from analytic.roots import brent_begin_k as brent_begin
from analytic.roots import brent_next_k as brent_next

# ----------------------------------------------------------------- the coefficients
# fmt: off
_C = (
    0.0, 0.05260015195876773, 0.0789002279381516, 0.1183503419072274, 0.2816496580927726,
    0.3333333333333333, 0.25, 0.3076923076923077, 0.6512820512820513, 0.6, 0.8571428571428571,
    1.0, 1.0, 0.1, 0.2, 0.7777777777777778,
)
_A_ROWS = (  # row s: a_s0 … a_s,s−1
    (),
    (0.05260015195876773,),
    (0.0197250569845379, 0.0591751709536137,),
    (0.02958758547680685, 0.0, 0.08876275643042054,),
    (0.2413651341592667, 0.0, -0.8845494793282861, 0.924834003261792,),
    (0.037037037037037035, 0.0, 0.0, 0.17082860872947386, 0.12546768756682242,),
    (0.037109375, 0.0, 0.0, 0.17025221101954405, 0.06021653898045596, -0.017578125,),
    (
        0.03709200011850479, 0.0, 0.0, 0.17038392571223998, 0.10726203044637328,
        -0.015319437748624402, 0.008273789163814023,
    ),
    (
        0.6241109587160757, 0.0, 0.0, -3.3608926294469414, -0.868219346841726, 27.59209969944671,
        20.154067550477894, -43.48988418106996,
    ),
    (
        0.47766253643826434, 0.0, 0.0, -2.4881146199716677, -0.590290826836843,
        21.230051448181193, 15.279233632882423, -33.28821096898486, -0.020331201708508627,
    ),
    (
        -0.9371424300859873, 0.0, 0.0, 5.186372428844064, 1.0914373489967295, -8.149787010746927,
        -18.52006565999696, 22.739487099350505, 2.4936055526796523, -3.0467644718982196,
    ),
    (
        2.273310147516538, 0.0, 0.0, -10.53449546673725, -2.0008720582248625, -17.9589318631188,
        27.94888452941996, -2.8589982771350235, -8.87285693353063, 12.360567175794303,
        0.6433927460157636,
    ),
    (
        0.054293734116568765, 0.0, 0.0, 0.0, 0.0, 4.450312892752409, 1.8915178993145003,
        -5.801203960010585, 0.3111643669578199, -0.1521609496625161, 0.20136540080403034,
        0.04471061572777259,
    ),
    (
        0.056167502283047954, 0.0, 0.0, 0.0, 0.0, 0.0, 0.25350021021662483, -0.2462390374708025,
        -0.12419142326381637, 0.15329179827876568, 0.00820105229563469, 0.007567897660545699,
        -0.008298,
    ),
    (
        0.03183464816350214, 0.0, 0.0, 0.0, 0.0, 0.028300909672366776, 0.053541988307438566,
        -0.05492374857139099, 0.0, 0.0, -0.00010834732869724932, 0.0003825710908356584,
        -0.00034046500868740456, 0.1413124436746325,
    ),
    (
        -0.42889630158379194, 0.0, 0.0, 0.0, 0.0, -4.697621415361164, 7.683421196062599,
        4.06898981839711, 0.3567271874552811, 0.0, 0.0, 0.0, -0.0013990241651590145,
        2.9475147891527724, -9.15095847217987,
    ),
)
_B = (
    0.054293734116568765, 0.0, 0.0, 0.0, 0.0, 4.450312892752409, 1.8915178993145003,
    -5.801203960010585, 0.3111643669578199, -0.1521609496625161, 0.20136540080403034,
    0.04471061572777259,
)
_E3 = (
    -0.18980075407240762, 0.0, 0.0, 0.0, 0.0, 4.450312892752409, 1.8915178993145003,
    -5.801203960010585, -0.4226823213237919, -0.1521609496625161, 0.20136540080403034,
    0.02265179219836082, 0.0,
)
_E5 = (
    0.01312004499419488, 0.0, 0.0, 0.0, 0.0, -1.2251564463762044, -0.4957589496572502,
    1.6643771824549864, -0.35032884874997366, 0.3341791187130175, 0.08192320648511571,
    -0.022355307863886294, 0.0,
)
_D = (
    (
        -8.428938276109013, 0.0, 0.0, 0.0, 0.0, 0.5667149535193777, -3.0689499459498917,
        2.38466765651207, 2.117034582445028, -0.871391583777973, 2.2404374302607883,
        0.6315787787694688, -0.08899033645133331, 18.148505520854727, -9.194632392478356,
        -4.436036387594894,
    ),
    (
        10.427508642579134, 0.0, 0.0, 0.0, 0.0, 242.28349177525817, 165.20045171727028,
        -374.5467547226902, -22.113666853125306, 7.733432668472264, -30.674084731089398,
        -9.332130526430229, 15.697238121770845, -31.139403219565178, -9.35292435884448,
        35.81684148639408,
    ),
    (
        19.985053242002433, 0.0, 0.0, 0.0, 0.0, -387.0373087493518, -189.17813819516758,
        527.8081592054236, -11.57390253995963, 6.8812326946963, -1.0006050966910838,
        0.7777137798053443, -2.778205752353508, -60.19669523126412, 84.32040550667716,
        11.99229113618279,
    ),
    (
        -25.69393346270375, 0.0, 0.0, 0.0, 0.0, -154.18974869023643, -231.5293791760455,
        357.6391179106141, 93.40532418362432, -37.45832313645163, 104.0996495089623,
        29.8402934266605, -43.53345659001114, 96.32455395918828, -39.17726167561544,
        -149.72683625798564,
    ),
)
# fmt: on

N_STAGES = 12  # the stages of one step (the 13th, f at the step's end, is the next's 1st)
N_EXTENDED = 16  # with the three extra stages of the dense output
N_DENSE = 7  # rows of the dense output's coefficients F
C = np.array(_C)
A = np.zeros((N_EXTENDED, N_EXTENDED))
for _s, _row in enumerate(_A_ROWS):
    A[_s, : len(_row)] = _row
B = np.array(_B)
E3, E5 = np.array(_E3), np.array(_E5)
D = np.array(_D)
for _a in (C, A, B, E3, E5, D):
    _a.setflags(write=False)

SAFETY, MIN_FACTOR, MAX_FACTOR = 0.9, 0.2, 10.0  # the step-size factor's bounds
ERROR_EXPONENT = -1.0 / 8.0  # −1/(error estimator order + 1)
N = 8  # the augmented state (y, W, D) of analytic.state

#: Statuses beyond the evaluation's own (:data:`analytic.geometry.OK` …): accelerations
#: that are not finite, the evaluation budget spent, a step below 10 ulp of t.
NONFINITE, WORK_LIMIT, TOO_SMALL_STEP = 100, 101, 102

_DDT, _DDPSI = INSTANT.offset["ddtheta"], INSTANT.offset["ddpsi"]
_POW, _FRIC = INSTANT.offset["power"], INSTANT.offset["friction"]


_inline, _py = jit.inline, jit.python


@_inline
def derivative(ev, P, codes, drv, Bf, t, y, out):
    """d/dt of the augmented state y (8,) into out (8,): θ̇, θ̈, ψ̇, ψ̈ of one
    evaluation (at the address ``ev``, :func:`analytic.hybrid.evaluation_address`) into
    Bf (:data:`analytic.hybrid.INSTANT`), the actuator power and the friction
    dissipation rate; the evaluation's status, or NONFINITE."""
    status = evaluate_at(ev, P, y[:6], codes, drv, Bf)
    if status != gm.OK:
        return status
    a0, a1, a2 = Bf[_DDT], Bf[_DDT + 1], Bf[_DDPSI]
    if not (math.isfinite(a0) and math.isfinite(a1) and math.isfinite(a2)):
        return NONFINITE
    out[0], out[1], out[2], out[3] = y[2], y[3], a0, a1
    out[4], out[5], out[6], out[7] = y[5], a2, Bf[_POW], Bf[_FRIC]
    return gm.OK


def _rms(x, scale) -> float:
    """scipy's ``norm(x / scale)``: the root mean square."""
    s = 0.0
    for i in range(x.size):
        q = float(x[i] / scale[i])
        s += q * q
    return math.sqrt(s) / x.size**0.5


def start(ev, P, codes, drv, Bf, B2, t0, t_bound, y0, f0, max_step, rtol, atol, budget):
    """f0 = f(t0, y0) (Bf then holds the evaluation at the start) and the first step:
    Hairer's rule, as scipy's ``select_initial_step`` (one more evaluation, into B2).
    Python around two compiled evaluations (its arithmetic is a few dozen floats).

    Returns (status, |h|, evaluations, time of the last good evaluation, time of the
    evaluation that failed); on a failure Bf holds the failing evaluation."""
    f = _py(derivative)
    if budget < 1:
        return WORK_LIMIT, 0.0, 0, t0, t0
    status = f(ev, P, codes, drv, Bf, t0, y0, f0)
    if status != gm.OK:
        return status, 0.0, 1, t0, t0
    length = abs(t_bound - t0)
    if length == 0.0:
        return gm.OK, 0.0, 1, t0, t0
    scale = atol + np.abs(y0) * rtol
    d0, d1 = _rms(y0, scale), _rms(f0, scale)
    h0 = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
    h0 = min(h0, length)
    y1, f1 = y0 + h0 * f0, np.empty(N)
    if budget < 2:
        return WORK_LIMIT, 0.0, 1, t0, t0 + h0
    status = f(ev, P, codes, drv, B2, t0 + h0, y1, f1)
    if status != gm.OK:
        Bf[:] = B2
        return status, 0.0, 2, t0, t0 + h0
    d2 = _rms(f1 - f0, scale) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / 8.0)
    return gm.OK, min(100.0 * h0, h1, length, max_step), 2, t0 + h0, t0 + h0


@_inline
def _stage(ev, P, codes, drv, Bf, K, s, t, h, y, ytmp):
    """Stage s: K[s] = f(t + c_s h, y + h Σ_j a_sj K[j]); the status."""
    for i in range(N):
        acc = 0.0
        for j in range(s):
            acc += K[j, i] * A[s, j]
        ytmp[i] = y[i] + acc * h
    return derivative(ev, P, codes, drv, Bf, t + C[s] * h, ytmp, K[s])


@_inline
def _stages(ev, P, codes, drv, Bf, K, lo, hi, t, h, y, ytmp, budget, nfev, t_ok):
    """Stages lo … hi − 1 in turn (:func:`_stage`) within the evaluation budget: (status,
    evaluations so far, time of the last good evaluation, time of the one that
    failed)."""
    for s in range(lo, hi):
        t_s = t + C[s] * h
        if nfev >= budget:
            return WORK_LIMIT, nfev, t_ok, t_s
        status = _stage(ev, P, codes, drv, Bf, K, s, t, h, y, ytmp)
        nfev += 1
        if status != gm.OK:
            return status, nfev, t_ok, t_s
        t_ok = t_s
    return gm.OK, nfev, t_ok, t_ok


@kernel
def step(
    ev, P, codes, drv, Bf, Bend, t, t_bound, h_abs, max_step, rtol, atol, budget, y, f, K, F, out
):
    """One accepted step from (t, y) with f = f(t, y): the stages, the error estimate
    and its rejections as scipy's ``RungeKutta._step_impl`` with DOP853's error norm;
    then the dense output's extra stages and its coefficients F (7, 8) as scipy's
    ``DOP853._dense_output_impl``.  out (8,) the state at the step's end, K (16, 8)
    the stages (K[12] the derivative at the end), Bend the evaluation at the end.

    Returns (status, t_new, |h| for the next step, evaluations, time of the last good
    evaluation, time of the evaluation that failed); on a failure Bf holds the failing
    evaluation."""
    nfev, t_ok = 0, t
    min_step = 10.0 * abs(math.nextafter(t, math.inf) - t)
    if h_abs > max_step:
        h_abs = max_step
    elif h_abs < min_step:
        h_abs = min_step
    rejected = False
    ytmp = F[0]  # scratch until the dense output is made
    while True:
        if h_abs < min_step:
            return TOO_SMALL_STEP, t, h_abs, nfev, t_ok, t
        t_new = t + h_abs
        if t_new - t_bound > 0:
            t_new = t_bound
        h = t_new - t
        h_abs = abs(h)
        for i in range(N):
            K[0, i] = f[i]
        status, nfev, t_ok, t_bad = _stages(
            ev, P, codes, drv, Bf, K, 1, N_STAGES, t, h, y, ytmp, budget, nfev, t_ok
        )
        if status != gm.OK:
            return status, t, h_abs, nfev, t_ok, t_bad
        for i in range(N):
            acc = 0.0
            for j in range(N_STAGES):
                acc += K[j, i] * B[j]
            out[i] = y[i] + h * acc
        if nfev >= budget:
            return WORK_LIMIT, t, h_abs, nfev, t_ok, t_new
        status = derivative(ev, P, codes, drv, Bend, t_new, out, K[N_STAGES])
        nfev += 1
        if status != gm.OK:
            for k in range(Bf.size):  # the failing evaluation, for its message
                Bf[k] = Bend[k]
            return status, t, h_abs, nfev, t_ok, t_new
        t_ok = t_new
        s5, s3 = 0.0, 0.0
        for i in range(N):
            scale = atol + max(abs(y[i]), abs(out[i])) * rtol
            e5, e3 = 0.0, 0.0
            for j in range(N_STAGES + 1):
                e5 += K[j, i] * E5[j]
                e3 += K[j, i] * E3[j]
            e5, e3 = e5 / scale, e3 / scale
            s5 += e5 * e5
            s3 += e3 * e3
        n5, n3 = math.sqrt(s5), math.sqrt(s3)  # scipy's norm(…)**2
        s5, s3 = n5 * n5, n3 * n3
        if s5 == 0.0 and s3 == 0.0:
            error_norm = 0.0
        else:
            error_norm = abs(h) * s5 / math.sqrt((s5 + 0.01 * s3) * N)
        if error_norm < 1.0:
            if error_norm == 0.0:
                factor = MAX_FACTOR
            else:
                factor = min(MAX_FACTOR, SAFETY * error_norm**ERROR_EXPONENT)
            if rejected:
                factor = min(1.0, factor)
            h_abs *= factor
            break
        h_abs *= max(MIN_FACTOR, SAFETY * error_norm**ERROR_EXPONENT)
        rejected = True
    status, nfev, t_ok, t_bad = _stages(  # the dense output's extra stages
        ev, P, codes, drv, Bf, K, N_STAGES + 1, N_EXTENDED, t, h, y, ytmp, budget, nfev, t_ok
    )
    if status != gm.OK:
        return status, t, h_abs, nfev, t_ok, t_bad
    for i in range(N):
        dy = out[i] - y[i]
        F[0, i] = dy
        F[1, i] = h * K[0, i] - dy
        F[2, i] = 2.0 * dy - h * (K[N_STAGES, i] + K[0, i])
        for r in range(4):
            acc = 0.0
            for j in range(N_EXTENDED):
                acc += D[r, j] * K[j, i]
            F[3 + r, i] = h * acc
    return gm.OK, t_new, h_abs, nfev, t_ok, t_new


# ------------------------------------------------------------ the dense output


# A step as the dense output keeps it, a row: t_old, h, the step's end (a terminal
# event's time at the last step), y_old (8), F (7 × 8).
_T_OLD, _H, _END, _Y_OLD, _F = 0, 1, 2, 3, 3 + N
STEP_SIZE = _F + N_DENSE * N


class Dense:
    """The dense output of a segment's steps, as scipy's ``OdeSolution`` of
    ``Dop853DenseOutput`` interpolants: ``sol(t)`` is the augmented state (8,) at a
    scalar t or (8, n) at the times t (n,); ``ts`` the step ends (the last one the
    segment's end), ``steps`` the steps' rows.  A time between two steps' ends is
    served by the step it falls in (at a step's end, the one that ends there);
    outside, by the first or last step's polynomial (:func:`dense_at`)."""

    def __init__(self, ts, steps):
        self.ts = np.asarray(ts, dtype=float)
        self.steps = np.ascontiguousarray(steps, dtype=float).reshape(-1, STEP_SIZE)

    def __call__(self, t):
        if not len(self.steps):
            raise IndexError("a dense output of no step has nothing to interpolate")
        scalar = np.ndim(t) == 0
        t = np.ascontiguousarray(np.atleast_1d(t), dtype=float)
        out = np.empty((t.size, N))
        dense_at(self.steps, self.ts, t, out)
        return out[0] if scalar else out.T


@jit.inline
def _interpolate(row, t, out):
    """DOP853's dense output of the step ``row`` at time t into out (8,), in scipy's
    order of operations: x = (t − t_old)/h, the rows of F from the last, times x and
    (1 − x) in turn, plus y_old."""
    x = (t - row[_T_OLD]) / row[_H]
    for i in range(N):
        y = row[_F + (N_DENSE - 1) * N + i] * x
        for k in range(1, N_DENSE):
            y = (y + row[_F + (N_DENSE - 1 - k) * N + i]) * (x if k % 2 == 0 else 1 - x)
        out[i] = y + row[_Y_OLD + i]


@kernel
def dense_at(steps, ts, t, out):
    """The dense output of the steps (rows) with ends ts at the times t into out (n, 8):
    each time by the step it falls in (bisect_left in ts, clipped to the steps)."""
    last = steps.shape[0] - 1
    for j in range(t.size):
        lo, hi = 0, ts.size
        while lo < hi:  # bisect_left
            mid = (lo + hi) // 2
            if ts[mid] < t[j]:
                lo = mid + 1
            else:
                hi = mid
        k = min(max(lo - 1, 0), last)
        _interpolate(steps[k], t[j], out[j])


# ------------------------------------------------------------------ the loop

_EPS = np.finfo(float).eps
TOO_SMALL_MESSAGE = "Required step size is less than spacing between numbers."


class EvaluationError(Exception):
    """An evaluation failed (its ``status``) at ``t_bad``; ``buf`` holds it (its
    trouble at the evaluation's error offset), ``t_ok`` is the time of the last good
    one, ``nfev`` the evaluations made."""

    def __init__(self, status: int, t_bad: float, buf: np.ndarray, t_ok: float, nfev: int):
        super().__init__(status, t_bad)
        self.status, self.t_bad, self.buf, self.t_ok, self.nfev = status, t_bad, buf, t_ok, nfev


class Solution(NamedTuple):
    """What the run needs of scipy's ``OdeResult``: the step ends, the dense output, the
    events' times and states, the status (0 reached t_bound, 1 a terminal event, −1
    the step size fell below 10 ulp), the message and the evaluations made."""

    t: np.ndarray
    sol: Dense
    t_events: list
    y_events: list
    status: int
    message: str
    nfev: int


@_inline
def _active(a, b, d):
    """Whether an event went from a to b across zero in its direction d (+1 rising, −1
    falling, 0 either), as scipy's ``find_active_events``: a value at zero counts on
    both sides."""
    up, down = a <= 0 <= b, a >= 0 >= b
    return (up and d > 0) or (down and d < 0) or ((up or down) and d == 0)


# An event as the compiled loop takes it, a row of floats: the witness
# (analytic.guards.witness_value: form, i, j, a, b, c), its direction, whether it is
# terminal, and whether at the segment's start it counts as on the side it crosses
# from (a guard of analytic.simulate: then its value there is min(v, 0) rising,
# max(v, 0) falling).
EVENT_SIZE = 9
_DIRECTION, _TERMINAL, _CLAMP = 6, 7, 8
# A located event: its index, its time and the state there (8).
FOUND_SIZE = 2 + N
#: Statuses of a root search on a step's dense output: its outcome
#: (:data:`analytic.roots.SAME_SIGN` …) offset past the evaluation's own statuses.
ROOT_STATUS = 200

_witness_value, _at_start = jit.inline(witness_value), jit.inline(at_start)


@kernel
def _value(events, e, t, t_start, B):
    """Event e's value at time t from the evaluation B (clamped at the segment's start
    as :class:`analytic.simulate._GuardEvent` does)."""
    r = events[e]
    v = _witness_value(int(r[0]), int(r[1]), int(r[2]), r[3], r[4], r[5], B)
    if r[_CLAMP] != 0.0 and t == t_start:
        v = _at_start(v, r[_DIRECTION])
    return v


@kernel
def advance(
    ev, P, codes, drv, Bf, Bend, t, t_bound, h_abs, max_step, rtol, atol, budget, y, f,
    events, t_start, g, steps, n_steps, found,
):  # fmt: skip
    """The loop of scipy's ``solve_ivp`` compiled, from (t, y) with f = f(t, y): step
    after step (:func:`step`, each kept as a row of ``steps``, grown as need be), each
    step's end tested for the ``events`` (rows of EVENT_SIZE) changing sign from their
    values ``g`` in their direction (:func:`_active`), each active one located on the
    step's dense output by Brent's method to 4 ulp (:func:`analytic.roots.brent_next`
    on the event's value there, :func:`_value` of one evaluation), as scipy's
    ``handle_events``: a terminal one ends the integration and the events after it
    are dropped.  Runs to t_bound, a terminal event, a step too small, a failure, or a
    step with more located events than
    ``found`` (rows of FOUND_SIZE: event, time, state) has room for past those it
    holds (then the caller makes room and calls again).  y, f and g are left at the
    last step's end; the first call (no step yet) sets g from the start's evaluation,
    which Bf holds then.

    Returns (status, result, t, |h| for the next step, steps, their count, located
    events, the evaluations, time of the last good evaluation, time of the failing
    one).  result: None yet (−2), 0 t_bound reached, 1 a terminal event, −1 the step
    fell below 10 ulp.  On a failure (status not OK) Bf holds the failing evaluation;
    a root search that found no root has status ROOT_STATUS + its outcome."""
    K, F, y_new = np.empty((N_EXTENDED, N)), np.empty((N_DENSE, N)), np.empty(N)
    n_ev = events.shape[0]
    active, roots, ytmp = np.empty(n_ev, dtype=np.int64), np.empty(n_ev), np.empty(N)
    search, dtmp = np.empty(STATE_SIZE), np.empty(N)
    n_found = int(found[0, 0])  # row 0: the count
    nfev, t_ok = 0, t
    if n_steps == 0:  # the first call: the events at the start, from its evaluation in Bf
        for e in range(n_ev):
            g[e] = _value(events, e, t, t_start, Bf)
    while True:
        if n_found + n_ev >= found.shape[0]:
            return gm.OK, -2, t, h_abs, steps, n_steps, nfev, t_ok, t
        status, t_new, h_abs, n, t_ok, t_bad = step(
            ev, P, codes, drv, Bf, Bend, t, t_bound, h_abs, max_step, rtol, atol, budget - nfev,
            y, f, K, F, y_new,
        )  # fmt: skip
        nfev += n
        if status == TOO_SMALL_STEP:
            return gm.OK, -1, t, h_abs, steps, n_steps, nfev, t_ok, t
        if status != gm.OK:
            return status, -2, t, h_abs, steps, n_steps, nfev, t_ok, t_bad
        if n_steps == steps.shape[0]:  # room for twice as many
            grown = np.empty((2 * n_steps, STEP_SIZE))
            for r in range(n_steps):
                for c in range(STEP_SIZE):
                    grown[r, c] = steps[r, c]
            steps = grown
        row = steps[n_steps]
        row[_T_OLD], row[_H], row[_END] = t, t_new - t, t_new
        for i in range(N):
            row[_Y_OLD + i] = y[i]
            for k in range(N_DENSE):
                row[_F + k * N + i] = F[k, i]
        n_steps += 1
        t_prev, t = t, t_new
        for i in range(N):
            y[i], f[i] = y_new[i], K[N_STAGES, i]
        result = 0 if t - t_bound >= 0 else -2
        n_active = 0
        for e in range(n_ev):
            v = _value(events, e, t, t_start, Bend)
            if _active(g[e], v, events[e, _DIRECTION]):
                active[n_active] = e
                n_active += 1
            g[e] = v
        for a in range(n_active):  # each root, on this step's dense output
            outcome, x = brent_begin(search, t_prev, t, 4 * _EPS, 4 * _EPS, MAXITER)
            while outcome == CONTINUE:
                _interpolate(row, x, ytmp)  # one evaluation there, as the Python run's
                status = derivative(ev, P, codes, drv, Bf, x, ytmp, dtmp)  # instant() makes
                if status != gm.OK:
                    return status, -2, t, h_abs, steps, n_steps, nfev, t_ok, x
                outcome, x = brent_next(search, _value(events, active[a], x, t_start, Bf))
            if outcome != FOUND:
                return ROOT_STATUS + outcome, -2, t, h_abs, steps, n_steps, nfev, t_ok, x
            roots[a] = x
        n_keep, stop = n_active, False
        for a in range(n_active):
            stop = stop or events[active[a], _TERMINAL] != 0.0
        if stop:  # in time order (a stable sort), up to the first terminal one
            for a in range(1, n_active):
                e, r, b = active[a], roots[a], a
                while b > 0 and roots[b - 1] > r:
                    active[b], roots[b] = active[b - 1], roots[b - 1]
                    b -= 1
                active[b], roots[b] = e, r
            n_keep = 1
            while events[active[n_keep - 1], _TERMINAL] == 0.0:
                n_keep += 1
        for a in range(n_keep):
            n_found += 1
            out = found[n_found]
            out[0], out[1] = active[a], roots[a]
            _interpolate(row, roots[a], ytmp)
            for i in range(N):
                out[2 + i] = ytmp[i]
        found[0, 0] = n_found
        if stop:
            t = roots[n_keep - 1]
            if n_steps > 1 and steps[n_steps - 2, _END] == t:  # at the step's start
                n_steps -= 1
            else:
                row[_END] = t
            return gm.OK, 1, t, h_abs, steps, n_steps, nfev, t_ok, t
        if result == 0:
            return gm.OK, 0, t, h_abs, steps, n_steps, nfev, t_ok, t


def solve(model, t0, t_bound, y0, rtol, atol, max_step, events=None, budget=None):
    """Integrate the augmented state from (t0, y0) to t_bound (> t0) with the compiled
    right-hand side ``model = (P, codes, drv)``, locating ``events`` (rows of
    EVENT_SIZE, None: none; clamped at t0) on each step's dense output
    (:func:`advance`).  ``budget``: the most evaluations (None: no limit).

    Returns the :class:`Solution` and the time of the latest evaluation.

    Raises:
        EvaluationError: an evaluation failed (the caller makes the error of its status),
            also one while an event is located.
        ValueError, RuntimeError: an event's root search failed, as scipy's brentq.
    """
    P, codes, drv = model
    if not t_bound > t0:
        raise ValueError(f"t_bound = {t_bound!r} must be after t0 = {t0!r}")
    budget = np.iinfo(np.int64).max if budget is None else int(budget)
    y = np.array(y0, dtype=float)
    f = np.empty(N)
    Bf, Bend = np.empty(INSTANT.size), np.empty(INSTANT.size)
    ev = evaluation_address()
    status, h_abs, nfev, t_ok, t_bad = start(
        ev, P, codes, drv, Bf, Bend, t0, t_bound, y, f, max_step, rtol, atol, budget
    )
    if status != gm.OK:
        raise EvaluationError(status, t_bad, Bf, t_ok, nfev)
    events = np.zeros((0, EVENT_SIZE)) if events is None else np.asarray(events, dtype=float)
    events = np.ascontiguousarray(events.reshape(-1, EVENT_SIZE))
    g = np.empty(len(events))  # the events' values, from the start on (advance)
    steps, n = np.empty((16, STEP_SIZE)), 0
    found = np.zeros((1 + 4 * max(len(events), 1), FOUND_SIZE))  # row 0: the count
    t, result = t0, -2
    while result == -2:
        status, result, t, h_abs, steps, n, k, t_ok, t_bad = advance(
            ev, P, codes, drv, Bf, Bend, t, t_bound, h_abs, max_step, rtol, atol,
            budget - nfev, y, f, events, t0, g, steps, n, found,
        )  # fmt: skip
        nfev += k
        if status >= ROOT_STATUS:
            raise failure(status - ROOT_STATUS, t_bad, MAXITER)
        if status != gm.OK:
            raise EvaluationError(status, t_bad, Bf, t_ok, nfev)
        if result == -2:  # more room for the located events
            found = np.concatenate([found, np.zeros_like(found)])
    steps = steps[:n]
    ts = np.concatenate([[t0], steps[:, _END]])
    located = found[1 : 1 + int(found[0, 0])]
    which = located[:, 0].astype(np.int64)
    t_events = [located[which == e, 1] for e in range(len(events))]
    y_events = [located[which == e, 2:] for e in range(len(events))]
    message = {
        0: "The solver successfully reached the end of the interval.",
        1: "A termination event occurred.",
        -1: TOO_SMALL_MESSAGE,
    }[result]
    return Solution(ts, Dense(ts, steps), t_events, y_events, result, message, nfev), t_ok
