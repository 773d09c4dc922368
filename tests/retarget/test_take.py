"""Retargeting a take: cluster marker sets on a static trial, partial bodies, and a plausible body or an error."""

import json

import numpy as np
import pandas as pd
import pytest

from pipeline.errors import InputError
from pipeline.human import REST, Body
from pipeline.human.joints import JOINT_INDEX
from pipeline.human.markersets import load_markerset
from pipeline.retarget.frames import frame_points, frame_poses
from pipeline.retarget.take import OBSERVED_COLUMNS, RetargetParams, SubjectSpec, retarget_take
from pipeline.retarget.virtual_markers import point_model
from pipeline.stages.retarget import summary_lines

RATE = 100.0
TRUE = Body.from_stature(1.70, upper_arm=0.30, forearm=0.25, hand=0.09)
PIG = load_markerset("plug_in_gait_upper")
UE = load_markerset("ue_adl")
NO_BODIES = pd.DataFrame(columns=["take", "time_ns", "subject", "body", "x", "y", "z", "qx", "qy", "qz", "qw"])
ARM = slice(9, 15)


def session(rng, n_reaches=3, torso=True) -> np.ndarray:
    """1 s still, then minimum-jerk reaches out and back."""
    rest = REST.copy()
    rest[:4] = [0.2, -0.4, 0.92, 0.7]
    rest[9:13] = np.deg2rad([20, 10, 0, 60])
    s = np.linspace(0, 1, 100, endpoint=False)[:, None]
    s = 10 * s**3 - 15 * s**4 + 6 * s**5
    parts = [np.tile(rest, (100, 1))]
    for _ in range(n_reaches):
        goal = rest.copy()
        goal[6] = rng.uniform(0, 0.3) if torso else 0.0
        goal[9:15] = rng.uniform(np.deg2rad([20, 0, -30, 20, -30, -10]), np.deg2rad([100, 40, 40, 110, 30, 10]))
        parts += [rest + s * (goal - rest), goal + s * (rest - goal)]
    return np.concatenate(parts)


def table(names, x, subject="alice", take="t1") -> pd.DataFrame:
    n, m = x.shape[:2]
    t = np.round(np.arange(n) * 1e9 / RATE).astype(np.int64)
    return pd.DataFrame(
        {
            "take": take,
            "time_ns": np.repeat(t, m),
            "frame": np.repeat(np.arange(n), m),
            "subject": subject,
            "marker": np.tile(list(names), n),
            "x": x[..., 0].ravel(),
            "y": x[..., 1].ravel(),
            "z": x[..., 2].ravel(),
            "occluded": ~np.isfinite(x).all(-1).ravel(),
        }
    )


def pig_take(q, rng, noise=0.002, drop=(), rename=None):
    pm = point_model(PIG)
    x = frame_points(q, TRUE, pm.frames, pm.default_offsets(TRUE)) + rng.normal(0, noise, (len(q), len(pm.names), 3))
    keep = [i for i, n in enumerate(pm.names) if n not in drop]
    names = [(rename or {}).get(pm.names[i], pm.names[i]) for i in keep]
    return table(names, x[:, keep])


# --- a cluster body (the ue_adl set) with known lengths --------------------------------------------------------

#: true places of the ue_adl markers on the model (cluster patterns of 4, off the bone like real clusters)
_PATTERN = np.array([[0.0, 0.0, 0.0], [0.03, 0.0, -0.02], [0.0, 0.0, -0.05], [-0.03, 0.01, -0.03]])


def _ue_offsets(body: Body) -> dict[str, tuple[int, np.ndarray]]:
    L = body
    top_r = np.array([0, -L.shoulder_width / 2, L.trunk + 0.05])
    top_l = top_r * [1, -1, 1]
    places = {"STRN": (8, np.array([0.10, 0, L.trunk - 0.05])), "RFTP": (14, np.array([0, 0, -L.hand - 0.08]))}
    for i in range(4):
        places[f"RSHO{i + 1}"] = (8, top_r + _PATTERN[i] * [1, 1, 0.3])
        places[f"LSHO{i + 1}"] = (8, top_l + _PATTERN[i] * [1, 1, 0.3])
        places[f"RUAR{i + 1}"] = (11, np.array([0.0, -0.05, -0.45 * L.upper_arm]) + _PATTERN[i])
        places[f"RLAR{i + 1}"] = (12, np.array([0.0, -0.04, -0.5 * L.forearm]) + _PATTERN[i])
        places[f"RHAN{i + 1}"] = (14, np.array([-0.03, 0.0, -0.04]) + _PATTERN[i] * [0.5, 1, 0.5])
    places |= {
        "RLEP": (11, np.array([0, -0.045, -L.upper_arm])),
        "RMEP": (11, np.array([0, 0.045, -L.upper_arm])),
        "RSPR": (12, np.array([0.025, 0, -L.forearm])),
        "RSPU": (12, np.array([-0.025, 0, -L.forearm])),
        "RFB": (14, np.array([0, 0, -L.hand])),
    }
    return places


def ue_trial(q, body=TRUE, noise=0.0, rng=None, static=False) -> pd.DataFrame:
    places = _ue_offsets(body)
    names = [n for n in places if static or n in UE.marker_names]
    frames = np.array([places[n][0] for n in names])
    x = frame_points(q, body, frames, np.array([places[n][1] for n in names]))
    if static:  # the greater tubercles: where the set's shoulder rule then gives the true shoulder centres
        R, p = frame_poses(q, body)
        for side, sign in (("R", -1), ("L", 1)):
            centre = p[:, 8] + np.einsum("nij,j->ni", R[:, 8], [0, sign * body.shoulder_width / 2, body.trunk])
            cluster = x[:, [names.index(f"{side}SHO{i}") for i in range(1, 5)]].mean(axis=1)
            names.append(f"{side}GTH")
            x = np.concatenate([x, (2 * (centre + [0, 0, 0.02]) - cluster)[:, None]], axis=1)
    if noise:
        x = x + rng.normal(0, noise, x.shape)
    return table(names, x)


def static_posture(n=40) -> np.ndarray:
    q = REST.copy()
    q[:4] = [0.2, -0.4, 0.92, 0.7]
    q[9:13] = np.deg2rad([45, 10, 10, 40])
    return np.tile(q, (n, 1))


def test_a_cluster_body_calibrates_on_its_static_trial_and_marks_what_no_marker_observes():
    rng = np.random.default_rng(0)
    q = session(rng, torso=False)
    motion = ue_trial(q, noise=0.001, rng=rng)
    static = ue_trial(static_posture(), noise=0.0005, rng=rng, static=True)
    assert not {"RLEP", "RSPR", "RGTH"} & set(motion["marker"])  # landmarks only in the static trial
    subjects, joints = retarget_take(
        motion, NO_BODIES, {"alice": SubjectSpec("alice", markerset="ue_adl", stature=1.70)}, static=static
    )
    s = subjects.iloc[0]
    assert s["calibration_kind"] == "static" and s["side"] == "right"
    for segment in ("upper_arm", "forearm", "hand"):
        assert abs(s[segment] - getattr(TRUE, segment)) < 0.005, segment
    assert abs(s["shoulder_width"] - TRUE.shoulder_width) < 0.01
    assert s["unobserved_segments"] == "pelvis,head"
    assert s["held_joints"] == "torso_flexion,torso_bend,torso_rotation"
    assert set(json.loads(s["cluster_rigidity_m"])) == {"RSHO", "LSHO", "RUAR", "RLAR", "RHAN"}
    assert (joints[["torso_flexion", "torso_bend", "torso_rotation"]].to_numpy() == 0).all()  # held, not invented
    observed = joints[OBSERVED_COLUMNS].to_numpy()
    assert not observed[:, :9].any() and observed[:, 9:].all()
    assert (joints["cluster_rms_m"] < 0.003).all() and joints["valid"].all()
    err = np.rad2deg(np.abs(joints.iloc[:, 4:19].to_numpy()[:, ARM] - q[:, ARM]))
    assert np.median(err) < 1.0 and np.percentile(err, 95) < 3.0


def test_a_cluster_set_without_a_static_trial_is_an_error():
    rng = np.random.default_rng(1)
    motion = ue_trial(session(rng, 1, torso=False))
    with pytest.raises(InputError, match="static trial"):
        retarget_take(motion, NO_BODIES, {"alice": SubjectSpec("alice", markerset="ue_adl")})


def test_partial_plug_in_gait_body_holds_the_torso_and_flags_pelvis_and_head():
    rng = np.random.default_rng(2)
    q = session(rng, torso=False)
    df = pig_take(q, rng, drop=("RASI", "LASI", "RPSI", "LPSI", "RFHD", "LFHD", "RBHD", "LBHD"))
    subjects, joints = retarget_take(df, NO_BODIES, {"alice": SubjectSpec("alice", stature=1.70)})
    s = subjects.iloc[0]
    assert s["unobserved_segments"] == "pelvis,head"
    assert (joints[["torso_flexion", "torso_bend", "torso_rotation"]].to_numpy() == 0).all()
    assert not joints[[f"observed_{j}" for j in ("pelvis_tx", "torso_flexion")]].to_numpy().any()
    assert joints["observed_elbow_flexion"].all()
    lines = summary_lines(subjects)
    assert "no markers on pelvis, head" in lines[0] and "held at rest: torso_flexion" in lines[0]


def test_a_mislabelled_marker_set_fails_naming_the_segment_and_both_lengths():
    rng = np.random.default_rng(3)
    q = session(rng)
    # the elbow marker labelled as a wrist marker and the other way round: the "elbow" sits at the wrist
    df = pig_take(q, rng, rename={"RELB": "RWRA", "RWRA": "RELB"})
    with pytest.raises(InputError) as err:
        retarget_take(df, NO_BODIES, {"alice": SubjectSpec("alice", stature=1.70)})
    message = str(err.value)
    assert "implausible body" in message and ("upper_arm" in message or "forearm" in message)
    segment = "upper_arm" if "upper_arm" in message else "forearm"
    expected = f"{Body.from_stature(1.70).as_dict()[segment]:.3f} m expected"
    assert expected in message  # both lengths: the fitted one and the stature's


def test_a_body_at_the_wrong_stature_is_an_error_and_measured_lengths_set_the_bounds():
    rng = np.random.default_rng(4)
    q = session(rng)
    df = pig_take(q, rng)
    with pytest.raises(InputError, match=r"upper_arm 0\.30\d m against 0\.2\d\d m expected"):
        retarget_take(df, NO_BODIES, {"alice": SubjectSpec("alice", stature=1.20)})  # a child's stature
    ok, _ = retarget_take(df, NO_BODIES, {"alice": SubjectSpec("alice", stature=1.70)})
    assert abs(ok.iloc[0]["upper_arm"] - 0.30) < 0.01
    with pytest.raises(InputError, match="forearm .* against 0.400 m expected \\(measured"):
        retarget_take(df, NO_BODIES, {"alice": SubjectSpec("alice", stature=1.70, segment_lengths={"forearm": 0.40})})


def test_too_few_valid_frames_is_an_error_unless_the_threshold_is_lowered():
    rng = np.random.default_rng(5)
    q = session(rng)
    df = pig_take(q, rng)
    lost = (df["marker"] == "RFIN") & (df["frame"] >= 200)  # the only hand marker, lost for 75 % of the take
    df.loc[lost, ["x", "y", "z"]] = np.nan
    df.loc[lost, "occluded"] = True
    with pytest.raises(InputError, match="min_valid_fraction 0.8"):
        retarget_take(df, NO_BODIES, {"alice": SubjectSpec("alice")})
    subjects, _ = retarget_take(df, NO_BODIES, {"alice": SubjectSpec("alice")}, RetargetParams(min_valid_fraction=0.2))
    assert 0.2 < subjects.iloc[0]["valid_fraction"] < 0.35


def test_a_calibration_far_better_than_the_motion_is_flagged():
    rng = np.random.default_rng(6)
    q = session(rng)
    clean = pig_take(q, rng, noise=0.0)
    noisy = clean.copy()
    late = noisy["frame"] >= 100  # after the still first second: 2.5 cm marker noise
    noisy.loc[late, ["x", "y", "z"]] += rng.normal(0, 0.025, (int(late.sum()), 3))
    spec = {"alice": SubjectSpec("alice", stature=1.70, calibration_ns=(0, 900_000_000))}
    s_noisy, _ = retarget_take(noisy, NO_BODIES, spec, RetargetParams(max_rms_m=0.2))
    s_clean, _ = retarget_take(clean, NO_BODIES, spec)
    assert s_noisy.iloc[0]["overfit"] and not s_clean.iloc[0]["overfit"]
    assert any(line.startswith("  WARNING t1/alice") for line in summary_lines(s_noisy))
    assert JOINT_INDEX["elbow_flexion"] == 12


def _stage_inputs(d, markers, static=None, params=None):
    from pipeline.io.store import write_table

    write_table(markers, d / "markers.parquet", contract="markers", version="1", params=params or {}, inputs=[])
    bodies = pd.DataFrame(
        {c: pd.Series(dtype="str" if c in ("take", "subject", "body") else "float64") for c in NO_BODIES.columns}
    ).astype({"time_ns": "int64"})
    write_table(bodies, d / "bodies.parquet", contract="bodies", version="1", params={}, inputs=[])
    if static is not None:
        write_table(static, d / "static_markers.parquet", contract="static_markers", version="1", params={}, inputs=[])


def test_the_stage_calibrates_on_static_markers_and_prints_the_summary(tmp_path, capsys):
    from pipeline.cli import main

    rng = np.random.default_rng(7)
    motion = ue_trial(session(rng, 1, torso=False), noise=0.001, rng=rng)
    _stage_inputs(tmp_path / "in", motion, ue_trial(static_posture(), static=True))
    assert (
        main(
            [
                "retarget",
                str(tmp_path / "in"),
                "-o",
                str(tmp_path / "out"),
                "--quiet",
                "--markerset",
                "alice=ue_adl",
                "--stature",
                "alice=1.70",
            ]
        )
        == 0
    )
    subjects = pd.read_parquet(tmp_path / "out" / "subjects.parquet")
    assert subjects.iloc[0]["calibration_kind"] == "static" and abs(subjects.iloc[0]["upper_arm"] - 0.30) < 0.005
    err = capsys.readouterr().err
    assert "t1/alice [ue_adl, right, calibration static]" in err and "no markers on pelvis, head" in err


def test_an_implausible_body_exits_2_naming_the_segment_and_writes_nothing(tmp_path, capsys):
    from pipeline.cli import main

    rng = np.random.default_rng(8)
    _stage_inputs(tmp_path / "in", pig_take(session(rng), rng, rename={"RELB": "RWRA", "RWRA": "RELB"}))
    assert (
        main(["retarget", str(tmp_path / "in"), "-o", str(tmp_path / "out"), "--quiet", "--stature", "alice=1.70"]) == 2
    )
    err = capsys.readouterr().err
    assert "implausible body" in err and "Traceback" not in err
    assert ("upper_arm" in err or "forearm" in err) and not (tmp_path / "out").exists()


def test_each_take_s_own_manifest_brings_its_stature(tmp_path, capsys):
    from pipeline.cli import main

    rng = np.random.default_rng(9)
    markers = pig_take(session(rng, 1), rng)
    for stature, code in ((1.20, 2), (1.70, 0)):
        manifests = {"t1": {"subjects": [{"name": "alice", "role": "person", "stature_m": stature, "mass_kg": 60.0}]}}
        inp = tmp_path / f"in{stature}"
        _stage_inputs(inp, markers, params={"manifest": None, "manifests": manifests})
        assert main(["retarget", str(inp), "-o", str(tmp_path / f"out{stature}"), "--quiet"]) == code
    assert "stature 1.20 m given" in capsys.readouterr().err
    subjects = pd.read_parquet(tmp_path / "out1.7" / "subjects.parquet")
    assert subjects.iloc[0]["stature_m"] == 1.70 and subjects.iloc[0]["mass"] == 60.0
