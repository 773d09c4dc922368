"""Segmentation on synthetic sessions whose reach boundaries are known (configurations straight from the
generator, so the test does not depend on retargeting), and the segment stage's CLI."""

import json
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from pipeline.cli import main
from pipeline.errors import InputError
from pipeline.human.joints import JOINT_NAMES
from pipeline.planning import StompSettings
from pipeline.segment.detection import DetectionSettings
from pipeline.segment.receding import cut_offsets
from pipeline.segment.tables import SegmentSettings, segment
from pipeline.synth.markers import model_point_markers
from pipeline.synth.session import SessionSettings, generate_session
from tests.conftest import FIXTURES

SEEDS = (0, 1, 2, 3)
#: true configurations are noise-free, so the hand at rest is exactly still: the onset is sought down to 1 cm/s
#: and 0.5 mm from rest (the defaults, 2 cm/s and 2 mm, sit above the noise of retargeted markers)
EXACT = SegmentSettings(detection=DetectionSettings(speed_rest=0.01, still_m=0.0005))
#: a cheaper planner than the fixtures' (shorter STOMP and polish), for the tests of the tables' structure
FAST = SessionSettings(n_reaches=6, stomp=StompSettings(n_iterations=25), polish_iterations=30)


@pytest.fixture(scope="module")
def sessions():
    return {seed: generate_session(seed, FAST, model_point_markers()) for seed in SEEDS}


def _tables(session):
    return session.joints_table(), session.subjects_table(), session.bodies_table()


def _score(reaches: pd.DataFrame, truth: list[dict], rate: float) -> tuple[int, int, list[float]]:
    """(reaches found within ±50 ms with the right object and partner, false reaches, boundary errors in ms)."""
    found, matched, errors_ms = 0, set(), []
    for t in truth:
        mine = reaches[
            (reaches["active"] == t["active"])
            & (np.abs(reaches["frame_start"] - t["frame_start"]) <= 0.05 * rate)
            & (np.abs(reaches["frame_end"] - t["frame_end"]) <= 0.05 * rate)
        ]
        if len(mine) == 1 and mine["object"].iloc[0] == t["object"] and mine["passive"].iloc[0] == t["passive"]:
            found += 1
            matched.add(int(mine["reach_id"].iloc[0]))
            errors_ms += [
                (mine["frame_start"].iloc[0] - t["frame_start"]) / rate * 1e3,
                (mine["frame_end"].iloc[0] - t["frame_end"]) / rate * 1e3,
            ]
    return found, len(set(reaches["reach_id"]) - matched), errors_ms


def _check_acceptance(results: list[tuple[int, int, list[float]]], total: int) -> None:
    found = sum(r[0] for r in results)
    assert found / total >= 0.95, f"{found}/{total} reaches found"
    assert sum(r[1] for r in results) == 0, "false reaches"
    assert np.abs(np.concatenate([r[2] for r in results])).max() <= 50.0


def _fixture_tables(log: Path):
    truth = json.loads(log.with_name(log.stem + ".truth.json").read_text())
    joints = pd.read_parquet(log.with_name(log.stem + ".truth.parquet"))
    subjects = pd.DataFrame([{"take": truth["take"], "subject": p, **b} for p, b in truth["subjects"].items()])
    times = np.unique(joints["time_ns"])
    bodies = pd.concat(
        [
            pd.DataFrame(
                {
                    "take": truth["take"],
                    "time_ns": times,
                    "subject": o,
                    "body": o,
                    "x": xyz[0],
                    "y": xyz[1],
                    "z": xyz[2],
                }
            )
            for o, xyz in truth["objects"].items()
        ]
    )
    return truth, joints, subjects, bodies


def test_speed_detection_on_the_fixture_sessions_finds_every_reach_within_50_ms():
    """The fixtures' true configurations (seeds 1 and 2, planned as the pipeline will learn them)."""
    results, total = [], 0
    for log in sorted(FIXTURES.glob("*.mcap")):
        truth, joints, subjects, bodies = _fixture_tables(log)
        reaches, _, _ = segment(joints, subjects, bodies, settings=EXACT)
        assert (reaches["method"] == "speed").all()
        results.append(_score(reaches, truth["reaches"], truth["rate_hz"]))
        total += len(truth["reaches"])
    assert total == 20
    _check_acceptance(results, total)


@pytest.mark.slow
def test_speed_detection_on_fresh_seeds_finds_every_reach_within_50_ms():
    """Sessions planned as the fixtures are (full STOMP + polish), from other seeds."""
    results, total = [], 0
    for seed in (3, 4, 5):
        session = generate_session(seed, SessionSettings(n_reaches=6), model_point_markers())
        truth = [asdict(r) for r in session.reaches]
        reaches, _, _ = segment(*_tables(session), settings=EXACT)
        results.append(_score(reaches, truth, session.settings.rate_hz))
        total += len(truth)
    _check_acceptance(results, total)


def test_demos_are_receding_cuts_resampled_with_their_context(sessions):
    session = sessions[0]
    settings = SegmentSettings()
    reaches, demos, contexts = segment(*_tables(session), settings=settings)
    n_cuts = [len(cut_offsets(r.frame_end - r.frame_start + 1)) for r in reaches.itertuples()]
    assert len(contexts) == sum(n_cuts) == demos["demo_id"].nunique()
    assert (demos.groupby("demo_id")["i"].agg(list) == [list(range(settings.n_waypoints))] * len(contexts)).all()
    for ctx in contexts.itertuples():
        demo = demos[demos["demo_id"] == ctx.demo_id]
        reach = reaches.set_index("reach_id").loc[ctx.reach_id]
        first = reach.frame_start + demo["cut"].iloc[0]
        assert_allclose(demo[list(JOINT_NAMES)].iloc[0], session.q[reach.active][first], atol=1e-12)
        assert_allclose(demo[list(JOINT_NAMES)].iloc[-1], session.q[reach.active][reach.frame_end], atol=1e-12)
        assert demo["time_ns"].iloc[0] == session.time_ns[first] == ctx.time_ns
        passive = [getattr(ctx, f"passive_{j}") for j in JOINT_NAMES]
        assert_allclose(passive, session.q[reach.passive][first])
        for name, xyz in session.objects.items():
            assert_allclose([getattr(ctx, f"obj_{name}_{a}") for a in "xyz"], xyz)
        assert ctx.active_body_trunk == session.bodies[reach.active].trunk


def test_splits_replace_detection_for_their_take(sessions):
    session = sessions[1]
    splits = pd.DataFrame(
        [
            {"take": session.take, "subject": r.active, "start_frame": r.frame_start, "end_frame": r.frame_end}
            for r in session.reaches
        ]
    )
    reaches, _, _ = segment(*_tables(session), splits=splits)
    reaches = reaches.sort_values("frame_start")
    assert (reaches["method"] == "splits").all()
    assert_array_equal(reaches["frame_start"], [r.frame_start for r in session.reaches])
    assert reaches["object"].tolist() == [r.object for r in session.reaches]


def test_missing_column_names_table_and_column(sessions):
    joints, subjects, bodies = _tables(sessions[0])
    with pytest.raises(InputError, match="joints: missing column.*elbow_flexion"):
        segment(joints.drop(columns="elbow_flexion"), subjects, bodies)
    with pytest.raises(InputError, match="subjects: no row for take"):
        segment(joints, subjects.iloc[:1], bodies)


def test_a_column_of_text_where_numbers_belong_is_named(sessions):
    """A joints or bodies column of strings was a ValueError traceback where it was first converted."""
    joints, subjects, bodies = _tables(sessions[0])
    with pytest.raises(InputError, match="^joints: column 'elbow_flexion' holds .*, expected numbers$"):
        segment(joints.assign(elbow_flexion=joints["elbow_flexion"].astype(str)), subjects, bodies)
    with pytest.raises(InputError, match="^bodies: column 'x' holds .*, expected numbers$"):
        segment(joints, subjects, bodies.assign(x="abc"))
    with pytest.raises(InputError, match="^subjects: column 'trunk' holds .*, expected numbers$"):
        segment(joints, subjects.assign(trunk="tall"), bodies)


def test_cli_names_the_file_of_a_bad_bodies_or_joints_table(sessions, tmp_path, capsys):
    """The bodies file was named by the retarget folder ('DIR2: bodies: ...'), an empty joints table gave 0 reaches."""
    joints, subjects, bodies = _tables(sessions[2])
    (tmp_path / "in").mkdir()
    for name, table in (("joints", joints), ("subjects", subjects), ("bodies", bodies.assign(x="abc"))):
        pq.write_table(pa.Table.from_pandas(table, preserve_index=False), tmp_path / "in" / f"{name}.parquet")
    assert main(["segment", str(tmp_path / "in"), "-o", str(tmp_path / "out")]) == 2
    assert f"error: {tmp_path / 'in' / 'bodies.parquet'}: column 'x' holds" in capsys.readouterr().err
    for name, table in (("joints", joints.iloc[:0]), ("bodies", bodies)):
        pq.write_table(pa.Table.from_pandas(table, preserve_index=False), tmp_path / "in" / f"{name}.parquet")
    assert main(["segment", str(tmp_path / "in"), "-o", str(tmp_path / "out")]) == 2
    assert f"error: {tmp_path / 'in' / 'joints.parquet'}: no rows" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_cli_writes_the_three_tables(sessions, tmp_path):
    joints, subjects, bodies = _tables(sessions[2])
    for name, table in (("joints", joints), ("subjects", subjects), ("bodies", bodies)):
        (tmp_path / "in").mkdir(exist_ok=True)
        pq.write_table(pa.Table.from_pandas(table, preserve_index=False), tmp_path / "in" / f"{name}.parquet")
    assert main(["segment", str(tmp_path / "in"), "-o", str(tmp_path / "out")]) == 0
    reaches = pd.read_parquet(tmp_path / "out" / "reaches.parquet")
    assert len(reaches) == len(sessions[2].reaches)
    assert {"demos.parquet", "contexts.parquet"} <= {p.name for p in (tmp_path / "out").iterdir()}
    (tmp_path / "in" / "bodies.parquet").unlink()
    assert main(["segment", str(tmp_path / "in"), "-o", str(tmp_path / "out2")]) == 2
    assert not (tmp_path / "out2").exists()


def test_objects_tracked_by_markers_count_as_their_centroid(sessions):
    from pipeline.segment.context_table import marker_centroids

    session = sessions[3]
    joints, subjects, bodies = _tables(session)
    # each object seen as two markers 4 cm either side of its centre, one of them occluded now and then
    markers = pd.concat(
        [
            bodies.assign(marker=f"m{k}", x=bodies["x"] + d, occluded=(k == 1) & (bodies["time_ns"] % 7 == 0))
            for k, d in enumerate((-0.04, 0.04))
        ]
    )
    markers.loc[markers["occluded"], "x"] = np.nan
    centroids = marker_centroids(markers, set(session.q), "markers")
    reaches_b, _, contexts_b = segment(joints, subjects, bodies)
    reaches_m, _, contexts_m = segment(joints, subjects, centroids)
    assert reaches_m["object"].tolist() == reaches_b["object"].tolist()
    obj = [c for c in contexts_b.columns if c.startswith("obj_")]
    assert_allclose(contexts_m[obj].iloc[0], contexts_b[obj].iloc[0], atol=0.041)


def test_no_reaches_gives_typed_empty_tables(sessions):
    session = sessions[0]
    joints, subjects, bodies = _tables(session)
    still = joints.groupby("subject").head(100)  # the lead-in rest only
    reaches, demos, contexts = segment(still, subjects, bodies)
    assert len(reaches) == len(demos) == len(contexts) == 0
    assert reaches["frame_start"].dtype == "int64" and demos["elbow_flexion"].dtype == float


@pytest.mark.parametrize("partitioned", [False, True])
def test_the_stage_segments_take_by_take_and_numbers_as_the_whole_tables_do(sessions, tmp_path, partitioned):
    from pipeline.io.store import load_contract, write_dataset, write_table

    # two takes, the later one's rows first: the numbering follows the take order, not the rows'
    first, second = _tables(sessions[2]), _tables(sessions[3])
    joints, subjects, bodies = (
        pd.concat([b.assign(take="t2"), a.assign(take="t1")], ignore_index=True) for a, b in zip(first, second)
    )
    for field in load_contract("joints")["fields"]:  # retarget's columns the segmenter does not read
        if field["name"] not in joints:
            joints[field["name"]] = True if field["type"] == "bool" else np.nan
    write = write_dataset if partitioned else write_table
    for name, table in (("joints", joints), ("bodies", bodies)):
        write(table, tmp_path / "in" / f"{name}.parquet", contract=name, params={}, inputs=[])
    pq.write_table(pa.Table.from_pandas(subjects, preserve_index=False), tmp_path / "in" / "subjects.parquet")
    assert main(["segment", str(tmp_path / "in"), "-o", str(tmp_path / "out")]) == 0
    whole = segment(joints, subjects, bodies)
    for name, expected in zip(("reaches", "demos", "contexts"), whole):
        got = pd.read_parquet(tmp_path / "out" / f"{name}.parquet")
        pd.testing.assert_frame_equal(got, expected, check_dtype=False)
    reaches = whole[0]
    assert reaches["take"].tolist() == sorted(reaches["take"]) and reaches["reach_id"].tolist() == list(
        range(len(reaches))
    )
    assert set(reaches["take"]) == {"t1", "t2"}
