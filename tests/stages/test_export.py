"""The export stage: a learn output becomes a cost.yaml whose Cost reproduces the learned cost of the demos."""

import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from pipeline import Cost
from pipeline.cli import main
from pipeline.features import FEATURE_NAMES
from pipeline.human.body import DEFAULT_BODY, Body
from pipeline.human.joints import JOINT_INDEX, JOINT_NAMES, REST
from pipeline.io.store import load_contract, read_table, write_table
from pipeline.planning.baselines import min_jerk_joint
from pipeline.segment.context_table import context_row, contexts_by_demo
from pipeline.segment.tables import demo_arrays
from pipeline.stages import learn as learn_stage
from pipeline.stages import sample as sample_stage

N = 16


def _segment(path):
    demos, contexts = [], []
    partner = REST.copy()
    partner[0], partner[3] = 1.0, np.pi
    for demo_id in range(4):
        q1 = REST.copy()
        q1[JOINT_INDEX["shoulder_flexion"]] = np.deg2rad(40 + 12 * demo_id)
        q1[JOINT_INDEX["elbow_flexion"]] = np.deg2rad(30 + 5 * demo_id)
        frame = pd.DataFrame(min_jerk_joint(REST, q1, N), columns=list(JOINT_NAMES))
        for col, value in (
            ("time_ns", np.arange(N) * (40_000_000 + 5_000_000 * demo_id)),
            ("i", np.arange(N)),
            ("cut", 0),
            ("reach_id", demo_id),
            ("demo_id", demo_id),
        ):
            frame.insert(0, col, value)
        demos.append(frame)
        contexts.append(
            {
                "demo_id": demo_id,
                "reach_id": demo_id,
                "time_ns": 0,
                "mirrored": False,
                **context_row(partner, np.empty((0, 3)), [], DEFAULT_BODY, DEFAULT_BODY),
            }
        )
    path.mkdir(parents=True)
    pd.concat(demos, ignore_index=True).to_parquet(path / "demos.parquet")
    pd.DataFrame(contexts).to_parquet(path / "contexts.parquet")


@pytest.fixture(scope="module")
def learned(tmp_path_factory):
    """segment tables -> sample (the features table) -> learn (PI-IRL, every demo in training)."""
    root = tmp_path_factory.mktemp("export")
    _segment(root / "segment")
    sample_stage.sample(
        root / "segment" / "demos.parquet",
        root / "segment" / "contexts.parquet",
        None,
        root / "sample",
        {**sample_stage.DEFAULTS, "k": 20, "workers": 1},
        progress=False,
    )
    learn_stage.learn(
        root / "sample" / "features.parquet",
        root / "learn",
        {**learn_stage.DEFAULTS, "method": "pi_irl", "holdout": 0.0, "max_iter": 200},
    )
    return root


def test_the_exported_cost_reproduces_the_learned_cost_of_every_demonstration(learned, tmp_path):
    assert main(["export", str(learned / "learn"), "-o", str(tmp_path / "cost.yaml")]) == 0
    cost = Cost.load(tmp_path / "cost.yaml")
    weights = read_table(learned / "learn" / "weights.parquet").to_pandas()
    assert weights["weight"].gt(0).sum() >= 2  # a cost that is not trivially one feature
    np.testing.assert_array_equal(cost.weights, weights["weight"])
    np.testing.assert_array_equal(cost.identifiable, weights["identifiable"])
    features = read_table(learned / "sample" / "features.parquet").to_pandas()
    demo_phi = features[features["sample"] == 0].set_index("demo_id")[list(FEATURE_NAMES)]
    # the learner's cost of a demonstration: its weights on the features table's Φ over the normalisers
    learned_cost = demo_phi.to_numpy() @ (weights["weight"] / weights["normaliser"]).to_numpy()
    ids, _, q, dt = demo_arrays(read_table(learned / "segment" / "demos.parquet").to_pandas(), "demos")
    contexts = contexts_by_demo(read_table(learned / "segment" / "contexts.parquet").to_pandas(), "contexts")
    for demo_id, demo, step, expected in zip(ids, q, dt, learned_cost[np.argsort(demo_phi.index)]):
        assert cost(demo, contexts[int(demo_id)], float(step)) == pytest.approx(expected, rel=1e-9)
    assert cost.source["method"] == "pi_irl" and cost.body == DEFAULT_BODY


def _subjects(path):
    """A subjects table as retarget writes it: every field of its contract, the segment lengths set."""
    rows = 3
    filler = {"double": 0.0, "string": "", "int64": 0, "bool": False}
    frame = pd.DataFrame({f["name"]: [filler[f["type"]]] * rows for f in load_contract("subjects")["fields"]})
    frame["take"], frame["subject"] = ["t1", "t1", "t2"], ["ann", "ben", "ann"]
    for k, v in DEFAULT_BODY.as_dict().items():
        frame[k] = [v * 1.1, v * 0.9, v * 0.95]
    path.mkdir()
    write_table(frame, path / "subjects.parquet", contract="subjects", params={}, inputs=[])


def test_a_subjects_body_and_its_urdf(learned, tmp_path):
    _subjects(tmp_path / "retarget")
    out = tmp_path / "out" / "cost.yaml"
    assert (
        main(
            [
                "export",
                str(learned / "learn"),
                "-o",
                str(out),
                "--subjects",
                str(tmp_path / "retarget"),
                "--subject",
                "ben",
                "--urdf",
            ]
        )
        == 0
    )
    cost = Cost.load(out)
    assert cost.body == Body(**{k: v * 0.9 for k, v in DEFAULT_BODY.as_dict().items()})
    urdf = (out.parent / "body.urdf").read_text()
    assert '<robot name="ben">' in urdf and f"{cost.body.upper_arm:.9g}" in urdf


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--subjects", "RET", "--subject", "ann"], "calibrated in several takes (t1, t2)"),
        (["--subjects", "RET", "--subject", "cat"], "no subject 'cat'"),
        (["--subject", "ann"], "--subjects and --subject go together"),
    ],
)
def test_bad_subject_choices_exit_2_and_leave_the_previous_cost(learned, tmp_path, capsys, args, message):
    _subjects(tmp_path / "retarget")
    out = tmp_path / "cost.yaml"
    assert main(["export", str(learned / "learn"), "-o", str(out)]) == 0
    before = out.read_bytes()
    args = [str(tmp_path / "retarget") if a == "RET" else a for a in args]
    assert main(["export", str(learned / "learn"), "-o", str(out), "--urdf", *args]) == 2
    assert message in capsys.readouterr().err
    assert out.read_bytes() == before and not (tmp_path / "body.urdf").exists()


@pytest.mark.parametrize("folder", ["cost.yaml", "body.urdf"])
def test_an_output_that_is_a_folder_is_refused_and_kept(learned, tmp_path, capsys, folder):
    """A folder named like the cost file was replaced by the file, and everything in it deleted (exit 0)."""
    (tmp_path / folder).mkdir()
    (tmp_path / folder / "keep.txt").write_text("precious")
    assert main(["export", str(learned / "learn"), "-o", str(tmp_path / "cost.yaml"), "--urdf"]) == 2
    assert f"{tmp_path / folder}: is a folder, cannot be replaced by a file" in capsys.readouterr().err
    assert (tmp_path / folder / "keep.txt").read_text() == "precious"


def test_a_missing_or_broken_weights_table_exits_2_naming_it(learned, tmp_path, capsys):
    assert main(["export", str(tmp_path / "nowhere"), "-o", str(tmp_path / "cost.yaml")]) == 2
    assert f"{tmp_path / 'nowhere' / 'weights.parquet'}: not found" in capsys.readouterr().err
    broken = tmp_path / "learn"
    broken.mkdir()
    weights = read_table(learned / "learn" / "weights.parquet").to_pandas()
    weights.loc[3, "weight"] = -0.5
    write_table(weights, broken / "weights.parquet", contract="weights", params={}, inputs=[])
    assert main(["export", str(broken), "-o", str(tmp_path / "cost.yaml")]) == 2
    err = capsys.readouterr().err
    assert str(broken / "weights.parquet") in err and f"({FEATURE_NAMES[3]}).weight" in err
    assert not (tmp_path / "cost.yaml").exists()


def test_the_stage_module_imports_no_science():
    # `mocap-ioc export --help` must start at once: the stage's own import (and pipeline's) pulls in no science
    code = (
        "import sys, pipeline.stages.export; "
        "print(sorted(m for m in ('numpy', 'pandas', 'pyarrow', 'pipeline.features', 'numba') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_a_subject_or_take_not_in_the_table_is_one_short_line_naming_what_is(learned, tmp_path, capsys):
    _subjects(tmp_path / "retarget")
    base = [
        "export",
        str(learned / "learn"),
        "-o",
        str(tmp_path / "cost.yaml"),
        "--subjects",
        str(tmp_path / "retarget"),
    ]
    assert main([*base, "--subject", "ann", "--take", "t9"]) == 2
    assert "no subject 'ann' in take 't9'; its takes: t1, t2\n" in capsys.readouterr().err
    assert main([*base, "--subject", "cat"]) == 2
    assert "no subject 'cat'; its subjects: ann, ben\n" in capsys.readouterr().err
