"""The MCAP writer: every family decodes with the reference decoders (mcap_ros2, json) to what was written."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st
from mcap.reader import make_reader
from mcap_ros2._dynamic import serialize_dynamic
from mcap_ros2.decoder import DecoderFactory
from numpy.testing import assert_allclose, assert_array_equal

from pipeline.errors import InputError
from pipeline.io.lab_recording import MarkerStream, PoseStream, Recording
from pipeline.io.markers_cdr import MarkersEncoder
from pipeline.io.mcap_writer import MANIFEST_METADATA, POSES_SCHEMA, write_recording
from pipeline.io.msgdefs import ros2_msgdef


def _recording(frames: int = 30) -> Recording:
    rng = np.random.default_rng(1)
    t = np.arange(frames, dtype=np.int64) * 10_000_000
    xyz = rng.normal(size=(frames, 3, 3))
    xyz[4, 1] = np.nan
    q = rng.normal(size=(frames, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return Recording(
        source="unit",
        markers=[MarkerStream("alice", ["LSHO", "RSHO", "C7"], t, xyz)],
        poses=[
            PoseStream("alice", "pelvis", t, rng.normal(size=(frames, 3)), q),
            PoseStream("box", "box", t[::2], rng.normal(size=(frames // 2, 3)), q[::2]),
        ],
    )


def _decoded(path):
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        out = []
        for schema, channel, message in reader.iter_messages():
            if channel.message_encoding == "json":
                out.append((schema.name, channel.topic, message.log_time, json.loads(message.data)))
            else:
                decoder = DecoderFactory().decoder_for(channel.message_encoding, schema)
                out.append((schema.name, channel.topic, message.log_time, decoder(message.data)))
        return out, list(reader.iter_metadata())


def test_markers_decode_with_mcap_ros2_and_omit_occluded(tmp_path):
    rec = _recording()
    path = write_recording(rec, tmp_path / "a.mcap", start_ns=5_000_000_000)
    messages, _ = _decoded(path)
    frames = [m for m in messages if m[1] == "/markers"]
    assert len(frames) == 30
    for frame, (_, _, log_time, msg) in enumerate(frames):
        assert msg.frame_number == frame
        assert msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec == log_time == 5_000_000_000 + frame * 10**7
        present = ~np.isnan(rec.markers[0].xyz[frame]).any(axis=1)
        names = [f"alice:{n}" for n, p in zip(rec.markers[0].names, present) if p]
        assert [m.marker_name for m in msg.markers] == names
        got = np.array([[m.translation.x, m.translation.y, m.translation.z] for m in msg.markers])
        assert_array_equal(got, rec.markers[0].xyz[frame][present])


@pytest.mark.parametrize("poses_as", sorted(POSES_SCHEMA))
def test_every_pose_family_decodes_to_the_written_poses(tmp_path, poses_as):
    rec = _recording()
    messages, _ = _decoded(write_recording(rec, tmp_path / "a.mcap", poses_as=poses_as))
    got: dict[str, list] = {}
    for schema, topic, _, msg in messages:
        if topic == "/markers":
            continue
        assert schema == POSES_SCHEMA[poses_as]
        if poses_as.endswith("rigidbodies"):
            for b in msg.rigidbodies:
                got.setdefault(b.rigid_body_name, []).append(b.pose)
        elif poses_as == "tf":
            for tr in msg.transforms:
                got.setdefault(tr.child_frame_id, []).append(tr.transform)
        elif poses_as == "transform_stamped":
            got.setdefault(msg.child_frame_id, []).append(msg.transform)
        elif poses_as == "pose_stamped":
            got.setdefault(topic, []).append(msg.pose)
        elif poses_as == "foxglove_frame_transform":
            got.setdefault(msg["child_frame_id"], []).append(msg)
        else:
            got.setdefault(topic, []).extend(msg["poses"])
    expected_names = {
        "mocap4r2_rigidbodies": ["alice:pelvis", "box"],
        "mocap_msgs_rigidbodies": ["alice:pelvis", "box"],
        "tf": ["vicon/alice/pelvis", "vicon/box/box"],
        "transform_stamped": ["vicon/alice/pelvis", "vicon/box/box"],
        "pose_stamped": ["/alice/pelvis/pose", "/box/box/pose"],
        "foxglove_frame_transform": ["alice/pelvis", "box/box"],
        "foxglove_poses_in_frame": ["/alice/pelvis/poses", "/box/box/poses"],
    }[poses_as]
    assert sorted(got) == expected_names
    for name, stream in zip(expected_names, rec.poses):
        items = got[name]
        if poses_as.startswith("foxglove"):
            p = np.array([[i["translation" if "translation" in i else "position"][k] for k in "xyz"] for i in items])
            q = np.array([[i["rotation" if "rotation" in i else "orientation"][k] for k in "xyzw"] for i in items])
        else:
            p = np.array([[getattr(getattr(i, "translation", None) or i.position, k) for k in "xyz"] for i in items])
            q = np.array([[getattr(getattr(i, "rotation", None) or i.orientation, k) for k in "xyzw"] for i in items])
        assert_allclose(p, stream.position)
        assert_allclose(q, stream.quaternion)


def test_manifest_is_stored_as_metadata(tmp_path):
    manifest = {"take": "t1", "units": "mm", "subjects": [{"name": "alice", "role": "person"}]}
    _, metadata = _decoded(write_recording(_recording(), tmp_path / "a.mcap", manifest=manifest))
    record = next(m for m in metadata if m.name == MANIFEST_METADATA)
    assert yaml.safe_load(record.metadata["yaml"]) == manifest


def test_failed_write_leaves_the_old_file_and_no_temp(tmp_path, monkeypatch):
    path = tmp_path / "a.mcap"
    path.write_bytes(b"old")
    with pytest.raises(ValueError, match="poses_as"):
        write_recording(_recording(), path, poses_as="nonsense")
    rec = _recording()
    rec.poses[0].quaternion = rec.poses[0].quaternion[:3]
    with pytest.raises(InputError, match="'alice'/'pelvis'"):
        write_recording(rec, path)
    assert path.read_bytes() == b"old"
    encode = MarkersEncoder.encode

    def fail_at_frame_10(self, stamp_ns, frame_number, xyz):
        if frame_number == 10:
            raise RuntimeError("disk full")
        return encode(self, stamp_ns, frame_number, xyz)

    monkeypatch.setattr(MarkersEncoder, "encode", fail_at_frame_10)
    with pytest.raises(RuntimeError, match="disk full"):
        write_recording(_recording(), path)
    assert path.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["a.mcap"]


@settings(max_examples=40, deadline=None)
@given(
    names=st.lists(st.text(alphabet="abcXYZ:_é0", min_size=0, max_size=11), min_size=1, max_size=6),
    frame_id=st.text(alphabet="abc/", max_size=7),
    stamp=st.integers(0, 2**40),
    frame=st.integers(0, 2**32 - 1),
    data=st.data(),
)
def test_fast_markers_encoder_matches_mcap_ros2_bytes(names, frame_id, stamp, frame, data):
    present = data.draw(st.lists(st.booleans(), min_size=len(names), max_size=len(names)))
    xyz = np.arange(len(names) * 3, dtype=float).reshape(-1, 3) * 0.37
    xyz[~np.array(present)] = np.nan
    schema = "mocap4r2_msgs/msg/Markers"
    reference = serialize_dynamic(schema, ros2_msgdef(schema))[schema]
    msg = {
        "header": {"stamp": {"sec": stamp // 10**9, "nanosec": stamp % 10**9}, "frame_id": frame_id},
        "frame_number": frame,
        "markers": [
            {"id_type": 2, "marker_index": i, "marker_name": n, "translation": dict(zip("xyz", map(float, xyz[i])))}
            for i, n in enumerate(names)
            if present[i]
        ],
    }
    assert MarkersEncoder(names, frame_id).encode(stamp, frame, xyz) == reference(msg)


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (lambda t: t.__setitem__(5, t[4]), r"markers of 'alice': frame 5 at 40000000 ns does not follow"),
        (lambda t: t.__setitem__(5, t[3]), r"markers of 'alice': frame 5 at 30000000 ns does not follow"),
        (lambda t: t.__setitem__(29, 2**62), r"markers of 'alice': frame 29 at 4611686018427387904 ns is out of range"),
        (lambda t: t.__setitem__(0, -1), r"markers of 'alice': frame 0 at -1 ns is out of range"),
    ],
)
def test_frames_at_one_time_or_out_of_range_are_refused(tmp_path, edit, match):
    """Two frames at one time were written as one message, the other silently lost; a huge time crashed the writer."""
    rec = _recording()
    edit(rec.markers[0].time_ns)  # the poses' times too (views of one array): the markers are checked first
    path = tmp_path / "a.mcap"
    with pytest.raises(InputError, match=r"^unit: " + match):
        write_recording(rec, path)
    assert not path.exists() and not list(tmp_path.iterdir())


def test_pose_times_are_checked_too(tmp_path):
    rec = _recording()
    rec.poses[1].time_ns = rec.poses[1].time_ns.copy()  # a view of the markers' times
    rec.poses[1].time_ns[3] = rec.poses[1].time_ns[2]
    with pytest.raises(InputError, match=r"pose of 'box'/'box': frame 3 .* does not follow"):
        write_recording(rec, tmp_path / "a.mcap")
