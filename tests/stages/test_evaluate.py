"""The evaluate stage: every method on every held-out reach, with finite errors, its figure, its refusals."""

import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pyarrow as pa
import pytest

from pipeline.evaluation import METHODS
from pipeline.features import FEATURE_NAMES, NF
from pipeline.human.body import DEFAULT_BODY
from pipeline.human.joints import JOINT_INDEX, JOINT_NAMES, REST
from pipeline.io.store import read_table, write_table
from pipeline.planning.baselines import min_jerk_joint
from pipeline.planning.reach import PLANNER_DEFAULTS
from pipeline.segment.context_table import context_row
from pipeline.stages.evaluate import DEFAULTS, evaluate

QUICK = {**DEFAULTS, "stomp_iterations": 5, "stomp_rollouts": 8, "polish_iterations": 5}
N = 16


def _segment(path, reaches=(0, 1, 2)):
    demos, contexts = [], []
    partner = REST.copy()
    partner[0], partner[3] = 1.2, np.pi
    for demo_id, reach_id in enumerate(reaches):
        q1 = REST.copy()
        q1[JOINT_INDEX["shoulder_flexion"]] = np.deg2rad(50 + 15 * demo_id)
        q1[JOINT_INDEX["elbow_flexion"]] = np.deg2rad(40)
        q = min_jerk_joint(REST, q1, N)
        frame = pd.DataFrame(q, columns=list(JOINT_NAMES))
        for col, value in (
            ("time_ns", np.arange(N) * 50_000_000),
            ("i", np.arange(N)),
            ("cut", 0),
            ("reach_id", reach_id),
            ("demo_id", demo_id),
        ):
            frame.insert(0, col, value)
        demos.append(frame)
        contexts.append(
            {
                "demo_id": demo_id,
                "reach_id": reach_id,
                "time_ns": 0,
                "mirrored": False,
                **context_row(partner, np.empty((0, 3)), [], DEFAULT_BODY, DEFAULT_BODY),
            }
        )
    path.mkdir(parents=True)
    pd.concat(demos, ignore_index=True).to_parquet(path / "demos.parquet")
    pd.DataFrame(contexts).to_parquet(path / "contexts.parquet")


def _learn(path, held=(1, 2)):
    w = np.random.default_rng(0).dirichlet(np.ones(NF))
    write_table(
        pd.DataFrame(
            {
                "feature": FEATURE_NAMES,
                "weight": w,
                "normaliser": np.ones(NF),
                "weight_original": w,
                "identifiable": np.ones(NF, dtype=bool),
                "weight_lo": np.full(NF, np.nan),  # no bootstrap
                "weight_hi": np.full(NF, np.nan),
            }
        ),
        path / "weights.parquet",
        contract="weights",
        params={},
        inputs=[],
    )
    (path / "learn_metrics.json").write_text(json.dumps({"heldout_reaches": list(held)}))


def test_every_method_appears_on_every_held_out_reach_with_finite_errors(tmp_path):
    _segment(tmp_path / "segment")
    _learn(tmp_path / "learn")
    # rest to rest: the demonstrations below are the classic rest-to-rest minimum-jerk reaches
    params = {**QUICK, "boundary": "ends"}
    metrics = evaluate(tmp_path / "segment", tmp_path / "learn", tmp_path / "out", params, progress=False)
    table = read_table(tmp_path / "out" / "evaluation.parquet", contract="evaluation").to_pandas()
    assert sorted(table["demo_id"].unique()) == [1, 2]  # the held-out reaches only
    assert table.groupby("demo_id")["method"].apply(list).map(lambda m: m == list(METHODS)).all()
    assert np.isfinite(table[["dtw_m", "wrist_error_m", "goal_error_m"]].to_numpy()).all()
    assert list(metrics["median"]) == list(METHODS)
    assert metrics["demos"] == 2 and metrics["min_jerk_hand_ik_residual_m"] < 1e-3
    # the demonstrations are joint-space minimum-jerk reaches: that baseline reproduces them exactly
    assert metrics["median"]["min_jerk_joint"]["dtw_m"] < 1e-9 < metrics["median"]["straight"]["dtw_m"]
    paths = read_table(tmp_path / "out" / "evaluation_paths.parquet").to_pandas()
    assert set(paths["method"]) == {"human", *METHODS}
    png = (tmp_path / "out" / "evaluate.png").read_bytes()
    assert png.startswith(b"\x89PNG") and len(png) > 20_000
    plot = pd.read_csv(tmp_path / "out" / "evaluate_plot.csv")
    assert list(plot["method"]) == list(METHODS)
    assert not [p.name for p in (tmp_path / "out").iterdir() if p.name.startswith(".")]  # no staging left


def test_a_learn_output_without_held_out_reaches_is_refused_and_nothing_is_written(tmp_path):
    from pipeline.errors import InputError

    _segment(tmp_path / "segment")
    _learn(tmp_path / "learn", held=())
    with pytest.raises(InputError, match="learn_metrics.json: no held-out reaches"):
        evaluate(tmp_path / "segment", tmp_path / "learn", tmp_path / "out", QUICK, progress=False)
    assert not (tmp_path / "out").exists()


def test_defaults_are_the_planners_and_the_help_does_not_import_the_science():
    assert {k: DEFAULTS[k] for k in PLANNER_DEFAULTS} == PLANNER_DEFAULTS
    code = (
        "import sys, pipeline.stages.evaluate; "
        "print(sorted(m for m in ('numpy', 'pandas', 'matplotlib', 'pipeline.planning.reach', 'pipeline.planning.stomp') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def _edit_weights(path, edit):
    import pyarrow.parquet as pq

    table = pq.read_table(path / "weights.parquet")
    pq.write_table(edit(table).replace_schema_metadata(table.schema.metadata), path / "weights.parquet")


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (
            lambda t: t.set_column(1, "weight", pa.array([np.nan, *t["weight"].to_pylist()[1:]])),
            rf"weights\.parquet: feature {FEATURE_NAMES[0]}: weight nan, expected a finite number ≥ 0",
        ),
        (lambda t: t.slice(0, 0), rf"weights\.parquet: missing feature\(s\) {FEATURE_NAMES[0]}"),
        (lambda t: t.slice(1), rf"weights\.parquet: missing feature\(s\) {FEATURE_NAMES[0]}$"),
    ],
)
def test_weights_that_are_nan_or_lack_features_are_refused_naming_the_feature(tmp_path, edit, match):
    """NaN was a ValueError traceback in the planner, a table without rows a KeyError traceback."""
    from pipeline.errors import InputError

    _segment(tmp_path / "segment")
    _learn(tmp_path / "learn")
    _edit_weights(tmp_path / "learn", edit)
    with pytest.raises(InputError, match=match):
        evaluate(tmp_path / "segment", tmp_path / "learn", tmp_path / "out", QUICK, progress=False)
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("held", ["abc", [1.5], [True], {"a": 1}])
def test_held_out_reaches_that_are_not_a_list_of_ids_are_refused(tmp_path, held):
    """A string was a TypeError traceback from pandas."""
    from pipeline.errors import InputError

    _segment(tmp_path / "segment")
    _learn(tmp_path / "learn")
    (tmp_path / "learn" / "learn_metrics.json").write_text(json.dumps({"heldout_reaches": held}))
    with pytest.raises(InputError, match=r"learn_metrics\.json: heldout_reaches: expected a list of reach ids"):
        evaluate(tmp_path / "segment", tmp_path / "learn", tmp_path / "out", QUICK, progress=False)
