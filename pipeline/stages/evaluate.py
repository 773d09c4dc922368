"""`mocap-ioc evaluate DIR3 DIR5 -o DIR6`: plan each held-out reach with the learned cost and baselines.

For every held-out reach (``learn_metrics.json``) its full demonstration (cut 0) is replanned from the
same start to the same grasp, in its own context, by STOMP followed by ``polish``, under:

* ``learned``: the learned weights; ``uniform``: equal weights on every identifiable feature;
  ``distance``: equal weights on the distance features only; ``zero``: no feature cost (the planner's
  control cost alone); and ``straight``: the straight line in joint space, not planned.

Per demo and method: DTW distance between joint-centre paths (pelvis, torso, shoulder, elbow, wrist),
mean wrist error and goal error → ``evaluation.parquet``; the planned and human trajectories →
``evaluation_paths.parquet``; medians per method → ``evaluate_metrics.json``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from pipeline.errors import InputError
from pipeline.planning.settings import PLANNER_DEFAULTS
from pipeline.stages.params import add_params_arguments, params_from_args

if TYPE_CHECKING:
    import numpy as np
    import pandas as pd

DEFAULTS = {"seed": 0, **PLANNER_DEFAULTS, "max_demos": 50}
METHODS = ("learned", "uniform", "distance", "zero", "straight")


def baseline_weights(weights: pd.DataFrame) -> dict[str, np.ndarray]:
    """Weight vectors on normalised features (Φ / normaliser) per method, each summing to 1 (0 for zero)."""
    import numpy as np

    from pipeline.features import FAMILIES, FEATURE_NAMES

    w = weights.set_index("feature").loc[list(FEATURE_NAMES)]
    ok = w["identifiable"].to_numpy(dtype=bool)
    uniform = ok / max(ok.sum(), 1)
    distance = np.zeros(len(FEATURE_NAMES))
    distance[FAMILIES["distance"]] = 1.0
    distance *= ok
    distance /= max(distance.sum(), 1e-300)
    return {"learned": w["weight"].to_numpy(dtype=float), "uniform": uniform, "distance": distance,
            "zero": np.zeros(len(FEATURE_NAMES))}


def evaluate(segment_dir: Path, learn_dir: Path, out_dir: Path, params: dict, progress: bool = True) -> dict:
    import numpy as np
    import pandas as pd
    from tqdm import tqdm

    from pipeline.evaluation import reach_errors
    from pipeline.features import FEATURE_NAMES
    from pipeline.human.joints import JOINT_NAMES
    from pipeline.io.store import read_table, write_json_atomic, write_table
    from pipeline.planning.reach import plan_reach, straight_line
    from pipeline.stages.sample import contexts_by_demo, demo_arrays

    demos_path, contexts_path = segment_dir / "demos.parquet", segment_dir / "contexts.parquet"
    weights_path, metrics_path = learn_dir / "weights.parquet", learn_dir / "learn_metrics.json"
    for p in (demos_path, contexts_path, weights_path, metrics_path):
        if not p.exists():
            raise InputError(f"{p}: not found")
    demos = read_table(demos_path).to_pandas()
    held = json.loads(metrics_path.read_text()).get("heldout_reaches", [])
    if not held:
        raise InputError(f"{metrics_path}: no held-out reaches to evaluate (learn.holdout is 0?)")
    demos = demos[demos["reach_id"].isin(held) & (demos["cut"] == 0)]
    if demos.empty:
        raise InputError(f"{demos_path}: none of the held-out reaches {held[:5]} has a cut-0 demonstration")
    ids, reach, q, dt = demo_arrays(demos, str(demos_path))
    ctx = contexts_by_demo(read_table(contexts_path).to_pandas(), str(contexts_path))
    keep = [i for i, d in enumerate(ids) if ctx.get(int(d)) is not None][: int(params["max_demos"])]
    weights = read_table(weights_path, contract="weights").to_pandas()
    normaliser = weights.set_index("feature").loc[list(FEATURE_NAMES), "normaliser"].to_numpy(dtype=float)
    methods = baseline_weights(weights)

    rows, paths = [], []
    bar = tqdm(total=len(keep) * len(METHODS), desc="evaluate", unit="plan", file=sys.stderr, disable=not progress)
    for i in keep:
        demo_id, c = int(ids[i]), ctx[int(ids[i])]
        plans = {}
        for k, (method, w) in enumerate(methods.items()):
            # a stream per method, so that a baseline's plan does not depend on what the learned one drew
            rng = np.random.default_rng([int(params["seed"]), demo_id, k])
            plans[method] = plan_reach(q[i], w, normaliser, c, float(dt[i]), params, rng)
            bar.update(1)
        plans["straight"] = straight_line(q[i])
        bar.update(1)
        for method, traj in plans.items():
            rows.append({"demo_id": demo_id, "reach_id": int(reach[i]), "method": method,
                         **reach_errors(traj, q[i], c.active_body)})
        for method, traj in {"human": q[i], **plans}.items():
            frame = pd.DataFrame(traj, columns=list(JOINT_NAMES))
            frame.insert(0, "i", np.arange(len(traj)))
            frame.insert(0, "method", method)
            frame.insert(0, "demo_id", demo_id)
            paths.append(frame)
    bar.close()
    table = pd.DataFrame(rows)
    out_dir.mkdir(parents=True, exist_ok=True)
    inputs = [demos_path, contexts_path, weights_path]
    write_table(table, out_dir / "evaluation.parquet", contract="evaluation", version="1", params=params, inputs=inputs)
    write_table(pd.concat(paths, ignore_index=True), out_dir / "evaluation_paths.parquet", contract="evaluation_paths",
                version="1", params=params, inputs=inputs)
    medians = table.groupby("method")[["dtw_m", "wrist_error_m", "goal_error_m"]].median()
    learned = medians.loc["learned", "dtw_m"]
    metrics = {
        "demos": len(keep),
        "median": {m: medians.loc[m].to_dict() for m in medians.index},
        "learned_beats_every_baseline": bool(all(learned < medians.loc[m, "dtw_m"] for m in medians.index if m != "learned")),
    }
    write_json_atomic(metrics, out_dir / "evaluate_metrics.json")
    plot = out_dir / "evaluate_plot.csv"
    tmp = plot.with_name(f".{plot.name}.tmp")
    medians.reset_index()[["method", "dtw_m", "wrist_error_m"]].to_csv(tmp, index=False)
    tmp.replace(plot)
    return metrics


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("segment_dir", type=Path, help="segment output (demos, contexts)")
    parser.add_argument("learn_dir", type=Path, help="learn output (weights.parquet, learn_metrics.json)")
    parser.add_argument("-o", "--output", type=Path, required=True, help="output directory")
    add_params_arguments(parser, DEFAULTS)


def run(args: argparse.Namespace) -> int:
    params = params_from_args(args, DEFAULTS, "evaluate")
    m = evaluate(args.segment_dir, args.learn_dir, args.output, params)
    print(f"evaluate: {m['demos']} held-out reaches; median DTW (m): "
          + ", ".join(f"{k} {v['dtw_m']:.4f}" for k, v in m["median"].items())
          + f"; learned beats every baseline: {m['learned_beats_every_baseline']}")
    return 0
