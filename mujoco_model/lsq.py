"""A bounded nonlinear least-squares solve: a line-by-line port of the one path of
``scipy.optimize.least_squares`` the pre-load uses (:func:`mujoco_model.preload.preload`)
— its Trust Region Reflective method (``method="trf"``, ``scipy/optimize/_lsq/trf.py``'s
``trf_bounds``, with the helpers of ``_lsq/common.py``; BSD licence) with bounds, the
exact trust-region solver on a dense Jacobian (one SVD a step), the linear loss, unit
``x_scale``, and the forward-difference Jacobian of ``scipy/optimize/_numdiff.py`` with
a relative step (``jac="2-point"``, ``diff_step``), evaluated as scipy's
``VectorFunction`` does (a point equal to the last one evaluated is not evaluated
again).

It exists because importing ``scipy.optimize`` costs ~21 MB of resident memory and
~0.15–0.4 s on every ``twofinger compare`` (it loads scipy's sparse, special, fft and
spatial packages), for one 2-variable solve.  The port keeps scipy's iteration: the
same points evaluated in the same order, the same numpy operations on arrays of the
same layouts, so the solution is scipy's own, bit for bit — with one substitution:
the SVD is numpy's (``numpy.linalg.svd``, LAPACK's ``gesdd`` as ``scipy.linalg.svd``
calls it), given scipy's memory layout.  tests/test_mujoco_model/test_lsq.py checks it
against the installed scipy: every evaluated point, the solution, the cost and the
status, bit for bit, on test problems and on every built-in scenario's pre-load.
"""

from __future__ import annotations

import dataclasses
from math import copysign

import numpy as np
from numpy.linalg import norm

EPS = np.finfo(float).eps
#: scipy's forward-difference step without ``diff_step`` (``_numdiff._eps_for_method``):
#: √eps, used where the relative step rounds to no step (x = 0).
_FD_STEP = EPS**0.5


@dataclasses.dataclass(frozen=True)
class Result:
    """What :func:`least_squares` found, as scipy's ``OptimizeResult`` names it: ``x``,
    ``cost`` (½‖f‖²), ``fun`` (f at x), ``jac``, ``grad``, ``optimality`` (the scaled
    gradient's ∞-norm), ``nfev``, ``njev`` and ``status`` (0 the evaluation limit, 1
    gtol, 2 ftol, 3 xtol, 4 ftol and xtol)."""

    x: np.ndarray
    cost: float
    fun: np.ndarray
    jac: np.ndarray
    grad: np.ndarray
    optimality: float
    nfev: int
    njev: int
    status: int


def least_squares(
    fun,
    x0,
    lb,
    ub=np.inf,
    *,
    diff_step: float,
    ftol: float = 1e-8,
    xtol: float = 1e-8,
    gtol: float = 1e-8,
    max_nfev: int | None = None,
) -> Result:
    """``scipy.optimize.least_squares(fun, x0, bounds=(lb, ub), diff_step=diff_step,
    ftol=ftol, xtol=xtol, gtol=gtol, max_nfev=max_nfev)`` with its other defaults (TRF,
    ``jac="2-point"``, linear loss, ``x_scale`` 1, ``tr_solver="exact"``): minimise
    ½‖fun(x)‖² subject to lb ≤ x ≤ ub, ``fun`` (n,) → (m,), m ≥ 1.

    Raises:
        ValueError: as scipy does for a non-1-D ``x0``, bounds of another shape, a
            lower bound not below its upper one, ``x0`` outside the bounds, a
            ``max_nfev`` ≤ 0, tolerances all below eps, or residuals not finite at
            ``x0``; and where scipy would take its unbounded path (no finite bound),
            which this port does not carry.
    """
    x0 = np.atleast_1d(x0).astype(float)
    if x0.ndim > 1:
        raise ValueError("`x0` must have at most 1 dimension.")
    lb, ub = (np.asarray(b, dtype=float) for b in (lb, ub))
    lb = np.resize(lb, x0.shape[0]) if lb.ndim == 0 else lb
    ub = np.resize(ub, x0.shape[0]) if ub.ndim == 0 else ub
    if lb.shape != x0.shape or ub.shape != x0.shape:
        raise ValueError("Inconsistent shapes between bounds and `x0`.")
    if np.any(lb >= ub):
        raise ValueError("Each lower bound must be strictly less than each upper bound.")
    if not _in_bounds(x0, lb, ub):
        raise ValueError("Initial guess is outside of provided bounds")
    if np.all(lb == -np.inf) and np.all(ub == np.inf):
        raise ValueError("no finite bound: scipy's unbounded TRF is not ported here")
    if max_nfev is not None and max_nfev <= 0:
        raise ValueError("`max_nfev` must be None or positive integer.")
    if ftol < EPS and xtol < EPS and gtol < EPS:
        raise ValueError(
            f"At least one of the tolerances must be higher than machine epsilon ({EPS:.2e})."
        )
    x_scale = np.resize(np.asarray(1.0), x0.shape)
    x0 = _make_strictly_feasible(x0, lb, ub)
    problem = _Function(fun, x0, diff_step, lb, ub)
    f0 = problem.fun(x0)
    J0 = problem.jac(x0)
    if f0.ndim != 1:
        raise ValueError(f"`fun` must return at most 1-d array_like. f0.shape: {f0.shape}")
    if not np.all(np.isfinite(f0)):
        raise ValueError("Residuals are not finite in the initial point.")
    return _trf_bounds(problem, x0, f0, J0, lb, ub, ftol, xtol, gtol, max_nfev, x_scale)


class _Function:
    """scipy's ``VectorFunction`` for a finite-difference Jacobian: f and J at the last
    point asked for, f evaluated at a new point only, J by :func:`_jacobian` at it."""

    def __init__(self, fun, x0, rel_step, lb, ub):
        self._fun, self._rel_step, self._lb, self._ub = fun, rel_step, lb, ub
        self.x = x0.astype(float)
        self.f = self._call(self.x.copy())
        self.J = _jacobian(self._call, self.x, self.f, rel_step, lb, ub)
        self._f_updated = self._J_updated = True

    def _call(self, x):
        return np.atleast_1d(self._fun(x))

    def _update_x(self, x):
        if not np.array_equal(x, self.x):
            self.x = np.atleast_1d(np.asarray(x)).astype(float)
            self._f_updated = self._J_updated = False

    def fun(self, x):
        self._update_x(x)
        if not self._f_updated:
            self.f = self._call(self.x.copy())
            self._f_updated = True
        return self.f.copy()

    def jac(self, x):
        self._update_x(x)
        if not self._J_updated:
            if not self._f_updated:
                self.f = self._call(self.x.copy())
                self._f_updated = True
            self.J = _jacobian(
                self._call, self.x.copy(), self.f, self._rel_step, self._lb, self._ub
            )
            self._J_updated = True
        return self.J.astype(self.J.dtype)


def _jacobian(fun, x0, f0, rel_step, lb, ub):
    """``scipy.optimize._numdiff.approx_derivative(fun, x0, method="2-point",
    rel_step=rel_step, f0=f0, bounds=(lb, ub))``: forward differences with steps
    ``rel_step`` |x| (√eps max(1, |x|) where that is no step), turned back where a step
    would leave the bounds, shortened to fit where neither way fits."""
    x0 = np.atleast_1d(np.asarray(x0)).astype(float)
    f0 = np.atleast_1d(f0)
    if np.any((x0 < lb) | (x0 > ub)):
        raise ValueError("`x0` violates bound constraints.")
    # _compute_absolute_step
    sign_x0 = (x0 >= 0).astype(float) * 2 - 1
    h = rel_step * sign_x0 * np.abs(x0)
    dx = (x0 + h) - x0
    h = np.where(dx == 0, _FD_STEP * sign_x0 * np.maximum(1.0, np.abs(x0)), h)
    # _adjust_scheme_to_bounds(x0, h, 1, "1-sided", lb, ub)
    if not np.all((lb == -np.inf) & (ub == np.inf)):
        h_total = h * 1
        h_adjusted = h.copy()
        lower_dist = x0 - lb
        upper_dist = ub - x0
        x = x0 + h_total
        violated = (x < lb) | (x > ub)
        fitting = np.abs(h_total) <= np.maximum(lower_dist, upper_dist)
        h_adjusted[violated & fitting] *= -1
        forward = (upper_dist >= lower_dist) & ~fitting
        h_adjusted[forward] = upper_dist[forward] / 1
        backward = (upper_dist < lower_dist) & ~fitting
        h_adjusted[backward] = -lower_dist[backward] / 1
        h = h_adjusted
    # _dense_difference(..., "2-point"): one column a coordinate, in order
    m, n = f0.size, x0.size
    J_transposed = np.empty((n, m))
    for i in range(n):
        x1 = np.copy(x0)
        x1[i] = x0[i] + h[i]
        f1 = fun(x1.astype(x0.dtype))
        J_transposed[i] = (f1 - f0) / ((x0[i] + h[i]) - x0[i])
    if m == 1:
        J_transposed = np.ravel(J_transposed)
    return np.atleast_2d(J_transposed.T)


def _svd(a):
    """``scipy.linalg.svd(a, full_matrices=False)`` by numpy (LAPACK's gesdd both), its
    factors in scipy's (Fortran) memory layout, which the products after it see."""
    u, s, vt = np.linalg.svd(a, full_matrices=False)
    return np.asfortranarray(u), s, np.asfortranarray(vt)


def _trf_bounds(problem, x0, f0, J0, lb, ub, ftol, xtol, gtol, max_nfev, x_scale) -> Result:
    """scipy's ``trf_bounds`` (linear loss, ``tr_solver="exact"``, no callback)."""
    x = x0.copy()
    f = f0
    f_true = f.copy()
    nfev = 1
    J = J0
    njev = 1
    m, n = J.shape
    cost = 0.5 * np.dot(f, f)
    g = J.T.dot(f)
    scale, scale_inv = x_scale, 1 / x_scale
    v, dv = _cl_scaling_vector(x, g, lb, ub)
    v[dv != 0] *= scale_inv[dv != 0]
    Delta = norm(x0 * scale_inv / v**0.5)
    if Delta == 0:
        Delta = 1.0
    g_norm = norm(g * v, ord=np.inf)
    f_augmented = np.zeros(m + n)
    J_augmented = np.empty((m + n, n))
    if max_nfev is None:
        max_nfev = x0.size * 100
    alpha = 0.0  # the Levenberg-Marquardt parameter
    termination_status = None
    while True:
        v, dv = _cl_scaling_vector(x, g, lb, ub)
        g_norm = norm(g * v, ord=np.inf)
        if g_norm < gtol:
            termination_status = 1
        if termination_status is not None or nfev == max_nfev:
            break
        v[dv != 0] *= scale_inv[dv != 0]
        d = v**0.5 * scale
        diag_h = g * dv * scale
        g_h = d * g
        f_augmented[:m] = f
        J_augmented[:m] = J * d
        J_h = J_augmented[:m]  # a view
        J_augmented[m:] = np.diag(diag_h**0.5)
        U, s, V = _svd(J_augmented)
        V = V.T
        uf = U.T.dot(f_augmented)
        theta = max(0.995, 1 - g_norm)  # the step back from the bounds
        actual_reduction = -1
        while actual_reduction <= 0 and nfev < max_nfev:
            p_h, alpha, _ = _solve_lsq_trust_region(n, m, uf, s, V, Delta, initial_alpha=alpha)
            p = d * p_h
            step, step_h, predicted_reduction = _select_step(
                x, J_h, diag_h, g_h, p, p_h, d, Delta, lb, ub, theta
            )
            x_new = _make_strictly_feasible(x + step, lb, ub, rstep=0)
            f_new = problem.fun(x_new)
            nfev += 1
            step_h_norm = norm(step_h)
            if not np.all(np.isfinite(f_new)):
                Delta = 0.25 * step_h_norm
                continue
            cost_new = 0.5 * np.dot(f_new, f_new)
            actual_reduction = cost - cost_new
            Delta_new, ratio = _update_tr_radius(
                Delta,
                actual_reduction,
                predicted_reduction,
                step_h_norm,
                step_h_norm > 0.95 * Delta,
            )
            step_norm = norm(step)
            termination_status = _check_termination(
                actual_reduction, cost, step_norm, norm(x), ratio, ftol, xtol
            )
            if termination_status is not None:
                break
            alpha *= Delta / Delta_new
            Delta = Delta_new
        if actual_reduction > 0:
            x = x_new
            f = f_new
            f_true = f.copy()
            cost = cost_new
            J = problem.jac(x)
            njev += 1
            g = J.T.dot(f)
    if termination_status is None:
        termination_status = 0
    return Result(x, cost, f_true, J, g, g_norm, nfev, njev, termination_status)


# ------------------------------------------------------------ scipy's _lsq/common.py
def _in_bounds(x, lb, ub):
    return np.all((x >= lb) & (x <= ub))


def _find_active_constraints(x, lb, ub, rtol=1e-10):
    active = np.zeros_like(x, dtype=int)
    if rtol == 0:
        active[x <= lb] = -1
        active[x >= ub] = 1
        return active
    lower_dist = x - lb
    upper_dist = ub - x
    lower_threshold = rtol * np.maximum(1, np.abs(lb))
    upper_threshold = rtol * np.maximum(1, np.abs(ub))
    lower_active = np.isfinite(lb) & (lower_dist <= np.minimum(upper_dist, lower_threshold))
    active[lower_active] = -1
    upper_active = np.isfinite(ub) & (upper_dist <= np.minimum(lower_dist, upper_threshold))
    active[upper_active] = 1
    return active


def _make_strictly_feasible(x, lb, ub, rstep=1e-10):
    x_new = x.copy()
    active = _find_active_constraints(x, lb, ub, rstep)
    lower_mask = np.equal(active, -1)
    upper_mask = np.equal(active, 1)
    if rstep == 0:
        x_new[lower_mask] = np.nextafter(lb[lower_mask], ub[lower_mask])
        x_new[upper_mask] = np.nextafter(ub[upper_mask], lb[upper_mask])
    else:
        x_new[lower_mask] = lb[lower_mask] + rstep * np.maximum(1, np.abs(lb[lower_mask]))
        x_new[upper_mask] = ub[upper_mask] - rstep * np.maximum(1, np.abs(ub[upper_mask]))
    tight_bounds = (x_new < lb) | (x_new > ub)
    x_new[tight_bounds] = 0.5 * (lb[tight_bounds] + ub[tight_bounds])
    return x_new


def _cl_scaling_vector(x, g, lb, ub):
    v = np.ones_like(x)
    dv = np.zeros_like(x)
    mask = (g < 0) & np.isfinite(ub)
    v[mask] = ub[mask] - x[mask]
    dv[mask] = -1
    mask = (g > 0) & np.isfinite(lb)
    v[mask] = x[mask] - lb[mask]
    dv[mask] = 1
    return v, dv


def _solve_lsq_trust_region(n, m, uf, s, V, Delta, initial_alpha=None, rtol=0.01, max_iter=10):
    def phi_and_derivative(alpha, suf, s, Delta):
        denom = s**2 + alpha
        p_norm = norm(suf / denom)
        phi = p_norm - Delta
        phi_prime = -np.sum(suf**2 / denom**3) / p_norm
        return phi, phi_prime

    suf = s * uf
    if m >= n:
        threshold = EPS * m * s[0]
        full_rank = s[-1] > threshold
    else:
        full_rank = False
    if full_rank:
        p = -V.dot(uf / s)
        if norm(p) <= Delta:
            return p, 0.0, 0
    alpha_upper = norm(suf) / Delta
    if full_rank:
        phi, phi_prime = phi_and_derivative(0.0, suf, s, Delta)
        alpha_lower = -phi / phi_prime
    else:
        alpha_lower = 0.0
    if initial_alpha is None or (not full_rank and initial_alpha == 0):
        alpha = max(0.001 * alpha_upper, (alpha_lower * alpha_upper) ** 0.5)
    else:
        alpha = initial_alpha
    for it in range(max_iter):  # noqa: B007 (scipy returns the count)
        if alpha < alpha_lower or alpha > alpha_upper:
            alpha = max(0.001 * alpha_upper, (alpha_lower * alpha_upper) ** 0.5)
        phi, phi_prime = phi_and_derivative(alpha, suf, s, Delta)
        if phi < 0:
            alpha_upper = alpha
        ratio = phi / phi_prime
        alpha_lower = max(alpha_lower, alpha - ratio)
        alpha -= (phi + Delta) * ratio / Delta
        if np.abs(phi) < rtol * Delta:
            break
    p = -V.dot(suf / (s**2 + alpha))
    p *= Delta / norm(p)
    return p, alpha, it + 1


def _update_tr_radius(Delta, actual_reduction, predicted_reduction, step_norm, bound_hit):
    if predicted_reduction > 0:
        ratio = actual_reduction / predicted_reduction
    elif predicted_reduction == actual_reduction == 0:
        ratio = 1
    else:
        ratio = 0
    if ratio < 0.25:
        Delta = 0.25 * step_norm
    elif ratio > 0.75 and bound_hit:
        Delta *= 2.0
    return Delta, ratio


def _build_quadratic_1d(J, g, s, diag=None, s0=None):
    v = J.dot(s)
    a = np.dot(v, v)
    if diag is not None:
        a += np.dot(s * diag, s)
    a *= 0.5
    b = np.dot(g, s)
    if s0 is not None:
        u = J.dot(s0)
        b += np.dot(u, v)
        c = 0.5 * np.dot(u, u) + np.dot(g, s0)
        if diag is not None:
            b += np.dot(s0 * diag, s)
            c += 0.5 * np.dot(s0 * diag, s0)
        return a, b, c
    return a, b


def _minimize_quadratic_1d(a, b, lb, ub, c=0):
    t = [lb, ub]
    if a != 0:
        extremum = -0.5 * b / a
        if lb < extremum < ub:
            t.append(extremum)
    t = np.asarray(t)
    y = t * (a * t + b) + c
    min_index = np.argmin(y)
    return t[min_index], y[min_index]


def _evaluate_quadratic(J, g, s, diag=None):
    Js = J.dot(s)  # s is 1-D here
    q = np.dot(Js, Js)
    if diag is not None:
        q += np.dot(s * diag, s)
    return 0.5 * q + np.dot(s, g)


def _step_size_to_bound(x, s, lb, ub):
    non_zero = np.nonzero(s)
    s_non_zero = s[non_zero]
    steps = np.empty_like(x)
    steps.fill(np.inf)
    with np.errstate(over="ignore"):
        steps[non_zero] = np.maximum(
            (lb - x)[non_zero] / s_non_zero, (ub - x)[non_zero] / s_non_zero
        )
    min_step = np.min(steps)
    return min_step, np.equal(steps, min_step) * np.sign(s).astype(int)


def _intersect_trust_region(x, s, Delta):
    a = np.dot(s, s)
    if a == 0:
        raise ValueError("`s` is zero.")
    b = np.dot(x, s)
    c = np.dot(x, x) - Delta**2
    if c > 0:
        raise ValueError("`x` is not within the trust region.")
    d = np.sqrt(b * b - a * c)
    q = -(b + copysign(d, b))
    t1 = q / a
    t2 = c / q
    return (t1, t2) if t1 < t2 else (t2, t1)


def _select_step(x, J_h, diag_h, g_h, p, p_h, d, Delta, lb, ub, theta):
    """scipy's ``select_step``: the trust-region step, its reflection off the bound it
    hits, or the scaled anti-gradient, whichever lowers the quadratic model most."""
    if _in_bounds(x + p, lb, ub):
        p_value = _evaluate_quadratic(J_h, g_h, p_h, diag=diag_h)
        return p, p_h, -p_value
    p_stride, hits = _step_size_to_bound(x, p, lb, ub)
    r_h = np.copy(p_h)
    r_h[hits.astype(bool)] *= -1
    r = d * r_h
    p *= p_stride
    p_h *= p_stride
    x_on_bound = x + p
    _, to_tr = _intersect_trust_region(p_h, r_h, Delta)
    to_bound, _ = _step_size_to_bound(x_on_bound, r, lb, ub)
    r_stride = min(to_bound, to_tr)
    if r_stride > 0:
        r_stride_l = (1 - theta) * p_stride / r_stride
        r_stride_u = theta * to_bound if r_stride == to_bound else to_tr
    else:
        r_stride_l = 0
        r_stride_u = -1
    if r_stride_l <= r_stride_u:
        a, b, c = _build_quadratic_1d(J_h, g_h, r_h, s0=p_h, diag=diag_h)
        r_stride, r_value = _minimize_quadratic_1d(a, b, r_stride_l, r_stride_u, c=c)
        r_h *= r_stride
        r_h += p_h
        r = r_h * d
    else:
        r_value = np.inf
    p *= theta
    p_h *= theta
    p_value = _evaluate_quadratic(J_h, g_h, p_h, diag=diag_h)
    ag_h = -g_h
    ag = d * ag_h
    to_tr = Delta / norm(ag_h)
    to_bound, _ = _step_size_to_bound(x, ag, lb, ub)
    ag_stride = theta * to_bound if to_bound < to_tr else to_tr
    a, b = _build_quadratic_1d(J_h, g_h, ag_h, diag=diag_h)
    ag_stride, ag_value = _minimize_quadratic_1d(a, b, 0, ag_stride)
    ag_h *= ag_stride
    ag *= ag_stride
    if p_value < r_value and p_value < ag_value:
        return p, p_h, -p_value
    if r_value < p_value and r_value < ag_value:
        return r, r_h, -r_value
    return ag, ag_h, -ag_value


def _check_termination(dF, F, dx_norm, x_norm, ratio, ftol, xtol):
    ftol_satisfied = dF < ftol * F and ratio > 0.25
    xtol_satisfied = dx_norm < xtol * (xtol + x_norm)
    if ftol_satisfied and xtol_satisfied:
        return 4
    if ftol_satisfied:
        return 2
    if xtol_satisfied:
        return 3
    return None
