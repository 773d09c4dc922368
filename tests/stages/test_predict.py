"""The predict stage: every method at every prediction time of every held-out reach, its outputs and refusals."""

import json

import numpy as np
import pandas as pd
import pytest
from mcap.reader import make_reader

from pipeline.cli import main
from pipeline.errors import InputError
from pipeline.features import FEATURE_NAMES, NF
from pipeline.human.body import DEFAULT_BODY
from pipeline.human.joints import JOINT_INDEX, JOINT_NAMES, REST
from pipeline.io.store import read_table, write_table
from pipeline.planning.baselines import min_jerk_joint
from pipeline.prediction.methods import METHODS
from pipeline.segment.context_table import context_row
from pipeline.stages.predict import DEFAULTS, predict

# a 0.06 s state window (3 waypoints): the default 0.2 s quadratic lags these short 0.58 s reaches by ~6e-3 rad
QUICK = {**DEFAULTS, "stomp_iterations": 3, "stomp_rollouts": 6, "polish_iterations": 2, "state_window_s": 0.06}
N, DT_NS = 30, 20_000_000  # 0.58 s reaches


def _segment(path, reaches=(0, 1, 2)):
    demos, contexts = [], []
    partner = REST.copy()
    partner[0], partner[3] = 1.2, np.pi
    for demo_id, reach_id in enumerate(reaches):
        q1 = REST.copy()
        q1[JOINT_INDEX["shoulder_flexion"]] = np.deg2rad(50 + 15 * demo_id)
        q1[JOINT_INDEX["elbow_flexion"]] = np.deg2rad(40)
        frame = pd.DataFrame(min_jerk_joint(REST, q1, N), columns=list(JOINT_NAMES))
        for col, value in (
            ("time_ns", 10**9 * demo_id + np.arange(N) * DT_NS),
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
                "time_ns": 10**9 * demo_id,
                "mirrored": demo_id == 2,
                **context_row(partner, np.empty((0, 3)), [], DEFAULT_BODY, DEFAULT_BODY),
            }
        )
    path.mkdir(parents=True)
    pd.concat(demos, ignore_index=True).to_parquet(path / "demos.parquet")
    pd.DataFrame(contexts).to_parquet(path / "contexts.parquet")
    pd.DataFrame({"reach_id": list(reaches), "take": ["take_a", "take_a", "take_b"][: len(reaches)]}).to_parquet(
        path / "reaches.parquet"
    )


def _learn(path, held=(1, 2)):
    w = np.random.default_rng(0).dirichlet(np.ones(NF))
    weights = pd.DataFrame(
        {"feature": FEATURE_NAMES, "weight": w, "normaliser": np.ones(NF), "weight_original": w,
         "identifiable": np.ones(NF, dtype=bool), "weight_lo": np.full(NF, np.nan), "weight_hi": np.full(NF, np.nan)}
    )  # fmt: skip
    write_table(weights, path / "weights.parquet", contract="weights", params={}, inputs=[])
    (path / "learn_metrics.json").write_text(json.dumps({"heldout_reaches": list(held)}))


@pytest.fixture(scope="module")
def predicted(tmp_path_factory):
    root = tmp_path_factory.mktemp("predict")
    _segment(root / "segment")
    _learn(root / "learn")
    metrics = predict(root / "segment", root / "learn", root / "out", QUICK, progress=False)
    return root, metrics


def test_every_method_predicts_every_held_out_reach_every_tenth_of_a_second(predicted):
    root, metrics = predicted
    table = read_table(root / "out" / "predictions.parquet", contract="predictions").to_pandas()
    assert sorted(table["reach_id"].unique()) == [1, 2]
    assert set(table["method"]) == set(METHODS)
    times = table[(table["method"] == "learned") & (table["reach_id"] == 1)]["time_ns"].to_numpy()
    assert_times = np.diff(times) / 1e9
    np.testing.assert_allclose(assert_times, 0.1, atol=0.02)
    assert np.isfinite(table["dtw_m"]).all() and (table["dtw_m"] >= 0).all()
    # 0.58 s reaches: +1 s is always past the end, +0.25 s only near it
    assert table["wrist_1s_m"].isna().all() and table["wrist_0.25s_m"].notna().any()
    assert metrics["reaches"] == 2 and set(metrics["median_at_observed"]) == {"25%", "50%", "75%"}
    assert (root / "out" / "predict.png").read_bytes()[:4] == b"\x89PNG"


def test_the_paths_start_in_the_observed_state_and_end_at_the_goal(predicted):
    root, _ = predicted
    paths = read_table(root / "out" / "prediction_paths.parquet", contract="prediction_paths").to_pandas()
    demos = pd.read_parquet(root / "segment" / "demos.parquet").set_index(["demo_id", "i"])
    predicted = paths[paths["method"] != "human"]
    for (demo_id, i_obs, method), g in predicted.groupby(["demo_id", "i_observed", "method"]):
        q = g.sort_values("i")[list(JOINT_NAMES)].to_numpy()
        assert g["i"].min() == i_obs and g["i"].max() == N - 1
        if method != "constant_velocity":  # the one method that is not told the goal
            np.testing.assert_allclose(q[-1], demos.loc[(demo_id, N - 1), list(JOINT_NAMES)].to_numpy(), atol=1e-9)
        # the state at i is estimated from the prefix only: within a mm-scale of the observed waypoint
        np.testing.assert_allclose(q[0], demos.loc[(demo_id, i_obs), list(JOINT_NAMES)].to_numpy(), atol=1e-3)


def test_the_mcap_holds_the_predicted_wrist_paths_on_foxglove_schemas(predicted):
    root, metrics = predicted
    with open(root / "out" / "predictions.mcap", "rb") as f:
        messages = list(make_reader(f).iter_messages())
    schemas = {ch.topic: s.name for s, ch, _ in messages}
    assert schemas["/take_a/prediction/wrist"] == schemas["/take_b/prediction/wrist"] == "foxglove.SceneUpdate"
    assert schemas["/take_b/prediction/learned/wrist"] == "foxglove.PosesInFrame"
    topics = ("/take_a/prediction/wrist", "/take_b/prediction/wrist")
    assert sum(ch.topic in topics for _, ch, _ in messages) == metrics["predictions"]
    scenes = [(m.log_time, json.loads(m.data)) for _, ch, m in messages if ch.topic == "/take_b/prediction/wrist"]
    assert [t for t, _ in scenes] == sorted(t for t, _ in scenes)
    paths = read_table(root / "out" / "prediction_paths.parquet").to_pandas()
    t, scene = scenes[-1]
    assert {e["metadata"][0]["value"] for e in scene["entities"]} == set(METHODS)
    entity = next(e for e in scene["entities"] if e["metadata"][0]["value"] == "learned")
    demo_id, i_obs = (int(x) for x in entity["id"].split("/")[1:])
    assert demo_id == 2  # the mirrored reach, last in time
    from pipeline.human.kinematics import POINT_INDEX, forward_kinematics

    g = paths[(paths["demo_id"] == demo_id) & (paths["i_observed"] == i_obs) & (paths["method"] == "learned")]
    wrist = forward_kinematics(g.sort_values("i")[list(JOINT_NAMES)].to_numpy(), DEFAULT_BODY)[0][
        :, POINT_INDEX["wrist_r"]
    ]
    points = np.array([[p["x"], p["y"], p["z"]] for p in entity["lines"][0]["points"]])
    np.testing.assert_allclose(points, wrist * [1.0, -1.0, 1.0])  # mirrored back to the world


def test_unknown_methods_and_missing_inputs_are_refused(tmp_path):
    _segment(tmp_path / "segment")
    _learn(tmp_path / "learn")
    with pytest.raises(InputError, match="predict.methods: expected a comma-separated list"):
        predict(tmp_path / "segment", tmp_path / "learn", tmp_path / "out", {**QUICK, "methods": "learned,kalman"})
    assert main(["predict", str(tmp_path / "segment"), str(tmp_path / "nowhere"), "-o", str(tmp_path / "out")]) == 2
    assert not (tmp_path / "out" / "predictions.parquet").exists()


def test_nan_weights_and_held_out_reaches_that_are_not_ids_are_refused(tmp_path):
    """NaN weights were a traceback in the planner, a string of held-out reaches a TypeError traceback."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    _segment(tmp_path / "segment")
    _learn(tmp_path / "learn")
    metrics = tmp_path / "learn" / "learn_metrics.json"
    good = metrics.read_text()
    metrics.write_text(json.dumps({"heldout_reaches": "abc"}))
    with pytest.raises(InputError, match=r"learn_metrics\.json: heldout_reaches: expected a list of reach ids"):
        predict(tmp_path / "segment", tmp_path / "learn", tmp_path / "out", QUICK)
    metrics.write_text(good)
    path = tmp_path / "learn" / "weights.parquet"
    table = pq.read_table(path)
    nan_first = pa.array([np.nan, *table["weight"].to_pylist()[1:]])
    pq.write_table(table.set_column(1, "weight", nan_first).replace_schema_metadata(table.schema.metadata), path)
    with pytest.raises(InputError, match=rf"weights\.parquet: feature {FEATURE_NAMES[0]}: weight nan"):
        predict(tmp_path / "segment", tmp_path / "learn", tmp_path / "out", QUICK)
    assert not (tmp_path / "out").exists()
