"""Retargeting takes (gap bridging, mirroring, calibrated virtual markers) and the retarget stage.

Retarget's per-subject options: a misspelt subject or a bad value is refused by name, not ignored."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose, assert_array_equal

from pipeline.cli import main
from pipeline.errors import InputError
from pipeline.human import NQ, REST, Body
from pipeline.human.markersets import load_markerset
from pipeline.human.mirror import mirror_points
from pipeline.io.manifest import manifest_from_dict
from pipeline.io.store import read_table, write_table
from pipeline.retarget.frames import frame_points
from pipeline.retarget.gaps import bridge_gaps
from pipeline.retarget.take import JOINT_COLUMNS, RetargetParams, SubjectSpec, retarget_take
from pipeline.retarget.takes import plan_takes, retarget_each, retarget_takes
from pipeline.retarget.virtual_markers import AXIS_LENGTH, body_points, point_model
from pipeline.stages import retarget as retarget_stage
from pipeline.stages.retarget import subject_specs
from tests.conftest import SHARED_REAL

RATE = 120.0
PIG = load_markerset("plug_in_gait_upper")
TRUE = Body.from_stature(1.70, upper_arm=0.30)
BODY_COLUMNS = ["take", "time_ns", "subject", "body", "x", "y", "z", "qx", "qy", "qz", "qw"]


def times(n: int) -> np.ndarray:
    return np.round(np.arange(n) * 1e9 / RATE).astype(np.int64)


def reach_session(rng, n_reaches=4) -> np.ndarray:
    """1 s at rest, then minimum-jerk reaches out and back."""
    rest = REST.copy()
    rest[:4] = [0.2, -0.4, 0.92, 0.7]
    s = np.linspace(0, 1, 120, endpoint=False)[:, None]
    s = 10 * s**3 - 15 * s**4 + 6 * s**5
    parts = [np.tile(rest, (120, 1))]
    for _ in range(n_reaches):
        goal = rest.copy()
        goal[6] = rng.uniform(0, 0.3)
        goal[9:15] = rng.uniform(np.deg2rad([20, 0, -30, 20, -30, -10]), np.deg2rad([110, 45, 40, 110, 30, 10]))
        parts += [rest + s * (goal - rest), goal + s * (rest - goal)]
    return np.concatenate(parts)


def marker_table(q, markerset=PIG, subject="alice", take="t1", noise=0.0, rng=None, mirrored=False) -> pd.DataFrame:
    pm = point_model(markerset)
    k = pm.n_markers
    x = frame_points(q, TRUE, pm.frames[:k], pm.default_offsets(TRUE)[:k])
    if noise:
        x = x + rng.normal(0, noise, x.shape)
    names = list(markerset.marker_names)
    if mirrored:  # the same person, reaching with the left arm: the world reflected, names swapped
        x = mirror_points(x)
        swap = markerset.mirror_names()
        names = [
            next(k for k, v in swap.items() if v == n and k != n)
            if any(v == n and k != n for k, v in swap.items())
            else n
            for n in names
        ]
    n, m = x.shape[:2]
    return pd.DataFrame(
        {
            "take": take,
            "time_ns": np.repeat(times(n), m),
            "frame": np.repeat(np.arange(n), m),
            "subject": subject,
            "marker": np.tile(names, n),
            "x": x[..., 0].ravel(),
            "y": x[..., 1].ravel(),
            "z": x[..., 2].ravel(),
            "occluded": False,
        }
    )


def occlude(df: pd.DataFrame, marker: str, frames: range) -> pd.DataFrame:
    df = df.copy()
    hit = (df["marker"] == marker) & df["frame"].isin(list(frames))
    df.loc[hit, "occluded"] = True
    df.loc[hit, ["x", "y", "z"]] = np.nan
    return df


def no_bodies() -> pd.DataFrame:
    return pd.DataFrame(
        {c: pd.Series(dtype="str" if c in ("take", "subject", "body") else "float64") for c in BODY_COLUMNS}
    ).astype({"time_ns": "int64"})


def angle_rms_deg(a, b) -> float:
    d = (np.asarray(a)[:, 3:] - np.asarray(b)[:, 3:] + np.pi) % (2 * np.pi) - np.pi
    return float(np.rad2deg(np.sqrt(np.mean(d**2))))


def test_short_gaps_are_interpolated_long_ones_and_edges_left_missing():
    t = times(100)
    x = np.stack([np.linspace(0, 1, 100)] * 3, axis=1)[:, None, :].repeat(2, axis=1)
    truth = x.copy()
    x[10:20, 0] = np.nan  # 10 frames = 83 ms: bridged
    x[40:60, 0] = np.nan  # 20 frames = 167 ms: not
    x[:5, 1] = np.nan  # the start: not
    filled, mask = bridge_gaps(x, t, 0.1)
    assert_allclose(filled[10:20, 0], truth[10:20, 0])
    assert np.isnan(filled[40:60, 0]).all() and np.isnan(filled[:5, 1]).all()
    assert mask[10:20, 0].all() and mask.sum() == 10


@settings(max_examples=60, deadline=None)
@given(st.lists(st.booleans(), min_size=30, max_size=30), st.floats(0.0, 0.2))
def test_bridging_fills_exactly_the_gaps_short_enough(seen, max_gap_s):
    t = times(30)
    truth = np.stack([np.linspace(0, 1, 30), np.linspace(1, 3, 30), np.zeros(30)], axis=1)[:, None]
    x = np.where(np.array(seen)[:, None, None], truth, np.nan)
    filled, mask = bridge_gaps(x, t, max_gap_s)
    idx = np.flatnonzero(seen)
    expect = np.zeros(30, bool)
    for a, b in zip(idx[:-1], idx[1:]):
        if b - a > 1 and (t[b] - t[a]) * 1e-9 - 1 / RATE <= max_gap_s + 1e-9:
            expect[a + 1 : b] = True
    assert_array_equal(mask[:, 0], expect)
    assert_allclose(filled[mask[:, 0] | np.array(seen), 0], truth[mask[:, 0] | np.array(seen), 0], atol=1e-12)
    assert np.isnan(filled[~(mask[:, 0] | np.array(seen)), 0]).all()


def test_body_points_are_the_origin_and_its_axes():
    quat = np.array([[0, 0, np.sin(np.pi / 4), np.cos(np.pi / 4)], [np.nan] * 4])  # 90° about z; lost
    pts = body_points(np.array([[1.0, 2.0, 3.0], [0, 0, 0]]), quat)
    assert_allclose(
        pts[0], [[1, 2, 3], [1, 2 + AXIS_LENGTH, 3], [1 - AXIS_LENGTH, 2, 3], [1, 2, 3 + AXIS_LENGTH]], atol=1e-12
    )
    assert np.isnan(pts[1]).all()


def test_retarget_take_recovers_the_motion_bridges_short_gaps_and_flags_long_ones():
    rng = np.random.default_rng(0)
    q = reach_session(rng)
    df = marker_table(q, noise=0.002, rng=rng)
    df = occlude(df, "RELB", range(300, 306))  # 50 ms: bridged
    df = occlude(df, "RFIN", range(500, 620))  # 1 s, the only hand marker: frames invalid
    subjects, joints = retarget_take(df, no_bodies(), {"alice": SubjectSpec("alice")})
    row = subjects.iloc[0]
    assert row["markerset"] == "plug_in_gait_upper" and row["side"] == "right" and row["calibration_kind"] == "rest"
    assert abs(row["upper_arm"] - 0.30) < 0.01 and abs(row["forearm"] - TRUE.forearm) < 0.01
    valid = joints["valid"].to_numpy()
    assert not valid[500:620].any() and valid[300:306].all()
    assert valid.mean() > 0.85
    err = angle_rms_deg(joints[JOINT_COLUMNS].to_numpy()[valid], q[valid])
    print(
        f"synthetic take, 2 mm noise: RMS joint error {err:.2f} deg over valid frames, "
        f"median residual {joints['ik_rms_m'].median() * 1e3:.1f} mm"
    )
    assert err < 2.0
    assert list(joints.columns) == [
        "take",
        "time_ns",
        "frame",
        "subject",
        *JOINT_COLUMNS,
        "ik_rms_m",
        "valid",
        *[f"observed_{j}" for j in JOINT_COLUMNS],
        "cluster_rms_m",
    ]
    assert joints[[f"observed_{j}" for j in JOINT_COLUMNS]].to_numpy()[valid].all()  # pelvis markers: all observed
    _, bridged = retarget_take(df, no_bodies(), {"alice": SubjectSpec("alice")}, RetargetParams(max_gap_s=1.5))
    assert bridged["valid"].to_numpy()[500:620].all()


def test_left_arm_reach_is_retargeted_by_mirroring():
    rng = np.random.default_rng(1)
    q = reach_session(rng, n_reaches=2)
    right = marker_table(q)
    left = marker_table(q, mirrored=True, subject="bob")
    assert set(left["marker"]) >= {"LELB", "LFIN", "RSHO"}
    _, j_right = retarget_take(right, no_bodies(), {"alice": SubjectSpec("alice", side="right")})
    s_left, j_left = retarget_take(left, no_bodies(), {"bob": SubjectSpec("bob", side="left")})
    assert s_left.iloc[0]["side"] == "left"
    assert_allclose(j_left[JOINT_COLUMNS].to_numpy(), j_right[JOINT_COLUMNS].to_numpy(), atol=1e-6)
    # auto: the arm that travels is the left one, whose markers only exist under their left names
    s_auto, _ = retarget_take(left, no_bodies(), {"bob": SubjectSpec("bob")})
    assert s_auto.iloc[0]["side"] == "left"


def pose_table(q, markerset, subject="carol", take="t1", shift_ns=0, seed=0) -> pd.DataFrame:
    """Tracked-body poses of ``markerset``'s bodies, each body's axes turned from its segment's by a fixed
    random rotation (a tracker's bone frames are not the model's), time-stamped ``shift_ns`` off the frames."""
    from scipy.spatial.transform import Rotation

    from pipeline.retarget.frames import frame_poses

    R, p = frame_poses(q, TRUE)
    turn = Rotation.random(len(markerset.bodies), random_state=seed).as_matrix()
    rows = []
    for spec, T in zip(markerset.bodies, turn):
        f = spec.frame
        pos = p[:, f] + np.einsum("nij,j->ni", R[:, f], spec.offset(TRUE))
        quat = Rotation.from_matrix(R[:, f] @ T).as_quat()
        rows.append(
            pd.DataFrame(
                {
                    "take": take,
                    "time_ns": times(len(q)) + shift_ns,
                    "subject": subject,
                    "body": spec.name,
                    **dict(zip("xyz", pos.T)),
                    **dict(zip(["qx", "qy", "qz", "qw"], quat.T)),
                }
            )
        )
    return pd.concat(rows, ignore_index=True)


def test_segment_poses_are_followed_through_calibrated_virtual_markers():
    rng = np.random.default_rng(5)
    q = reach_session(rng, n_reaches=2)
    skeleton = load_markerset("optitrack_skeleton")
    poses = pose_table(q, skeleton)
    empty = marker_table(q[:0])
    subjects, joints = retarget_take(empty, poses, {})
    row = subjects.iloc[0]
    assert row["markerset"] == "optitrack_skeleton" and row["calibration_kind"] == "rest"
    assert abs(row["upper_arm"] - 0.30) < 0.01 and abs(row["forearm"] - TRUE.forearm) < 0.01
    err = angle_rms_deg(joints[JOINT_COLUMNS].to_numpy(), q)
    print(f"segment poses (axes turned at random from the model's): RMS joint error {err:.3f} deg")
    assert err < 0.5 and joints["valid"].all()


def test_markers_with_rigid_bodies_sampled_off_the_marker_frames():
    rng = np.random.default_rng(6)
    q = reach_session(rng, n_reaches=2)
    authors = load_markerset("authors")
    markers = marker_table(q, markerset=authors, subject="carol", noise=0.002, rng=rng)
    poses = pose_table(q, authors, shift_ns=1_000_000)  # rigid bodies stamped 1 ms after the marker frames
    subjects, joints = retarget_take(markers, poses, {"carol": SubjectSpec("carol", markerset="authors")})
    assert subjects.iloc[0]["markerset"] == "authors"
    err = angle_rms_deg(joints[JOINT_COLUMNS].to_numpy(), q)
    print(f"authors' set with pelvis and head rigid bodies, 2 mm noise: RMS joint error {err:.2f} deg")
    assert err < 2.0 and joints["valid"].mean() > 0.95


def test_subjects_without_a_matching_marker_set_are_skipped_or_refused():
    rng = np.random.default_rng(2)
    q = reach_session(rng, n_reaches=1)
    box = pd.DataFrame(
        {
            "take": "t1",
            "time_ns": times(len(q)),
            "frame": np.arange(len(q)),
            "subject": "box",
            "marker": "corner",
            "x": 0.0,
            "y": 0.0,
            "z": 0.7,
            "occluded": False,
        }
    )
    both = pd.concat([marker_table(q), box], ignore_index=True)
    subjects, _ = retarget_take(both, no_bodies(), {})
    assert list(subjects["subject"]) == ["alice"]
    with pytest.raises(InputError, match="box"):
        retarget_take(both, no_bodies(), {"box": SubjectSpec("box")})


def _write_inputs(d: Path, markers: pd.DataFrame, manifest: dict | None = None) -> None:
    params = {"manifest": manifest}
    write_table(markers, d / "markers.parquet", contract="markers", version="1", params=params, inputs=[])
    write_table(no_bodies(), d / "bodies.parquet", contract="bodies", version="1", params=params, inputs=[])


def test_stage_takes_people_and_marker_sets_from_the_manifest_ingest_stored(tmp_path):
    rng = np.random.default_rng(4)
    q = reach_session(rng, n_reaches=1)
    # two copies of one person; the manifest says only alice is a person, and names her set
    both = pd.concat([marker_table(q), marker_table(q, subject="statue")], ignore_index=True)
    manifest = {
        "subjects": [
            {"name": "alice", "role": "person", "markerset": "plugin_gait_upper"},
            {"name": "statue", "role": "object"},
        ]
    }
    _write_inputs(tmp_path / "in", both, manifest)
    assert (
        main(
            [
                "retarget",
                str(tmp_path / "in"),
                "-o",
                str(tmp_path / "out"),
                "--quiet",
                "--side",
                "alice=right",
                "--calibration",
                "alice=0.1:0.6",
            ]
        )
        == 0
    )
    subjects = read_table(tmp_path / "out" / "subjects.parquet", contract="subjects").to_pandas()
    assert list(subjects["subject"]) == ["alice"] and subjects.iloc[0]["markerset"] == "plug_in_gait_upper"
    assert subjects.iloc[0]["calibration_kind"] == "given"
    assert subjects.iloc[0]["calibration_start_ns"] == times(len(q))[12]


def test_stage_writes_both_tables_and_a_failed_run_keeps_them(tmp_path):
    rng = np.random.default_rng(3)
    q = reach_session(rng, n_reaches=1)
    inp, out = tmp_path / "in", tmp_path / "out"
    _write_inputs(inp, marker_table(q))
    assert main(["retarget", str(inp), "-o", str(out), "--quiet"]) == 0
    subjects = read_table(out / "subjects.parquet", contract="subjects").to_pandas()
    joints = read_table(out / "joints.parquet", contract="joints").to_pandas()
    assert len(subjects) == 1 and len(joints) == len(q) and joints["valid"].all()
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    assert main(["retarget", str(inp), "-o", str(out), "--quiet", "--markerset", "alice=no_such_set"]) == 2
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert main(["retarget", str(tmp_path / "nowhere"), "-o", str(out), "--quiet"]) == 2


def test_stage_reads_its_params_section_and_refuses_unknown_keys(tmp_path):
    rng = np.random.default_rng(7)
    q = reach_session(rng, n_reaches=1)
    _write_inputs(tmp_path / "in", occlude(marker_table(q), "RFIN", range(30, 100)))  # during the rest
    params = tmp_path / "params.yaml"
    params.write_text("retarget:\n  max_gap_s: 0.1\n  window_s: 0.5\n")
    out = tmp_path / "out"
    assert main(["retarget", str(tmp_path / "in"), "-o", str(out), "--quiet", "--params", str(params)]) == 0
    assert not read_table(out / "joints.parquet").to_pandas()["valid"].iloc[30:100].any()
    assert (
        main(
            [
                "retarget",
                str(tmp_path / "in"),
                "-o",
                str(out),
                "--quiet",
                "--params",
                str(params),
                "--set",
                "max_gap_s=0.7",
            ]
        )
        == 0
    )
    assert read_table(out / "joints.parquet").to_pandas()["valid"].iloc[30:100].all()
    assert main(["retarget", str(tmp_path / "in"), "-o", str(out), "--quiet", "--set", "max_gap=1"]) == 2


def _recording_tables(recording, take: str) -> tuple[pd.DataFrame, pd.DataFrame]:
    markers, bodies = [], []
    for s in recording.markers:
        n, m = s.xyz.shape[:2]
        markers.append(
            pd.DataFrame(
                {
                    "take": take,
                    "time_ns": np.repeat(s.time_ns, m),
                    "frame": np.repeat(np.arange(n), m),
                    "subject": s.subject,
                    "marker": np.tile(s.names, n),
                    "x": s.xyz[..., 0].ravel(),
                    "y": s.xyz[..., 1].ravel(),
                    "z": s.xyz[..., 2].ravel(),
                    "occluded": np.isnan(s.xyz).any(axis=-1).ravel(),
                }
            )
        )
    for p in recording.poses:
        ok = np.isfinite(p.position).all(axis=1)
        bodies.append(
            pd.DataFrame(
                {
                    "take": take,
                    "time_ns": p.time_ns[ok],
                    "subject": p.subject,
                    "body": p.body,
                    **dict(zip("xyz", p.position[ok].T)),
                    **dict(zip(["qx", "qy", "qz", "qw"], p.quaternion[ok].T)),
                }
            )
        )
    m = pd.concat(markers, ignore_index=True) if markers else marker_table(np.zeros((0, NQ)))
    b = pd.concat(bodies, ignore_index=True) if bodies else no_bodies()
    return m, b


def test_real_vicon_reach_to_box():
    path = SHARED_REAL / "pyomeca_markers_analogs.c3d"
    if not path.exists():
        pytest.skip(f"needs ../shared: {path} not found (else set MOCAP_IOC_SHARED)")
    from pipeline.io.c3d import read_c3d

    markers, bodies = _recording_tables(read_c3d(path), "pyomeca")
    subjects, joints = retarget_take(markers, bodies, {})
    assert list(subjects["subject"]) == ["Daphnee"]  # the box ("boite") matches no marker set
    row = subjects.iloc[0]
    print(
        f"pyomeca C3D: lengths {[round(row[k], 3) for k in ('trunk', 'shoulder_width', 'upper_arm', 'forearm')]}, "
        f"calibration {row['calibration_kind']} RMS {row['calibration_rms_m'] * 1e3:.1f} mm, IK residual median "
        f"{joints['ik_rms_m'].median() * 1e3:.1f} mm, max {joints['ik_rms_m'].max() * 1e3:.1f} mm, "
        f"valid {joints['valid'].mean():.0%}, peak shoulder flexion {np.rad2deg(joints['shoulder_flexion'].max()):.0f} deg"
    )
    assert row["markerset"] == "vicon_arm"
    assert 0.24 < row["upper_arm"] < 0.36 and 0.20 < row["forearm"] < 0.30
    assert joints["ik_rms_m"].median() < 0.03 and joints["valid"].mean() > 0.9
    assert np.rad2deg(joints["shoulder_flexion"].max()) > 80  # the shelf is above the shoulder
    first, last = joints.iloc[:50], joints.iloc[-50:]  # rest at both ends
    assert (
        np.rad2deg(first["shoulder_flexion"]).abs().max() < 30 and np.rad2deg(last["shoulder_flexion"]).abs().max() < 30
    )


def test_real_kth_handover_segment_poses():
    path = SHARED_REAL / "kth_handover_sample"
    if not path.exists():
        pytest.skip(f"needs ../shared: {path} not found (else set MOCAP_IOC_SHARED)")
    from pipeline.io.optitrack_csv import read_optitrack_folder

    markers, bodies = _recording_tables(read_optitrack_folder(path), "kth")
    subjects, joints = retarget_take(markers, bodies, {})
    assert sorted(subjects["subject"]) == ["giver", "taker"]  # the baton matches no marker set
    assert (subjects["markerset"] == "optitrack_skeleton").all() and (subjects["side"] == "right").all()
    for _, row in subjects.iterrows():
        j = joints[joints["subject"] == row["subject"]]
        print(
            f"KTH {row['subject']}: upper arm {row['upper_arm']:.3f} m, forearm {row['forearm']:.3f} m, shoulder width "
            f"{row['shoulder_width']:.3f} m, IK residual median {j['ik_rms_m'].median() * 1e3:.1f} mm, "
            f"valid {j['valid'].mean():.0%}"
        )
        assert 0.2 < row["upper_arm"] < 0.33 and 0.2 < row["forearm"] < 0.3
        assert j["ik_rms_m"].median() < 0.03 and j["valid"].mean() > 0.95
    taker = joints[joints["subject"] == "taker"].set_index("frame")
    # the taker reaches in between frames ~240 and ~400 (README): the shoulder flexes, then comes back down
    assert np.rad2deg(taker.loc[240:400, "shoulder_flexion"].max()) > 40
    assert np.rad2deg(taker.loc[0:200, "shoulder_flexion"].abs().max()) < 20


def test_real_tennis_serves_of_a_recording_and_its_shifted_copy_calibrate_alike():
    path = SHARED_REAL / "ktk_kinematics_tennis_serve_2players.c3d"
    if not path.exists():
        pytest.skip(f"needs ../shared: {path} not found (else set MOCAP_IOC_SHARED)")
    from pipeline.io.c3d import read_c3d

    markers, bodies = _recording_tables(read_c3d(path), "tennis")
    # serves leave the model's range (abduction past 85°, the head turning on the neck): a third of the frames
    # exceed max_rms_m, which fails a subject by default; the user accepts them by lowering the threshold
    with pytest.raises(InputError, match="min_valid_fraction"):
        retarget_take(markers, bodies, {})
    subjects, joints = retarget_take(markers, bodies, {}, RetargetParams(min_valid_fraction=0.5))
    assert sorted(subjects["subject"]) == ["Derrick", "Viktor"]
    assert (subjects["markerset"] == "plug_in_gait_upper").all() and (subjects["side"] == "right").all()
    lengths = subjects.set_index("subject")[["lumbar", "trunk", "shoulder_width", "upper_arm", "forearm"]]
    lengths = lengths.assign(spine=lengths["lumbar"] + lengths["trunk"]).drop(columns=["lumbar", "trunk"])
    print(
        f"tennis C3D: lengths\n{lengths.round(3)}\nIK residual median "
        f"{joints.groupby('subject')['ik_rms_m'].median().round(4).to_dict()} m"
    )
    # Viktor is Derrick's recording moved ~2.8 m and shifted in time (README): the same body comes out, though
    # calibrated in another still window (a still posture measures lumbar + trunk, not their split)
    assert np.abs(lengths.loc["Derrick"] - lengths.loc["Viktor"]).max() < 0.015
    assert (joints.groupby("subject")["ik_rms_m"].median() < 0.05).all()  # moderate residuals all the same


MANIFEST = manifest_from_dict(
    {
        "subjects": [
            {"name": "alice", "role": "person"},
            {"name": "bob", "role": "person"},
            {"name": "box", "role": "object"},
        ]
    },
    "take.yaml",
)


def _args(**options) -> argparse.Namespace:
    return argparse.Namespace(**{"side": [], "markerset": [], "stature": [], "calibration": [], **options})


@pytest.mark.parametrize(
    "options, match",
    [
        (
            {"stature": ["alcie=1.7"]},
            "--stature alcie=1.7: no person 'alcie' in the manifest \\(persons: alice, bob\\)",
        ),
        ({"side": ["box=left"]}, "--side box=left: no person 'box' in the manifest"),
        ({"side": ["alice=up"]}, "--side alice=up: expected one of right, left, auto"),
        ({"stature": ["alice=tall"]}, "--stature alice=tall: expected a stature in metres in \\[0.5, 2.5\\]"),
        ({"stature": ["alice=175"]}, "--stature alice=175: expected a stature in metres"),
        ({"calibration": ["bob=3:1"]}, "--calibration bob=3:1: expected START_S:END_S with 0 <= START_S < END_S"),
        ({"calibration": ["bob=a:b"]}, "--calibration bob=a:b: expected START_S:END_S"),
    ],
)
def test_bad_subject_options_are_refused_by_name(options, match):
    with pytest.raises(InputError, match=match):
        subject_specs(MANIFEST, _args(**options))


def test_good_subject_options_are_applied():
    specs = subject_specs(MANIFEST, _args(side=["bob=left"], stature=["alice=1.62"], calibration=["alice=0.5:2"]))
    assert specs["bob"].side == "left" and specs["alice"].stature == 1.62
    assert specs["alice"].calibration_ns == (500_000_000, 2_000_000_000)


def test_without_a_manifest_any_subject_name_is_taken():
    assert subject_specs(None, _args(side=["carol=right"]))["carol"].side == "right"


@pytest.fixture(scope="module")
def two_takes(tmp_path_factory):
    """The inputs of two takes, and their tables retargeted and collected whole."""
    rng = np.random.default_rng(5)
    markers = pd.concat(
        [marker_table(reach_session(rng, n_reaches=1), take=take) for take in ("t2", "t1")], ignore_index=True
    )
    inp = tmp_path_factory.mktemp("two_takes")
    _write_inputs(inp, markers)
    specs = {"alice": SubjectSpec("alice")}
    return inp, specs, retarget_takes(inp, specs, RetargetParams(), progress=False)


@pytest.mark.parametrize("partitioned", [False, True])
def test_stage_publishes_take_by_take_the_bytes_of_the_whole_tables(tmp_path, two_takes, partitioned):
    inp, specs, run = two_takes
    whole, parts = tmp_path / "whole", tmp_path / "parts"
    digests = {"t1": "a", "t2": "b"} if partitioned else None
    retarget_stage.write_outputs(
        run.subjects, run.joints, whole, params={}, inputs=[], partitioned=partitioned, digests=digests
    )
    plan = plan_takes(inp, specs)
    assert plan.takes == ["t1", "t2"]
    results = retarget_each(plan, RetargetParams(), progress=False)
    done = retarget_stage.publish_takes(results, parts, params={}, inputs=[], partitioned=partitioned, digests=digests)
    assert done.joint_rows == len(run.joints) and done.valid_rows == run.joints["valid"].sum()
    pd.testing.assert_frame_equal(done.subjects, run.subjects)
    files = sorted(p.relative_to(whole) for p in whole.rglob("*") if p.is_file())
    assert len(files) == (4 if partitioned else 2)
    assert sorted(p.relative_to(parts) for p in parts.rglob("*") if p.is_file()) == files
    for file in files:
        assert (parts / file).read_bytes() == (whole / file).read_bytes(), file


def test_stage_take_failing_mid_stream_leaves_the_published_tables(tmp_path, two_takes):
    inp, specs, run = two_takes
    out = tmp_path / "out"
    retarget_stage.write_outputs(run.subjects, run.joints, out, params={}, inputs=[])
    before = {p.name: p.read_bytes() for p in out.iterdir()}

    def failing():
        results = retarget_each(plan_takes(inp, specs), RetargetParams(), progress=False)
        yield next(results)
        raise InputError("take t2: no markers")

    with pytest.raises(InputError, match="take t2"):
        retarget_stage.publish_takes(failing(), out, params={"other": 1}, inputs=[])
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
