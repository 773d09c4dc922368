"""The goal-inference experiment: its candidates, temperature, summary and refusals (the inference itself is
tested in tests/prediction/test_goal.py)."""

import numpy as np
import pandas as pd
import pytest
from numpy.testing import assert_allclose

from pipeline.cli import main
from pipeline.errors import InputError
from pipeline.experiments.goals import (
    end_candidates,
    object_candidates,
    reach_task,
    summarise_goals,
    temperature_fit,
)


def test_the_task_is_the_letter_after_the_person_in_a_ue_adl_take():
    assert reach_task("ADL001FR1") == "F"
    assert reach_task("ADL003AL5") == "A"
    assert reach_task("session_a") is None


def test_training_ends_are_the_start_plus_each_task_s_mean_displacement_on_the_same_side():
    training = pd.DataFrame(
        {
            "task": ["F", "F", "A", "A", "F"],
            "mirrored": [False, False, False, False, True],
            "dx": [0.0, 0.2, -0.3, -0.1, 9.0],
            "dy": [0.3, 0.1, 0.2, 0.2, 9.0],
            "dz": [0.0, 0.0, 0.0, 0.0, 9.0],
        }
    )
    cand = end_candidates(np.array([1.0, 1.0, 1.0]), "F", False, training)
    assert cand.names == ["A", "F"]
    assert cand.truth == 1
    assert_allclose(cand.targets, [[0.8, 1.2, 1.0], [1.1, 1.2, 1.0]])
    with pytest.raises(InputError, match="every task on the reach's side, have F"):
        end_candidates(np.zeros(3), "F", True, training)


def test_object_candidates_name_the_true_object_or_refuse():
    cand = object_candidates((["a", "b"], np.eye(2, 3)), "b", "reaches.parquet: reach 3")
    assert cand.truth == 1
    with pytest.raises(InputError, match=r"reaches.parquet: reach 3: object 'c' is not among .*a, b"):
        object_candidates((["a", "b"], np.eye(2, 3)), "c", "reaches.parquet: reach 3")


def test_the_temperature_is_small_when_the_regrets_separate_and_large_when_they_mislead():
    rng = np.random.default_rng(0)
    clean = [np.array([0.0, 5.0, 5.0]) + rng.normal(scale=0.1, size=3) for _ in range(20)]
    noisy = [np.array([0.0, 1.0, 1.0]) + rng.normal(scale=5.0, size=3) for _ in range(20)]
    t_clean, t_noisy = temperature_fit(clean, [0] * 20), temperature_fit(noisy, [0] * 20)
    assert t_clean < 1.0 < t_noisy
    assert temperature_fit([], []) == 1.0


def test_the_temperature_scales_with_the_regrets_units():
    # a learned normaliser sets the cost's units: the same inferences in units 1000 times smaller fit T 1000 times
    # larger, and the posterior, a function of regret / T, stays the same
    rng = np.random.default_rng(1)
    regrets = [np.array([0.0, 1.0, 1.5]) + rng.normal(scale=0.5, size=3) for _ in range(30)]
    truths = [0] * 30
    t = temperature_fit(regrets, truths)
    assert 0.05 < t < 20.0  # inside the grid, not at an edge
    assert_allclose(temperature_fit([1000.0 * r for r in regrets], truths), 1000.0 * t, rtol=1e-9)


def _rows(reach, fraction, truth, posterior, direction, velocity, role="heldout"):
    return [
        {
            "reach_id": reach,
            "fraction": fraction,
            "role": role,
            "true_goal": g == truth,
            "posterior": p,
            "direction_cosine": d,
            "velocity_cosine": v,
            "infer_s": 1.0,
        }
        for g, (p, d, v) in enumerate(zip(posterior, direction, velocity))
    ]


def test_the_summary_counts_a_reach_right_when_the_method_s_argmax_is_its_goal():
    table = pd.DataFrame(
        _rows(0, 0.5, 0, [0.9, 0.1], [0.1, 0.9], [0.8, 0.2])
        + _rows(1, 0.5, 1, [0.3, 0.7], [0.2, 0.9], [0.9, 0.1])
        + _rows(2, 0.5, 2, [0.2, 0.5, 0.3], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0])
    )
    summary = summarise_goals(table).set_index("method")
    assert summary.loc["learned_cost", "accuracy"] == pytest.approx(2 / 3)
    assert summary.loc["direction", "accuracy"] == pytest.approx(2 / 3)
    assert summary.loc["velocity", "accuracy"] == pytest.approx(1 / 3)
    assert summary.loc["learned_cost", "chance"] == pytest.approx((0.5 + 0.5 + 1 / 3) / 3)
    assert summary.loc["learned_cost", "mean_log_p_true"] == pytest.approx(np.log([0.9, 0.7, 0.3]).mean())


def test_a_training_reach_that_calibrates_two_folds_counts_once_in_each():
    table = pd.DataFrame(
        [r | {"fold": "p"} for r in _rows(7, 0.5, 0, [0.9, 0.1], [1, 0], [1, 0], role="train")]
        + [r | {"fold": "q"} for r in _rows(7, 0.5, 0, [0.2, 0.8], [1, 0], [1, 0], role="train")]
    )
    summary = summarise_goals(table).set_index("method")
    assert summary.loc["learned_cost", "reaches"] == 2
    assert summary.loc["learned_cost", "chance"] == pytest.approx(0.5)
    assert summary.loc["learned_cost", "accuracy"] == pytest.approx(0.5)


@pytest.mark.parametrize(
    "extra, message",
    [
        ([], "give LEARN_DIR or --by-person"),
        (["LEARN", "--by-person", "SAMPLE"], "give LEARN_DIR or --by-person"),
        (["LEARN", "--fractions", "0.5,1.5"], "--fractions: every fraction must lie in"),
        (["LEARN", "--fractions", "half"], "--fractions: expected comma-separated numbers"),
        (["LEARN"], "demos.parquet: not found"),
        (["LEARN", "--anchor-s", "-0.1"], "--anchor-s must be ≥ 0"),
        (["LEARN", "--start-s", "-0.1"], "--start-s must be ≥ 0"),
        (["LEARN", "--start-s", "0.1", "--anchor-s", "0.1"], "cannot both be given"),
        (["LEARN", "--free-start", "--start-s", "0.1"], "--free-start cannot be given with"),
        (["LEARN", "--explore", "-1"], "--explore must be ≥ 0"),
    ],
)
def test_bad_arguments_exit_2_with_a_one_line_error(tmp_path, capsys, extra, message):
    extra = [str(tmp_path / e) if e in ("LEARN", "SAMPLE") else e for e in extra]
    code = main(["experiment", "goals", str(tmp_path / "segment"), *extra, "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2
    assert message in err
    assert "Traceback" not in err
