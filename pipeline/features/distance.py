"""Distance between human links: a proximity penalty between the two people's joint centres.

For each pair (a of the active person, b of the passive person) of the points
{pelvis, wrist, elbow, shoulder} (right side), with d = ‖x_a − x_b‖:

    φ(d) = 5 · 6^(−d / 0.16)   if d < 0.8 m,   else 0,

the authors' definition: 5 at contact, falling by a factor of 6 every 0.16 m, cut off at 0.8 m
(where it has fallen to 5·6⁻⁵ ≈ 6.4e-4).
"""

from __future__ import annotations

import numpy as np

from pipeline.human.kinematics import POINT_INDEX

#: (short name, point name) of the four points compared, in feature order.
POINTS: tuple[tuple[str, str], ...] = (
    ("pelvis", "pelvis"), ("wrist", "wrist_r"), ("elbow", "elbow_r"), ("shoulder", "shoulder_r"),
)
POINT_IDS = np.array([POINT_INDEX[p] for _, p in POINTS])

#: ``distance/<active>-<passive>``, active point major.
NAMES: tuple[str, ...] = tuple(f"distance/{a}-{b}" for a, _ in POINTS for b, _ in POINTS)

AMPLITUDE = 5.0
BASE = 6.0
LENGTH = 0.16  # m
CUTOFF = 0.8  # m


def proximity(d: np.ndarray) -> np.ndarray:
    """φ(d) = 5·6^(−d/0.16) for d < 0.8 m, else 0."""
    d = np.asarray(d, dtype=np.float64)
    return np.where(d < CUTOFF, AMPLITUDE * BASE ** (-d / LENGTH), 0.0)


def distance_features(active_points: np.ndarray, passive_points: np.ndarray) -> np.ndarray:
    """φ for the 16 pairs of NAMES, ``(..., 16)``.

    ``active_points`` (..., P, 3) and ``passive_points`` (P, 3) are indexed by POINT_NAMES.
    """
    a = active_points[..., POINT_IDS, :]  # (..., 4, 3)
    b = passive_points[POINT_IDS, :]  # (4, 3)
    d = np.linalg.norm(a[..., :, None, :] - b[None, :, :], axis=-1)  # (..., 4, 4)
    return proximity(d).reshape(*d.shape[:-2], len(NAMES))
