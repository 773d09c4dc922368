"""Rerun logging: save recordings of hand-built stage tables and read them back (rerun.chunk.RrdReader)."""

from __future__ import annotations

import json
from collections import defaultdict
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
import rerun as rr
from numpy.testing import assert_allclose, assert_array_equal
from rerun.chunk import RrdReader

from pipeline.cli import main
from pipeline.errors import InputError
from pipeline.human import DEFAULT_BODY, JOINT_NAMES, POINT_INDEX, REST, Body, forward_kinematics
from pipeline.io.lab_import import import_file
from pipeline.io.log_ingest import ingest
from pipeline.viz import log, log_stage_dir, new_recording, save_stage_rrd, table_kind
from pipeline.viz.log import SKELETON
from tests.conftest import SHARED_REAL, needs_shared

N_FRAMES = 6
DT_NS = 8_333_333
N_WAYPOINTS = 7
BOB = Body.from_stature(1.9)


def record(tmp_path: Path, fn, name: str = "t.rrd") -> Path:
    """Save what ``fn(rec)`` logs to an .rrd and return its path."""
    path = tmp_path / name
    rec = new_recording()
    rec.save(path)
    fn(rec)
    rec.disconnect()
    return path


def read_back(path: Path) -> dict[str, list[tuple[list[str], dict]]]:
    """entity path → [(timelines, columns as Python lists)] over the recording's chunks."""
    out: dict[str, list] = defaultdict(list)
    for chunk in RrdReader(path).stream():
        out[chunk.entity_path].append((chunk.timeline_names, chunk.to_record_batch().to_pydict()))
    return out


def column(chunks: list[tuple[list[str], dict]], name: str, timeline: str | None = None) -> list:
    """One component's rows over an entity's chunks, in the order of ``timeline`` when given."""
    rows = []
    for timelines, data in chunks:
        if name in data and (timeline is None or timeline in timelines):
            rows += list(zip(data[timeline], data[name])) if timeline else [(None, v) for v in data[name]]
    if timeline:
        rows.sort(key=lambda r: r[0])
    return [v for _, v in rows]


def walk(q0: np.ndarray, n: int, dx: float) -> np.ndarray:
    """n configurations from q0 with the pelvis moving along x and the shoulder rising."""
    q = np.tile(q0, (n, 1))
    q[:, 0] += dx * np.arange(n)
    q[:, JOINT_NAMES.index("shoulder_flexion")] = np.linspace(0, 1.2, n)
    return q


def joint_columns(q: np.ndarray, prefix: str = "") -> dict[str, np.ndarray]:
    return {prefix + name: q[:, j] for j, name in enumerate(JOINT_NAMES)}


# ------------------------------------------------------------------------------------------- fixtures


@pytest.fixture
def markers() -> pd.DataFrame:
    rng = np.random.default_rng(0)
    rows = []
    for f in range(N_FRAMES):
        for subject, names in (("alice", ("LWRA", "RSHO", "RWRA")), ("bob", ("C7", "RELB"))):
            for m in names:
                x, y, z = rng.normal(size=3)
                occluded = subject == "alice" and m == "RSHO" and f == 2
                rows.append(
                    dict(
                        take="take 1",
                        time_ns=f * DT_NS,
                        frame=f,
                        subject=subject,
                        marker=m,
                        x=np.nan if occluded else x,
                        y=np.nan if occluded else y,
                        z=np.nan if occluded else z,
                        occluded=occluded,
                    )
                )
    return pd.DataFrame(rows)


@pytest.fixture
def joints() -> pd.DataFrame:
    alice = walk(REST, N_FRAMES, 0.01)
    bob = walk(REST, N_FRAMES, -0.01)
    bob[:, 0] += 1.5
    bob[:, 3] = np.pi
    parts = []
    for subject, q in (("alice", alice), ("bob", bob)):
        parts.append(
            pd.DataFrame(
                dict(
                    take="take 1",
                    time_ns=np.arange(N_FRAMES) * DT_NS,
                    frame=np.arange(N_FRAMES),
                    subject=subject,
                    **joint_columns(q),
                    ik_rms_m=0.01 + 0.001 * np.arange(N_FRAMES),
                    valid=np.arange(N_FRAMES) != 3,
                )
            )
        )
    return pd.concat(parts, ignore_index=True)


@pytest.fixture
def subjects() -> pd.DataFrame:
    return pd.DataFrame(
        [
            dict(take="take 1", subject=s, **{k: getattr(b, k) for k in log.SEGMENTS}, mass=b.mass)
            for s, b in (("alice", DEFAULT_BODY), ("bob", BOB))
        ]
    )


@pytest.fixture
def segment_tables() -> dict[str, pd.DataFrame]:
    reaches = pd.DataFrame(
        dict(
            reach_id=[0, 1],
            take="take 1",
            active=["alice", "bob"],
            passive=["bob", "alice"],
            object=["cup", "plate"],
            frame_start=[10, 200],
            frame_end=[110, 320],
            t_start=[83_333_330, 1_666_666_600],
            t_end=[916_666_630, 2_666_666_560],
            method="speed",
        )
    )
    demos, contexts = [], []
    for demo_id, (reach_id, cut) in enumerate(((0, 0), (0, 10), (1, 0))):
        q = walk(REST, N_WAYPOINTS, 0.02 * (reach_id + 1))
        demos.append(
            pd.DataFrame(
                dict(
                    demo_id=demo_id,
                    reach_id=reach_id,
                    cut=cut,
                    i=np.arange(N_WAYPOINTS),
                    time_ns=(cut + np.arange(N_WAYPOINTS)) * DT_NS,
                    **joint_columns(q),
                )
            )
        )
        passive = REST.copy()
        passive[0] = 1.5 + demo_id
        active, partner = (DEFAULT_BODY, BOB) if reach_id == 0 else (BOB, DEFAULT_BODY)
        contexts.append(
            dict(
                demo_id=demo_id,
                reach_id=reach_id,
                time_ns=cut * DT_NS,
                **{k: v[0] for k, v in joint_columns(passive[None], "passive_").items()},
                **{f"active_body_{f}": v for f, v in active.as_dict().items()},
                **{f"passive_body_{f}": v for f, v in partner.as_dict().items()},
                obj_cup_x=0.5,
                obj_cup_y=0.1 * demo_id,
                obj_cup_z=0.8,
                obj_plate_x=np.nan,
                obj_plate_y=np.nan,
                obj_plate_z=np.nan,
            )
        )
    return dict(reaches=reaches, demos=pd.concat(demos, ignore_index=True), contexts=pd.DataFrame(contexts))


@pytest.fixture
def samples() -> pd.DataFrame:
    rng = np.random.default_rng(1)
    parts = []
    for demo_id in (0, 2):
        demo = walk(REST, N_WAYPOINTS, 0.02)
        for k, cost in enumerate((1.0, 3.0, 2.0, 5.0)):
            q = demo + (k > 0) * rng.normal(scale=0.05, size=demo.shape)
            parts.append(
                pd.DataFrame(dict(demo_id=demo_id, sample=k, i=np.arange(N_WAYPOINTS), **joint_columns(q), cost=cost))
            )
    return pd.concat(parts, ignore_index=True)


@pytest.fixture
def weights() -> pd.DataFrame:
    return pd.DataFrame(
        dict(
            feature=["distance/wrist-pelvis", "visibility/wrist", "smoothness/jerk"],
            weight=[0.5, 0.2, 0.3],
            normaliser=[1.0, 2.0, 3.0],
        )
    )


def write(path: Path, df: pd.DataFrame) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    pq.write_table(pa.Table.from_pandas(df, preserve_index=False), path)


# ------------------------------------------------------------------------------------------- per table


def test_markers_keep_positions_and_drop_occluded(tmp_path, markers):
    got = read_back(record(tmp_path, lambda rec: log.log_markers(rec, pa.Table.from_pandas(markers))))
    chunks = got["/world/take\\ 1/alice/markers"]
    positions = column(chunks, "Points3D:positions", "frame")
    assert [len(p) for p in positions] == [3, 3, 2, 3, 3, 3]
    alice = markers[(markers.subject == "alice") & (markers.frame == 2) & ~markers.occluded].sort_values("marker")
    assert_allclose(positions[2], alice[["x", "y", "z"]].to_numpy(), atol=1e-6)
    keypoints = column(chunks, "Points3D:keypoint_ids", "frame")
    assert keypoints[2] == [0, 2]  # LWRA, RWRA: the occluded RSHO (1) is left out
    assert "/world/take\\ 1/bob/markers" in got
    times = column(chunks, "time", "frame")
    assert times[-1] == pd.Timedelta((N_FRAMES - 1) * DT_NS, "ns")


def test_skeleton_is_forward_kinematics_with_each_subjects_lengths(tmp_path, joints, subjects):
    got = read_back(record(tmp_path, lambda rec: log.log_joints(rec, joints, subjects)))
    strips = column(got["/world/take\\ 1/bob/skeleton"], "LineStrips3D:strips", "frame")
    assert [len(s) for s in strips] == [4, 4, 4, 0, 4, 4]  # frame 3 is not valid
    bob = joints[joints.subject == "bob"]
    points, _ = forward_kinematics(bob[list(JOINT_NAMES)].to_numpy()[5], BOB)
    for strip, names in zip(strips[5], SKELETON):
        assert_allclose(strip, points[[POINT_INDEX[n] for n in names]], atol=1e-6)
    # a subject's colour is the same wherever it is drawn
    assert column(got["/world/take\\ 1/bob/skeleton"], "LineStrips3D:colors", "frame")[0][0] == log_rgba(
        log.subject_color("bob")
    )
    ik = column(got["/plots/ik_rms_m/take\\ 1/alice"], "Scalars:scalars", "frame")
    assert_allclose(np.ravel(ik), 0.01 + 0.001 * np.arange(N_FRAMES))


def test_segment_chains_skip_unseen_segments(tmp_path):
    rows = [
        dict(take="t", time_ns=t, subject="p", body=b, x=float(k), y=float(t), z=1.0, qx=0.0, qy=0.0, qz=0.0, qw=1.0)
        for t in (0, 10)
        for k, b in enumerate(("Hip", "Ab", "Chest", "Neck", "Head"))
        if not (t == 10 and b == "Ab")
    ]
    rows.append(
        dict(take="t", time_ns=20, subject="p", body="Head", x=0.0, y=0.0, z=0.0, qx=0.0, qy=0.0, qz=0.0, qw=1.0)
    )
    got = read_back(record(tmp_path, lambda rec: log.log_bodies(rec, pd.DataFrame(rows))))
    chains = column(got["/world/t/p/segments"], "LineStrips3D:strips", "time")
    assert [len(c) for c in chains] == [1, 1, 0]  # the spine; at 20 ns only the head is seen
    assert_allclose(np.array(chains[1][0])[:, 0], [0, 2, 3, 4])  # the unseen Ab is left out of the line


def test_bodies_are_transforms_over_time(tmp_path):
    bodies = pd.DataFrame(
        dict(
            take="t",
            time_ns=[0, 10, 20],
            subject="cup",
            body="cup",
            x=[0.1, 0.2, 0.3],
            y=0.0,
            z=0.8,
            qx=0.0,
            qy=0.0,
            qz=np.sin(0.25),
            qw=np.cos(0.25),
        )
    )
    got = read_back(record(tmp_path, lambda rec: log.log_bodies(rec, bodies)))
    chunks = got["/world/t/cup/bodies/cup"]
    translations = column(chunks, "Transform3D:translation", "time")
    assert_allclose(np.array(translations).reshape(3, 3), bodies[["x", "y", "z"]].to_numpy(), atol=1e-6)
    assert_allclose(
        np.ravel(column(chunks, "Transform3D:quaternion", "time")[1]), [0, 0, np.sin(0.25), np.cos(0.25)], atol=1e-6
    )
    assert column(chunks, "Boxes3D:half_sizes")  # the static box drawn at the body


def test_each_reach_on_its_own_timeline_with_label_and_context(tmp_path, segment_tables):
    t = segment_tables
    got = read_back(record(tmp_path, lambda rec: log.log_reaches(rec, t["reaches"], t["demos"], t["contexts"])))
    labels = column(got["/reach/label"], "TextDocument:text", "reach_1")
    assert len(labels) == 1 and "plate" in labels[0][0] and "bob" in labels[0][0]
    assert "sub-demonstrations**: 2" in column(got["/reach/label"], "TextDocument:text", "reach_0")[0][0]
    active = column(got["/reach/active"], "LineStrips3D:strips", "reach_1")
    assert len(active) == N_WAYPOINTS
    q = t["demos"].query("demo_id == 2")[list(JOINT_NAMES)].to_numpy()
    points, _ = forward_kinematics(q[-1], BOB)  # reach 1's active person is bob: lengths from the contexts
    assert_allclose(active[-1][2], points[[POINT_INDEX[n] for n in SKELETON[2]]], atol=1e-6)
    # the context of reach 0 is that of its whole-reach demo (demo 0): passive pelvis at x = 1.5
    passive = column(got["/reach/passive"], "LineStrips3D:strips", "reach_0")
    assert_allclose(passive[0][0][0][0], 1.5, atol=1e-6)
    objects = column(got["/reach/objects"], "Points3D:positions", "reach_1")
    assert_allclose(objects[0], [[0.5, 0.2, 0.8]], atol=1e-6)  # the plate was not seen: left out
    assert column(got["/reach/objects"], "Points3D:labels", "reach_1") == [["cup"]]
    assert "1.667 s to 2.667 s" in labels[0][0]
    # nothing of reach 1 leaks onto reach 0's timeline, and no wall-clock timeline plays them in turn
    assert len(column(got["/reach/objects"], "Points3D:positions", "reach_0")) == 1
    assert all(timelines == ["reach_1"] for timelines, _ in got["/reach/objects"] if "reach_1" in timelines)


def test_a_reach_without_partner_has_no_passive_skeleton(tmp_path, segment_tables):
    t = segment_tables
    contexts = t["contexts"].copy()
    contexts.loc[contexts.demo_id == 2, [f"passive_{j}" for j in JOINT_NAMES]] = np.nan
    got = read_back(record(tmp_path, lambda rec: log.log_reaches(rec, t["reaches"], t["demos"], contexts)))
    assert column(got["/reach/passive"], "LineStrips3D:strips", "reach_0")
    assert not column(got["/reach/passive"], "LineStrips3D:strips", "reach_1")
    assert len(column(got["/reach/active"], "LineStrips3D:strips", "reach_1")) == N_WAYPOINTS


def test_samples_are_wrist_paths_coloured_by_cost(tmp_path, samples):
    got = read_back(record(tmp_path, lambda rec: log.log_samples(rec, samples)))
    paths = column(got["/samples/paths"], "LineStrips3D:strips", "demo")
    colors = column(got["/samples/paths"], "LineStrips3D:colors", "demo")
    assert [len(p) for p in paths] == [3, 3]  # three perturbations per demo; sample 0 is drawn apart
    cheapest, dearest = colors[0][1], colors[0][2]  # costs 3, 2, 5 → the middle one is cheapest
    assert cheapest == log_rgba(log.cost_colors(np.array([0.0, 1.0]))[0])
    assert dearest == log_rgba(log.cost_colors(np.array([0.0, 1.0]))[1])
    g = samples.query("demo_id == 2 and sample == 1")
    wrist = forward_kinematics(g[list(JOINT_NAMES)].to_numpy())[0][:, POINT_INDEX["wrist_r"]]
    assert_allclose(paths[1][0], wrist, atol=1e-6)
    demo = column(got["/samples/demo"], "LineStrips3D:strips", "demo")
    assert len(demo) == 2 and len(demo[0][0]) == N_WAYPOINTS
    assert sorted(column(got["/samples/demo"], "demo", "demo")) == [0, 2]


def log_rgba(rgba: np.ndarray) -> int:
    """A uint8 RGBA as rerun stores it (one u32, 0xRRGGBBAA)."""
    r, g, b, a = (int(c) for c in rgba)
    return (r << 24) | (g << 16) | (b << 8) | a


def test_cost_colours_are_viridis_cheap_yellow():
    from matplotlib import colormaps

    cost = np.linspace(2.0, 7.0, 501)
    expected = np.round(colormaps["viridis"]((cost.max() - cost) / np.ptp(cost)) * 255)
    assert np.abs(log.cost_colors(cost).astype(int) - expected).max() <= 6
    assert_array_equal(log.cost_colors(np.array([3.0, 3.0]))[0], log.cost_colors(np.array([0.0, 1.0, 2.0]))[1])


def test_sample_cost_is_the_learned_weights_on_normalised_features(samples, weights):
    features = features_of(samples, weights)
    cost = log.sample_costs(features, weights.assign(weight_original=weights.weight / weights.normaliser))
    expected = samples.groupby(["demo_id", "sample"])["cost"].first()
    assert_allclose(cost.loc[expected.index].to_numpy(), expected.to_numpy())
    assert_allclose(log.sample_costs(features, weights).to_numpy(), cost.to_numpy())  # weight / normaliser


def test_weights_bar_chart_and_learning_curve(tmp_path, weights):
    def fn(rec):
        log.log_weights(rec, weights)
        log.log_learning_curve(rec, pd.DataFrame(dict(iteration=[1, 2, 3], loss=[3.0, 2.0, 1.5])))

    got = read_back(record(tmp_path, fn))
    bars = column(got["/weights"], "BarChart:values")[0][0]  # a tensor: {shape, names, buffer}
    assert_allclose(bars["buffer"], [0.5, 0.2, 0.3])
    assert "| 1 | visibility/wrist | 0.2 | 2 |" in column(got["/weights/table"], "TextDocument:text")[0][0]
    loss = column(got["/plots/learning/loss"], "Scalars:scalars", "iteration")
    assert_allclose(np.ravel(loss), [3.0, 2.0, 1.5])


def test_evaluation_overlays_and_metrics(tmp_path, segment_tables):
    demos = segment_tables["demos"]
    paths = pd.concat(
        [
            demos.query("demo_id in (0, 2)").assign(method="human"),
            demos.query("demo_id in (0, 2)").assign(method="learned", pelvis_tx=lambda d: d.pelvis_tx + 0.1),
        ]
    )
    per_demo = pd.DataFrame(
        dict(
            demo_id=[0, 2, 0, 2],
            method=["learned", "learned", "zero", "zero"],
            dtw=[0.1, 0.2, 0.5, 0.6],
            goal_error=[0.01, 0.02, 0.1, 0.2],
        )
    )

    def fn(rec):
        log.log_evaluation_paths(rec, paths[["demo_id", "method", "i", *JOINT_NAMES]], segment_tables["contexts"])
        log.log_evaluation(rec, per_demo)

    got = read_back(record(tmp_path, fn))
    human = column(got["/evaluation/human"], "LineStrips3D:strips", "demo")
    learned = column(got["/evaluation/learned"], "LineStrips3D:strips", "demo")
    assert len(human) == len(learned) == 2
    assert_allclose(np.array(learned[0][0])[:, 0] - np.array(human[0][0])[:, 0], 0.1, atol=1e-6)
    assert_allclose(np.ravel(column(got["/plots/evaluation/dtw/zero"], "Scalars:scalars", "demo")), [0.5, 0.6])
    # one colour per method in the overlay and the plot
    assert (
        column(got["/evaluation/learned"], "LineStrips3D:colors", "demo")[0]
        == column(got["/plots/evaluation/dtw/learned"], "SeriesPoints:colors")[0]
    )
    objects = column(got["/evaluation/context/objects"], "Points3D:positions", "demo")
    assert_allclose(np.array(objects)[:, 0], [[0.5, 0.0, 0.8], [0.5, 0.2, 0.8]], atol=1e-6)  # demos 0 and 2
    # demo 2 is bob's reach: his wrist path uses his lengths, from the contexts
    q = paths.query("demo_id == 2 and method == 'human'")[list(JOINT_NAMES)].to_numpy()
    assert_allclose(human[1][0], forward_kinematics(q, BOB)[0][:, POINT_INDEX["wrist_r"]], atol=1e-6)


def test_bad_table_names_the_missing_column(markers):
    with pytest.raises(InputError, match="markers.*occluded"):
        log.log_markers(new_recording(), markers.drop(columns="occluded"))


# ------------------------------------------------------------------------------------------- directories


def test_table_kinds_are_told_by_their_columns(markers, joints, subjects, segment_tables, samples, weights):
    assert table_kind(list(markers.columns)) == "markers"
    assert table_kind(list(joints.columns)) == "joints"
    assert table_kind(list(subjects.columns)) == "subjects"
    assert {k: table_kind(list(v.columns)) for k, v in segment_tables.items()} == {
        "reaches": "reaches",
        "demos": "demos",
        "contexts": "contexts",
    }
    assert table_kind(list(samples.columns)) == "samples"
    assert table_kind(list(weights.columns)) == "weights"
    assert table_kind(["demo_id", "sample", "distance/wrist-pelvis"]) == "features"
    assert table_kind(["a", "b"]) is None


def features_of(samples: pd.DataFrame, weights: pd.DataFrame) -> pd.DataFrame:
    """A features table whose learned cost under ``weights`` is the samples' ``cost`` column: every feature
    equal to cost / Σ weight_original."""
    rows = samples.groupby(["demo_id", "sample"], as_index=False)["cost"].first()
    per_unit = (weights.weight / weights.normaliser).sum()
    return rows.assign(reach_id=0, take="take 1", **{f: rows.cost / per_unit for f in weights.feature}).drop(
        columns="cost"
    )


@pytest.fixture
def run_dir(tmp_path, markers, joints, subjects, segment_tables, samples, weights) -> Path:
    run = tmp_path / "run"
    write(run / "ingest" / "markers.parquet", markers)
    write(run / "retarget" / "joints.parquet", joints)
    write(run / "retarget" / "subjects.parquet", subjects)
    for name, df in segment_tables.items():
        write(run / "segment" / f"{name}.parquet", df)
    write(run / "sample" / "samples_view.parquet", samples.drop(columns="cost"))  # the contract has no cost
    write(run / "sample" / "features.parquet", features_of(samples, weights))
    write(run / "learn" / "weights.parquet", weights)
    write(run / "learn" / "learn_curve.parquet", pd.DataFrame(dict(iteration=[1, 2, 3], loss=[3.0, 2.0, 1.5])))
    (run / "learn" / "learn_metrics.json").write_text(json.dumps({"loss": 1.5, "iterations": 3, "converged": True}))
    return run


def test_stage_dir_recording_holds_every_table_and_a_blueprint(tmp_path, run_dir):
    path = save_stage_rrd(run_dir, tmp_path / "out" / "run.rrd")
    got = read_back(path)
    for entity in (
        "/world/take\\ 1/alice/markers",
        "/world/take\\ 1/bob/skeleton",
        "/reach/active",
        "/samples/paths",
        "/weights",
        "/plots/learning/loss",
        "/summary",
    ):
        assert entity in got, entity
    summary = column(got["/summary"], "TextDocument:text")[0][0]
    assert "samples_view.parquet" in summary and "learn_metrics.json" in summary and "**iterations**: 3" in summary
    assert f"| take 1 | bob | {BOB.lumbar:.4g} |" in summary
    assert path.stat().st_mode & 0o044  # readable by others, like the tables beside it
    assert RrdReader(path).blueprints()
    assert not list(path.parent.glob(".*"))  # the temp file was renamed, not left behind
    # the skeleton in a run folder uses the calibrated lengths found beside it
    strips = column(got["/world/take\\ 1/bob/skeleton"], "LineStrips3D:strips", "frame")
    q = pd.read_parquet(run_dir / "retarget" / "joints.parquet").query("subject == 'bob'")[list(JOINT_NAMES)]
    assert_allclose(strips[0][0][-1], forward_kinematics(q.to_numpy()[0], BOB)[0][POINT_INDEX["head"]], atol=1e-6)
    # and sampled demo 2 is bob's reach: his lengths come from the contexts table
    paths = column(got["/samples/paths"], "LineStrips3D:strips", "demo")
    colors = column(got["/samples/paths"], "LineStrips3D:colors", "demo")
    cheap, dear = (log_rgba(c) for c in log.cost_colors(np.array([0.0, 1.0])))
    assert (colors[0][1], colors[0][2]) == (cheap, dear)  # costs 3, 2, 5 from features × weights
    label = column(got["/samples/demo"], "LineStrips3D:labels", "demo")[0][0]
    assert label == "demo 0: cost 1, 100% of its samples cost more"
    g = pd.read_parquet(run_dir / "sample" / "samples_view.parquet").query("demo_id == 2 and sample == 1")
    wrist = forward_kinematics(g[list(JOINT_NAMES)].to_numpy(), BOB)[0][:, POINT_INDEX["wrist_r"]]
    assert_allclose(paths[1][0], wrist, atol=1e-6)


def test_one_stage_folder_shows_only_its_tables(tmp_path, run_dir):
    got = read_back(save_stage_rrd(run_dir / "learn", tmp_path / "learn.rrd"))
    assert "/weights" in got and not any(e.startswith("/world") for e in got)


def test_other_stages_lend_lookups_but_are_not_drawn(tmp_path, run_dir):
    plain = read_back(save_stage_rrd(run_dir / "sample", tmp_path / "plain.rrd"))
    grey = column(plain["/samples/paths"], "LineStrips3D:colors", "demo")[0]
    assert len(set(grey)) == 1  # no weights at hand: no cost to colour by
    out = tmp_path / "sample.rrd"
    assert (
        main(
            [
                "view",
                str(run_dir / "sample"),
                "--with",
                str(run_dir / "segment"),
                "--with",
                str(run_dir / "learn"),
                "--save",
                str(out),
            ]
        )
        == 0
    )
    got = read_back(out)
    colors = column(got["/samples/paths"], "LineStrips3D:colors", "demo")[0]
    cheap, dear = (log_rgba(c) for c in log.cost_colors(np.array([0.0, 1.0])))
    assert (colors[1], colors[2]) == (cheap, dear)
    assert "/weights" not in got and "/reach/label" not in got
    g = pd.read_parquet(run_dir / "sample" / "samples_view.parquet").query("demo_id == 2 and sample == 1")
    wrist = forward_kinematics(g[list(JOINT_NAMES)].to_numpy(), BOB)[0][:, POINT_INDEX["wrist_r"]]
    assert_allclose(column(got["/samples/paths"], "LineStrips3D:strips", "demo")[1][0], wrist, atol=1e-6)


def test_two_tables_of_one_kind_are_refused(tmp_path, weights):
    write(tmp_path / "a" / "weights.parquet", weights)
    write(tmp_path / "b" / "weights.parquet", weights)
    with pytest.raises(InputError, match="two weights tables"):
        log_stage_dir(new_recording(), tmp_path)


def blueprint_views(path: Path) -> set[tuple[str, str]]:
    """(view class, origin) of every view in the recording's blueprint, and ("timeline", name) it opens on."""
    reader = RrdReader(path)
    views = set()
    for chunk in reader.stream(store=reader.blueprints()[0]):
        data = chunk.to_record_batch().to_pydict()
        if "ViewBlueprint:class_identifier" in data:
            views.add((data["ViewBlueprint:class_identifier"][-1][0], data["ViewBlueprint:space_origin"][-1][0]))
        if "TimePanelBlueprint:timeline" in data:
            views.add(("timeline", data["TimePanelBlueprint:timeline"][-1][0]))
    return views


def test_blueprint_lays_out_the_views_of_what_was_logged(tmp_path, run_dir):
    views = blueprint_views(save_stage_rrd(run_dir, tmp_path / "run.rrd"))
    assert {
        ("3D", "/world/take\\ 1"),
        ("3D", "/reach"),
        ("3D", "/samples"),
        ("TimeSeries", "/plots/ik_rms_m"),
        ("TimeSeries", "/plots/learning"),
        ("BarChart", "/weights"),
        ("TextDocument", "/reach/label"),
        ("TextDocument", "/summary"),
        ("timeline", "time"),
    } <= views
    assert ("3D", "/evaluation") not in views  # no evaluation output in this run
    learn_only = blueprint_views(save_stage_rrd(run_dir / "learn", tmp_path / "learn.rrd"))
    assert not any(kind == "3D" for kind, _ in learn_only)
    assert ("timeline", "iteration") in learn_only
    assert ("timeline", "reach_0") in blueprint_views(save_stage_rrd(run_dir / "segment", tmp_path / "segment.rrd"))


def test_view_without_save_spawns_a_viewer(tmp_path, run_dir, monkeypatch):
    """The viewer is never started in tests: spawn is replaced by a save, to see what the viewer would get."""
    sink = tmp_path / "spawned.rrd"
    monkeypatch.setattr(rr.RecordingStream, "spawn", lambda self, **kw: self.save(sink))
    assert main(["view", str(run_dir / "learn")]) == 0
    got = read_back(sink)
    assert "/weights" in got and RrdReader(sink).blueprints()


def test_strip_array_cuts_vertices_by_lengths():
    rng = np.random.default_rng(2)
    lengths = rng.integers(0, 5, size=40)
    vertices = rng.normal(size=(int(lengths.sum()), 3))
    strips = log.strip_array(vertices, lengths).to_pylist()
    starts = np.concatenate([[0], np.cumsum(lengths)[:-1]])
    for strip, s0, n in zip(strips, starts, lengths):
        assert_allclose(np.array(strip).reshape(-1, 3), vertices[s0 : s0 + n], atol=1e-6)


def test_empty_stage_outputs_make_a_recording(tmp_path, segment_tables):
    for name, df in segment_tables.items():
        write(tmp_path / "segment" / f"{name}.parquet", df.iloc[:0])
    got = read_back(save_stage_rrd(tmp_path / "segment", tmp_path / "segment.rrd"))
    assert "/summary" in got and "/reach/label" not in got


def test_view_command_saves_and_reports_bad_input(tmp_path, run_dir, capsys):
    out = tmp_path / "view.rrd"
    assert main(["view", str(run_dir / "learn"), "--save", str(out)]) == 0
    assert out.exists() and "/weights" in read_back(out)
    assert main(["view", str(tmp_path / "missing"), "--save", str(out)]) == 2
    assert "no such directory" in capsys.readouterr().err
    (tmp_path / "empty").mkdir()
    assert main(["view", str(tmp_path / "empty"), "--save", str(out)]) == 2


# ------------------------------------------------------------------------------------------- real recordings


@needs_shared()
def test_real_two_person_recordings_through_import_and_ingest(tmp_path):
    """The KTH handover (OptiTrack segment poses) and the two-subject tennis C3D, imported to MCAP and ingested as
    the pipeline does, then logged and read back: a hand pose and a marker frame survive the trip."""
    logs = [
        import_file(SHARED_REAL / "kth_handover_sample", tmp_path / "kth.mcap", take="kth").output,
        import_file(
            SHARED_REAL / "ktk_kinematics_tennis_serve_2players.c3d", tmp_path / "tennis.mcap", take="tennis"
        ).output,
    ]
    tables = ingest(logs, None)
    bodies, markers = tables.bodies.to_pandas(), tables.markers.to_pandas()

    def fn(rec):
        log.log_bodies(rec, tables.bodies)
        log.log_markers(rec, tables.markers)

    got = read_back(record(tmp_path, fn))
    hand = bodies[(bodies["take"] == "kth") & (bodies.subject == "taker") & (bodies.body == "RHand")].sort_values(
        "time_ns"
    )
    translations = column(got["/world/kth/taker/bodies/RHand"], "Transform3D:translation", "time")
    assert len(translations) == len(hand) > 700
    assert_allclose(np.ravel(translations[400]), hand[["x", "y", "z"]].to_numpy()[400], atol=1e-6)
    # the taker's tracked segments are joined up: spine, and each arm from the chest
    chains = column(got["/world/kth/taker/segments"], "LineStrips3D:strips", "time")
    assert len(chains) == len(hand) and [len(c) for c in chains[400]] == [5, 5, 5]
    at = bodies[(bodies["take"] == "kth") & (bodies.subject == "taker")].query("time_ns == @hand.time_ns.iloc[400]")
    assert_allclose(chains[400][2][-1], at[at.body == "RHand"][["x", "y", "z"]].to_numpy()[0], atol=1e-6)
    subjects = sorted(markers[markers["take"] == "tennis"].subject.unique())
    assert len(subjects) == 2
    frame = markers[(markers.subject == subjects[1]) & (markers.frame == 300) & ~markers.occluded].sort_values("marker")
    chunks = got[f"/world/tennis/{subjects[1]}/markers"]
    assert_allclose(column(chunks, "Points3D:positions", "frame")[300], frame[["x", "y", "z"]].to_numpy(), atol=1e-5)
