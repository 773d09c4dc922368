"""Trajectory matching: the weights under which the planner's plans reproduce the demonstrations.

A demonstration x ``(N, 15)`` is modelled as x = x*(v, b) + o_s + e: the plan of the cost vᵀΦ between
boundary waypoints b (the ``n_boundary`` first and last ones), a constant body-joint offset o_s per
subject (the bias a retargeting calibration leaves), and white error e ~ N(0, S), S diagonal per body
joint. The weights minimise

    J(v) = Σ_d min_{b_d, o_s} ‖x_d − o_s − x*(v, b_d)‖²_{S⁻¹} + Σ_s ‖o_s‖² / σ_o²

PI-IRL's first-order test needs demonstrations stationary to ~0.01° (see the acceptance experiment);
retargeting leaves ~1° of white error and, worse, boundary waypoints whose noise fixes the boundary
velocity wrong by ~100°/s, which moves a plan by 10–30°. Matching fits b and o instead.

The lower level is one Newton step on the features' quadratic models (``quadratic_model``) at a
smooth fit x₀ of each demonstration (its minimum-joint-acceleration plan with fitted boundary), so
x*(v, b) is linear in b and J, its minimisers b, o and its gradient in v are closed-form (the gradient
by the envelope theorem over b and o). The pelvis is frozen at its mean over the demonstration: the
planner holds it, and its retargeting jitter would otherwise enter the wrist features.
"""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np
from scipy.linalg import LinAlgError, cho_solve_banded, cholesky_banded
from scipy.optimize import minimize

from pipeline.errors import InputError
from pipeline.features.context import Context
from pipeline.human.joints import BODY_JOINTS
from pipeline.ioc.quadratic_model import BAND_WAYPOINTS, NB, joint_acceleration_model, quadratic_model

BW = (BAND_WAYPOINTS + 1) * NB - 1  # sub-diagonals of a waypoint-major model Hessian


@dataclass(frozen=True)
class MatchingDemo:
    """One demonstration's quadratic models over the features k: g (K, 9N), the free-free band of H
    (K, BW+1, n_free) in LAPACK lower storage, the free-boundary block (K, n_free, n_b), the data
    y = x − x₀ (9N,) and its subject's index."""

    g: np.ndarray
    band: np.ndarray
    coupling: np.ndarray
    y: np.ndarray
    subject: int


@dataclass(frozen=True)
class MatchingRun:
    """The L-BFGS search from one start: where it ended (weights on the simplex), J there, J per
    iteration, and the norm of the gradient in log v at the end."""

    start: str
    weights: np.ndarray
    loss: float
    history: np.ndarray
    grad_norm: float
    converged: bool


def freeze_pelvis(q: np.ndarray) -> np.ndarray:
    """q ``(N, 15)`` with the pelvis (joints 0–5) at its mean over the trajectory."""
    out = np.array(q, dtype=np.float64, copy=True)
    out[:, :6] = out[:, :6].mean(axis=0)
    return out


def noise_std(trajectories: list[np.ndarray]) -> np.ndarray:
    """Per body joint std of white error in trajectories ``(N, 15)``, from their third differences
    (var D₃e = 20 σ², robust median estimate; a reach's own third differences are far smaller)."""
    d3 = np.concatenate([np.diff(np.asarray(x)[:, BODY_JOINTS], 3, axis=0) for x in trajectories])
    mad = np.median(np.abs(d3 - np.median(d3, axis=0)), axis=0)
    return 1.4826 * mad / np.sqrt(20.0)


def _indices(n_waypoints: int, n_boundary: int) -> tuple[np.ndarray, np.ndarray]:
    n = n_waypoints * NB
    boundary = np.r_[np.arange(n_boundary * NB), np.arange((n_waypoints - n_boundary) * NB, n)]
    return boundary, np.arange(n_boundary * NB, (n_waypoints - n_boundary) * NB)


def _to_band(h: np.ndarray) -> np.ndarray:
    nf = h.shape[-1]
    out = np.zeros(h.shape[:-2] + (BW + 1, nf))
    for u in range(BW + 1):
        out[..., u, : nf - u] = np.diagonal(h, offset=-u, axis1=-2, axis2=-1)
    return out


def _band_matvec(band: np.ndarray, x: np.ndarray) -> np.ndarray:
    nf = band.shape[-1]
    y = band[..., 0, :] * x
    for u in range(1, BW + 1):
        y[..., u:] += band[..., u, : nf - u] * x[: nf - u]
        y[..., : nf - u] += band[..., u, : nf - u] * x[u:]
    return y


def _cholesky(band: np.ndarray) -> np.ndarray:
    """The banded Cholesky factor of H + εI, ε the smallest of 1e-12 … 1e-6 of H's largest diagonal
    entry that makes it positive definite: the jerk terms' curvature spans ~16 decades, and the rounding
    of the PSD-projected task blocks can leave a sum of PSD terms a little indefinite."""
    diagonal = band[0]
    band = band.copy()
    for ridge in (1e-12, 1e-10, 1e-8, 1e-6):
        band[0] = diagonal + ridge * diagonal.max()
        try:
            return cholesky_banded(band, lower=True)
        except LinAlgError:
            continue
    raise LinAlgError("matching: a plan's Hessian is not positive definite even with a 1e-6 relative ridge")


class _Plan:
    """x*(v, ·) − x₀ for one demonstration: δ_f = c + A δ_b, and the data fit of δ_b."""

    def __init__(self, band: np.ndarray, coupling: np.ndarray, g: np.ndarray, boundary: np.ndarray,
                 free: np.ndarray, s_b: np.ndarray, s_f: np.ndarray):
        self.factor = (_cholesky(band), True)
        self.c = -cho_solve_banded(self.factor, g[free])
        self.a = -cho_solve_banded(self.factor, coupling)
        self.boundary, self.free, self.s_b, self.s_f = boundary, free, s_b, s_f
        self.normal = np.diag(1 / s_b) + self.a.T @ (self.a / s_f[:, None])

    def delta(self, y: np.ndarray, with_c: bool = True) -> np.ndarray:
        """The plan's δ whose boundary best fits data y ``(n,)`` or ``(n, m)`` column by column (with
        ``with_c`` False: the linear part only)."""
        y2 = y.reshape(len(y), -1)
        c = self.c[:, None] if with_c else 0.0
        db = np.linalg.solve(self.normal, y2[self.boundary] / self.s_b[:, None]
                             + self.a.T @ ((y2[self.free] - c) / self.s_f[:, None]))
        out = np.empty_like(y2)
        out[self.boundary] = db
        out[self.free] = c + self.a @ db
        return out.reshape(y.shape)


def build_demo(q: np.ndarray, ctx: Context, dt: float, features: np.ndarray, scale: np.ndarray, subject: int,
               noise_var: np.ndarray, n_boundary: int = 2, kink_step: float | None = 0.01) -> MatchingDemo:
    """The quadratic models of ``features`` (indices into FEATURE_NAMES), divided by ``scale`` (the
    normaliser: v is in normalised units), at the smooth fit of demonstration q ``(N, 15)``; the kinked
    features' from differences ``kink_step`` radians wide (``quadratic_model``)."""
    q = freeze_pelvis(q)
    n = q.shape[0]
    if n < 2 * n_boundary + 4:
        raise InputError(f"a demonstration of {n} waypoints is too short for {n_boundary} boundary waypoints a side")
    boundary, free = _indices(n, n_boundary)
    s = np.tile(noise_var, n)
    g_acc, h_acc = joint_acceleration_model(q, dt)
    fit = _Plan(_to_band(h_acc[np.ix_(free, free)]), h_acc[np.ix_(free, boundary)], g_acc, boundary, free,
                s[boundary], s[free]).delta(np.zeros(n * NB))
    x0 = q.copy()
    x0[:, BODY_JOINTS] += fit.reshape(n, NB)
    g, h = quadratic_model(x0, ctx, dt, kink_step=kink_step)
    g, h = g[features] / scale[:, None], h[features] / scale[:, None, None]
    return MatchingDemo(g=g, band=_to_band(h[:, free][:, :, free]), coupling=np.ascontiguousarray(h[:, free][:, :, boundary]),
                        y=(q - x0)[:, BODY_JOINTS].ravel(), subject=subject)


def matching_loss(v: np.ndarray, demos: list[MatchingDemo], noise_var: np.ndarray, n_subjects: int,
                  offset_std: float = np.deg2rad(5.0), n_boundary: int = 2,
                  offsets: np.ndarray | None = None) -> tuple[float, np.ndarray, np.ndarray]:
    """J(v), dJ/dv and the fitted offsets o ``(n_subjects, 9)`` (with ``offsets`` given, J at those: the
    fit of new reaches of the same subjects; the gradient then ignores their dependence on v)."""
    n = len(demos[0].y)
    n_waypoints = n // NB
    boundary, free = _indices(n_waypoints, n_boundary)
    s = np.tile(noise_var, n_waypoints)
    e = np.tile(np.eye(NB), (n_waypoints, 1))
    plans = [_Plan(np.tensordot(v, d.band, 1), np.tensordot(v, d.coupling, 1), v @ d.g, boundary, free,
                   s[boundary], s[free]) for d in demos]
    if offsets is None:
        # o enters the residual r = (y − E o) − δ(y − E o) linearly; its normal equations sum over demos.
        normal = np.tile(np.eye(NB) / offset_std**2, (n_subjects, 1, 1))
        rhs = np.zeros((n_subjects, NB))
        for d, p in zip(demos, plans):
            r0 = d.y - p.delta(d.y)
            dr = p.delta(e, with_c=False) - e
            normal[d.subject] += dr.T @ (dr / s[:, None])
            rhs[d.subject] -= dr.T @ (r0 / s)
        offsets = np.linalg.solve(normal, rhs[..., None])[..., 0]
    loss = float(np.sum(offsets**2) / offset_std**2)
    grad = np.zeros(len(v))
    for d, p in zip(demos, plans):
        y = d.y - e @ offsets[d.subject]
        delta = p.delta(y)
        r = y - delta
        loss += float(r @ (r / s))
        a = cho_solve_banded(p.factor, r[free] / s[free])
        grad += 2 * ((_band_matvec(d.band, delta[free]) + d.coupling @ delta[boundary]) @ a + d.g[:, free] @ a)
    return loss, grad, offsets


def _search(demos: list[MatchingDemo], noise_var: np.ndarray, n_subjects: int, offset_std: float, max_iter: int,
            name: str, v0: np.ndarray) -> MatchingRun:
    history: list[float] = []

    def objective(theta):
        # A long L-BFGS step can underflow every weight that carries curvature to exactly 0; floored, the
        # plan is merely absurd, J huge, and the line search steps back.
        v = np.maximum(np.exp(theta - theta.max()), 1e-300)
        try:
            with np.errstate(over="ignore", invalid="ignore"):
                loss, grad, _ = matching_loss(v, demos, noise_var, n_subjects, offset_std)
        except LinAlgError:
            loss = np.inf
        if not np.isfinite(loss):
            return 1e300, np.zeros_like(theta)
        return loss, grad * v

    res = minimize(objective, np.log(v0 / v0.sum()), jac=True, method="L-BFGS-B", options={"maxiter": max_iter},
                   callback=lambda intermediate_result: history.append(float(intermediate_result.fun)))
    w = np.exp(res.x - res.x.max())
    return MatchingRun(start=name, weights=w / w.sum(), loss=float(res.fun), history=np.asarray(history),
                       grad_norm=float(np.linalg.norm(res.jac)), converged=bool(res.success))


_WORKER: dict = {}


def _init_worker(*args) -> None:
    _WORKER["args"] = args


def _search_in_worker(name: str, v0: np.ndarray) -> MatchingRun:
    return _search(*_WORKER["args"], name, v0)


def fit_matching(demos: list[MatchingDemo], noise_var: np.ndarray, n_subjects: int,
                 starts: dict[str, np.ndarray], max_iter: int = 150, offset_std: float = np.deg2rad(5.0),
                 workers: int = 1, progress=None) -> list[MatchingRun]:
    """Minimise J over the simplex (J is scale-free) by L-BFGS on log v from each start, the starts in
    ``workers`` processes. J has several local minima of nearly the same value (the data fix the joint-
    against wrist-smoothness ratio only loosely): the caller chooses among the runs."""
    if not demos:
        raise InputError("trajectory matching needs at least one demonstration")
    for name, v0 in starts.items():
        v0 = np.asarray(v0, dtype=float)
        if v0.shape != demos[0].g.shape[:1] or np.any(v0 <= 0):
            raise InputError(f"matching start {name!r}: expected {demos[0].g.shape[0]} positive weights")
    args = (demos, noise_var, n_subjects, offset_std, max_iter)
    runs = []
    if workers > 1 and len(starts) > 1:
        with ProcessPoolExecutor(max_workers=min(workers, len(starts)), initializer=_init_worker, initargs=args) as pool:
            futures = [pool.submit(_search_in_worker, name, np.asarray(v0, dtype=float)) for name, v0 in starts.items()]
            for future in futures:
                runs.append(future.result())
                if progress:
                    progress(runs[-1])
    else:
        for name, v0 in starts.items():
            runs.append(_search(*args, name, np.asarray(v0, dtype=float)))
            if progress:
                progress(runs[-1])
    return runs
