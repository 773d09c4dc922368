"""Visibility: how far the active person's body points lie from the passive person's line of sight.

For each point x of the active person, with h the passive person's head centre, g their unit gaze
axis and p̂ = (x − h)/‖x − h‖, the authors' published definition is

    c = (acos(g·p̂) + 1) / 2,        φ = clip(c − 0.8, 0, 1).

With θ = acos(g·p̂) ∈ [0, π] the angle between the gaze axis and the line from the eyes to the
point, φ = clip(θ/2 − 0.3, 0, 1): it is 0 inside a cone of half-angle 0.6 rad (≈ 34°) around the
gaze axis, rises by 0.5 per radian off the axis, and saturates at 1 from θ = 2.6 rad (≈ 149°),
i.e. behind the passive person. A cost, so it is lowest where the partner looks. (The "+1, /2"
looks like the affine map of a cosine onto [0, 1] carried over to an angle; we keep it as published.)
"""

from __future__ import annotations

import numpy as np

from pipeline.human.kinematics import POINT_INDEX

POINTS: tuple[str, ...] = ("pelvis", "shoulder_r", "shoulder_l", "elbow_r", "elbow_l", "wrist_r", "wrist_l")
POINT_IDS = np.array([POINT_INDEX[p] for p in POINTS])
NAMES: tuple[str, ...] = tuple(f"visibility/{p}" for p in POINTS)

OFFSET = 0.8
#: the cone of zero cost and the angle of saturation, for reference: θ/2 + 1/2 − 0.8 ∈ {0, 1}.
CONE_HALF_ANGLE = 2 * OFFSET - 1  # 0.6 rad
SATURATION_ANGLE = 2 * (OFFSET + 1) - 1  # 2.6 rad


def off_gaze(points: np.ndarray, head: np.ndarray, gaze: np.ndarray) -> np.ndarray:
    """φ = clip((acos(g·p̂) + 1)/2 − 0.8, 0, 1) for points ``(..., 3)``; a point at the head counts as θ = π/2."""
    rel = np.asarray(points, dtype=np.float64) - head
    norm = np.linalg.norm(rel, axis=-1)
    cos = np.divide(rel @ gaze, norm, out=np.zeros_like(norm), where=norm > 0)
    c = (np.arccos(np.clip(cos, -1.0, 1.0)) + 1.0) / 2.0
    return np.clip(c - OFFSET, 0.0, 1.0)


def visibility_features(active_points: np.ndarray, head: np.ndarray, gaze: np.ndarray) -> np.ndarray:
    """φ for the 7 points of NAMES, ``(..., 7)``, from ``active_points`` (..., P, 3)."""
    return off_gaze(active_points[..., POINT_IDS, :], head, gaze)
