"""Distance between human links: a proximity penalty between the two people's joint centres.

For each pair (a of the active person, b of the passive person) of the points
{pelvis, wrist, elbow, shoulder} (right side), with d = ‖x_a − x_b‖:

    φ(d) = 5 · (6^(−d / 0.16) − 6⁻⁵) / (1 − 6⁻⁵)   if d < 0.8 m,   else 0.

This is the authors' 5 · 6^(−d/0.16), cut off at 0.8 m, made continuous at the cut-off: theirs
jumps from 5·6⁻⁵ ≈ 6.4e-4 to 0 there, ours differs from it by at most that much and keeps
φ(0) = 5. The jump matters: a planner's optimum then sits on the discontinuity, so a planned
demonstration is not a stationary point of its own cost, and PI-IRL, which reads the weights from
the first-order changes around a demonstration, recovers them badly (cosine 0.6 against 0.996 on
the recovery experiment's reach at σ = 1e-5; DESIGN "What makes PI-IRL work"). Lead's decision —
keep it, and keep the fused kernel equal to it.
"""

from __future__ import annotations

import numpy as np

from pipeline.human.kinematics import POINT_INDEX

#: (short name, point name) of the four points compared, in feature order.
POINTS: tuple[tuple[str, str], ...] = (
    ("pelvis", "pelvis"),
    ("wrist", "wrist_r"),
    ("elbow", "elbow_r"),
    ("shoulder", "shoulder_r"),
)
POINT_IDS = np.array([POINT_INDEX[p] for _, p in POINTS])

#: ``distance/<active>-<passive>``, active point major.
NAMES: tuple[str, ...] = tuple(f"distance/{a}-{b}" for a, _ in POINTS for b, _ in POINTS)

AMPLITUDE = 5.0
BASE = 6.0
LENGTH = 0.16  # m
CUTOFF = 0.8  # m


#: the authors' value at the cut-off, 5·6⁻⁵, removed so that φ is continuous there.
FLOOR = BASE ** (-CUTOFF / LENGTH)


def proximity(d: np.ndarray) -> np.ndarray:
    """φ(d) = 5·(6^(−d/0.16) − 6⁻⁵)/(1 − 6⁻⁵) for d < 0.8 m, else 0: continuous, 5 at contact."""
    d = np.asarray(d, dtype=np.float64)
    return np.where(d < CUTOFF, AMPLITUDE * (BASE ** (-d / LENGTH) - FLOOR) / (1.0 - FLOOR), 0.0)


def distance_features(active_points: np.ndarray, passive_points: np.ndarray) -> np.ndarray:
    """φ for the 16 pairs of NAMES, ``(..., 16)``.

    ``active_points`` (..., P, 3) and ``passive_points`` (P, 3) are indexed by POINT_NAMES.
    """
    a = active_points[..., POINT_IDS, :]  # (..., 4, 3)
    b = passive_points[POINT_IDS, :]  # (4, 3)
    d = np.linalg.norm(a[..., :, None, :] - b[None, :, :], axis=-1)  # (..., 4, 4)
    return proximity(d).reshape(*d.shape[:-2], len(NAMES))
