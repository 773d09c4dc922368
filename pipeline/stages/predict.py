"""`mocap-ioc predict DIR3 DIR5 -o DIR7`: predict each held-out reach while it happens (receding horizon).

For every held-out reach (``learn_metrics.json``, as ``evaluate``), at every ``every_s`` of observed motion,
the rest of the reach is predicted from the state the observed prefix has reached (position and velocity,
``pipeline.prediction.receding``) to the reach's demonstrated end (the goal known) by the learned cost, the
weight baselines of ``evaluate`` replanned the same way, constant-velocity extrapolation and minimum jerk to
the goal (``pipeline.prediction.forecast``). With ``goal: inferred`` the goal of every replan is instead the
most probable of the reach's context objects under the learned cost (``pipeline.prediction.goal``), and the
rows record it, its probability and the true object's. Outputs: ``predictions.parquet`` (one row per reach, prediction
time and method: DTW, wrist errors at +0.25/+0.5/+1 s), ``prediction_paths.parquet`` (the predicted joint
paths), ``predict_metrics.json`` (medians per method at 25/50/75 % of the reach observed),
``predict_plot.csv`` and ``predict.png`` (error against the fraction observed), ``predictions.mcap`` (the
predicted wrist paths on Foxglove schemas, ``pipeline.io.prediction_mcap``).
"""

from __future__ import annotations

import argparse
import io
import sys
from pathlib import Path

from pipeline.errors import InputError
from pipeline.io.params_spec import defaults as spec_defaults
from pipeline.stages.params import add_params_arguments, params_from_args

DEFAULTS = spec_defaults("predict")


def predict(segment_dir: Path, learn_dir: Path, out_dir: Path, params: dict, progress: bool = True) -> dict:
    import numpy as np
    import pandas as pd
    from tqdm import tqdm

    from pipeline.human.joints import JOINT_NAMES
    from pipeline.human.kinematics import POINT_INDEX, forward_kinematics
    from pipeline.io.lineage import check_made_from
    from pipeline.io.prediction_mcap import predictions_mcap
    from pipeline.io.store import publish, read_json, read_table
    from pipeline.io.weights_table import weight_arrays
    from pipeline.parallel import Executor
    from pipeline.prediction.figure import prediction_figure
    from pipeline.prediction.forecast import forecast_reaches
    from pipeline.prediction.scoring import HORIZONS_S, horizon_column
    from pipeline.prediction.summary import binned, goal_accuracy_at, medians_at
    from pipeline.segment.context_table import context_objects, contexts_by_demo
    from pipeline.segment.tables import demo_arrays

    demos_path, contexts_path = segment_dir / "demos.parquet", segment_dir / "contexts.parquet"
    reaches_path = segment_dir / "reaches.parquet"
    weights_path, metrics_path = learn_dir / "weights.parquet", learn_dir / "learn_metrics.json"
    for p in (demos_path, contexts_path, reaches_path, weights_path, metrics_path):
        if not p.exists():
            raise InputError(f"{p}: not found")
    demos = read_table(demos_path).to_pandas()
    contexts, reaches = read_table(contexts_path).to_pandas(), read_table(reaches_path).to_pandas()
    check_made_from(weights_path, [demos_path, contexts_path, reaches_path])  # before the held-out ids are used
    held = read_json(metrics_path, "learn metrics file", expect=dict).get("heldout_reaches", [])
    if not isinstance(held, list) or not all(isinstance(r, int) and not isinstance(r, bool) for r in held):
        raise InputError(f"{metrics_path}: heldout_reaches: expected a list of reach ids, got {str(held)[:60]!r}")
    if not held:
        raise InputError(f"{metrics_path}: no held-out reaches to predict (learn.holdout is 0?)")
    demos = demos[demos["reach_id"].isin(held) & (demos["cut"] == 0)].sort_values(["demo_id", "i"])
    if demos.empty:
        raise InputError(f"{demos_path}: none of the held-out reaches {held[:5]} has a cut-0 demonstration")
    ids, reach, q, dt = demo_arrays(demos, str(demos_path))
    stamps = demos["time_ns"].to_numpy(dtype=np.int64).reshape(len(ids), -1)
    ctx = contexts_by_demo(contexts, str(contexts_path))
    take_of = dict(zip(reaches["reach_id"].astype(int), reaches["take"].astype(str)))
    mirrored = dict(zip(contexts["demo_id"].astype(int), contexts["mirrored"].astype(bool)))
    keep = [i for i, d in enumerate(ids) if ctx.get(int(d)) is not None][: int(params["max_reaches"])]
    weight, identifiable, normaliser = weight_arrays(
        read_table(weights_path, contract="weights").to_pydict(), str(weights_path)
    )
    methods = _methods(params["methods"])
    objects = reaches["object"] if "object" in reaches else pd.Series("", index=reaches.index)
    object_of = dict(zip(reaches["reach_id"].astype(int), objects.fillna("").astype(str)))
    candidates = None
    if params["goal"] == "inferred":
        rows_of = contexts.set_index("demo_id")
        candidates = [context_objects(rows_of.loc[int(ids[i])].to_dict()) for i in keep]
        for i, (names, _) in zip(keep, candidates):
            if len(names) < 1:
                raise InputError(
                    f"{contexts_path}: demo {int(ids[i])} has no objects: predict.goal=inferred needs candidate "
                    "goals (the context's objects); use goal=known"
                )

    bar = tqdm(total=len(keep), desc="predict", unit="reach", file=sys.stderr, disable=not progress)
    result = forecast_reaches(
        ids[keep],
        reach[keep],
        q[keep],
        stamps[keep],
        dt[keep],
        [ctx[int(ids[i])] for i in keep],
        weight,
        identifiable,
        normaliser,
        {**params, "methods": methods},
        progress=bar.update,
        candidates=candidates,
        executor=Executor.from_params(params),
    )
    bar.close()
    table = pd.DataFrame(result.rows)
    table["goal_true"] = table["reach_id"].map(object_of).fillna("")
    table["goal_probability_true"] = [
        result.posteriors[(d, i)].get(g, 0.0) if (d, i) in result.posteriors else 1.0
        for d, i, g in zip(table["demo_id"], table["i_observed"], table["goal_true"])
    ]
    columns = ["dtw_m", *(horizon_column(h) for h in HORIZONS_S)]
    at = medians_at(table, columns, methods)
    metrics = {
        "reaches": len(keep),
        "predictions": int((table["method"] == "learned").sum()),
        "methods": methods,
        "goal": params["goal"],
        "median_at_observed": at,
        "learned_beats_every_baseline_at_50%": bool(
            all(at["50%"]["learned"]["dtw_m"] < at["50%"][m]["dtw_m"] for m in methods if m != "learned")
        ),
    }
    if params["goal"] == "inferred":
        metrics["goal_at_observed"] = goal_accuracy_at(table)
    plot = binned(table, "dtw_m")
    figure = prediction_figure(
        {"joint-centre DTW": plot, "wrist error at +0.5 s": binned(table, horizon_column(0.5))},
        title=f"predict: {len(keep)} held-out reaches, replanned every {params['every_s']:g} s (goal {params['goal']})",
    )
    png = io.BytesIO()
    figure.savefig(png, format="png", dpi=110)

    frames, scenes = [], {}
    row_of = {int(ids[k]): k for k in keep}
    wrist = POINT_INDEX["wrist_r"]
    for (demo_id, i, method), path in result.paths.items():
        frame = pd.DataFrame(path, columns=list(JOINT_NAMES))
        frame.insert(0, "time_ns", stamps[row_of[demo_id], i:])
        frame.insert(0, "i", np.arange(i, i + len(path), dtype=np.int64))
        frame.insert(0, "i_observed", np.int64(i))
        frame.insert(0, "method", method)
        frame.insert(0, "reach_id", np.int64(reach[row_of[demo_id]]))
        frame.insert(0, "demo_id", np.int64(demo_id))
        frames.append(frame)
        xyz = forward_kinematics(path, ctx[demo_id].active_body)[0][:, wrist]
        if mirrored.get(demo_id, False):
            xyz = xyz * np.array([1.0, -1.0, 1.0])  # back from the mirrored model world
        s = stamps[row_of[demo_id]]
        take = take_of.get(int(reach[row_of[demo_id]]), "unknown")
        scene = scenes.setdefault(
            (demo_id, i), {"take": take, "demo_id": demo_id, "i": i, "time_ns": int(s[i]), "end_ns": int(s[-1])}
        )
        scene.setdefault("wrist", {})[method] = xyz
    for demo_id, k in row_of.items():  # what the person did, for the recording
        frame = pd.DataFrame(q[k], columns=list(JOINT_NAMES))
        for name, value in (("time_ns", stamps[k]), ("i", np.arange(len(q[k]), dtype=np.int64)), ("i_observed", np.int64(0)),
                            ("method", "human"), ("reach_id", np.int64(reach[k])), ("demo_id", np.int64(demo_id))):  # fmt: skip
            frame.insert(0, name, value)
        frames.append(frame)
    paths = pd.concat(frames, ignore_index=True).sort_values(
        ["demo_id", "i_observed", "method", "i"], ignore_index=True
    )
    publish(
        out_dir,
        {"predictions": table, "prediction_paths": paths},
        {
            "predict_metrics.json": metrics,
            "predict_plot.csv": plot.reset_index(),
            "predict.png": png.getvalue(),
            "predictions.mcap": predictions_mcap(list(scenes.values()), methods),
        },
        params=params,
        inputs=[demos_path, contexts_path, reaches_path, weights_path, metrics_path],
    )
    return metrics


def _methods(text: str) -> list[str]:
    from pipeline.prediction.methods import METHODS

    names = [m.strip() for m in text.split(",")]
    if "learned" not in names or any(m not in METHODS for m in names) or len(set(names)) < len(names):
        raise InputError(
            f"predict.methods: expected a comma-separated list of {', '.join(METHODS)} (learned among them, "
            f"each once), got {text!r}"
        )
    return names


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("segment_dir", type=Path, help="segment output (demos, contexts)")
    parser.add_argument("learn_dir", type=Path, help="learn output (weights.parquet, learn_metrics.json)")
    parser.add_argument("-o", "--output", type=Path, required=True, help="output directory")
    add_params_arguments(parser, DEFAULTS)


def run(args: argparse.Namespace) -> int:
    from pipeline.io.store import check_output_dir

    params = params_from_args(args, DEFAULTS, "predict")
    check_output_dir(args.output)  # refuse an unusable -o before the work, not after it
    m = predict(args.segment_dir, args.learn_dir, args.output, params)
    at = m["median_at_observed"]["50%"]
    print(
        f"predict: {m['reaches']} held-out reaches, {m['predictions']} prediction times; median DTW (m) at 50 % "
        "observed: "
        + ", ".join(f"{k} {v['dtw_m']:.4f}" for k, v in at.items())
        + f"; learned beats every baseline: {m['learned_beats_every_baseline_at_50%']}"
    )
    if "goal_at_observed" in m:
        print(
            "predict: inferred goal right at 25/50/75 % observed: "
            + ", ".join(f"{v['accuracy']:.2f}" for v in m["goal_at_observed"].values())
            + "; mean probability of the true goal: "
            + ", ".join(f"{v['mean_probability_true']:.2f}" for v in m["goal_at_observed"].values())
        )
    return 0
