"""Receding-horizon sub-demonstrations: the rest of a reach seen from later and later starts.

A reach of F frames becomes demonstrations starting at offsets ``c = 0, s, 2s, …`` (``s`` = ``step``
frames) as long as at least ``min_remaining`` frames are left from the offset to the grasp; the whole
reach (``c = 0``) is always one. Each is resampled to N waypoints equally spaced in time.
"""

from __future__ import annotations

import numpy as np

from pipeline.human.joints import JOINT_INDEX

#: the only joint whose range spans ±π (a person facing −x stands at yaw π): unwrapped over a demo so
#: resampling does not interpolate across the cut.
YAW = JOINT_INDEX["pelvis_yaw"]


def cut_offsets(n_frames: int, step: int = 10, min_remaining: int = 80) -> np.ndarray:
    """Offsets ``c`` (frames from the reach start) of the sub-demonstrations of an ``n_frames`` reach."""
    if step < 1 or min_remaining < 2:
        raise ValueError(f"need step >= 1 and min_remaining >= 2, got {step}, {min_remaining}")
    if n_frames < 2:
        raise ValueError(f"a reach needs at least 2 frames, got {n_frames}")
    later = np.arange(step, n_frames, step)
    return np.concatenate([[0], later[n_frames - later >= min_remaining]]).astype(np.int64)


def resample(time_ns: np.ndarray, q: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """``q (F, D)`` sampled at ``time_ns (F,)`` → N waypoints equally spaced in time, linearly interpolated.

    Returns ``(time_ns (N,) int64, q (N, D))``; the first and last waypoints are the first and last frames.
    """
    time_ns = np.asarray(time_ns, dtype=np.int64)
    q = np.array(q, dtype=float, copy=True)
    if n < 2:
        raise ValueError(f"need at least 2 waypoints, got {n}")
    if q.ndim != 2 or len(q) != len(time_ns) or len(q) < 2:
        raise ValueError(f"need q (F >= 2, D) matching time_ns (F,), got {q.shape} and {time_ns.shape}")
    if np.any(np.diff(time_ns) <= 0):
        raise ValueError("time_ns must increase strictly")
    if q.shape[1] > YAW:
        q[:, YAW] = np.unwrap(q[:, YAW])
    t = (time_ns - time_ns[0]).astype(float)
    tw = np.linspace(0.0, t[-1], n)
    qw = np.stack([np.interp(tw, t, q[:, j]) for j in range(q.shape[1])], axis=1)
    return time_ns[0] + np.round(tw).astype(np.int64), qw
