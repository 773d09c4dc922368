import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal
from scipy.spatial.transform import Rotation

from pipeline.errors import InputError
from pipeline.io.optitrack_csv import read_optitrack_folder, split_pose_filename
from tests.conftest import KTH, needs_shared

needs_real = needs_shared(KTH)

SEGMENTS = {"hip", "ab", "chest", "neck", "head"} | {
    f"{side}{part}" for side in "LR" for part in ("Shoulder", "UArm", "FArm", "Hand")
}
# Parent → child along Motive's upper-body skeleton; the offsets of these are fixed bone lengths.
RIGID_BONES = [
    ("hip", "ab"), ("chest", "neck"), ("neck", "head"),
    ("chest", "LShoulder"), ("LShoulder", "LUArm"), ("LUArm", "LFArm"),
    ("chest", "RShoulder"), ("RShoulder", "RUArm"), ("RUArm", "RFArm"),
]  # fmt: skip


@pytest.fixture(scope="module")
def kth():
    return read_optitrack_folder(KTH)


def _pose(recording, subject, body):
    return next(p for p in recording.poses if p.subject == subject and p.body == body)


def _offset_in_parent_frame(parent, child, xyzw):
    """R_parentᵀ (p_child − p_parent) per frame, reading the parent's quaternion columns in order ``xyzw``."""
    return Rotation.from_quat(parent.quaternion[:, xyzw]).inv().apply(child.position - parent.position)


@needs_real
def test_kth_subjects_segments_and_frames(kth):
    assert {(p.subject) for p in kth.poses} == {"giver", "taker", "baton"}
    for person in ("giver", "taker"):
        assert {p.body for p in kth.poses if p.subject == person} == SEGMENTS
    assert [p.body for p in kth.poses if p.subject == "baton"] == ["baton"]
    assert len(kth.poses) == 27
    for pose in kth.poses:
        assert pose.position.shape == (801, 3) and pose.quaternion.shape == (801, 4)
        assert_array_equal(pose.time_ns[:2], [0, 8_333_333])  # 120 Hz
        assert not np.isnan(pose.position).any()
    head, hip = _pose(kth, "giver", "head"), _pose(kth, "giver", "hip")
    assert 0.45 < np.median(head.position[:, 2] - hip.position[:, 2]) < 0.7  # metres, z up
    wrench = [w for w in kth.warnings if "Wrench_" in w]
    assert len(wrench) == 3 and all("left out" in w for w in wrench)


@needs_real
def test_kth_quaternions_are_xyzw(kth):
    """The evidence behind the (x, y, z, w) reading: bone offsets are constant in the parent's frame."""
    for pose in kth.poses:
        assert_allclose(np.linalg.norm(pose.quaternion, axis=1), 1.0, atol=1e-5)  # holds in any order
    as_read, as_wxyz = [0, 1, 2, 3], [1, 2, 3, 0]
    for person in ("giver", "taker"):
        for parent_name, child_name in RIGID_BONES:
            parent, child = _pose(kth, person, parent_name), _pose(kth, person, child_name)
            spread_xyzw = _offset_in_parent_frame(parent, child, as_read).std(axis=0).max()
            spread_wxyz = _offset_in_parent_frame(parent, child, as_wxyz).std(axis=0).max()
            spread_world = (child.position - parent.position).std(axis=0).max()
            bone = (person, parent_name, child_name)
            assert spread_xyzw < 1e-4, bone  # < 0.1 mm: a rigid bone (the files' rounding is ~0.04 mm)
            assert spread_wxyz > 2e-3 and spread_wxyz > 0.5 * spread_world, bone  # as wobbly as no frame at all


def _write_pose(path, rows):
    path.write_text("x,y,z,q0,q1,q2,q3\n" + "".join(",".join(map(str, r)) + "\n" for r in rows))


def test_folder_layout_rate_and_lost_frames(tmp_path):
    _write_pose(
        tmp_path / "anna_head_pose_saved.csv", [[0, 0, 1, 0, 0, 0, 1], [0, 0, 1, 0, 0, 0, 0], [1, 2, 3, 0, 0, 0, 1]]
    )
    _write_pose(
        tmp_path / "cup_pose_saved.csv", [[1, 0, 0, 0, 0, 0, 1], ["", "", "", "", "", "", ""], [1, 0, 0, 0, 0, 0, 1]]
    )
    (tmp_path / "Wrench_anna_saved.csv").write_text("Fx,Fy,Fz,Tx,Ty,Tz\n0,0,0,0,0,0\n")
    recording = read_optitrack_folder(tmp_path, rate_hz=100.0, units="mm")
    head, cup = recording.poses  # sorted by file name
    assert (head.subject, head.body, cup.subject, cup.body) == ("anna", "head", "cup", "cup")
    assert_array_equal(head.time_ns, [0, 10_000_000, 20_000_000])
    assert_allclose(head.position[2], [1e-3, 2e-3, 3e-3])
    assert np.isnan(head.position[1]).all() and np.isnan(head.quaternion[1]).all()  # zero quaternion: lost
    assert np.isnan(cup.position[1]).all() and not np.isnan(cup.position[[0, 2]]).any()
    assert sum("1 of 3 frames not tracked" in w for w in recording.warnings) == 2
    assert any("Wrench_anna_saved.csv" in w for w in recording.warnings)


def test_bad_folders_and_cells_name_the_file(tmp_path):
    with pytest.raises(InputError, match="no \\*_pose_saved.csv"):
        read_optitrack_folder(tmp_path)
    (tmp_path / "a_b_pose_saved.csv").write_text("x,y,z,qw,qx,qy,qz\n0,0,0,1,0,0,0\n")
    with pytest.raises(InputError, match=r"a_b_pose_saved\.csv: line 1: expected header"):
        read_optitrack_folder(tmp_path)
    _write_pose(tmp_path / "a_b_pose_saved.csv", [[0, 0, 0, 0, 0, 0, 1], [0, "oops", 0, 0, 0, 0, 1]])
    with pytest.raises(InputError, match=r"a_b_pose_saved\.csv: line 3, column y: 'oops'"):
        read_optitrack_folder(tmp_path)
    with pytest.raises(InputError, match="not a folder"):
        read_optitrack_folder(tmp_path / "a_b_pose_saved.csv")


@pytest.mark.parametrize("rate", [0.0, -5.0, float("nan"), float("inf")])
def test_rate_must_be_finite_and_positive(tmp_path, rate):
    _write_pose(tmp_path / "a_b_pose_saved.csv", [[0, 0, 0, 0, 0, 0, 1]])
    with pytest.raises(InputError, match=r"rate .* Hz, expected a finite number > 0"):
        read_optitrack_folder(tmp_path, rate_hz=rate)


def test_split_pose_filename():
    assert split_pose_filename("giver_LFArm_pose_saved.csv") == ("giver", "LFArm")
    assert split_pose_filename("baton_pose_saved.csv") == ("baton", "baton")
