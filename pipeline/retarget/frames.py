"""Points fixed on any joint frame of the 15-DoF model, and their Jacobians, over batches of configurations.

A marker m rides joint frame f_m (the frame after joint f_m's motion) at a local offset c_m:
``x_m(q) = p_f(q) + R_f(q) c_m``. Column j of its Jacobian is ``a_j × (x_m − o_j)`` for a revolute joint
upstream of f_m (world axis a_j through origin o_j), ``a_j`` for a prismatic one, zero downstream.
The chain is the one of ``pipeline.human.kinematics`` (same joint offsets, axes and signs); the kernels
here also return each joint frame's pose, which the retargeting needs and the feature code does not.
"""

from __future__ import annotations

import numba
import numpy as np

from pipeline.human.body import DEFAULT_BODY, Body
from pipeline.human.joints import NQ
from pipeline.human.kinematics import _AXIS_INDEX, _AXIS_SIGN, _IS_PRISMATIC, chain_frames, joint_offsets


@numba.njit(cache=True, nogil=True)
def _points_kernel(
    q, joint_off, frame, off, axis_index, axis_sign, is_prismatic, with_jac, with_frames, points, jac, frame_R, frame_p
):
    n = q.shape[0]
    Rs = np.empty((NQ, 3, 3))
    ps = np.empty((NQ, 3))
    for i in range(n):
        chain_frames(q[i], joint_off, axis_index, axis_sign, is_prismatic, Rs, ps)
        if with_frames:
            frame_R[i] = Rs
            frame_p[i] = ps
        for m in range(frame.shape[0]):
            f = frame[m]
            for r in range(3):
                points[i, m, r] = ps[f, r] + Rs[f, r, 0] * off[m, 0] + Rs[f, r, 1] * off[m, 1] + Rs[f, r, 2] * off[m, 2]
            if with_jac:
                for j in range(NQ):
                    if j > f:
                        for r in range(3):
                            jac[i, m, r, j] = 0.0
                        continue
                    k = axis_index[j]
                    a0 = axis_sign[j] * Rs[j, 0, k]
                    a1 = axis_sign[j] * Rs[j, 1, k]
                    a2 = axis_sign[j] * Rs[j, 2, k]
                    if is_prismatic[j]:
                        jac[i, m, 0, j] = a0
                        jac[i, m, 1, j] = a1
                        jac[i, m, 2, j] = a2
                    else:
                        d0 = points[i, m, 0] - ps[j, 0]
                        d1 = points[i, m, 1] - ps[j, 1]
                        d2 = points[i, m, 2] - ps[j, 2]
                        jac[i, m, 0, j] = a1 * d2 - a2 * d1
                        jac[i, m, 1, j] = a2 * d0 - a0 * d2
                        jac[i, m, 2, j] = a0 * d1 - a1 * d0


def _run(q, body, frame_idx, local_offsets, with_jac, with_frames=False):
    q = np.asarray(q, dtype=np.float64)
    if q.shape[-1] != NQ:
        raise ValueError(f"configurations must have shape (..., {NQ}), got {q.shape}")
    frame_idx = np.ascontiguousarray(frame_idx, dtype=np.int64)
    off = np.ascontiguousarray(local_offsets, dtype=np.float64).reshape(-1, 3)
    if frame_idx.shape != (off.shape[0],):
        raise ValueError(f"{frame_idx.shape[0]} frame indices for {off.shape[0]} offsets")
    if frame_idx.size and not (0 <= frame_idx.min() and frame_idx.max() < NQ):
        raise ValueError(f"frame indices must lie in 0..{NQ - 1}")
    batch = q.shape[:-1]
    flat = np.ascontiguousarray(q.reshape(-1, NQ))
    n, m = flat.shape[0], off.shape[0]
    points = np.empty((n, m, 3))
    jac = np.empty((n, m, 3, NQ) if with_jac else (1, 1, 3, NQ))
    frame_R = np.empty((n if with_frames else 1, NQ, 3, 3))
    frame_p = np.empty((n if with_frames else 1, NQ, 3))
    _points_kernel(
        flat,
        joint_offsets(body),
        frame_idx,
        off,
        _AXIS_INDEX,
        _AXIS_SIGN,
        _IS_PRISMATIC,
        with_jac,
        with_frames,
        points,
        jac,
        frame_R,
        frame_p,
    )
    return batch, points, jac, frame_R, frame_p


def frame_points(q: np.ndarray, body: Body, frame_idx: np.ndarray, local_offsets: np.ndarray) -> np.ndarray:
    """World positions ``(..., M, 3)`` of points at ``local_offsets`` (M, 3) on joint frames ``frame_idx`` (M,)."""
    batch, points, _, _, _ = _run(q, body, frame_idx, local_offsets, with_jac=False)
    return points.reshape(*batch, points.shape[1], 3)


def frame_point_jacobians(
    q: np.ndarray, body: Body, frame_idx: np.ndarray, local_offsets: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Points ``(..., M, 3)`` and their translational Jacobians ``(..., M, 3, 15)``."""
    batch, points, jac, _, _ = _run(q, body, frame_idx, local_offsets, with_jac=True)
    m = points.shape[1]
    return points.reshape(*batch, m, 3), jac.reshape(*batch, m, 3, NQ)


def frame_poses(q: np.ndarray, body: Body = DEFAULT_BODY) -> tuple[np.ndarray, np.ndarray]:
    """Every joint frame's rotation ``(..., 15, 3, 3)`` and origin ``(..., 15, 3)`` in the world."""
    batch, _, _, frame_R, frame_p = _run(
        q, body, np.zeros(0, np.int64), np.zeros((0, 3)), with_jac=False, with_frames=True
    )
    return frame_R.reshape(*batch, NQ, 3, 3), frame_p.reshape(*batch, NQ, 3)
