"""Smoothness: length and squared velocity, acceleration and jerk of a trajectory, in
configuration space and in task space (the active right wrist).

Joint-space terms are measured in joint units divided by joints.MOTION_RANGE (a radian of elbow
and a radian of trunk rotation are not the same effort), task-space terms in metres. For a path
x_0 … x_{N−1} sampled every δt, the per-waypoint rates φ_i, whose sum Σ_i φ_i δt is the
trajectory feature, are one-sided finite differences taken wherever their stencil fits:

    length        φ_i = ‖x_{i+1} − x_i‖ / δt                         i = 0 … N−2
    velocity      φ_i = ‖(x_{i+1} − x_i) / δt‖²                       i = 0 … N−2
    acceleration  φ_i = ‖(x_{i+1} − 2x_i + x_{i−1}) / δt²‖²           i = 1 … N−2
    jerk          φ_i = ‖(x_{i+2} − 3x_{i+1} + 3x_i − x_{i−1}) / δt³‖²  i = 1 … N−3

and 0 at the waypoints where the stencil does not fit (no padding: the ends of a demonstration
are not assumed to be at rest). So Σ φ_i δt of "length" is the polygonal length of the path, and a
straight path at constant speed has zero acceleration and jerk.
"""

from __future__ import annotations

import numpy as np

from pipeline.human.joints import MOTION_RANGE

#: joint-space paths are q · JOINT_SCALE, i.e. q / MOTION_RANGE.
JOINT_SCALE = 1.0 / MOTION_RANGE

TERMS: tuple[str, ...] = ("length", "velocity", "acceleration", "jerk")
NAMES: tuple[str, ...] = tuple(f"smoothness/{space}-{term}" for space in ("joint", "wrist") for term in TERMS)


def path_rates(x: np.ndarray, dt: float) -> np.ndarray:
    """The four rates of TERMS at each waypoint of paths ``x`` (T, N, D), ``(T, N, 4)``."""
    t, n, _ = x.shape
    out = np.zeros((t, n, 4))
    step = np.diff(x, axis=1)  # (T, N−1, D): x_{i+1} − x_i at i
    speed = np.linalg.norm(step, axis=-1) / dt
    out[:, : n - 1, 0] = speed
    out[:, : n - 1, 1] = speed**2
    if n >= 3:
        acc = (x[:, 2:] - 2 * x[:, 1:-1] + x[:, :-2]) / dt**2
        out[:, 1 : n - 1, 2] = (acc**2).sum(axis=-1)
    if n >= 4:
        jerk = (x[:, 3:] - 3 * x[:, 2:-1] + 3 * x[:, 1:-2] - x[:, :-3]) / dt**3
        out[:, 1 : n - 2, 3] = (jerk**2).sum(axis=-1)
    return out


def smoothness_features(q: np.ndarray, wrist: np.ndarray, dt: float) -> np.ndarray:
    """φ for the 8 features of NAMES, ``(T, N, 8)``, from configurations q (T, N, 15) and the
    active wrist positions (T, N, 3)."""
    return np.concatenate([path_rates(q * JOINT_SCALE, dt), path_rates(wrist, dt)], axis=-1)
