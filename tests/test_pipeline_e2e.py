"""End to end on the bundled fixtures: the stages chained by DVC, cached, and rerun only downstream of a change;
from the raw MCAP, the learned weights are the fixture's true ones (acceptance)."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pandas as pd
import pyarrow.parquet as pq
import pytest
import yaml

from pipeline.evaluation import METHODS
from pipeline.experiments.acceptance import cosine_to_truth, families_off, family_agreement, read_truth
from tests.conftest import FIXTURES, REPO

BIN = Path(sys.executable).parent
FAST = {  # small enough for CI, large enough to exercise every stage
    "sample": {"k": 20, "workers": 2},
    "planner": {"stomp_iterations": 20, "polish_iterations": 20},  # learn's selection and evaluate
    "evaluate": {"max_demos": 2},
    # the intervals are still computed and published, from fewer resamples; refine stays at its default, auto,
    # which refines here (the fixtures have a partner) and so recovers the human-aware weights (checked last)
    "learn": {"bootstrap": 4},
    "predict": {"max_reaches": 2},
}


def _project_copy(tmp_path: Path) -> Path:
    work = tmp_path / "project"
    work.mkdir()
    for name in ("dvc.yaml", "params.yaml", ".dvcignore"):
        if (REPO / name).exists():
            shutil.copy(REPO / name, work / name)
    for name in ("pipeline", "datasets"):
        shutil.copytree(REPO / name, work / name, ignore=shutil.ignore_patterns("__pycache__"))
    params = yaml.safe_load((work / "params.yaml").read_text())
    for stage, values in FAST.items():
        params.setdefault(stage, {}).update(values)
    (work / "params.yaml").write_text(yaml.safe_dump(params))
    env = _env()
    for cmd in (["git", "init", "-q"], [str(BIN / "dvc"), "init", "-q"]):
        subprocess.run(cmd, cwd=work, check=True, env=env)
    return work


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PATH"] = f"{BIN}{os.pathsep}{env['PATH']}"
    env["DVC_NO_ANALYTICS"] = "1"
    env.setdefault("GIT_AUTHOR_NAME", "ci")
    env.setdefault("GIT_AUTHOR_EMAIL", "ci@example.invalid")
    return env


def _repro(work: Path) -> tuple[set[str], str]:
    out = subprocess.run([str(BIN / "dvc"), "repro"], check=False, cwd=work, env=_env(), capture_output=True, text=True)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    return set(re.findall(r"Running stage '(\w+)'", out.stdout)), out.stdout


@dataclass(frozen=True)
class E2ERun:
    """One `dvc repro` of a project copy at FAST, with the matching learner's outputs kept before the rerun
    with pi_irl replaces them."""

    work: Path
    ran: set[str]
    reran: set[str]
    pi_irl_ran: set[str]
    weights: pd.DataFrame
    metrics: dict
    evaluation: dict


@pytest.fixture(scope="module")
def e2e(tmp_path_factory) -> E2ERun:
    work = _project_copy(tmp_path_factory.mktemp("e2e"))
    ran, _ = _repro(work)
    run = work / "runs" / "fixtures"
    weights = pq.read_table(run / "learn" / "weights.parquet").to_pandas()
    metrics = json.loads((run / "learn" / "learn_metrics.json").read_text())
    evaluation = json.loads((run / "evaluate" / "evaluate_metrics.json").read_text())
    reran, _ = _repro(work)
    params = yaml.safe_load((work / "params.yaml").read_text())
    params["learn"]["method"] = "pi_irl"
    (work / "params.yaml").write_text(yaml.safe_dump(params))
    pi_irl_ran, _ = _repro(work)
    return E2ERun(work, ran, reran, pi_irl_ran, weights, metrics, evaluation)


@pytest.mark.slow
def test_dvc_repro_runs_every_stage_caches_and_reruns_only_downstream(e2e):
    science = {"ingest", "retarget", "segment", "sample", "learn", "evaluate", "predict"}
    assert e2e.ran == science | {f"{stage}_recording" for stage in science} | {"report"}
    run = e2e.work / "runs" / "fixtures"
    for table in (
        "ingest/markers.parquet",
        "retarget/joints.parquet",
        "segment/demos.parquet",
        "sample/features.parquet",
        "learn/weights.parquet",
        "evaluate/evaluation.parquet",
        "predict/predictions.parquet",
    ):
        assert pq.ParquetFile(run / table).metadata.num_rows > 0, table
    learned = e2e.weights[e2e.weights.identifiable]
    assert (learned.weight_lo <= learned.weight_hi).all()  # NaN (no bootstrap) fails this too
    for stage in ("ingest", "retarget", "segment", "sample", "learn", "evaluate", "predict"):
        assert (run / f"{stage}.rrd").stat().st_size > 0
    assert e2e.metrics["demos_train"] > 0 and e2e.metrics["heldout_reaches"]
    assert list(e2e.evaluation["median"]) == list(METHODS)
    assert (run / "evaluate" / "evaluate.png").stat().st_size > 20_000
    # the default learner, trajectory matching, recovers the weights the fixture's planner used
    truth = read_truth(FIXTURES, ["session_a", "session_b"])
    cosine = cosine_to_truth(e2e.weights, truth.weights)
    assert cosine >= 0.9, (cosine, e2e.metrics["starts"])

    assert e2e.reran == set()
    assert e2e.pi_irl_ran == {
        "learn",
        "evaluate",
        "predict",
        "learn_recording",
        "evaluate_recording",
        "predict_recording",
        "report",
    }
    assert json.loads((run / "learn" / "learn_metrics.json").read_text())["method"] == "pi_irl"


@pytest.mark.slow
def test_the_human_aware_families_are_recovered_and_the_learned_plans_lead(e2e):
    # issue 12 item 6: per family, in the truth's units, the human-aware weights recovered and each family's
    # share within 2x of the truth's; the learned plans ahead of every baseline. (Trajectory matching alone,
    # refine: none, fails it on the regenerated fixtures; its refinement on the plans passes:
    # datasets/fixtures/README.md.)
    truth = read_truth(FIXTURES, ["session_a", "session_b"])
    agreement = family_agreement(e2e.weights, truth.weights, truth.normaliser)
    assert agreement["cosine_human_aware"] >= 0.9, agreement
    assert families_off(agreement, factor=2.0) == [], agreement
    median = {m: v["dtw_m"] for m, v in e2e.evaluation["median"].items()}
    assert median["learned"] < min(v for m, v in median.items() if m != "learned"), median


@pytest.mark.slow
def test_the_learned_weights_have_cosine_099_to_the_truth(e2e):
    truth = read_truth(FIXTURES, ["session_a", "session_b"])
    cosine = cosine_to_truth(e2e.weights, truth.weights)
    assert cosine >= 0.99, cosine
