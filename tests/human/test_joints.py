import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from pipeline.human import REST, forward_kinematics
from pipeline.human.joints import JOINT_INDEX, humerus_elevation
from pipeline.retarget.frames import frame_poses


@settings(max_examples=40, deadline=None)
@given(st.floats(-1.0, 3.0), st.floats(-0.7, 1.4), st.floats(-1.5, 1.2), st.floats(-0.5, 0.5), st.floats(-0.5, 0.5))
def test_humerus_elevation_is_the_angle_from_the_thorax_downward_axis(flexion, abduction, rotation, torso, yaw):
    q = REST.copy()
    q[JOINT_INDEX["shoulder_flexion"]], q[JOINT_INDEX["shoulder_abduction"]] = flexion, abduction
    q[JOINT_INDEX["shoulder_rotation"]], q[JOINT_INDEX["torso_flexion"]], q[3] = rotation, torso, yaw
    points, _ = forward_kinematics(q)
    R, _ = frame_poses(q)
    humerus = points[6] - points[4]  # elbow_r − shoulder_r, in the world
    down = -R[8][:, 2]  # the thorax's downward axis
    expected = np.arctan2(np.linalg.norm(np.cross(humerus, down)), humerus @ down)
    assert_allclose(humerus_elevation(q), expected, atol=1e-9)


def test_humerus_elevation_of_plain_postures():
    q = np.tile(REST, (3, 1))
    q[1, JOINT_INDEX["shoulder_flexion"]] = np.pi / 2
    q[2, JOINT_INDEX["shoulder_abduction"]] = np.pi / 4
    assert_allclose(humerus_elevation(q), [0.0, np.pi / 2, np.pi / 4], atol=1e-12)
