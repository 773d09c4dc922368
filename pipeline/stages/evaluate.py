"""`mocap-ioc evaluate DIR3 DIR5 -o DIR6`: plan each held-out reach with the learned cost and baselines.

For every held-out reach (``learn_metrics.json``) its full demonstration (cut 0) is replanned between the
same ends, on the same time grid, in its own context (``pipeline.evaluation.replan``), every method but
``straight`` with the planner section's ``boundary`` (the end positions, or the person's end velocities too;
``pipeline.planning.boundary``), by:

* ``learned``: STOMP + ``polish`` under the learned weights;
* weight baselines, planned the same way: ``uniform`` (equal weights on every identifiable feature),
  ``distance`` (the distance features only), ``smoothness_only`` (the learned weights restricted to the
  smoothness family, renormalised) and ``zero`` (no feature cost: the planner's control cost alone, i.e.
  minimum joint acceleration);
* classic models, not planned: ``straight`` (the straight line in joint space), ``min_jerk_joint``
  (minimum jerk in joint space) and ``min_jerk_hand`` (Flash & Hogan's minimum-jerk hand path, straight
  when rest-to-rest, through the IK with its posture prior).

Per demo and method: DTW distance between joint-centre paths (pelvis, torso, shoulder, elbow, wrist),
mean wrist error and goal error → ``evaluation.parquet``; the planned and human trajectories →
``evaluation_paths.parquet``; medians per method → ``evaluate_metrics.json`` and ``evaluate_plot.csv``;
DTW per method and the wrist paths of three reaches (the learned cost's best, median, worst) →
``evaluate.png``.
"""

from __future__ import annotations

import argparse
import io
import sys
from pathlib import Path

from pipeline.errors import InputError
from pipeline.io.params_spec import stage_defaults
from pipeline.stages.params import add_params_arguments, params_from_args

#: evaluate's section and the shared planner section, as pipeline.io.params_spec states them
DEFAULTS = stage_defaults("evaluate")


def evaluate(segment_dir: Path, learn_dir: Path, out_dir: Path, params: dict, progress: bool = True) -> dict:
    import pandas as pd
    from tqdm import tqdm

    from pipeline.evaluation.figure import evaluation_figure, example_reaches, wrist_paths
    from pipeline.evaluation.replan import METHODS, paths_frame, replan_reaches
    from pipeline.io.lineage import check_made_from
    from pipeline.io.store import publish, read_json, read_table
    from pipeline.io.weights_table import weight_arrays
    from pipeline.parallel import Executor
    from pipeline.segment.context_table import contexts_by_demo
    from pipeline.segment.tables import demo_arrays

    demos_path, contexts_path = segment_dir / "demos.parquet", segment_dir / "contexts.parquet"
    weights_path, metrics_path = learn_dir / "weights.parquet", learn_dir / "learn_metrics.json"
    for p in (demos_path, contexts_path, weights_path, metrics_path):
        if not p.exists():
            raise InputError(f"{p}: not found")
    demos = read_table(demos_path).to_pandas()
    contexts = read_table(contexts_path).to_pandas()
    check_made_from(weights_path, [demos_path, contexts_path])  # before the held-out ids are looked up in demos
    held = read_json(metrics_path, "learn metrics file", expect=dict).get("heldout_reaches", [])
    if not isinstance(held, list) or not all(isinstance(r, int) and not isinstance(r, bool) for r in held):
        raise InputError(f"{metrics_path}: heldout_reaches: expected a list of reach ids, got {str(held)[:60]!r}")
    if not held:
        raise InputError(f"{metrics_path}: no held-out reaches to evaluate (learn.holdout is 0?)")
    demos = demos[demos["reach_id"].isin(held) & (demos["cut"] == 0)]
    if demos.empty:
        raise InputError(f"{demos_path}: none of the held-out reaches {held[:5]} has a cut-0 demonstration")
    ids, reach, q, dt = demo_arrays(demos, str(demos_path))
    ctx = contexts_by_demo(contexts, str(contexts_path))
    keep = [i for i, d in enumerate(ids) if ctx.get(int(d)) is not None][: int(params["max_demos"])]
    weight, identifiable, normaliser = weight_arrays(
        read_table(weights_path, contract="weights").to_pydict(), str(weights_path)
    )

    bar = tqdm(total=len(keep), desc="evaluate", unit="reach", file=sys.stderr, disable=not progress)
    result = replan_reaches(
        ids[keep],
        reach[keep],
        q[keep],
        dt[keep],
        [ctx[int(ids[i])] for i in keep],
        weight,
        identifiable,
        normaliser,
        params,
        progress=bar.update,
        executor=Executor.from_params(params),
    )
    bar.close()
    table = pd.DataFrame(result.rows)
    medians = table.groupby("method")[["dtw_m", "wrist_error_m", "goal_error_m"]].median().loc[list(METHODS)]
    learned = medians.loc["learned", "dtw_m"]
    metrics = {
        "demos": len(keep),
        "median": {m: medians.loc[m].to_dict() for m in medians.index},
        "learned_beats_every_baseline": bool(
            all(learned < medians.loc[m, "dtw_m"] for m in medians.index if m != "learned")
        ),
        "min_jerk_hand_ik_residual_m": result.hand_ik_residual_m,
    }
    dtw = {m: g["dtw_m"].to_numpy() for m, g in table.groupby("method", sort=False)}
    learned_dtw = dict(
        zip(table.loc[table["method"] == "learned", "demo_id"], table.loc[table["method"] == "learned", "dtw_m"])
    )
    examples = [(label, wrist_paths(result.plans[d], ctx[d].active_body)) for d, label in example_reaches(learned_dtw)]
    figure = evaluation_figure(
        dtw, examples, title=f"evaluate: {len(keep)} held-out reaches, best median first (median under each)"
    )

    png = io.BytesIO()
    figure.savefig(png, format="png", dpi=110)
    paths, inputs, by = paths_frame(result.plans), [demos_path, contexts_path, weights_path, metrics_path], None
    if params["partitioned"]:  # each row in the dataset of its reach's take
        inputs.append(segment_dir / "reaches.parquet")
        reaches = read_table(inputs[-1], contract="reaches").to_pandas()
        take, reach_of = dict(zip(reaches["reach_id"], reaches["take"].astype(str))), dict(zip(ids, reach))
        by = {"evaluation": table["reach_id"].map(take), "evaluation_paths": paths["demo_id"].map(reach_of).map(take)}
    publish(
        out_dir,
        {"evaluation": table, "evaluation_paths": paths},
        {
            "evaluate_metrics.json": metrics,
            "evaluate_plot.csv": medians.reset_index()[["method", "dtw_m", "wrist_error_m"]],
            "evaluate.png": png.getvalue(),
        },
        params=params,
        inputs=inputs,
        partitioned=params["partitioned"],
        by=by,
    )
    return metrics


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("segment_dir", type=Path, help="segment output (demos, contexts)")
    parser.add_argument("learn_dir", type=Path, help="learn output (weights.parquet, learn_metrics.json)")
    parser.add_argument("-o", "--output", type=Path, required=True, help="output directory")
    add_params_arguments(parser, DEFAULTS, "evaluate")


def run(args: argparse.Namespace) -> int:
    from pipeline.io.store import check_output_dir

    params = params_from_args(args, DEFAULTS, "evaluate")
    check_output_dir(args.output)  # refuse an unusable -o before the work, not after it
    m = evaluate(args.segment_dir, args.learn_dir, args.output, params)
    print(
        f"evaluate: {m['demos']} held-out reaches; median DTW (m): "
        + ", ".join(f"{k} {v['dtw_m']:.4f}" for k, v in m["median"].items())
        + f"; learned beats every baseline: {m['learned_beats_every_baseline']}"
    )
    return 0
