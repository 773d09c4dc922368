"""MCAP logs → the markers and bodies tables: as contracted, units and up axis normalised, bad input caught.

Ingest names markers that are never seen, and refuses a log in which nothing is ever seen."""

from __future__ import annotations

import numpy as np
import pyarrow as pa
import pytest
from mcap.writer import Writer
from mcap_ros2._dynamic import serialize_dynamic
from numpy.testing import assert_allclose, assert_array_equal

from pipeline.errors import InputError
from pipeline.io.lab_recording import MarkerStream, PoseStream, Recording
from pipeline.io.log_frame import quaternion_multiply
from pipeline.io.log_ingest import ingest
from pipeline.io.manifest import manifest_from_dict
from pipeline.io.mcap_writer import POSES_SCHEMA, write_recording
from pipeline.io.msgdefs import ros2_msgdef
from tests.conftest import SHARED_REAL, needs_shared

START = 1_650_000_000 * 10**9
FRAMES = 30
# An upper-body Plug-in-Gait-like person standing at the origin, z up, metres.
PERSON = {
    "LFHD": (0.06, 0.07, 1.72),
    "RFHD": (0.06, -0.07, 1.72),
    "LBHD": (-0.08, 0.07, 1.70),
    "RBHD": (-0.08, -0.07, 1.70),
    "C7": (-0.07, 0.0, 1.50),
    "LSHO": (0.0, 0.19, 1.46),
    "RSHO": (0.0, -0.19, 1.46),
    "RELB": (0.02, -0.24, 1.17),
    "RWRA": (0.2, -0.24, 1.02),
    "LASI": (0.1, 0.12, 1.0),
    "RASI": (0.1, -0.12, 1.0),
    "LPSI": (-0.08, 0.05, 1.03),
    "RPSI": (-0.08, -0.05, 1.03),
}
BODIES = {"Head": (0.0, 0.0, 1.65), "LShoulder": (0.0, 0.05, 1.45), "Hip": (0.0, 0.0, 1.0)}
Q_X90 = np.array([np.sqrt(0.5), 0, 0, np.sqrt(0.5)])  # y-up -> z-up


def _truth():
    """Ground truth in the world frame (z up, metres): marker tracks and body poses."""
    rng = np.random.default_rng(3)
    t = np.arange(FRAMES, dtype=np.int64) * 10_000_000
    sway = 0.02 * np.sin(np.arange(FRAMES) / 5)[:, None, None] * np.array([1.0, 0.5, 0.0])
    xyz = np.array(list(PERSON.values()))[None] + sway + rng.normal(scale=1e-3, size=(FRAMES, len(PERSON), 3))
    xyz[5, 2] = np.nan
    xyz[7:9, 8] = np.nan
    q = rng.normal(size=(FRAMES, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    box = np.array([0.6, 0.0, 0.75]) + 0.01 * rng.normal(size=(FRAMES, 3))
    return t, xyz, q, box


def _to_log(p: np.ndarray, units: str, up_axis: str) -> np.ndarray:
    """World positions as a log with these units and up axis would hold them: R^T p, scaled."""
    if up_axis == "y":
        p = np.stack([p[..., 0], p[..., 2], -p[..., 1]], axis=-1)
    return p / {"m": 1.0, "cm": 0.01, "mm": 0.001}[units]


def _log_q(q: np.ndarray, up_axis: str) -> np.ndarray:
    if up_axis == "y":
        inverse = Q_X90 * [-1, -1, -1, 1]
        return quaternion_multiply(inverse, q)
    return q


def _recording(units="m", up_axis="z", *, person_bodies: bool = False) -> Recording:
    t, xyz, q, box = _truth()
    poses = [PoseStream("box", "box", t, _to_log(box, units, up_axis), _log_q(q, up_axis))]
    if person_bodies:
        poses += [
            PoseStream(
                "alice",
                name,
                t,
                _to_log(np.tile(p, (FRAMES, 1)), units, up_axis),
                _log_q(np.tile([0.0, 0, 0, 1], (FRAMES, 1)), up_axis),
            )
            for name, p in BODIES.items()
        ]
    return Recording(
        "unit", markers=[MarkerStream("alice", list(PERSON), t, _to_log(xyz, units, up_axis))], poses=poses
    )


def _manifest(units="m", up_axis="z", take=None) -> dict:
    raw = {
        "units": units,
        "up_axis": up_axis,
        "subjects": [
            {"name": "alice", "role": "person", "markerset": "plugin_gait_upper"},
            {"name": "box", "role": "object"},
        ],
    }
    if take:
        raw["take"] = take
    return raw


def _log(tmp_path, name="take1.mcap", units="m", up_axis="z", poses_as="mocap4r2_rigidbodies", embed=None, **kw):
    return write_recording(
        _recording(units, up_axis, **kw), tmp_path / name, poses_as=poses_as, start_ns=START, manifest=embed
    )


def _marker_grid(markers: pa.Table, subject: str) -> tuple[list[str], np.ndarray, np.ndarray]:
    df = markers.to_pandas()
    df = df[df.subject == subject]
    names = sorted(df.marker.unique())
    frames = df.frame.max() + 1
    xyz = df[["x", "y", "z"]].to_numpy().reshape(frames, len(names), 3)
    return names, xyz, df.occluded.to_numpy().reshape(frames, len(names))


@pytest.mark.parametrize("poses_as", sorted(POSES_SCHEMA))
def test_tables_hold_what_was_recorded(tmp_path, poses_as):
    t, xyz, q, box = _truth()
    result = ingest([_log(tmp_path, poses_as=poses_as)], manifest_from_dict(_manifest(), "m.yaml"))
    m = result.markers
    assert m.column_names == ["take", "time_ns", "frame", "subject", "marker", "x", "y", "z", "occluded"]
    assert m.num_rows == FRAMES * len(PERSON)
    names, got, occluded = _marker_grid(m, "alice")
    order = [list(PERSON).index(n) for n in names]
    assert_array_equal(got, xyz[:, order])
    assert_array_equal(occluded, np.isnan(xyz[:, order]).any(axis=2))
    assert_array_equal(np.unique(m["time_ns"].to_numpy()), t)
    assert set(m["take"].to_pylist()) == {"take1"}
    b = result.bodies.to_pandas()
    assert list(b.columns) == ["take", "time_ns", "subject", "body", "x", "y", "z", "qx", "qy", "qz", "qw"]
    assert set(zip(b.subject, b.body)) == {("box", "box")}
    assert_array_equal(b.time_ns, t)
    assert_allclose(b[["x", "y", "z"]], box)
    assert_allclose(b[["qx", "qy", "qz", "qw"]], q)
    log = result.report["logs"][0]
    assert log["markers"]["occluded"] == 3 and log["markers"]["missing_from_messages"] == 3
    assert log["subjects"]["alice"] == {"role": "person", "markers": len(PERSON), "bodies": 0}


@pytest.mark.parametrize("units, up_axis", [("mm", "y"), ("cm", "z"), ("mm", "z"), ("m", "y")])
def test_units_and_up_axis_are_normalised(tmp_path, units, up_axis):
    t, xyz, q, box = _truth()
    result = ingest([_log(tmp_path, units=units, up_axis=up_axis)], manifest_from_dict(_manifest(units, up_axis), "m"))
    names, got, _ = _marker_grid(result.markers, "alice")
    assert_allclose(got, xyz[:, [list(PERSON).index(n) for n in names]], atol=1e-12)
    b = result.bodies.to_pandas()
    assert_allclose(b[["x", "y", "z"]], box, atol=1e-12)
    assert_allclose(b[["qx", "qy", "qz", "qw"]], q, atol=1e-12)
    assert result.report["logs"][0]["metres_per_unit"] == {"m": 1, "cm": 0.01, "mm": 0.001}[units]


@pytest.mark.parametrize(
    "log_units, said, mistake",
    [
        ("mm", "m", "millimetres read as metres?"),
        ("cm", "m", "centimetres read as metres?"),
        ("m", "mm", "metres read as millimetres?"),
        ("m", "cm", "metres read as centimetres?"),
    ],
)
def test_implausible_sizes_name_the_units_mistake(tmp_path, log_units, said, mistake):
    with pytest.raises(InputError, match=rf"take1.mcap: person 'alice' spans .* m, not a person's size: {mistake}"):
        ingest([_log(tmp_path, units=log_units)], manifest_from_dict(_manifest(said), "m"))


@pytest.mark.parametrize("log_up, said, mistake", [("y", "z", "y-up read as z-up?"), ("z", "y", "z-up read as y-up?")])
@pytest.mark.parametrize("person_bodies", [False, True])
def test_a_person_lying_down_names_the_axis_mistake(tmp_path, log_up, said, mistake, person_bodies):
    path = _log(tmp_path, up_axis=log_up, person_bodies=person_bodies)
    if person_bodies:  # only the segment poses can tell: drop the markers
        rec = _recording(up_axis=log_up, person_bodies=True)
        rec.markers = []
        path = write_recording(rec, tmp_path / "take1.mcap", start_ns=START)
    with pytest.raises(InputError, match=rf"person 'alice' is not upright \(head at height .*\): {mistake}"):
        ingest([path], manifest_from_dict(_manifest(up_axis=said), "m"))


def test_a_consistent_person_passes_with_bodies_too(tmp_path):
    result = ingest(
        [_log(tmp_path, units="mm", up_axis="y", person_bodies=True)], manifest_from_dict(_manifest("mm", "y"), "m")
    )
    b = result.bodies.to_pandas()
    head = b[(b.subject == "alice") & (b.body == "Head")]
    assert_allclose(head[["x", "y", "z"]].to_numpy(), np.tile(BODIES["Head"], (FRAMES, 1)), atol=1e-12)
    assert not [w for w in result.report["warnings"] if "alice" in w]


def _raw_markers_log(path, stamps, values, names=("alice:LSHO", "alice:RSHO")):
    """A Markers log written message by message through mcap_ros2's encoder (NaN kept on the wire)."""
    schema = "mocap4r2_msgs/msg/Markers"
    encode = serialize_dynamic(schema, ros2_msgdef(schema))[schema]
    with open(path, "wb") as f:
        w = Writer(f)
        w.start("ros2")
        cid = w.register_channel("/markers", "cdr", w.register_schema(schema, "ros2msg", ros2_msgdef(schema).encode()))
        for k, (stamp, value) in enumerate(zip(stamps, values)):
            markers = [
                {"marker_name": n, "translation": {"x": value if i == 0 else 0.5, "y": float(i), "z": 1.0}}
                for i, n in enumerate(names)
            ]
            w.add_message(
                cid,
                log_time=START + k,
                publish_time=START + k,
                data=encode(
                    {
                        "header": {"stamp": {"sec": stamp // 10**9, "nanosec": stamp % 10**9}, "frame_id": "world"},
                        "frame_number": k,
                        "markers": markers,
                    }
                ),
            )
        w.finish()
    return path


def test_out_of_order_and_duplicated_timestamps_are_sorted_and_dropped(tmp_path):
    stamps = [START + s * 10**7 for s in (0, 2, 1, 2, 3)]
    path = _raw_markers_log(tmp_path / "d.mcap", stamps, [0.0, 2.0, 1.0, 99.0, 3.0])
    result = ingest([path], None)
    m = result.markers.to_pandas()
    lsho = m[m.marker == "LSHO"]
    assert_array_equal(lsho.time_ns, np.arange(4) * 10**7)
    assert_array_equal(lsho.frame, np.arange(4))
    assert_array_equal(lsho.x, [0.0, 1.0, 2.0, 3.0])  # the first of the two samples at t = 2 is kept
    log = result.report["logs"][0]
    assert log["markers"]["duplicates_dropped"] == 2 and log["out_of_order_messages"] == 1
    assert any("sorted" in w for w in result.report["warnings"])
    assert any("2 marker and 0 body samples dropped" in w for w in result.report["warnings"])


def test_nan_on_the_wire_and_missing_markers_become_occlusions(tmp_path):
    path = _raw_markers_log(tmp_path / "n.mcap", [START + k * 10**7 for k in range(3)], [0.0, np.nan, 2.0])
    result = ingest([path], None)
    m = result.markers.to_pandas()
    assert m.occluded.tolist() == [False, False, True, False, False, False]
    assert np.isnan(m.loc[m.occluded, ["x", "y", "z"]].to_numpy()).all()
    assert result.report["logs"][0]["markers"]["nan_in_messages"] == 1


def test_embedded_manifest_is_used_and_a_given_one_overrides_it(tmp_path):
    path = _log(tmp_path, units="mm", embed=_manifest("mm", take="handover"))
    result = ingest([path], None)
    assert set(result.markers["take"].to_pylist()) == {"handover"}
    assert "metadata record" in result.report["logs"][0]["manifest"]
    with pytest.raises(InputError, match="millimetres read as metres"):
        ingest([path], manifest_from_dict(_manifest("m"), "given.yaml"))


def test_several_logs_are_several_takes(tmp_path):
    a, b = _log(tmp_path, "a.mcap"), _log(tmp_path, "b.mcap")
    result = ingest([a, b], manifest_from_dict(_manifest(take="one"), "m"))
    assert result.markers["take"].unique().to_pylist() == ["a", "b"]
    assert result.markers.num_rows == 2 * FRAMES * len(PERSON)
    with pytest.raises(InputError, match="take 'a' is also the take of"):
        ingest([a, a], None)


def test_data_no_subject_claims_is_listed(tmp_path):
    manifest = manifest_from_dict(
        {"subjects": [{"name": "box", "role": "object"}, {"name": "carol", "role": "person"}]}, "m.yaml"
    )
    result = ingest([_log(tmp_path)], manifest)
    log = result.report["logs"][0]
    assert len(log["unassigned"]["markers"]) == len(PERSON)
    assert "/markers: alice:LSHO" in log["unassigned"]["markers"]
    assert result.markers.num_rows == 0 and result.bodies.num_rows == FRAMES
    assert any("manifest subject 'carol' matched nothing" in w for w in result.report["warnings"])
    assert any(f"{len(PERSON)} marker names belong to no subject" in w for w in result.report["warnings"])


def test_without_manifest_conventions_apply(tmp_path):
    result = ingest([_log(tmp_path)], None)
    assert set(result.markers["subject"].to_pylist()) == {"alice"}
    assert any("no manifest" in w for w in result.report["warnings"])


def test_a_truncated_log_is_ingested_up_to_the_cut(tmp_path):
    path = write_recording(_recording(), tmp_path / "t.mcap", start_ns=START, chunk_size=2048)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    result = ingest([path], manifest_from_dict(_manifest(), "m"))
    assert result.report["logs"][0]["read"]["truncated"]["file_bytes"] == len(data) // 2
    assert any("truncated at byte" in w for w in result.report["warnings"])
    frames = result.report["logs"][0]["frames"]
    assert 0 < frames < FRAMES
    # The manifest travels at the head of the log, so a cut log still knows its take.
    embedded = write_recording(
        _recording(), tmp_path / "e.mcap", start_ns=START, chunk_size=2048, manifest=_manifest(take="kept")
    )
    embedded.write_bytes(embedded.read_bytes()[: len(data) // 2])
    assert set(ingest([embedded], None).markers["take"].to_pylist()) == {"kept"}
    path.write_bytes(data[:200])
    with pytest.raises(InputError, match=r"t.mcap: no marker or pose messages .* \(truncated at byte 200\)"):
        ingest([path], None)


# -- command line ------------------------------------------------------------------------------------------


@needs_shared()
@pytest.mark.parametrize(
    "name, roles",
    [
        ("pyomeca_markers_analogs.c3d", {"Daphnee": "person", "boite": "object"}),  # Vicon arm set, no head
        ("ktk_kinematics_tennis_serve_2players.c3d", {"Derrick": "person", "Viktor": "person"}),
        ("kth_handover_sample", {"giver": "person", "taker": "person", "baton": "object"}),  # segment poses only
    ],
)
def test_real_recordings_pass_and_a_wrong_axis_or_unit_is_named(tmp_path, name, roles):
    from pipeline.io.c3d import read_c3d
    from pipeline.io.optitrack_csv import read_optitrack_folder

    path = SHARED_REAL / name
    recording = read_c3d(path) if path.suffix == ".c3d" else read_optitrack_folder(path)
    log = write_recording(recording, tmp_path / "real.mcap")
    subjects = [{"name": n, "role": r} for n, r in roles.items()]
    result = ingest([log], manifest_from_dict({"subjects": subjects}, "m.yaml"))
    assert result.markers.num_rows + result.bodies.num_rows > 0
    assert not [w for w in result.report["warnings"] if "not checked" in w or "matched nothing" in w]
    with pytest.raises(InputError, match=r"is not upright .*z-up read as y-up\?"):
        ingest([log], manifest_from_dict({"up_axis": "y", "subjects": subjects}, "m.yaml"))
    with pytest.raises(InputError, match=r"not a person's size: metres read as millimetres\?"):
        ingest([log], manifest_from_dict({"units": "mm", "subjects": subjects}, "m.yaml"))


T = np.arange(20, dtype=np.int64) * 10_000_000


def _unseen_marker_log(tmp_path, xyz):
    rec = Recording(source="unit", markers=[MarkerStream("alice", ["LSHO", "RSHO", "RWRA"], T, xyz)], poses=[])
    return write_recording(rec, tmp_path / "take.mcap", start_ns=10**18)


def test_a_marker_never_seen_is_named_in_the_report(tmp_path):
    xyz = np.random.default_rng(0).normal(size=(20, 3, 3))
    xyz[:, 2] = np.inf  # RWRA is sent every frame, but never at a finite place
    result = ingest([_unseen_marker_log(tmp_path, xyz)], None)
    log = result.report["logs"][0]
    assert log["markers"]["never_seen"] == ["alice/RWRA"]
    assert any("1 markers never seen in any frame: alice/RWRA" in w for w in result.report["warnings"])


def test_a_log_in_which_no_marker_is_ever_seen_is_refused(tmp_path):
    xyz = np.full((20, 3, 3), np.inf)
    xyz[::2] = -np.inf
    with pytest.raises(InputError, match="take.mcap: no marker is ever seen"):
        ingest([_unseen_marker_log(tmp_path, xyz)], None)
