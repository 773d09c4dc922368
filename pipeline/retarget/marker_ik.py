"""Weighted least-squares inverse kinematics over every frame of a take, in one compiled loop.

Per frame, OpenSim's formulation: minimise over q

    E(q) = Σ_m w_m ‖x_m(q) − x̂_m‖² + ‖q − q_ref‖²_W

with x_m(q) = p_f(q) + R_f(q) c_m the model marker (``pipeline.retarget.frames``), x̂_m the measured one
(w_m = 0 when it is missing), and a small posture prior W towards q_ref, the warm start (the previous
frame's solution, or the initial guess on a restart). The prior fixes what the markers leave free (shoulder
rotation with the elbow straight) without biasing what they see.

Levenberg–Marquardt with analytic Jacobians; steps are projected onto the joint limits, and joints held at a
limit by the gradient are frozen for that step (a projected Newton active set). The pelvis translations and
yaw are not bounded (the room and the heading are not anatomy); yaw is wrapped to (−π, π] on output.
Frames run sequentially inside one numba kernel, so frame i warm-starts from frame i − 1; a take is split
into chunks solved in parallel threads.
"""

from __future__ import annotations

import math
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, replace

import numba
import numpy as np

from pipeline.human.body import Body
from pipeline.human.joints import JOINT_INDEX, LOWER, NQ, REST, UPPER
from pipeline.human.kinematics import _AXIS_INDEX, _AXIS_SIGN, _IS_PRISMATIC, joint_offsets
from pipeline.retarget.frames import chain_frames, frame_points, frame_poses
from pipeline.retarget.settings import IKParams

YAW = JOINT_INDEX["pelvis_yaw"]

#: bounds used by the solver: anatomical limits for the body joints, none for the pelvis pose's translation and yaw.
IK_LOWER = LOWER.copy()
IK_UPPER = UPPER.copy()
IK_LOWER[[0, 1, 2, YAW]] = -np.inf
IK_UPPER[[0, 1, 2, YAW]] = np.inf

PELVIS_FRAME = 5
THORAX_FRAME = 8


@dataclass(frozen=True)
class IKResult:
    q: np.ndarray  # (n, 15)
    rms: np.ndarray  # (n,) RMS marker residual over the markers seen (m); NaN when none is
    iterations: np.ndarray  # (n,)


@numba.njit(cache=True, nogil=True)
def _normal_equations(q, target, weight, frame, off, joint_off, axis_index, axis_sign, is_prismatic, Rs, ps, H, g, mom):
    """Fill H = Σ w JᵀJ and g = Σ w Jᵀr; return Σ w ‖r‖².

    Every Jacobian column is a_j × (x − o_j) (revolute) or a_j (prismatic), so the sums over markers need
    only the weighted moments of the markers downstream of each joint: S0 = Σw, S1 = Σwx, S2 = Σw xxᵀ,
    T1 = Σwr, T2 = Σw x×r (per frame, then summed from the hand down). With u = x − o_j, v = x − o_k,
    (a_j×u)·(a_k×v) = (a_j·a_k)(u·v) − (a_j·v)(a_k·u). The cost per joint pair no longer grows with the
    number of markers. Coordinates are taken from the pelvis origin to keep the moments small.
    """
    chain_frames(q, joint_off, axis_index, axis_sign, is_prismatic, Rs, ps)
    c0 = ps[PELVIS_FRAME, 0]
    c1 = ps[PELVIS_FRAME, 1]
    c2 = ps[PELVIS_FRAME, 2]
    mom[:] = 0.0
    cost = 0.0
    for m in range(frame.shape[0]):
        w = weight[m]
        if w == 0.0:
            continue
        f = frame[m]
        x0 = ps[f, 0] + Rs[f, 0, 0] * off[m, 0] + Rs[f, 0, 1] * off[m, 1] + Rs[f, 0, 2] * off[m, 2]
        x1 = ps[f, 1] + Rs[f, 1, 0] * off[m, 0] + Rs[f, 1, 1] * off[m, 1] + Rs[f, 1, 2] * off[m, 2]
        x2 = ps[f, 2] + Rs[f, 2, 0] * off[m, 0] + Rs[f, 2, 1] * off[m, 1] + Rs[f, 2, 2] * off[m, 2]
        r0 = x0 - target[m, 0]
        r1 = x1 - target[m, 1]
        r2 = x2 - target[m, 2]
        cost += w * (r0 * r0 + r1 * r1 + r2 * r2)
        x0 -= c0
        x1 -= c1
        x2 -= c2
        b = mom[f]
        b[0] += w
        b[1] += w * x0
        b[2] += w * x1
        b[3] += w * x2
        b[4] += w * x0 * x0
        b[5] += w * x0 * x1
        b[6] += w * x0 * x2
        b[7] += w * x1 * x1
        b[8] += w * x1 * x2
        b[9] += w * x2 * x2
        b[10] += w * r0
        b[11] += w * r1
        b[12] += w * r2
        b[13] += w * (x1 * r2 - x2 * r1)
        b[14] += w * (x2 * r0 - x0 * r2)
        b[15] += w * (x0 * r1 - x1 * r0)
    for f in range(NQ - 2, -1, -1):
        for t in range(16):
            mom[f, t] += mom[f + 1, t]
    for j in range(NQ):
        s = mom[j]
        kj = axis_index[j]
        a0 = axis_sign[j] * Rs[j, 0, kj]
        a1 = axis_sign[j] * Rs[j, 1, kj]
        a2 = axis_sign[j] * Rs[j, 2, kj]
        S0 = s[0]
        p0 = s[1]
        p1 = s[2]
        p2 = s[3]
        if is_prismatic[j]:
            g[j] = a0 * s[10] + a1 * s[11] + a2 * s[12]
            for k in range(j + 1):  # joints before a prismatic one are prismatic
                kk = axis_index[k]
                H[j, k] = S0 * axis_sign[k] * (a0 * Rs[k, 0, kk] + a1 * Rs[k, 1, kk] + a2 * Rs[k, 2, kk])
            continue
        o0 = ps[j, 0] - c0
        o1 = ps[j, 1] - c1
        o2 = ps[j, 2] - c2
        # g_j = a_j · (T2 − o_j × T1)
        g[j] = (
            a0 * (s[13] - (o1 * s[12] - o2 * s[11]))
            + a1 * (s[14] - (o2 * s[10] - o0 * s[12]))
            + a2 * (s[15] - (o0 * s[11] - o1 * s[10]))
        )
        trS2 = s[4] + s[7] + s[9]
        # S2 a_j, and a_j · S1
        sa0 = s[4] * a0 + s[5] * a1 + s[6] * a2
        sa1 = s[5] * a0 + s[7] * a1 + s[8] * a2
        sa2 = s[6] * a0 + s[8] * a1 + s[9] * a2
        ajS1 = a0 * p0 + a1 * p1 + a2 * p2
        # m_j = S1 − S0 o_j, for the prismatic columns: a_k · (a_j × m_j)
        m0 = p0 - S0 * o0
        m1 = p1 - S0 * o1
        m2 = p2 - S0 * o2
        n0 = a1 * m2 - a2 * m1
        n1 = a2 * m0 - a0 * m2
        n2 = a0 * m1 - a1 * m0
        for k in range(j + 1):
            kk = axis_index[k]
            b0 = axis_sign[k] * Rs[k, 0, kk]
            b1 = axis_sign[k] * Rs[k, 1, kk]
            b2 = axis_sign[k] * Rs[k, 2, kk]
            if is_prismatic[k]:
                H[j, k] = b0 * n0 + b1 * n1 + b2 * n2
                continue
            e0 = ps[k, 0] - c0
            e1 = ps[k, 1] - c1
            e2 = ps[k, 2] - c2
            ab = a0 * b0 + a1 * b1 + a2 * b2
            uv = trS2 - (p0 * (o0 + e0) + p1 * (o1 + e1) + p2 * (o2 + e2)) + S0 * (o0 * e0 + o1 * e1 + o2 * e2)
            a_e = a0 * e0 + a1 * e1 + a2 * e2
            b_o = b0 * o0 + b1 * o1 + b2 * o2
            bS1 = b0 * p0 + b1 * p1 + b2 * p2
            cross = (sa0 * b0 + sa1 * b1 + sa2 * b2) - a_e * bS1 - b_o * ajS1 + S0 * a_e * b_o
            H[j, k] = ab * uv - cross
    for j in range(NQ):
        for k in range(j):
            H[k, j] = H[j, k]
    return cost


@numba.njit(cache=True, nogil=True)
def _cholesky_solve(A, b, L, x):
    """Solve A x = b for symmetric positive definite A (15 × 15); False if A is not."""
    n = A.shape[0]
    for i in range(n):
        for j in range(i + 1):
            s = A[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            if i == j:
                if s <= 0.0:
                    return False
                L[i, i] = math.sqrt(s)
            else:
                L[i, j] = s / L[j, j]
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= L[i, k] * x[k]
        x[i] = s / L[i, i]
    for i in range(n - 1, -1, -1):
        s = x[i]
        for k in range(i + 1, n):
            s -= L[k, i] * x[k]
        x[i] = s / L[i, i]
    return True


@numba.njit(cache=True, nogil=True)
def _add_prior(q, q_ref, prior_w, H, g):
    """Add the posture prior ‖q − q_ref‖²_W to H and g; return its cost."""
    cost = 0.0
    for j in range(NQ):
        dq = q[j] - q_ref[j]
        cost += prior_w[j] * dq * dq
        g[j] += prior_w[j] * dq
        H[j, j] += prior_w[j]
    return cost


@numba.njit(cache=True, nogil=True)
def _solve_kernel(
    targets,
    weights,
    q_init,
    restart,
    frame,
    off,
    joint_off,
    axis_index,
    axis_sign,
    is_prismatic,
    lower,
    upper,
    prior_w,
    max_iter,
    tol,
    q_out,
    iters_out,
):
    n = targets.shape[0]
    Rs = np.empty((NQ, 3, 3))
    ps = np.empty((NQ, 3))
    H = np.empty((NQ, NQ))
    H_new = np.empty((NQ, NQ))
    A = np.empty((NQ, NQ))
    L = np.empty((NQ, NQ))
    g = np.empty(NQ)
    g_new = np.empty(NQ)
    b = np.empty(NQ)
    step = np.empty(NQ)
    mom = np.empty((NQ, 16))
    q = np.empty(NQ)
    q_ref = np.empty(NQ)
    q_new = np.empty(NQ)
    free = np.empty(NQ, dtype=np.bool_)
    for i in range(n):
        cold = i == 0 or restart[i]
        if cold:
            q[:] = q_init[i]
        else:
            q[:] = q_out[i - 1]
        for j in range(NQ):
            q[j] = min(max(q[j], lower[j]), upper[j])
        q_ref[:] = q
        # a cold start's prior pulls towards a guess, not a neighbour: once converged, re-anchor it there
        anchored = not cold
        target = targets[i]
        weight = weights[i]
        cost = _normal_equations(
            q, target, weight, frame, off, joint_off, axis_index, axis_sign, is_prismatic, Rs, ps, H, g, mom
        ) + _add_prior(q, q_ref, prior_w, H, g)
        mu = 1e-3 if cold else 1e-5
        it = 0
        while it < max_iter:
            it += 1
            for j in range(NQ):
                free[j] = not ((q[j] <= lower[j] and g[j] > 0.0) or (q[j] >= upper[j] and g[j] < 0.0))
            converged = True
            for _ in range(10):
                for j in range(NQ):
                    for k in range(NQ):
                        A[j, k] = H[j, k] if (free[j] and free[k]) else 0.0
                    if free[j]:
                        A[j, j] = H[j, j] * (1.0 + mu) + 1e-12
                        b[j] = -g[j]
                    else:
                        A[j, j] = 1.0
                        b[j] = 0.0
                if not _cholesky_solve(A, b, L, step):
                    mu *= 10.0
                    continue
                moved = 0.0
                for j in range(NQ):
                    q_new[j] = min(max(q[j] + step[j], lower[j]), upper[j])
                    moved = max(moved, abs(q_new[j] - q[j]))
                if moved < tol:
                    break
                # the trial point's normal equations serve the next iteration when the step is accepted
                new_cost = _normal_equations(
                    q_new,
                    target,
                    weight,
                    frame,
                    off,
                    joint_off,
                    axis_index,
                    axis_sign,
                    is_prismatic,
                    Rs,
                    ps,
                    H_new,
                    g_new,
                    mom,
                )
                new_cost += _add_prior(q_new, q_ref, prior_w, H_new, g_new)
                if new_cost <= cost:
                    q, q_new = q_new, q
                    H, H_new = H_new, H
                    g, g_new = g_new, g
                    cost = new_cost
                    mu = max(mu * 0.3, 1e-9)
                    converged = False
                    break
                mu *= 4.0
            if converged:
                if anchored:
                    break
                anchored = True
                q_ref[:] = q
                cost = _normal_equations(
                    q, target, weight, frame, off, joint_off, axis_index, axis_sign, is_prismatic, Rs, ps, H, g, mom
                ) + _add_prior(q, q_ref, prior_w, H, g)
                mu = 1e-5
        q_out[i] = q
        iters_out[i] = it


def wrap_yaw(q: np.ndarray) -> np.ndarray:
    q = np.array(q, dtype=float, copy=True)
    q[..., YAW] = (q[..., YAW] + np.pi) % (2 * np.pi) - np.pi
    q[..., YAW] = np.where(q[..., YAW] == -np.pi, np.pi, q[..., YAW])
    return q


def marker_rms(
    q: np.ndarray, body: Body, frames: np.ndarray, offsets: np.ndarray, targets: np.ndarray, weights: np.ndarray
) -> np.ndarray:
    """Per-frame RMS distance (m) between model and measured markers over the markers with weight > 0."""
    err = np.linalg.norm(frame_points(q, body, frames, offsets) - np.nan_to_num(targets), axis=-1)
    seen = weights > 0
    count = seen.sum(axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(count > 0, np.sqrt((np.where(seen, err, 0.0) ** 2).sum(axis=-1) / count), np.nan)


def _kabsch(local: np.ndarray, world: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """R, t minimising Σ w ‖R local + t − world‖² for each frame: local (M, 3), world (n, M, 3), w (n, M)."""
    sw = w.sum(axis=1, keepdims=True)
    cl = (w[..., None] * local[None]).sum(axis=1) / sw
    cw = (w[..., None] * world).sum(axis=1) / sw
    cov = np.einsum("nm,nmi,nmj->nij", w, world - cw[:, None], local[None] - cl[:, None])
    u, _, vt = np.linalg.svd(cov)
    d = np.sign(np.linalg.det(u @ vt))
    u[:, :, -1] *= d[:, None]
    R = u @ vt
    return R, cw - np.einsum("nij,nj->ni", R, cl)


def initial_guess(
    targets: np.ndarray,
    weights: np.ndarray,
    body: Body,
    frames: np.ndarray,
    offsets: np.ndarray,
    q_rest: np.ndarray = REST,
) -> np.ndarray:
    """An analytic first guess per frame: the pelvis pose, then the torso, by a rigid fit of their markers.

    The pelvis and the thorax are each rigid; their markers' positions in the pelvis frame at the rest torso
    give the pelvis pose by a weighted Kabsch fit (from the thorax markers if the pelvis has fewer than three),
    and the thorax markers then give the torso's y-x-z angles. The arm starts at its rest posture.
    """
    n = targets.shape[0]
    q = np.tile(np.asarray(q_rest, dtype=float), (n, 1))
    if n == 0:
        return q
    q[:, :6] = 0.0
    q[:, 6:9] = 0.0
    w = np.where(np.isfinite(targets).all(axis=-1), weights, 0.0)
    x = np.nan_to_num(targets)
    local = frame_points(q[0], body, frames, offsets)  # pelvis at the origin, torso upright
    R_rest, p_rest = frame_poses(q[0], body)
    on_pelvis, on_thorax = frames == PELVIS_FRAME, frames == THORAX_FRAME
    by_pelvis = (w[:, on_pelvis] > 0).sum(axis=1) >= 3
    placed = np.zeros(n, dtype=bool)
    for rows, rigid in ((by_pelvis, on_pelvis), (~by_pelvis, on_pelvis | on_thorax)):
        ok = rows & ((w[:, rigid] > 0).sum(axis=1) >= 3)
        if not ok.any():
            continue
        R, t = _kabsch(local[rigid], x[ok][:, rigid], w[ok][:, rigid] + 1e-12)
        q[ok, 0:3] = t
        q[ok, 3] = np.arctan2(R[:, 1, 0], R[:, 0, 0])
        q[ok, 4] = np.arcsin(np.clip(-R[:, 2, 0], -1, 1))
        q[ok, 5] = np.arctan2(R[:, 2, 1], R[:, 2, 2])
        placed |= ok
    if not placed.all():  # nothing rigid seen: stand the body at the centroid of whatever is seen
        seen = w[~placed] > 0
        count = np.maximum(seen.sum(axis=1), 1)[:, None]
        q[~placed, 0:3] = ((x[~placed] - local[None]) * seen[..., None]).sum(axis=1) / count
    ok_t = (w[:, on_thorax] > 0).sum(axis=1) >= 3
    if ok_t.any() and on_thorax.any():
        R_p, p_p = frame_poses(q[ok_t], body)
        # thorax markers in the pelvis frame, against their positions in the thorax frame at the rest torso
        loc_t = np.einsum("ji,mj->mi", R_rest[THORAX_FRAME], local[on_thorax] - p_rest[THORAX_FRAME])
        meas = np.einsum("nji,nmj->nmi", R_p[:, PELVIS_FRAME], x[ok_t][:, on_thorax] - p_p[:, PELVIS_FRAME][:, None])
        R, _ = _kabsch(loc_t, meas, w[ok_t][:, on_thorax] + 1e-12)
        q[ok_t, 6] = np.arctan2(R[:, 0, 2], R[:, 2, 2])
        q[ok_t, 7] = np.arcsin(np.clip(-R[:, 1, 2], -1, 1))
        q[ok_t, 8] = np.arctan2(R[:, 1, 0], R[:, 1, 1])
    return np.clip(q, IK_LOWER, IK_UPPER)


#: other arm postures to restart from when a frame converges badly: forward, sideways and overhead reaches.
_ARM_SEEDS = np.deg2rad(
    np.array(
        [
            [90.0, 10.0, 0.0, 60.0],
            [30.0, 60.0, 0.0, 90.0],
            [150.0, 20.0, 0.0, 20.0],
            [60.0, 20.0, 60.0, 100.0],
            [60.0, 20.0, -60.0, 100.0],
            [140.0, 75.0, -75.0, 40.0],
            [120.0, 75.0, 50.0, 20.0],
        ]
    )
)


def _run_chunks(targets, weights, q_init, restart, frames, offsets, body, prior_w, params, lower, upper):
    n = targets.shape[0]
    q_out = np.empty((n, NQ))
    iters = np.empty(n, dtype=np.int64)
    bounds = list(range(0, n, params.chunk_frames)) + [n]
    args = (
        np.ascontiguousarray(frames, dtype=np.int64),
        np.ascontiguousarray(offsets, dtype=np.float64),
        joint_offsets(body),
        _AXIS_INDEX,
        _AXIS_SIGN,
        _IS_PRISMATIC,
        lower,
        upper,
        prior_w,
        params.max_iterations,
        params.tolerance,
    )

    def solve(a: int, b: int) -> None:
        _solve_kernel(targets[a:b], weights[a:b], q_init[a:b], restart[a:b], *args, q_out[a:b], iters[a:b])

    pairs = list(zip(bounds[:-1], bounds[1:]))
    if params.threads > 1 and len(pairs) > 1:
        with ThreadPoolExecutor(params.threads) as pool:
            list(pool.map(lambda ab: solve(*ab), pairs))
    else:
        for a, b in pairs:
            solve(a, b)
    return q_out, iters


def held_bounds(held: np.ndarray | None, q_rest: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The solver's bounds with the ``held`` joints (bool (15,)) pinned at their ``q_rest`` values."""
    lower, upper = IK_LOWER.copy(), IK_UPPER.copy()
    if held is not None:
        lower[held] = upper[held] = np.asarray(q_rest, dtype=float)[held]
    return lower, upper


def solve_ik(
    targets: np.ndarray,
    weights: np.ndarray,
    body: Body,
    frames: np.ndarray,
    offsets: np.ndarray,
    q_init: np.ndarray | None = None,
    params: IKParams = IKParams(),
    q_rest: np.ndarray = REST,
    held: np.ndarray | None = None,
) -> IKResult:
    """Solve every frame: targets (n, M, 3) with NaN where missing, weights (n, M) or (M,), markers on
    joint frames ``frames`` (M,) at local ``offsets`` (M, 3). ``q_init`` defaults to :func:`initial_guess`.

    ``held`` (bool (15,)) names joints no marker observes (the torso of a body without pelvis markers): the
    posture prior holds them at ``q_rest`` rather than letting them drift along the directions the markers
    leave free."""
    lower, upper = held_bounds(held, q_rest)
    targets = np.asarray(targets, dtype=np.float64)
    n, m = targets.shape[:2]
    weights = np.broadcast_to(np.asarray(weights, dtype=np.float64), (n, m))
    missing = ~np.isfinite(targets).all(axis=-1)
    w = np.ascontiguousarray(np.where(missing, 0.0, weights))
    x = np.ascontiguousarray(np.where(missing[..., None], 0.0, targets))
    restart = np.full(n, not params.warm_start)
    restart[0] = True
    restart[1:] |= (w[:-1] > 0).sum(axis=1) < 3  # nothing to warm-start from
    restart[:: params.chunk_frames] = True
    if q_init is None:
        q_init = np.zeros((n, NQ))
        cold = np.flatnonzero(restart)
        q_init[cold] = initial_guess(targets[cold], w[cold], body, frames, offsets, q_rest)
    q_init = np.ascontiguousarray(np.clip(np.broadcast_to(q_init, (n, NQ)), lower, upper), dtype=np.float64)
    prior_w = np.full(NQ, params.prior_weight)
    q, iters = _run_chunks(x, w, q_init, restart, frames, offsets, body, prior_w, params, lower, upper)
    rms = marker_rms(q, body, frames, offsets, x, w)
    floor = params.restart_factor * np.nanmedian(rms) if np.isfinite(rms).any() else 0.0
    bad = np.flatnonzero(rms > max(params.restart_rms, floor))
    if bad.size:
        missing_guess = bad[~restart[bad]]
        q_init = q_init.copy()
        q_init[missing_guess] = np.clip(
            initial_guess(targets[missing_guess], w[missing_guess], body, frames, offsets, q_rest), lower, upper
        )
        q, rms, iters = _restart(q, rms, iters, bad, x, w, q_init, frames, offsets, body, prior_w, params, lower, upper)
    return IKResult(q=wrap_yaw(q), rms=rms, iterations=iters)


def _restart(q, rms, iters, bad, x, w, q_init, frames, offsets, body, prior_w, params, lower, upper):
    """Solve the badly converged frames again from each arm seed (torso and pelvis from the initial guess)."""
    q, rms, iters = q.copy(), rms.copy(), iters.copy()
    single = replace(params, max_iterations=params.max_iterations * 2, warm_start=False)
    for seed in _ARM_SEEDS:
        start = q_init[bad].copy()
        start[:, 9:13] = seed
        start[:, 13:] = 0.0
        start = np.clip(start, lower, upper)
        q_try, it_try = _run_chunks(
            x[bad], w[bad], start, np.ones(bad.size, bool), frames, offsets, body, prior_w, single, lower, upper
        )
        rms_try = marker_rms(q_try, body, frames, offsets, x[bad], w[bad])
        better = rms_try < rms[bad]
        q[bad[better]], rms[bad[better]], iters[bad[better]] = q_try[better], rms_try[better], it_try[better]
    return q, rms, iters


__all__ = [
    "IK_LOWER",
    "IK_UPPER",
    "IKParams",
    "IKResult",
    "held_bounds",
    "initial_guess",
    "marker_rms",
    "solve_ik",
    "wrap_yaw",
]
