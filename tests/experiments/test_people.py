"""Leave-one-person-out: who is a person, the refusals, and the summary per person and method."""

import numpy as np
import pandas as pd
import pytest

from pipeline.cli import main
from pipeline.errors import InputError
from pipeline.evaluation import METHODS
from pipeline.experiments.people import leave_one_person_out, person_of_reach, summarise

REACHES = pd.DataFrame(
    {"reach_id": [0, 1, 2, 3], "take": ["a", "a", "b", "b"], "active": ["alice", "bob", "alice", "bob"]}
)


def test_a_person_is_the_active_name_or_the_take_and_name():
    assert person_of_reach(REACHES).to_dict() == {0: "alice", 1: "bob", 2: "alice", 3: "bob"}
    assert person_of_reach(REACHES, "subject").to_dict() == {0: "a/alice", 1: "a/bob", 2: "b/alice", 3: "b/bob"}
    with pytest.raises(InputError, match="--by"):
        person_of_reach(REACHES, "name")


def test_fewer_than_three_people_are_refused_with_their_names():
    with pytest.raises(InputError, match=r"reaches.parquet: .*at least 3 people, found 2 \(alice, bob\).*--by subject"):
        leave_one_person_out(
            pd.DataFrame(),
            pd.DataFrame(),
            REACHES,
            (None, None, None),
            {},
            {},
            sources=("demos.parquet", "contexts.parquet", "reaches.parquet"),
        )


def test_summary_has_the_medians_per_person_and_method_in_method_order():
    rng = np.random.default_rng(0)
    rows = [
        {
            "person": p,
            "demo_id": d,
            "method": m,
            "dtw_m": rng.random(),
            "wrist_error_m": rng.random(),
            "goal_error_m": 0.0,
        }
        for p, ds in (("x", (1, 2, 3)), ("y", (4, 5)))
        for d in ds
        for m in METHODS[::-1]
    ]
    table = pd.DataFrame(rows)
    summary = summarise(table, {"x": {"learn": 1.0, "replan": 2.0}, "y": {"learn": 3.0, "replan": 4.0}})
    assert list(summary["method"]) == list(METHODS) * 2
    assert list(summary["person"]) == ["x"] * len(METHODS) + ["y"] * len(METHODS)
    row = summary[(summary["person"] == "x") & (summary["method"] == "learned")].iloc[0]
    mine = table[(table["person"] == "x") & (table["method"] == "learned")]
    assert row["reaches"] == 3 and row["dtw_m"] == np.median(mine["dtw_m"])
    assert row["wrist_error_m"] == np.median(mine["wrist_error_m"]) and row["learn_s"] == 1.0
    assert (summary.loc[summary["person"] == "y", "replan_s"] == 4.0).all()


def test_the_command_names_a_missing_input(tmp_path, capsys):
    code = main(
        ["experiment", "people", str(tmp_path / "segment"), str(tmp_path / "sample"), "--out", str(tmp_path / "out")]
    )
    assert code == 2
    assert "segment/demos.parquet: not found" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_fit_diagnostics_report_the_fold_in_degrees_per_subject():
    from pipeline.experiments.people import fit_diagnostics
    from pipeline.ioc.trajectory_matching import MatchingResult

    offsets = np.deg2rad(np.arange(18, dtype=float).reshape(2, 9))
    result = MatchingResult(
        weights=np.zeros(34),
        normaliser=np.ones(34),
        identifiable=np.ones(34, bool),
        runs=[],
        chosen="uniform",
        planned_dtw={"uniform": 0.02, "smoothness/joint-jerk": 0.03},
        loss=1.5,
        train_nll=-2.0,
        heldout_nll=None,
        uniform_nll=None,
        noise_std=np.deg2rad(np.full(9, 0.5)),
        subjects=[("t1", "a"), ("t2", "b")],
        offsets=offsets,
        n_train=2,
        n_heldout=0,
        n_values=1800,
    )
    fits = fit_diagnostics(result)
    assert fits["chosen"] == "uniform"
    assert fits["planned_dtw_train_m"] == {"uniform": 0.02, "smoothness/joint-jerk": 0.03}
    np.testing.assert_allclose(fits["noise_std_deg"], 0.5)
    np.testing.assert_allclose(fits["offsets_deg"]["t2/b"], np.arange(9, 18), atol=1e-3)
    assert fits["heldout_nll"] is None and fits["n_train"] == 2
