"""Per-reach errors of a planned trajectory against the human one."""

from __future__ import annotations

import numpy as np

from pipeline.evaluation.dtw import dtw_distance
from pipeline.human.body import Body
from pipeline.human.kinematics import POINT_INDEX, forward_kinematics

#: the joint centres compared by DTW (the follow-up papers' choice).
JOINT_CENTRES = ("pelvis", "torso", "shoulder_r", "elbow_r", "wrist_r")
_CENTRES = np.array([POINT_INDEX[p] for p in JOINT_CENTRES])
_WRIST = POINT_INDEX["wrist_r"]


def reach_errors(planned: np.ndarray, human: np.ndarray, body: Body) -> dict[str, float]:
    """DTW distance between joint-centre paths, mean wrist distance at equal waypoints, final wrist error (m)."""
    p, _ = forward_kinematics(planned, body)
    h, _ = forward_kinematics(human, body)
    return {
        "dtw_m": dtw_distance(p[:, _CENTRES], h[:, _CENTRES]),
        "wrist_error_m": float(np.linalg.norm(p[:, _WRIST] - h[:, _WRIST], axis=-1).mean()),
        "goal_error_m": float(np.linalg.norm(p[-1, _WRIST] - h[-1, _WRIST])),
    }
