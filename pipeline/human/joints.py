"""The 15 degrees of freedom of the right-arm reaching model, their axes, limits and rest posture.

All joint frames coincide in orientation with the pelvis frame at q = 0 (x forward, y left, z up),
with the arms hanging. Rotation sequences are chosen so their singularities lie outside the
reaching workspace:

* pelvis z-y-x (yaw, pitch, roll): singular only at ±90° pitch;
* torso y-x-z (flexion, lateral bend, axial rotation): singular at ±90° lateral bend;
* shoulder y-x-z (flexion, abduction, internal rotation about the humerus): singular with the arm
  abducted 90° straight out to the side, not at rest (ISB's Y-X-Y is singular with the arm hanging,
  where every reach starts);
* elbow flexion; wrist flexion and radial deviation.

Limits (active range of motion of healthy adults) from the AAOS tables (Greene & Heckman 1994) and
Soucie et al. 2011, rounded; the shoulder abduction bound stops short of the 90° singularity.

Lab conventions, mapped by measurement on the UE ADL set's own processing (``tests/retarget/test_ue_adl_lab.py``;
Vicon Nexus, angles zero at the static trial's posture):

* lab ``elbow flexion-extension`` = ``elbow_flexion`` − its value in the static posture (flexion positive);
* lab ``Shoulder flexion-extension`` = :func:`humerus_elevation` − its static value: the lab's shoulder triple
  (``horiz abd-adduction``, ``flexion-extension``, ``internal-external rotation``) is a plane-of-elevation /
  elevation / axial-rotation sequence (ISB's Y-X-Y kind), whose middle angle is the humerus's elevation from
  the thorax's downward axis, not the model's y-x-z ``shoulder_flexion`` (which differs from it by 14° median
  there, the elevation by 4°).
"""

from __future__ import annotations

import numpy as np

NQ = 15

#: (name, kind, axis in the parent frame). Kind "P" prismatic, "R" revolute.
JOINTS: tuple[tuple[str, str, tuple[float, float, float]], ...] = (
    ("pelvis_tx", "P", (1.0, 0.0, 0.0)),
    ("pelvis_ty", "P", (0.0, 1.0, 0.0)),
    ("pelvis_tz", "P", (0.0, 0.0, 1.0)),
    ("pelvis_yaw", "R", (0.0, 0.0, 1.0)),
    ("pelvis_pitch", "R", (0.0, 1.0, 0.0)),  # + leans forward
    ("pelvis_roll", "R", (1.0, 0.0, 0.0)),  # + tilts to the right
    ("torso_flexion", "R", (0.0, 1.0, 0.0)),  # + bends forward
    ("torso_bend", "R", (1.0, 0.0, 0.0)),  # + bends to the right
    ("torso_rotation", "R", (0.0, 0.0, 1.0)),  # + turns to the left
    ("shoulder_flexion", "R", (0.0, -1.0, 0.0)),  # + raises the arm forward
    ("shoulder_abduction", "R", (-1.0, 0.0, 0.0)),  # + raises the arm to the right side
    ("shoulder_rotation", "R", (0.0, 0.0, 1.0)),  # + internal rotation
    ("elbow_flexion", "R", (0.0, -1.0, 0.0)),
    ("wrist_flexion", "R", (1.0, 0.0, 0.0)),  # + towards the palm (palm faces the midline)
    ("wrist_deviation", "R", (0.0, -1.0, 0.0)),  # + radial (towards the thumb)
)

JOINT_NAMES: tuple[str, ...] = tuple(j[0] for j in JOINTS)
JOINT_INDEX: dict[str, int] = {name: i for i, name in enumerate(JOINT_NAMES)}
AXES = np.array([j[2] for j in JOINTS])
PRISMATIC = np.array([j[1] == "P" for j in JOINTS])

#: the joints of the body proper (torso and arm), on which effort is measured; the pelvis pose
#: says where the person stands, not how hard they work.
BODY_JOINTS = np.arange(6, NQ)

_deg = np.deg2rad
LOWER = np.array(
    [
        -5.0,
        -5.0,
        0.3,
        -np.pi,
        _deg(-30),
        _deg(-30),
        _deg(-30),
        _deg(-35),
        _deg(-45),
        _deg(-60),
        _deg(-40),
        _deg(-90),
        _deg(0),
        _deg(-70),
        _deg(-30),
    ]
)
UPPER = np.array(
    [
        5.0,
        5.0,
        1.3,
        np.pi,
        _deg(60),
        _deg(30),
        _deg(90),
        _deg(35),
        _deg(45),
        _deg(180),
        _deg(85),
        _deg(70),
        _deg(145),
        _deg(80),
        _deg(20),
    ]
)

#: a typical excursion of each joint during a reach: the joint range, except the pelvis
#: translations, which are bounded by the room rather than by anatomy.
MOTION_RANGE = UPPER - LOWER
MOTION_RANGE[:3] = 0.5

#: relaxed standing with the arm hanging and the elbow slightly bent; pelvis at hip height of the
#: default body (overwritten per subject from its calibration).
REST = np.zeros(NQ)
REST[2] = 0.93
REST[JOINT_INDEX["elbow_flexion"]] = _deg(15)


def humerus_elevation(q: np.ndarray) -> np.ndarray:
    """Angle θ between the humerus and the thorax's downward axis (rad), ``(..., 15)`` → ``(...)``.

    With the y-x-z sequence the humerus's direction in the thorax frame is R_y(−f) R_x(−a) (0, 0, −1) =
    (sin f cos a, −sin a, −cos f cos a) up to the signs of its horizontal parts: θ = arccos(cos f · cos a),
    f = shoulder_flexion, a = shoulder_abduction, taken as atan2 of the horizontal and downward parts (exact
    near 0, where arccos is not).
    """
    q = np.asarray(q, dtype=float)
    f, a = q[..., JOINT_INDEX["shoulder_flexion"]], q[..., JOINT_INDEX["shoulder_abduction"]]
    return np.arctan2(np.hypot(np.sin(f) * np.cos(a), np.sin(a)), np.cos(f) * np.cos(a))


def clip_to_limits(q: np.ndarray) -> np.ndarray:
    return np.clip(q, LOWER, UPPER)
