"""The 15-DoF upper-body human model: segment lengths, joints, batch FK, pinocchio model, URDF."""

from pipeline.human.body import DEFAULT_BODY, Body
from pipeline.human.joints import JOINT_NAMES, LOWER, MOTION_RANGE, NQ, REST, UPPER
from pipeline.human.kinematics import POINT_INDEX, POINT_NAMES, forward_kinematics, point_jacobians

__all__ = [
    "Body",
    "DEFAULT_BODY",
    "JOINT_NAMES",
    "LOWER",
    "UPPER",
    "MOTION_RANGE",
    "NQ",
    "REST",
    "POINT_NAMES",
    "POINT_INDEX",
    "forward_kinematics",
    "point_jacobians",
]
