"""`mocap-ioc report`: the medians per method, the cosine to the true weights, and one flat metrics file."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from pipeline.cli import main
from pipeline.io.store import read_table, write_table
from tests.conftest import REPO

FEATURES = ["a", "b", "c", "d"]
NORMALISER = np.array([2.0, 0.5, 1.0, 1.0])
TRUE = {"a": 3.0, "b": 4.0}  # c, d: 0; d is not identifiable


def _run_dir(tmp_path: Path, learned: np.ndarray, truth_b: dict | None = None) -> Path:
    logs = tmp_path / "logs"
    logs.mkdir()
    for i, take in enumerate(("t1", "t2")):
        (logs / f"{take}.mcap").write_bytes(b"")
        weights = TRUE if (i == 0 or truth_b is None) else truth_b
        (logs / f"{take}.truth.json").write_text(json.dumps({"take": take, "weights": weights}))
    run = tmp_path / "run"
    for stage in ("ingest", "learn", "evaluate"):
        (run / stage).mkdir(parents=True)
    (run / "ingest" / "ingest_report.json").write_text(
        json.dumps({"logs": [{"log": str(logs / "t1.mcap")}, {"log": str(logs / "t2.mcap")}]})
    )
    (run / "learn" / "learn_metrics.json").write_text(json.dumps({"method": "matching", "demos_train": 7}))
    write_table(
        pd.DataFrame(
            {
                "feature": FEATURES,
                "weight": learned,
                "normaliser": NORMALISER,
                "weight_original": learned / NORMALISER,
                "identifiable": [True, True, True, False],
                "weight_lo": np.nan,  # no bootstrap
                "weight_hi": np.nan,
            }
        ),
        run / "learn" / "weights.parquet",
        contract="weights",
        params={},
        inputs=[],
    )
    rows = []
    for demo in range(3):
        for method, dtw, wrist in (
            ("learned", 0.01 + demo, 0.02 + demo),
            ("uniform", 0.05 + 2 * demo, 0.1),
            ("straight", 0.2, 0.3 + demo),
        ):
            rows.append(
                {
                    "demo_id": demo,
                    "reach_id": 10 + demo,
                    "method": method,
                    "dtw_m": dtw,
                    "wrist_error_m": wrist,
                    "goal_error_m": 0.0,
                }
            )
    write_table(
        pd.DataFrame(rows),
        run / "evaluate" / "evaluation.parquet",
        contract="evaluation",
        version="1",
        params={},
        inputs=[],
    )
    return run


def test_report_prints_medians_and_the_cosine_and_writes_flat_metrics(tmp_path, capsys, monkeypatch):
    # learned ∝ w* ⊙ n on the identifiable features: cosine 1 (d's weight is not learned, so it cannot count)
    learned = np.array([3.0 * 2.0, 4.0 * 0.5, 0.0, 5.0])
    _run_dir(tmp_path, learned)
    monkeypatch.chdir(tmp_path)
    metrics = Path("out") / "metrics.json"
    assert main(["report", "run", "--metrics", str(metrics)]) == 0
    out = capsys.readouterr().out
    flat = json.loads(metrics.read_text())
    # no predict stage and no bootstrap in this run: those figures are null
    assert flat == {"cosine": 1.0, "dtw": 1.01, "dtw_ratio": 5.05, "pred_ratio": None, "ci_width": None}
    assert all(not isinstance(v, (dict, list)) for v in flat.values())
    lines = {line.split()[0]: line.split()[1:] for line in out.splitlines() if line.startswith("  ")}
    assert lines["learned"] == ["1.0100", "1.0200"]
    assert lines["uniform"] == ["2.0500", "0.1000"]
    assert lines["straight"] == ["0.2000", "1.3000"]
    assert "cosine to the true weights: 1.0000 (t1.truth.json, t2.truth.json)" in out
    assert "no, best is straight" in out
    assert max(len(line) for line in out.splitlines()) <= 100, out


def test_report_cosine_is_below_one_for_other_weights(tmp_path, capsys):
    run = _run_dir(tmp_path, np.array([1.0, 0.0, 1.0, 0.0]))
    assert main(["report", str(run)]) == 0
    expected = (6.0 * 1) / np.linalg.norm([6.0, 2.0, 0.0]) / np.sqrt(2)
    assert f"true weights: {expected:.4f}" in capsys.readouterr().out


def test_report_says_when_the_takes_disagree_on_the_truth(tmp_path, capsys):
    run = _run_dir(tmp_path, np.array([1.0, 1.0, 0.0, 0.0]), truth_b={"a": 1.0})
    assert main(["report", str(run)]) == 0
    assert "cosine to the true weights: not known, the takes' true weights differ" in capsys.readouterr().out


def test_report_without_a_truth_file_leaves_the_cosine_out(tmp_path, capsys):
    run = _run_dir(tmp_path, np.array([1.0, 1.0, 0.0, 0.0]))
    (tmp_path / "logs" / "t2.truth.json").unlink()
    metrics = tmp_path / "metrics.json"
    assert main(["report", str(run), "--metrics", str(metrics)]) == 0
    assert "not known, no true weights" in capsys.readouterr().out
    assert json.loads(metrics.read_text())["cosine"] is None


@pytest.mark.parametrize("broken", ["missing_evaluation", "garbage_metrics"])
def test_report_on_an_unfinished_run_exits_2_naming_the_file(tmp_path, capsys, broken):
    run = _run_dir(tmp_path, np.array([1.0, 1.0, 0.0, 0.0]))
    if broken == "missing_evaluation":
        path = run / "evaluate" / "evaluation.parquet"
        path.unlink()
    else:
        path = run / "learn" / "learn_metrics.json"
        path.write_text("{not json")
    assert main(["report", str(run)]) == 2
    err = capsys.readouterr().err
    assert str(path) in err and len(err.strip().splitlines()) == 1


def _recorded(run: Path, stages: list[str]) -> None:
    for stage in stages:
        (run / f"{stage}.rrd").write_bytes(b"rrd")


def test_the_recordings_are_those_the_pipeline_declares_and_the_missing_ones_are_named(tmp_path, capsys, monkeypatch):
    run = _run_dir(tmp_path, np.array([1.0, 1.0, 0.0, 0.0]))
    outs = "\n".join(f"  {s}_recording:\n    cmd: x\n    outs:\n      - ${{out}}/{s}.rrd" for s in ("a", "b", "c", "d"))
    (tmp_path / "dvc.yaml").write_text(
        f"vars:\n  - out: run\nstages:\n{outs}\n  other:\n    outs:\n      - elsewhere/e.rrd\n"
    )
    monkeypatch.chdir(tmp_path)
    _recorded(run, ["a", "b", "d"])
    assert main(["report", "run"]) == 0
    out = capsys.readouterr().out
    assert "recordings: run/<stage>.rrd (3 of 4); open:" in out and "missing:    c.rrd\n" in out


def test_a_run_without_dvc_yaml_expects_a_recording_per_stage_folder_with_tables(tmp_path, capsys, monkeypatch):
    run = _run_dir(tmp_path, np.array([1.0, 1.0, 0.0, 0.0]))  # ingest holds no table; learn and evaluate do
    monkeypatch.chdir(tmp_path)
    _recorded(run, ["learn", "evaluate"])
    assert main(["report", "run"]) == 0
    assert "recordings: run/<stage>.rrd (2 of 2); open:" in capsys.readouterr().out


def test_the_projects_dvc_yaml_declares_a_recording_for_every_recording_stage(monkeypatch):
    from pipeline.stages.report import declared_recordings

    monkeypatch.chdir(REPO)
    stages = yaml.safe_load((REPO / "dvc.yaml").read_text())["stages"]
    recording = [name.removesuffix("_recording") for name in stages if name.endswith("_recording")]
    assert "predict" in recording
    assert declared_recordings(Path("runs/fixtures")) == recording


def _predict_and_bootstrap(run: Path) -> None:
    at = {"learned": 0.003, "min_jerk": 0.004, "zero": 0.009, "constant_velocity": float("nan")}
    metrics = {"median_at_observed": {"50%": {m: {"dtw_m": v} for m, v in at.items()}}}
    (run / "predict").mkdir()
    (run / "predict" / "predict_metrics.json").write_text(json.dumps(metrics))
    learn = json.loads((run / "learn" / "learn_metrics.json").read_text())
    learn["bootstrap"] = {"resamples": 20, "level": 0.9, "unit": "reach"}
    (run / "learn" / "learn_metrics.json").write_text(json.dumps(learn))
    weights = read_table(run / "learn" / "weights.parquet").to_pandas()
    # relative widths 0.5 and 0.25 on the learned weights; c's 1e-4 is below the headline's floor
    weights["weight"] = [0.6, 0.4, 1e-4, 0.0]
    weights["weight_lo"], weights["weight_hi"] = [0.45, 0.35, 0.0, 0.0], [0.75, 0.45, 0.5, 0.0]
    write_table(weights, run / "learn" / "weights.parquet", contract="weights", params={}, inputs=[])


def test_the_prediction_and_the_bootstrap_are_reported_and_in_the_flat_metrics(tmp_path, capsys, monkeypatch):
    run = _run_dir(tmp_path, np.array([1.0, 1.0, 0.0, 0.0]))
    _predict_and_bootstrap(run)
    monkeypatch.chdir(tmp_path)  # short paths, as `make run` prints them
    metrics = Path("metrics.json")
    assert main(["report", "run", "--metrics", str(metrics)]) == 0
    out = capsys.readouterr().out
    flat = json.loads(metrics.read_text())
    assert flat["pred_ratio"] == pytest.approx(0.75) and flat["ci_width"] == pytest.approx(0.375)
    assert "predicted from half the reach (median DTW): learned 0.0030 m, best baseline min_jerk 0.0040 m" in out
    assert "bootstrap: 90% intervals from 20 resamples of the training reaches; median width 38% of the weight" in out
    assert max(len(line) for line in out.splitlines()) <= 100, out


def test_a_broken_predict_metrics_file_exits_2_naming_the_field(tmp_path, capsys):
    run = _run_dir(tmp_path, np.array([1.0, 1.0, 0.0, 0.0]))
    _predict_and_bootstrap(run)
    path = run / "predict" / "predict_metrics.json"
    path.write_text(json.dumps({"median_at_observed": {"50%": {"learned": {"dtw_m": "small"}}}}))
    assert main(["report", str(run)]) == 2
    err = capsys.readouterr().err
    assert str(path) in err and "50%.learned.dtw_m: expected a number" in err


def test_dvc_metrics_show_fits_in_100_columns(tmp_path):
    """The declared metrics file, as the report writes it with every figure present at its widest, rendered
    by DVC itself: a key added to it that widens the table past 100 columns fails here."""
    from pipeline.evaluation.run_summary import flat_metrics

    declared = yaml.safe_load((REPO / "dvc.yaml").read_text())
    out = next(v for entry in declared["vars"] for k, v in entry.items() if k == "out")
    (metrics_file,) = [next(iter(m)) for m in declared["stages"]["report"]["metrics"]]
    widest = {
        "reaches": 12345,
        "medians": {"learned": {"dtw_m": 0.123456789}, "min_jerk_hand_long_name": {"dtw_m": 0.0123456789}},
        "best_baseline": "min_jerk_hand_long_name",
        "cosine": -0.987654321,
        "learned_beats_baselines": False,
        "predict": {"learned": 0.123456789, "min_jerk": 0.0123456789},
        "bootstrap": {"width": 12.3456789},
    }
    path = tmp_path / metrics_file.replace("${out}", out)
    path.parent.mkdir(parents=True)
    path.write_text(json.dumps(flat_metrics(widest)))
    (tmp_path / "dvc.yaml").write_text(
        yaml.safe_dump({"vars": declared["vars"], "stages": {"report": {"cmd": "true", "metrics": [metrics_file]}}})
    )
    env = {**os.environ, "DVC_NO_ANALYTICS": "1"}
    dvc = Path(sys.executable).with_name("dvc")
    subprocess.run([str(dvc), "init", "--no-scm", "-q"], cwd=tmp_path, env=env, check=True)
    shown = subprocess.run([str(dvc), "metrics", "show"], cwd=tmp_path, env=env, capture_output=True, text=True)
    assert shown.returncode == 0, shown.stderr
    lines = shown.stdout.splitlines()
    assert len(lines) == 2 and all(k in lines[0] for k in flat_metrics(widest)), shown.stdout
    assert max(map(len, lines)) <= 100, shown.stdout


def test_an_evaluation_left_from_an_earlier_learn_is_refused_naming_both_folders(tmp_path, capsys, monkeypatch):
    run = _run_dir(tmp_path, np.array([1.0, 1.0, 0.0, 0.0]))
    evaluation = read_table(run / "evaluate" / "evaluation.parquet")
    write_table(evaluation, run / "evaluate" / "evaluation.parquet", contract="evaluation", params={},
                inputs=[run / "learn" / "weights.parquet"])  # fmt: skip
    monkeypatch.chdir(tmp_path)
    assert main(["report", "run"]) == 0
    weights = read_table(run / "learn" / "weights.parquet").to_pandas()
    weights["weight"] = [0.5, 0.5, 0.0, 0.0]  # learn again, evaluate not
    write_table(weights, run / "learn" / "weights.parquet", contract="weights", params={}, inputs=[])
    assert main(["report", "run"]) == 2
    err = capsys.readouterr().err
    assert "the evaluate output run/evaluate was not made from run/learn: weights.parquet differs" in err
