import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from numpy.testing import assert_array_equal

from pipeline.io.c3d import read_c3d
from pipeline.io.lab_import import find_static, import_file
from pipeline.io.manifest import manifest_from_dict
from tests.conftest import SHARED_REAL, needs_shared

SEGMENTS = {"hip", "ab", "chest", "neck", "head"} | {
    f"{s}{p}" for s in "LR" for p in ("Shoulder", "UArm", "FArm", "Hand")
}
needs_real = needs_shared()


def _read_mcap(path):
    """(channel topic → (schema name, message count), manifest dict, decoded messages by topic)."""
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        channels = {
            c.topic: (summary.schemas[c.schema_id].name, summary.statistics.channel_message_counts[i])
            for i, c in summary.channels.items()
        }
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
        messages: dict[str, list] = {}
        for _, channel, _, decoded in reader.iter_decoded_messages():
            messages.setdefault(channel.topic, []).append(decoded)
    return channels, yaml.safe_load(metadata["mocap-ioc/manifest"]["yaml"]), messages


def _subjects(manifest):
    return {s["name"]: s["role"] for s in manifest["subjects"]}


@needs_real
@pytest.mark.parametrize(
    ("name", "frames", "markers", "seen", "subjects", "markersets", "up"),
    [
        (
            "pyomeca_markers_analogs.c3d",
            580,
            51,
            580 * 51 - 305,
            {"boite": "object", "Daphnee": "person"},
            {"Daphnee": "vicon_arm"},
            "z",
        ),
        (
            "ktk_kinematics_tennis_serve_2players.c3d",
            599,
            78,
            599 * 78,
            {"Derrick": "person", "Viktor": "person"},
            {"Derrick": "plug_in_gait_upper", "Viktor": "plug_in_gait_upper"},
            "z",
        ),
        ("rmr_thoracoscapular_FLX01.trc", 794, 9, 794 * 9, {"subject": "person"}, {}, "y"),
        (
            "pyomeca_markers_truncated.trc",
            93,
            51,
            93 * 51,
            {"subject": "person", "boite": "object"},
            {"subject": "vicon_arm"},
            "z",
        ),
    ],
)
def test_marker_files_to_mcap(tmp_path, name, frames, markers, seen, subjects, markersets, up):
    result = import_file(SHARED_REAL / name, tmp_path / "take.mcap")
    channels, manifest, messages = _read_mcap(tmp_path / "take.mcap")
    assert channels == {"/markers": ("mocap4r2_msgs/msg/Markers", frames)}
    assert sum(len(m.markers) for m in messages["/markers"]) == seen  # occluded markers left out
    names = {k.marker_name for m in messages["/markers"] for k in m.markers}
    assert len(names) == markers and all(n.split(":")[0] in subjects for n in names)
    assert [m.frame_number for m in messages["/markers"]] == list(range(frames))
    assert _subjects(manifest) == subjects
    assert {s["name"]: s["markerset"] for s in manifest["subjects"] if "markerset" in s} == markersets
    assert manifest["units"] == "m" and manifest["up_axis"] == up and manifest["take"] == Path(name).stem
    parsed = manifest_from_dict(manifest, "embedded")
    assert all(parsed.assign_marker("/markers", n) == tuple(n.split(":", 1)) for n in names)
    assert result.recording.metadata["up_axis_detected"] == up


@needs_real
def test_vicon_marker_positions_survive_in_metres(tmp_path):
    import_file(SHARED_REAL / "pyomeca_markers_analogs.c3d", tmp_path / "take.mcap")
    _, _, messages = _read_mcap(tmp_path / "take.mcap")
    person = next(m for m in read_c3d(SHARED_REAL / "pyomeca_markers_analogs.c3d").markers if m.subject == "Daphnee")
    k = person.names.index("WRIST")
    first_seen = int(np.argmax(~np.isnan(person.xyz[:, k, 0])))
    wrist = next(x for x in messages["/markers"][first_seen].markers if x.marker_name == "Daphnee:WRIST")
    assert_array_equal([wrist.translation.x, wrist.translation.y, wrist.translation.z], person.xyz[first_seen, k])


@needs_real
def test_kth_handover_to_rigid_bodies(tmp_path):
    result = import_file(SHARED_REAL / "kth_handover_sample", tmp_path / "take.mcap")
    channels, manifest, messages = _read_mcap(tmp_path / "take.mcap")
    assert channels == {"/rigid_bodies": ("mocap4r2_msgs/msg/RigidBodies", 801)}
    first = messages["/rigid_bodies"][0]
    names = {b.rigid_body_name for b in first.rigidbodies}
    assert len(names) == 27 and {"baton", "giver:head", "taker:RHand"} <= names
    assert all(len(m.rigidbodies) == 27 for m in messages["/rigid_bodies"])
    assert _subjects(manifest) == {"baton": "object", "giver": "person", "taker": "person"}
    assert manifest["up_axis"] == "z"
    assert sum("Wrench_" in w for w in result.recording.warnings) == 3


def _pose_names(poses_as, topic, message):
    """(kind, name) of each body a pose message carries, as :meth:`Manifest.assign_body` takes them."""
    if poses_as.endswith("rigidbodies"):
        return [("rigid_body", b.rigid_body_name) for b in message.rigidbodies]
    if poses_as == "tf":
        return [("frame", t.child_frame_id) for t in message.transforms]
    if poses_as == "transform_stamped":
        return [("frame", message.child_frame_id)]
    if poses_as == "foxglove_frame_transform":
        return [("frame", message["child_frame_id"])]
    return [("topic", "")]


@needs_real
@pytest.mark.parametrize(
    ("poses_as", "topics", "per_topic"),
    [
        ("mocap4r2_rigidbodies", 1, 801),
        ("tf", 1, 801),
        pytest.param("mocap_msgs_rigidbodies", 1, 801, marks=pytest.mark.slow),
        pytest.param("transform_stamped", 27, 801, marks=pytest.mark.slow),
        pytest.param("pose_stamped", 27, 801, marks=pytest.mark.slow),
        pytest.param("foxglove_frame_transform", 1, 27 * 801, marks=pytest.mark.slow),
        pytest.param("foxglove_poses_in_frame", 27, 801, marks=pytest.mark.slow),
    ],
)
def test_kth_every_pose_family_is_recognised_by_the_manifest(tmp_path, poses_as, topics, per_topic):
    import_file(SHARED_REAL / "kth_handover_sample", tmp_path / "take.mcap", poses_as=poses_as)
    with open(tmp_path / "take.mcap", "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        counts = summary.statistics.channel_message_counts
        assert len(summary.channels) == topics and set(counts.values()) == {per_topic}
        manifest = manifest_from_dict(
            yaml.safe_load(next(m for m in reader.iter_metadata()).metadata["yaml"]), "embedded"
        )
        cdr = DecoderFactory()
        first_frame = []  # every body appears in the messages of the first frame time
        for schema, channel, message in reader.iter_messages():
            if message.log_time > 0:
                break
            decode = json.loads if channel.message_encoding == "json" else cdr.decoder_for("cdr", schema)
            first_frame.append((channel.topic, decode(message.data)))
    assigned = [
        manifest.assign_body(kind, topic, name)
        for topic, message in first_frame
        for kind, name in _pose_names(poses_as, topic, message)
    ]
    assert len(assigned) == 27
    assigned = set(assigned)
    expected = {("baton", "baton")} | {(p, b) for p in ("giver", "taker") for b in SEGMENTS}
    assert assigned == expected
    assert {s.name: s.markerset for s in manifest.subjects} == {
        "baton": None,
        "giver": "optitrack_skeleton",
        "taker": "optitrack_skeleton",
    }


@needs_real
def test_truncated_trc_gets_the_same_marker_names_as_its_c3d(tmp_path):
    """The TRC flattens ``boite:gauche_ext`` to ``boite_gauche_ext``; import puts the box back as its own subject."""
    import_file(SHARED_REAL / "pyomeca_markers_truncated.trc", tmp_path / "trc.mcap", subject="Daphnee")
    import_file(SHARED_REAL / "pyomeca_markers_analogs.c3d", tmp_path / "c3d.mcap")
    names = [
        {k.marker_name for m in _read_mcap(tmp_path / f)[2]["/markers"] for k in m.markers}
        for f in ("trc.mcap", "c3d.mcap")
    ]
    assert names[0] == names[1] and len(names[0]) == 51


@needs_real
@pytest.mark.parametrize(
    ("name", "marker_rows", "occluded", "body_rows", "subjects"),
    [
        ("pyomeca_markers_analogs.c3d", 580 * 51, 305, 0, {"Daphnee", "boite"}),
        ("ktk_kinematics_tennis_serve_2players.c3d", 599 * 78, 0, 0, {"Derrick", "Viktor"}),
        ("rmr_thoracoscapular_FLX01.trc", 794 * 9, 0, 0, {"subject"}),
        ("pyomeca_markers_truncated.trc", 93 * 51, 0, 0, {"subject", "boite"}),
        ("kth_handover_sample", 0, 0, 801 * 27, {"giver", "taker", "baton"}),
    ],
)
def test_ingest_of_the_imported_log(tmp_path, name, marker_rows, occluded, body_rows, subjects):
    ingest = pytest.importorskip("pipeline.io.log_ingest").ingest
    import_file(SHARED_REAL / name, tmp_path / "take.mcap")
    result = ingest([tmp_path / "take.mcap"], None)
    markers, bodies = result.markers.to_pandas(), result.bodies.to_pandas()
    assert len(markers) == marker_rows and len(bodies) == body_rows
    assert set(markers["subject"]) | set(bodies["subject"]) == subjects
    if marker_rows:
        assert int(markers["occluded"].sum()) == occluded
        assert set(markers["take"]) == {Path(name).stem}
    # z up after ingest, whatever the file's up axis: the trunk's top is above its bottom
    heights = pd.concat([markers.groupby("marker")["z"].mean(), bodies.groupby("body")["z"].mean()])
    above = {"STER": "ASISr", "C7": "LASI", "centijc7": "centpxt8", "head": "hip"}
    pairs = [(a, b) for a, b in above.items() if a in heights and b in heights]
    assert pairs and all(heights[a] > heights[b] + 0.1 for a, b in pairs)


def test_find_static_prefers_the_one_named_like_the_trial(tmp_path):
    for name in ("ADL001_static.csv", "ADL002_static.csv", "ADL001FL1.csv"):
        (tmp_path / name).write_text("")
    assert find_static(tmp_path / "ADL001FL1.csv", {"ADL001"}).name == "ADL001_static.csv"
    assert find_static(tmp_path / "X.csv", {"ADL002"}).name == "ADL002_static.csv"
    assert find_static(tmp_path / "X.csv", {"nobody"}) is None
