"""``parallel.partitioned``: retarget's, segment's and evaluate's tables as datasets by take, read by the next
stage, the report and the viewer as they read the single files, and holding the same rows."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from pipeline.cli import main
from pipeline.evaluation.run_summary import method_medians
from pipeline.features import FEATURE_NAMES, NF
from pipeline.io import store
from pipeline.planning import StompSettings
from pipeline.stages import evaluate as evaluate_stage
from pipeline.stages import retarget as retarget_stage
from pipeline.synth.markers import model_point_markers
from pipeline.synth.session import SessionSettings, generate_session
from pipeline.viz.stage_outputs import find_tables, save_stage_rrd

FAST = SessionSettings(n_reaches=3, stomp=StompSettings(n_iterations=25), polish_iterations=30)
QUICK = {**evaluate_stage.DEFAULTS, "stomp_iterations": 5, "stomp_rollouts": 8, "polish_iterations": 5}


def _same_rows(a, b) -> None:
    pd.testing.assert_frame_equal(store.read_table(a).to_pandas(), store.read_table(b).to_pandas())


@pytest.fixture(scope="module")
def retargeted(tmp_path_factory):
    """Two takes' joints, subjects and bodies, as retarget publishes them: one file each, and by take."""
    sessions = [generate_session(seed, FAST, model_point_markers(), take=f"take_{seed}") for seed in (0, 1)]
    joints = pd.concat([s.joints_table() for s in sessions], ignore_index=True)
    subjects = pd.concat([s.subjects_table() for s in sessions], ignore_index=True)
    bodies = pd.concat([s.bodies_table() for s in sessions], ignore_index=True)
    root = tmp_path_factory.mktemp("partitioned")
    with pytest.MonkeyPatch.context() as patch:
        # the synthetic tables are the ground truth, not retarget's (no IK residual, no calibration columns)
        patch.setattr(store, "contract_check", lambda table, contract, where: None)
        for name, partitioned in (("file", False), ("part", True)):
            retarget_stage.write_outputs(subjects, joints, root / name, params={}, inputs=[], partitioned=partitioned)
            store.write_table(bodies, root / name / "bodies.parquet", contract="bodies", params={}, inputs=[])
    return root


def test_retarget_publishes_joints_and_subjects_by_take(retargeted):
    for name in ("joints", "subjects"):
        path = retargeted / "part" / f"{name}.parquet"
        assert store.dataset_partitions(path) == ["take_0", "take_1"]
        _same_rows(path, retargeted / "file" / f"{name}.parquet")


@pytest.fixture(scope="module")
def segmented(retargeted):
    params = retargeted / "params.yaml"
    params.write_text("parallel:\n  partitioned: true\nsegment: {}\n")
    assert main(["segment", str(retargeted / "file"), "-o", str(retargeted / "seg_file")]) == 0
    # the shared setting, read from the parallel section, on inputs that are datasets themselves
    assert main(["segment", str(retargeted / "part"), "-o", str(retargeted / "seg_part"), "--params", str(params)]) == 0
    return retargeted


def test_segment_reads_datasets_and_writes_its_three_tables_by_take(segmented):
    for name in ("reaches", "demos", "contexts"):
        path = segmented / "seg_part" / f"{name}.parquet"
        assert store.dataset_partitions(path) == ["take_0", "take_1"], name
        _same_rows(path, segmented / "seg_file" / f"{name}.parquet")
    reaches = store.read_table(segmented / "seg_part" / "reaches.parquet", partitions=["take_1"]).to_pandas()
    demos = store.read_table(segmented / "seg_part" / "demos.parquet", partitions=["take_1"]).to_pandas()
    assert set(demos["reach_id"]) == set(reaches["reach_id"])  # each demo in its reach's take
    # a stage's own section overrides the shared one: one file again
    params = segmented / "params.yaml"
    out = segmented / "seg_again"
    assert (
        main(
            ["segment", str(segmented / "part"), "-o", str(out), "--params", str(params), "--set", "partitioned=false"]
        )
        == 0
    )
    assert (out / "demos.parquet").is_file()


def test_the_viewer_shows_a_dataset_as_one_table(segmented, tmp_path):
    found, unknown, _ = find_tables(segmented / "seg_part")
    assert {k: p.name for k, p in found.items()} == {
        "reaches": "reaches.parquet",
        "demos": "demos.parquet",
        "contexts": "contexts.parquet",
    }
    assert unknown == []
    for folder in ("seg_part", "part"):
        rrd = save_stage_rrd(segmented / folder, tmp_path / f"{folder}.rrd", context=[segmented / "part"])
        assert rrd.stat().st_size > 10_000


def _learn(path, held) -> None:
    w = np.random.default_rng(0).dirichlet(np.ones(NF))
    weights = pd.DataFrame(
        {
            "feature": FEATURE_NAMES,
            "weight": w,
            "normaliser": np.ones(NF),
            "weight_original": w,
            "identifiable": np.ones(NF, dtype=bool),
            "weight_lo": np.full(NF, np.nan),
            "weight_hi": np.full(NF, np.nan),
        }
    )
    store.write_table(weights, path / "weights.parquet", contract="weights", params={}, inputs=[])
    (path / "learn_metrics.json").write_text(json.dumps({"heldout_reaches": held}))


@pytest.mark.slow
def test_evaluate_writes_its_tables_by_the_take_of_each_reach_and_the_report_reads_them(segmented):
    reaches = store.read_table(segmented / "seg_file" / "reaches.parquet").to_pandas()
    held = [int(reaches.loc[reaches["take"] == t, "reach_id"].iloc[0]) for t in ("take_0", "take_1")]
    (segmented / "learn").mkdir()
    _learn(segmented / "learn", held)
    for name, partitioned in (("file", False), ("part", True)):
        params = {**QUICK, "partitioned": partitioned, "workers": 1}
        run = segmented / f"run_{name}"
        evaluate_stage.evaluate(segmented / f"seg_{name}", segmented / "learn", run / "evaluate", params, False)
    for table in ("evaluation", "evaluation_paths"):
        path = segmented / "run_part" / "evaluate" / f"{table}.parquet"
        assert store.dataset_partitions(path) == ["take_0", "take_1"], table
        _same_rows(path, segmented / "run_file" / "evaluate" / f"{table}.parquet")
    assert method_medians(segmented / "run_part") == method_medians(segmented / "run_file")
