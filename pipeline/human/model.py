"""The 15-DoF human model in pinocchio, built from a Body's segment lengths.

Pinocchio's ``addJoint`` makes no frames, so every point of POINT_NAMES is added as an
operational frame on its joint; ``frame_positions`` reads them back after ``framesForwardKinematics``.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from pipeline.human.body import DEFAULT_BODY, Body
from pipeline.human.joints import JOINTS, LOWER, NQ, UPPER
from pipeline.human.kinematics import _POINT_FRAME, POINT_NAMES, joint_offsets, point_offsets


def _joint_model(kind: str, axis: tuple[float, float, float]) -> pin.JointModel:
    k = int(np.argmax(np.abs(axis)))
    positive = axis[k] > 0
    if kind == "P":
        return (
            [pin.JointModelPX, pin.JointModelPY, pin.JointModelPZ][k]()
            if positive
            else (pin.JointModelPrismaticUnaligned(np.array(axis, dtype=float)))
        )
    if positive:
        return [pin.JointModelRX, pin.JointModelRY, pin.JointModelRZ][k]()
    return pin.JointModelRevoluteUnaligned(np.array(axis, dtype=float))


def build_model(body: Body = DEFAULT_BODY) -> pin.Model:
    """A pinocchio model with the 15 joints of ``joints.JOINTS`` and one frame per point."""
    model = pin.Model()
    model.name = "human_right_arm"
    offsets = joint_offsets(body)
    parent = 0
    for j, (name, kind, axis) in enumerate(JOINTS):
        placement = pin.SE3(np.eye(3), offsets[j])
        big = np.array([1e3])
        parent = model.addJoint(
            parent, _joint_model(kind, axis), placement, name, big, big, np.array([LOWER[j]]), np.array([UPPER[j]])
        )
    for name, frame, offset in zip(POINT_NAMES, _POINT_FRAME, point_offsets(body)):
        joint_id = int(frame) + 1  # pinocchio's joint 0 is the universe
        model.addFrame(pin.Frame(name, joint_id, pin.SE3(np.eye(3), offset), pin.FrameType.OP_FRAME))
    assert model.nq == NQ and model.nv == NQ
    return model


def frame_positions(model: pin.Model, data: pin.Data, q: np.ndarray) -> np.ndarray:
    """Positions of POINT_NAMES at one configuration through pinocchio, (P, 3)."""
    pin.framesForwardKinematics(model, data, np.asarray(q, dtype=float))
    return np.array([data.oMf[model.getFrameId(name)].translation for name in POINT_NAMES])
