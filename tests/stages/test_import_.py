import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from numpy.testing import assert_array_equal

from pipeline.cli import main
from pipeline.io.c3d import read_c3d
from pipeline.io.lab_recording import MarkerStream, PoseStream, Recording
from pipeline.io.manifest import manifest_from_dict
from pipeline.stages.import_ import detect_up_axis, import_file, subject_roles
from tests.conftest import SHARED_REAL, needs_shared, nexus_person_csv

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


def _person(subject="p", up=2, n=200, seed=0):
    """A standing person's trunk landmarks, vertical along axis ``up``, swaying a little."""
    rng = np.random.default_rng(seed)
    heights = {"head": 1.7, "C7": 1.5, "STRN": 1.35, "LASI": 1.0, "RPSI": 1.0, "T10": 1.2}
    xyz = np.zeros((n, len(heights), 3))
    xyz[:, :, up] = list(heights.values())
    xyz += rng.normal(0, 0.05, (n, 1, 3)) + rng.normal(0, 0.01, xyz.shape)
    return MarkerStream(subject, list(heights), np.arange(n, dtype=np.int64) * 10_000_000, xyz)


@pytest.mark.parametrize("up", [1, 2])
def test_up_axis_is_the_trunk_direction(up):
    recording = Recording("synthetic", markers=[_person(up=up)])
    assert detect_up_axis(recording, {"p": "person"}) == "xyz"[up]


def test_up_axis_not_detected_for_a_person_lying_diagonally():
    stream = _person()
    stream.xyz = stream.xyz[:, :, [2, 2, 0]] * [1, 1, 0]  # trunk along x + y: no axis dominates
    assert detect_up_axis(Recording("synthetic", markers=[stream]), {"p": "person"}) is None


def test_roles_from_names_rigidity_and_own_body():
    rng = np.random.default_rng(1)
    corners = rng.uniform(-0.2, 0.2, (1, 4, 3))
    drift = np.cumsum(rng.normal(0, 0.01, (100, 1, 3)), axis=0)
    t = np.arange(100, dtype=np.int64)
    crate = MarkerStream("thing7", ["a", "b", "c", "d"], t, corners + drift)  # rigid, unknown name
    box = MarkerStream("box", ["a"], t, drift)  # one marker: rigidity cannot tell, the name does
    q = np.tile([0.0, 0.0, 0.0, 1.0], (100, 1))
    poses = [PoseStream("stick", "stick", t, drift[:, 0], q), PoseStream("anna", "head", t, drift[:, 0], q)]
    recording = Recording("synthetic", markers=[_person(), crate, box], poses=poses)
    assert subject_roles(recording) == {
        "p": "person",
        "thing7": "object",
        "box": "object",
        "stick": "object",
        "anna": "person",
    }


@needs_real
def test_cli_prints_summary_and_warnings(tmp_path, capsys):
    out = tmp_path / "t.mcap"
    assert (
        main(["import", str(SHARED_REAL / "pyomeca_markers_truncated.trc"), "-o", str(out), "--subject", "Dapo"]) == 0
    )
    printed = capsys.readouterr().out
    assert "Dapo (person, vicon_arm): 43 markers, 93 frames" in printed and "boite (object): 8 markers" in printed
    assert "559 frames missing" in printed
    assert "100 Hz" in printed and "up z" in printed
    _, manifest, _ = _read_mcap(out)
    assert _subjects(manifest) == {"Dapo": "person", "boite": "object"}
    with open(out, "rb") as f:
        recording = next(m for m in make_reader(f).iter_metadata() if m.name == "mocap-ioc/recording")
    assert "559 frames missing" in recording.metadata["import_warnings"]


@needs_real
def test_cli_up_override_is_kept_and_disagreement_warned(tmp_path, capsys):
    out = tmp_path / "t.mcap"
    assert (
        main(["import", str(SHARED_REAL / "ktk_kinematics_tennis_serve_2players.c3d"), "-o", str(out), "--up", "y"])
        == 0
    )
    assert "trunks point along z" in capsys.readouterr().out
    assert _read_mcap(out)[1]["up_axis"] == "y"


def test_cli_bad_input_exits_2_and_writes_nothing(tmp_path, capsys):
    bad = tmp_path / "bad.trc"
    bad.write_text("PathFileType\t4\nDataRate\tNumFrames\n100\t2\n")
    out = tmp_path / "t.mcap"
    assert main(["import", str(bad), "-o", str(out)]) == 2
    assert "bad.trc" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == [bad]
    assert main(["import", str(tmp_path / "notes.txt"), "-o", str(out)]) == 2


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
    ingest = pytest.importorskip("pipeline.stages.ingest").ingest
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


def _lab(tmp_path, bad_second=True):
    lab = tmp_path / "lab"
    lab.mkdir()
    (lab / "P1FL1.csv").write_text(nexus_person_csv())
    (lab / "P1FL2.csv").write_text(nexus_person_csv(bad_row=3 if bad_second else None))
    (lab / "P1_static.csv").write_text(nexus_person_csv(20, first=41))
    return lab


def _tree(folder):
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def test_folder_import_with_a_bad_trial_leaves_no_output(tmp_path, capsys):
    lab, out = _lab(tmp_path), tmp_path / "logs"
    assert main(["import", str(lab), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"{lab / 'P1FL2.csv'}: line 9" in err and "Traceback" not in err
    assert not out.exists()  # not even the first trial's log, nor the static trial's


def test_folder_import_with_a_bad_trial_leaves_the_previous_output_as_it_was(tmp_path, capsys):
    good, out = tmp_path / "good", tmp_path / "logs"
    good.mkdir()
    (good / "P1FL1.csv").write_text(nexus_person_csv(30))
    (good / "P1_static.csv").write_text(nexus_person_csv(10, first=41))
    assert main(["import", str(good), "-o", str(out)]) == 0
    (out / "notes.txt").write_text("kept")
    before = _tree(out)
    assert set(before) == {"P1FL1.mcap", "static/P1_static.mcap", "notes.txt"}
    capsys.readouterr()

    assert main(["import", str(_lab(tmp_path)), "-o", str(out)]) == 2
    assert "P1FL2.csv" in capsys.readouterr().err
    assert _tree(out) == before  # the same files, byte for byte, and no staging folder or temp file
    assert sorted(p.name for p in out.iterdir()) == ["P1FL1.mcap", "notes.txt", "static"]


def test_folder_import_adds_to_an_output_folder_and_prints_the_published_paths(tmp_path, capsys):
    out = tmp_path / "logs"
    out.mkdir()
    (out / "static").mkdir()
    (out / "static" / "P9_static.mcap").write_bytes(b"another person's")
    assert main(["import", str(_lab(tmp_path, bad_second=False)), "-o", str(out)]) == 0
    printed = capsys.readouterr().out
    assert set(_tree(out)) == {"P1FL1.mcap", "P1FL2.mcap", "static/P1_static.mcap", "static/P9_static.mcap"}
    assert (out / "static" / "P9_static.mcap").read_bytes() == b"another person's"
    assert f"-> {out / 'P1FL2.mcap'}" in printed and f"-> {out / 'static' / 'P1_static.mcap'}" in printed
    assert ".publish" not in printed


def test_single_file_import_that_fails_after_its_static_trial_writes_nothing(tmp_path, capsys):
    lab, out = _lab(tmp_path), tmp_path / "logs"
    (out / "P1FL1.mcap").mkdir(parents=True)  # the log's place is taken by a folder: its write fails last
    assert main(["import", str(lab / "P1FL1.csv"), "-o", str(out / "P1FL1.mcap")]) == 2
    err = capsys.readouterr().err
    assert f"{out / 'P1FL1.mcap'}: is a folder" in err and "Traceback" not in err
    assert sorted(p.name for p in out.iterdir()) == ["P1FL1.mcap"]  # no static/ and no staging folder
    assert not any((out / "P1FL1.mcap").iterdir())
