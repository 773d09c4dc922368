"""The learn stage: its choice among matching's minima and its refusals."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pipeline.errors import InputError
from pipeline.ioc.matching import MatchingRun
from pipeline.ioc.trajectory_matching import compared_minima
from pipeline.stages.learn import DEFAULTS, learn, summary


def _run(name: str, loss: float, weights) -> MatchingRun:
    w = np.asarray(weights, dtype=float)
    return MatchingRun(
        start=name, weights=w / w.sum(), loss=loss, history=np.array([loss]), grad_norm=0.0, converged=True
    )


def test_compared_minima_keep_one_run_per_minimum_within_the_tolerance():
    runs = [
        _run("far", 110.0, [1, 0, 0]),
        _run("a", 100.5, [0.5, 0.5, 0.0]),
        _run("a-again", 100.6, [0.5, 0.5, 1e-4]),
        _run("b", 100.0, [0.0, 0.1, 0.9]),
    ]
    assert [r.start for r in compared_minima(runs, 0.02)] == ["b", "a"]
    assert [r.start for r in compared_minima(runs, 0.2)] == ["b", "a", "far"]
    assert [r.start for r in compared_minima(runs, 0.0)] == ["b"]


@settings(max_examples=50, deadline=None)
@given(
    st.lists(
        st.tuples(st.floats(1.0, 1e4), st.lists(st.floats(0.01, 1.0), min_size=3, max_size=3)), min_size=1, max_size=8
    ),
    st.floats(0.0, 0.5),
)
def test_compared_minima_always_keep_the_lowest_and_never_one_beyond_the_tolerance(rows, tolerance):
    runs = [_run(str(k), loss, w) for k, (loss, w) in enumerate(rows)]
    kept = compared_minima(runs, tolerance)
    lowest = min(loss for loss, _ in rows)
    assert kept[0].loss == lowest
    assert all(r.loss <= lowest * (1 + tolerance) for r in kept)
    assert [r.loss for r in kept] == sorted(r.loss for r in kept)


def test_learn_refuses_an_unknown_method_and_matching_without_the_segment_output(tmp_path):
    features = tmp_path / "sample" / "features.parquet"
    with pytest.raises(InputError, match="learn.method.*'gradient'"):
        learn(features, tmp_path / "out", {**DEFAULTS, "method": "gradient"})
    with pytest.raises(InputError, match="--segment"):
        learn(features, tmp_path / "out", DEFAULTS)
    with pytest.raises(InputError, match="features.parquet: not found"):
        learn(features, tmp_path / "out", DEFAULTS, segment_dir=tmp_path / "segment")
    for key, value in (
        ("trim", 3),
        ("trim", [2, -1]),
        ("kink_step", 0.0),
        ("noise_floor_deg", -1),
        ("select_tolerance", -0.1),
        ("workers", 0),
    ):
        with pytest.raises(InputError, match=f"learn.{key}"):
            learn(features, tmp_path / "out", {**DEFAULTS, key: value}, segment_dir=tmp_path / "segment")
    features.parent.mkdir()
    features.touch()
    with pytest.raises(InputError, match=r"segment/demos.parquet: not found \(run `mocap-ioc segment`"):
        learn(features, tmp_path / "out", DEFAULTS, segment_dir=tmp_path / "segment")
    assert not (tmp_path / "out").exists()


def test_the_summary_line_says_n_a_when_nothing_was_held_out():
    metrics = {
        "method": "matching",
        "demos_train": 10,
        "iterations": 3,
        "loss": 1.25,
        "heldout_nll": None,
        "uniform_nll": None,
    }
    line = summary(metrics, {"smoothness/joint-jerk": 0.7, "effort/potential": 0.3})
    assert "held-out NLL n/a (uniform n/a)" in line
    assert line.endswith("top weights: smoothness/joint-jerk 0.700, effort/potential 0.300")
    assert "held-out NLL 0.5 (uniform 2)" in summary({**metrics, "heldout_nll": 0.5, "uniform_nll": 2.0}, {})


@pytest.mark.parametrize(("key", "value"), [("select_race_z", -1.0), ("select_min_reaches", 1), ("select_race_z", "x")])
def test_a_race_parameter_out_of_range_is_refused_by_name(key, value):
    from pipeline.io import params_spec

    with pytest.raises(InputError, match=f"learn.{key}"):
        params_spec.check_value("learn", key, value)


def _features(path, phi, reach, takes, ids=None, partitioned=False):
    """A features table of Φ (D, K+1, F) for demos ``ids`` (default 0..D-1), as the sample stage lays it out."""
    import pyarrow as pa

    from pipeline.io import store
    from pipeline.stages.sample import _features_batch

    ids = np.arange(len(phi)) if ids is None else np.asarray(ids)
    table = pa.Table.from_batches([_features_batch(ids, reach, np.asarray(takes), phi)])
    write = store.write_dataset if partitioned else store.write_table
    return write(table, path, contract="features", params={}, inputs=[])


@pytest.mark.parametrize("partitioned", [False, True])
@pytest.mark.parametrize("ids", [None, [4, 5, 0, 1, 2, 3]])
def test_the_training_moments_read_take_by_take_are_the_whole_tables_to_the_bit(tmp_path, partitioned, ids):
    from pipeline.features import FEATURE_NAMES
    from pipeline.ioc import difference_moments
    from pipeline.stages.learn import training_moments

    rng = np.random.default_rng(3)
    phi = rng.standard_normal((6, 5, len(FEATURE_NAMES))) * rng.uniform(1e-3, 1e3, len(FEATURE_NAMES))
    reach, takes = np.array([0, 0, 1, 2, 2, 3]), ["a", "a", "a", "b", "b", "c"]
    # ids [4, 5, 0, ...]: take a's demos come after take b's and c's, so the takes are read whole instead
    path = _features(tmp_path / "features.parquet", phi, reach, takes, ids, partitioned)
    held = np.array([1])
    got = training_moments(path, held)
    order = np.argsort(np.arange(6) if ids is None else ids, kind="stable")  # the whole table's demo order
    train = order[~np.isin(reach[order], held)]
    want = difference_moments(phi[train])
    assert (got.differences, got.values) == (want.differences, want.values)
    np.testing.assert_array_equal(got.difference_squares, want.difference_squares)
    np.testing.assert_array_equal(got.value_squares, want.value_squares)


def test_training_moments_refuse_takes_of_unequal_samples_and_no_training_demo(tmp_path):
    from pipeline.features import FEATURE_NAMES
    from pipeline.stages.learn import training_moments

    f = len(FEATURE_NAMES)
    a = _features(tmp_path / "a.parquet", np.ones((2, 4, f)), np.array([0, 1]), ["a", "a"])
    with pytest.raises(InputError, match="no demonstration left"):
        training_moments(a, np.array([0, 1]))
    b = _features(tmp_path / "b" / "features.parquet", np.ones((2, 4, f)), np.array([0, 1]), ["a", "b"], None, True)
    short = _features(tmp_path / "s" / "features.parquet", np.ones((1, 3, f)), np.array([1]), ["b"], [1], True)
    (b / "take=b" / "part.parquet").write_bytes((short / "take=b" / "part.parquet").read_bytes())
    with pytest.raises(InputError, match="demo 1 has 3 samples, demo 0 4"):
        training_moments(b, np.array([], dtype=np.int64))


@pytest.mark.parametrize("partitioned", [False, True])
@pytest.mark.parametrize("ids", [None, [9, 10, 11, 0, 1, 2, 3, 4, 5, 6, 7, 8]])
@pytest.mark.parametrize("holdout", [0.0, 0.4])
def test_pi_irl_on_differences_read_take_by_take_learns_what_the_whole_table_in_memory_does(
    tmp_path, partitioned, ids, holdout
):
    """Today's ΔΦ on disk, memory-mapped, against the stage's former path: Φ of the whole table, split in memory."""
    from pipeline.features import FEATURE_NAMES
    from pipeline.io.store import read_table
    from pipeline.ioc import negative_log_likelihood, pi_irl
    from pipeline.ioc.sampling import features_array
    from pipeline.stages.learn import split_reaches

    rng = np.random.default_rng(5)
    scale = rng.uniform(1e-3, 1e3, len(FEATURE_NAMES))
    phi = rng.standard_normal((12, 21, len(FEATURE_NAMES))) * scale
    phi[:, 1:] += np.abs(rng.standard_normal((12, 20, len(FEATURE_NAMES)))) * scale  # samples cost more
    reach = np.repeat(np.arange(6), 2)
    takes = ["a"] * 4 + ["b"] * 6 + ["c"] * 2
    path = _features(tmp_path / "features.parquet", phi, reach, takes, ids, partitioned)
    params = {**DEFAULTS, "method": "pi_irl", "holdout": holdout, "seed": 2}
    metrics = learn(path, tmp_path / "out", params)

    _, reach_w, phi_w = features_array(read_table(path, contract="features").to_pandas(), str(path))
    test = np.isin(reach_w, split_reaches(reach_w, holdout, 2))
    want = pi_irl(phi_w[~test], lam=float(params["lam"]), max_iter=int(params["max_iter"]))
    w_fit = want.temperature * want.weights_original
    got = read_table(tmp_path / "out" / "weights.parquet").to_pandas()
    np.testing.assert_array_equal(got["weight"], want.weights)
    np.testing.assert_array_equal(got["normaliser"], want.normaliser)
    np.testing.assert_array_equal(got["identifiable"], want.identifiable)
    np.testing.assert_array_equal(read_table(tmp_path / "out" / "learn_curve.parquet")["loss"], want.loss_history)
    assert (metrics["loss"], metrics["iterations"], metrics["temperature"]) == (
        want.loss,
        want.n_iterations,
        want.temperature,
    )
    assert (metrics["demos_train"], metrics["demos_heldout"]) == ((~test).sum(), test.sum())
    assert metrics["train_nll"] == negative_log_likelihood(w_fit, phi_w[~test, 1:] - phi_w[~test, :1])
    if holdout:
        assert metrics["heldout_nll"] == negative_log_likelihood(w_fit, phi_w[test, 1:] - phi_w[test, :1])
    else:
        assert metrics["heldout_nll"] is None
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == [
        "learn_curve.csv",
        "learn_curve.parquet",
        "learn_metrics.json",
        "weights.parquet",
    ]  # the scratch files of ΔΦ are gone


def test_pi_irl_refuses_a_split_with_no_training_demonstration_and_leaves_no_output(tmp_path):
    from pipeline.features import FEATURE_NAMES

    # one reach: a held-out fraction that rounds to one reach holds out every demonstration
    path = _features(tmp_path / "features.parquet", np.ones((2, 4, len(FEATURE_NAMES))), np.array([0, 0]), ["a", "a"])
    with pytest.raises(InputError, match="features.parquet: no demonstration left to learn from"):
        learn(path, tmp_path / "out", {**DEFAULTS, "method": "pi_irl", "holdout": 0.6}, None)
    assert not (tmp_path / "out").exists()
    # every sample is its demonstration: no feature to weigh (L-BFGS-B, all bounds fixed, had raised AttributeError)
    with pytest.raises(InputError, match="features.parquet: delta_phi: no feature changes across the samples"):
        learn(path, tmp_path / "out", {**DEFAULTS, "method": "pi_irl", "holdout": 0.0}, None)
    assert not (tmp_path / "out").exists()
