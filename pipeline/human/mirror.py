"""Left-arm reaching by mirroring: reflect the world in the sagittal (x-z) plane.

A left-arm reach is retargeted onto the right-arm model after reflecting its markers with
``mirror_points``; the model's points are mapped back to the real world with the same reflection.
Point names keep meaning *the reaching arm*: after mirroring, ``wrist_r`` is the real left wrist,
so features treat the reaching arm alike on both sides.
"""

from __future__ import annotations

import numpy as np

#: S = diag(1, −1, 1): reflection y → −y.
MIRROR = np.diag([1.0, -1.0, 1.0])


def mirror_points(x: np.ndarray) -> np.ndarray:
    """Reflect world points ``(..., 3)`` in the x-z plane (an involution)."""
    return np.asarray(x) * np.array([1.0, -1.0, 1.0])


def mirror_configuration(q: np.ndarray) -> np.ndarray:
    """The pelvis and torso of the reflected person: y translation and the x- and z-axis rotations flip.

    The arm joints keep their values: reflecting a right-arm posture gives the same posture of the
    left arm, which the right-arm model represents in the mirrored world.
    """
    q = np.array(q, dtype=float, copy=True)
    q[..., [1, 3, 5, 7, 8]] *= -1.0  # pelvis_ty, pelvis_yaw, pelvis_roll, torso_bend, torso_rotation
    return q
