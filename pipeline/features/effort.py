"""Musculoskeletal effort of the active person (Marler et al. 2005), three features:

* ``displacement``: weighted joint displacement from the rest posture,
  Σ_k w_k |q_k − q_k^rest| / range_k over the body joints (torso and arm, joints.BODY_JOINTS),
  with range_k = joints.MOTION_RANGE. w_k (``DISPLACEMENT_WEIGHTS``) is our choice: the trunk
  counts twice the arm, after Marler et al.'s observation that people move the arm before the trunk.
* ``potential``: potential energy of the upper arm and the forearm-and-hand,
  Σ_i (m_i g)² Δh_i², with Δh_i the height of segment i's centre of mass above its height in the
  rest posture *with the same pelvis pose* (where the person stands is not effort). Masses and
  centre-of-mass fractions are Winter's (body.MASS_FRACTIONS, body.COM_FRACTIONS); the
  forearm-and-hand centre of mass lies on the elbow-wrist line.
* ``discomfort``: joint-limit discomfort, Σ_k [D((q_max − q)/r_k) + D((q − q_min)/r_k)] over the
  body joints, r_k = q_max − q_min and D(u) = (½(sin(5u + 1.571) + 1))^100: ≈ 1 at a limit
  (u = 0), 1.8e-3 at a tenth of the range from it, 4e-12 at a fifth, 5e-101 at mid-range. D is even in u, so past a
  limit it falls again: configurations are expected inside the limits.
"""

from __future__ import annotations

import numpy as np

from pipeline.human.body import COM_FRACTIONS, DEFAULT_BODY, Body
from pipeline.human.joints import BODY_JOINTS, JOINT_INDEX, LOWER, MOTION_RANGE, REST, UPPER
from pipeline.human.kinematics import POINT_INDEX, forward_kinematics

NAMES: tuple[str, ...] = ("effort/displacement", "effort/potential", "effort/discomfort")

GRAVITY = 9.81  # m/s²

#: w_k for joints.BODY_JOINTS (torso ×3, shoulder ×3, elbow, wrist ×2).
DISPLACEMENT_WEIGHTS = np.where(BODY_JOINTS < JOINT_INDEX["shoulder_flexion"], 2.0, 1.0)

DISCOMFORT_GAIN = 5.0
DISCOMFORT_PHASE = 1.571  # the authors' rounding of π/2
DISCOMFORT_POWER = 100

#: (segment, proximal point, distal point) of the two segments whose potential energy counts.
SEGMENTS: tuple[tuple[str, str, str], ...] = (
    ("upper_arm", "shoulder_r", "elbow_r"),
    ("forearm_hand", "elbow_r", "wrist_r"),
)


def displacement(q: np.ndarray) -> np.ndarray:
    """Σ_k w_k |q_k − q_k^rest| / range_k over the body joints, ``(...)``."""
    dq = np.abs(q[..., BODY_JOINTS] - REST[BODY_JOINTS]) / MOTION_RANGE[BODY_JOINTS]
    return dq @ DISPLACEMENT_WEIGHTS


def limit_discomfort(u: np.ndarray) -> np.ndarray:
    """D(u) = (½(sin(5u + 1.571) + 1))^100 for u the distance to a limit in units of the range."""
    return (0.5 * (np.sin(DISCOMFORT_GAIN * u + DISCOMFORT_PHASE) + 1.0)) ** DISCOMFORT_POWER


def discomfort(q: np.ndarray) -> np.ndarray:
    """Σ_k [D((q_max − q)/r) + D((q − q_min)/r)] over the body joints, ``(...)``."""
    qb = q[..., BODY_JOINTS]
    lo, hi = LOWER[BODY_JOINTS], UPPER[BODY_JOINTS]
    r = hi - lo
    return (limit_discomfort((hi - qb) / r) + limit_discomfort((qb - lo) / r)).sum(axis=-1)


def segment_com_heights(points: np.ndarray) -> np.ndarray:
    """Heights of the centres of mass of SEGMENTS, ``(..., 2)``, from points ``(..., P, 3)``."""
    heights = []
    for segment, proximal, distal in SEGMENTS:
        z0 = points[..., POINT_INDEX[proximal], 2]
        z1 = points[..., POINT_INDEX[distal], 2]
        heights.append(z0 + COM_FRACTIONS[segment] * (z1 - z0))
    return np.stack(heights, axis=-1)


def rest_com_heights(q: np.ndarray, body: Body = DEFAULT_BODY) -> np.ndarray:
    """The same heights in the rest posture with q's pelvis pose, ``(..., 2)``."""
    rest = np.array(q, dtype=np.float64, copy=True)
    rest[..., BODY_JOINTS] = REST[BODY_JOINTS]
    return segment_com_heights(forward_kinematics(rest, body)[0])


def segment_weights(body: Body = DEFAULT_BODY) -> np.ndarray:
    """m_i g of SEGMENTS, (2,) newtons."""
    masses = body.segment_masses()
    return np.array([masses[segment] * GRAVITY for segment, _, _ in SEGMENTS])


def potential(heights: np.ndarray, rest_heights: np.ndarray, body: Body = DEFAULT_BODY) -> np.ndarray:
    """Σ_i (m_i g)² Δh_i², ``(...)``, from centre-of-mass heights and their rest heights ``(..., 2)``."""
    return ((heights - rest_heights) ** 2) @ segment_weights(body) ** 2


def effort_features(q: np.ndarray, points: np.ndarray, body: Body = DEFAULT_BODY) -> np.ndarray:
    """The three effort features of NAMES, ``(..., 3)``, from configurations q ``(..., 15)`` and
    their points ``(..., P, 3)``."""
    pe = potential(segment_com_heights(points), rest_com_heights(q, body), body)
    return np.stack([displacement(q), pe, discomfort(q)], axis=-1)
