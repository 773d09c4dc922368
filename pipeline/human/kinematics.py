"""Batch forward kinematics of the 15-DoF model over arrays of configurations ``(..., 15)``.

Pinocchio has no batched FK; this is the same serial chain written as one compiled loop over
configurations, checked against pinocchio in ``tests/test_kinematics.py``. Every joint axis is a
signed coordinate axis of its parent frame, so a joint rotation only mixes two columns of the
running rotation matrix.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from pipeline.human.body import DEFAULT_BODY, Body
from pipeline.human.joints import AXES, NQ, PRISMATIC

#: the points the features, retargeting and evaluation use; index with POINT_INDEX.
POINT_NAMES: tuple[str, ...] = (
    "pelvis",
    "torso",
    "neck",
    "head",
    "shoulder_r",
    "shoulder_l",
    "elbow_r",
    "elbow_l",
    "wrist_r",
    "wrist_l",
    "hand_r",
)
POINT_INDEX: dict[str, int] = {name: i for i, name in enumerate(POINT_NAMES)}
NP = len(POINT_NAMES)

# Joint j's origin sits at _JOINT_OFFSET[j] in joint (j-1)'s frame; each row of _JOINT_OFFSET is a
# linear map from the seven segment lengths of Body.as_array(): lumbar, trunk, neck,
# shoulder_width, upper_arm, forearm, hand.
_L = {"lumbar": 0, "trunk": 1, "neck": 2, "shoulder_width": 3, "upper_arm": 4, "forearm": 5, "hand": 6}


def _offset(**coeffs: tuple[float, float, float]) -> np.ndarray:
    m = np.zeros((3, 7))
    for name, vec in coeffs.items():
        m[:, _L[name]] = vec
    return m


_JOINT_OFFSET_MAP = np.zeros((NQ, 3, 7))
_JOINT_OFFSET_MAP[6] = _offset(lumbar=(0, 0, 1))
_JOINT_OFFSET_MAP[9] = _offset(trunk=(0, 0, 1), shoulder_width=(0, -0.5, 0))
_JOINT_OFFSET_MAP[12] = _offset(upper_arm=(0, 0, -1))
_JOINT_OFFSET_MAP[13] = _offset(forearm=(0, 0, -1))

#: (frame after joint j's motion, offset map) for every point.
_POINT_FRAME = np.array([5, 8, 8, 8, 8, 8, 11, 8, 12, 8, 14])
_POINT_OFFSET_MAP = np.stack(
    [
        _offset(),
        _offset(),
        _offset(trunk=(0, 0, 1)),
        _offset(trunk=(0, 0, 1), neck=(0, 0, 1)),
        _offset(trunk=(0, 0, 1), shoulder_width=(0, -0.5, 0)),
        _offset(trunk=(0, 0, 1), shoulder_width=(0, 0.5, 0)),
        _offset(upper_arm=(0, 0, -1)),
        _offset(trunk=(0, 0, 1), shoulder_width=(0, 0.5, 0), upper_arm=(0, 0, -1)),
        _offset(forearm=(0, 0, -1)),
        _offset(trunk=(0, 0, 1), shoulder_width=(0, 0.5, 0), upper_arm=(0, 0, -1), forearm=(0, 0, -1)),
        _offset(hand=(0, 0, -1)),
    ]
)
#: the gaze axis is the head's forward axis; the head is rigid on the trunk (joint 8's frame).
GAZE_FRAME = 8

_AXIS_INDEX = np.abs(AXES).argmax(axis=1).astype(np.int64)
_AXIS_SIGN = AXES[np.arange(NQ), _AXIS_INDEX].astype(np.float64)
_IS_PRISMATIC = PRISMATIC.astype(np.bool_)


def joint_offsets(body: Body = DEFAULT_BODY) -> np.ndarray:
    """Origin of each joint in its parent joint's frame, (15, 3) metres."""
    return _JOINT_OFFSET_MAP @ body.as_array()


def point_offsets(body: Body = DEFAULT_BODY) -> np.ndarray:
    """Each point's position in the frame of joint ``_POINT_FRAME[p]``, (P, 3) metres."""
    return _POINT_OFFSET_MAP @ body.as_array()


@numba.njit(cache=True, nogil=True)
def chain_frames(q, joint_off, axis_index, axis_sign, is_prismatic, Rs, ps):
    """Fill Rs (15, 3, 3) and ps (15, 3): frame j's rotation and origin after joint j's motion.

    A revolute joint's pivot is ps[j]; a joint's world axis is ``axis_sign[j] * Rs[j][:, axis_index[j]]``
    (rotating about an axis leaves that column unchanged).
    """
    r00 = 1.0
    r01 = 0.0
    r02 = 0.0  # noqa: E702 - the running rotation, unrolled for speed
    r10 = 0.0
    r11 = 1.0
    r12 = 0.0  # noqa: E702
    r20 = 0.0
    r21 = 0.0
    r22 = 1.0  # noqa: E702
    p0 = 0.0
    p1 = 0.0
    p2 = 0.0
    R = np.empty((3, 3))
    for j in range(NQ):
        o0 = joint_off[j, 0]
        o1 = joint_off[j, 1]
        o2 = joint_off[j, 2]
        p0 += r00 * o0 + r01 * o1 + r02 * o2
        p1 += r10 * o0 + r11 * o1 + r12 * o2
        p2 += r20 * o0 + r21 * o1 + r22 * o2
        R[0, 0] = r00
        R[0, 1] = r01
        R[0, 2] = r02  # noqa: E702
        R[1, 0] = r10
        R[1, 1] = r11
        R[1, 2] = r12  # noqa: E702
        R[2, 0] = r20
        R[2, 1] = r21
        R[2, 2] = r22  # noqa: E702
        k = axis_index[j]
        sg = axis_sign[j]
        if is_prismatic[j]:
            d = sg * q[j]
            p0 += R[0, k] * d
            p1 += R[1, k] * d
            p2 += R[2, k] * d
        else:
            a = (k + 1) % 3
            b = (k + 2) % 3
            c = math.cos(q[j])
            s = sg * math.sin(q[j])
            for r in range(3):
                ra = R[r, a]
                rb = R[r, b]
                R[r, a] = c * ra + s * rb
                R[r, b] = c * rb - s * ra
        r00 = R[0, 0]
        r01 = R[0, 1]
        r02 = R[0, 2]  # noqa: E702
        r10 = R[1, 0]
        r11 = R[1, 1]
        r12 = R[1, 2]  # noqa: E702
        r20 = R[2, 0]
        r21 = R[2, 1]
        r22 = R[2, 2]  # noqa: E702
        for r in range(3):
            for cc in range(3):
                Rs[j, r, cc] = R[r, cc]
        ps[j, 0] = p0
        ps[j, 1] = p1
        ps[j, 2] = p2


@numba.njit(cache=True, nogil=True)
def _fk_kernel(
    q,
    joint_off,
    point_frame,
    point_off,
    axis_index,
    axis_sign,
    is_prismatic,
    points,
    gaze,
    joint_axes,
    joint_origins,
    with_joints,
):
    n = q.shape[0]
    Rs = np.empty((NQ, 3, 3))
    ps = np.empty((NQ, 3))
    for i in range(n):
        chain_frames(q[i], joint_off, axis_index, axis_sign, is_prismatic, Rs, ps)
        if with_joints:
            for j in range(NQ):
                for r in range(3):
                    joint_axes[i, j, r] = axis_sign[j] * Rs[j, r, axis_index[j]]
                    joint_origins[i, j, r] = ps[j, r]
        for m in range(point_frame.shape[0]):
            f = point_frame[m]
            for r in range(3):
                points[i, m, r] = (
                    ps[f, r]
                    + Rs[f, r, 0] * point_off[m, 0]
                    + Rs[f, r, 1] * point_off[m, 1]
                    + Rs[f, r, 2] * point_off[m, 2]
                )
        gaze[i, 0] = Rs[GAZE_FRAME, 0, 0]
        gaze[i, 1] = Rs[GAZE_FRAME, 1, 0]
        gaze[i, 2] = Rs[GAZE_FRAME, 2, 0]


def _run(q: np.ndarray, body: Body, with_joints: bool):
    q = np.asarray(q, dtype=np.float64)
    if q.shape[-1] != NQ:
        raise ValueError(f"configurations must have shape (..., {NQ}), got {q.shape}")
    batch = q.shape[:-1]
    flat = np.ascontiguousarray(q.reshape(-1, NQ))
    n = flat.shape[0]
    points = np.empty((n, NP, 3))
    gaze = np.empty((n, 3))
    shape_j = (n, NQ, 3) if with_joints else (1, NQ, 3)
    axes = np.empty(shape_j)
    origins = np.empty(shape_j)
    _fk_kernel(
        flat,
        joint_offsets(body),
        _POINT_FRAME,
        point_offsets(body),
        _AXIS_INDEX,
        _AXIS_SIGN,
        _IS_PRISMATIC,
        points,
        gaze,
        axes,
        origins,
        with_joints,
    )
    return batch, points, gaze, axes, origins


def forward_kinematics(q: np.ndarray, body: Body = DEFAULT_BODY) -> tuple[np.ndarray, np.ndarray]:
    """World positions of POINT_NAMES, ``(..., P, 3)``, and the unit gaze axis, ``(..., 3)``."""
    batch, points, gaze, _, _ = _run(q, body, with_joints=False)
    return points.reshape(*batch, NP, 3), gaze.reshape(*batch, 3)


def point_jacobians(q: np.ndarray, body: Body = DEFAULT_BODY) -> tuple[np.ndarray, np.ndarray]:
    """Points ``(..., P, 3)`` and their world-frame translational Jacobians ``(..., P, 3, 15)``.

    Column j of point p's Jacobian is ``a_j × (x_p − o_j)`` for a revolute joint with world axis
    a_j through o_j, ``a_j`` for a prismatic one, and zero for joints not upstream of p.
    """
    batch, points, _, axes, origins = _run(q, body, with_joints=True)
    rel = points[:, :, None, :] - origins[:, None, :, :]  # (n, P, 15, 3)
    cols = np.where(_IS_PRISMATIC[None, None, :, None], axes[:, None, :, :], np.cross(axes[:, None, :, :], rel))
    upstream = np.arange(NQ)[None, :] <= _POINT_FRAME[:, None]  # (P, 15)
    cols = cols * upstream[None, :, :, None]
    jac = np.swapaxes(cols, -1, -2)  # (n, P, 3, 15)
    return points.reshape(*batch, NP, 3), jac.reshape(*batch, NP, 3, NQ)


def point(q: np.ndarray, name: str, body: Body = DEFAULT_BODY) -> np.ndarray:
    """One named point, ``(..., 3)``."""
    return forward_kinematics(q, body)[0][..., POINT_INDEX[name], :]
