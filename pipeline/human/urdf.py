"""URDF export of a parametrised body, so ROS tools and Rerun show the same person.

Each joint of ``joints.JOINTS`` becomes a URDF joint between two links; the visuals are capsule-like
cylinders along the segments. Loading the URDF back in pinocchio gives the same kinematics
(checked in ``tests/test_urdf.py``).
"""

from __future__ import annotations

from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from pipeline.human.body import DEFAULT_BODY, Body
from pipeline.human.joints import JOINTS, LOWER, UPPER
from pipeline.human.kinematics import joint_offsets


def _vec(v) -> str:
    return " ".join(f"{float(x):.9g}" for x in v)


def _cylinder(start: np.ndarray, end: np.ndarray, radius: float) -> str:
    """A cylinder visual from ``start`` to ``end`` in the link frame (segments are axis-aligned)."""
    axis = end - start
    length = float(np.linalg.norm(axis))
    if length < 1e-9:
        return ""
    k = int(np.argmax(np.abs(axis)))
    rpy = {0: (0.0, np.pi / 2, 0.0), 1: (np.pi / 2, 0.0, 0.0), 2: (0.0, 0.0, 0.0)}[k]
    return (
        f'<visual><origin xyz="{_vec((start + end) / 2)}" rpy="{_vec(rpy)}"/>'
        f'<geometry><cylinder radius="{radius:.4g}" length="{length:.6g}"/></geometry></visual>'
    )


def to_urdf(body: Body = DEFAULT_BODY, name: str = "human") -> str:
    """URDF text of the 15-DoF model of ``body``; link ``<joint>_link`` follows joint ``<joint>``."""
    offsets = joint_offsets(body)
    # segment drawn in the link that carries it: the child joint's offset
    visuals = {
        5: (offsets[6], 0.12),
        8: (offsets[9] + np.array([0, body.shoulder_width / 2, 0]), 0.1),
        11: (offsets[12], 0.04),
        12: (offsets[13], 0.035),
        14: (np.array([0, 0, -body.hand]), 0.03),
    }
    parts = [f'<?xml version="1.0"?>\n<robot name={quoteattr(name)}>', '<link name="world"/>']
    parent = "world"
    for j, (jname, kind, axis) in enumerate(JOINTS):
        link = f"{jname}_link"
        visual = ""
        if j in visuals:
            end, radius = visuals[j]
            visual = _cylinder(np.zeros(3), end, radius)
        if j == 8:  # shoulders and head on the trunk
            half = body.shoulder_width / 2
            top = np.array([0, 0, body.trunk])
            visual += _cylinder(top + [0, -half, 0], top + [0, half, 0], 0.05)
            visual += (
                f'<visual><origin xyz="{_vec(top + [0, 0, body.neck])}"/>'
                f'<geometry><sphere radius="0.1"/></geometry></visual>'
            )
        parts.append(
            f'<link name="{link}"><inertial><mass value="1e-3"/>'
            f'<inertia ixx="1e-6" iyy="1e-6" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial>{visual}</link>'
        )
        jtype = "prismatic" if kind == "P" else "revolute"
        parts.append(
            f'<joint name="{jname}" type="{jtype}"><parent link="{parent}"/><child link="{link}"/>'
            f'<origin xyz="{_vec(offsets[j])}" rpy="0 0 0"/><axis xyz="{_vec(axis)}"/>'
            f'<limit lower="{LOWER[j]:.9g}" upper="{UPPER[j]:.9g}" effort="1000" velocity="10"/></joint>'
        )
        parent = link
    parts.append("</robot>\n")
    return "\n".join(parts)


def write_urdf(path: str | Path, body: Body = DEFAULT_BODY, name: str = "human") -> Path:
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(to_urdf(body, name))
    tmp.replace(path)
    return path
