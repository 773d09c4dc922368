"""Goal inference at 10 Hz: the time of one posterior update over all candidate goals, streamed, against a
fresh inference, and whether the two agree.

On the fixtures' held-out reaches (run ``uv run dvc repro learn`` first; candidates: the objects of each
reach's context), the posterior is updated at every 0.1 s of observed motion, as ``predict`` with
``goal: inferred`` does, in two ways in this process:

* ``streamed``: each update warm-started from the previous one's completions, ``WARM_ITERATIONS`` polish
  iterations per goal (``pipeline.prediction.goal.infer_goal(warm=...)``);
* ``restart``: as streamed, and each goal's quintic polished as many times too, the cheaper completion kept
  (``infer_goal(restart=True)``), its own stream of warm starts;
* ``fresh``: every update from the quintic, 50 polish iterations per goal (the inference of session 18):
  the baseline.

The streams' first update starts from V_g(ξ_0)'s plans and from the quintic, 50 iterations each. V_g(ξ_0), the
start's cost-to-go with its plans (STOMP's ``EXPLORE_ITERATIONS``, then the polish; once per reach, shared by
all three), is timed apart. Prints the median wall and
CPU seconds of one update, the ratios streamed / fresh and restart / streamed, how often each picks the fresh
inference's goal, the median |Δ regret| against it, and the medians against the 0.1 s budget.

    uv run python benchmarks/bench_goal.py [--segment runs/fixtures/segment] [--learn runs/fixtures/learn] [--reaches 2]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from pipeline.features import FEATURE_NAMES
from pipeline.io.store import read_table
from pipeline.prediction.goal import (
    EXPLORE_ITERATIONS,
    WARM_ITERATIONS,
    goal_configurations,
    held_in,
    infer_goal,
    start_plans,
)
from pipeline.prediction.receding import prediction_waypoints
from pipeline.segment.context_table import context_objects, contexts_by_demo
from pipeline.segment.tables import demo_arrays

TARGET_S = 0.1
FRESH_ITERATIONS = 50


def _inputs(segment: Path, learn: Path, n_reaches: int):
    demos = read_table(segment / "demos.parquet").to_pandas()
    held = json.loads((learn / "learn_metrics.json").read_text())["heldout_reaches"]
    demos = demos[demos["reach_id"].isin(held) & (demos["cut"] == 0)].sort_values(["demo_id", "i"])
    ids, _, q, dt = demo_arrays(demos, "demos")
    contexts = read_table(segment / "contexts.parquet").to_pandas()
    ctx, rows = contexts_by_demo(contexts, "contexts"), contexts.set_index("demo_id")
    weights = read_table(learn / "weights.parquet").to_pandas().set_index("feature").loc[list(FEATURE_NAMES)]
    reaches = []
    for k, d in enumerate(ids[:n_reaches]):
        _, targets = context_objects(rows.loc[int(d)].to_dict())
        held_joints = held_in(q[k])
        goals, _ = goal_configurations(targets, q[k][0], ctx[int(d)].active_body, held_joints)
        reaches.append((q[k], float(dt[k]), ctx[int(d)], goals, held_joints))
    return reaches, (weights["weight"] / weights["normaliser"]).to_numpy(dtype=float)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--segment", type=Path, default=Path("runs/fixtures/segment"))
    parser.add_argument("--learn", type=Path, default=Path("runs/fixtures/learn"))
    parser.add_argument("--reaches", type=int, default=2, help="held-out reaches (default 2)")
    parser.add_argument("--every-s", type=float, default=0.1)
    args = parser.parse_args()
    reaches, w = _inputs(args.segment, args.learn, args.reaches)
    names = ("streamed", "restart", "fresh")
    times = {name: ([], []) for name in names}
    start_cpu, n_goals = [], []
    same = {name: [] for name in names[:2]}
    gap = {name: [] for name in names[:2]}
    # one inference first, so that numba's compilation and the caches are not timed
    q, dt, ctx, goals, held = reaches[0]
    infer_goal(q[:10], goals[:1], len(q), w, ctx, dt, iterations=2, held=held)
    for q, dt, ctx, goals, held in reaches:
        n = len(q)
        c0 = time.process_time()
        v0, plans = start_plans(
            q[0], goals, n, w, ctx, dt, held, FRESH_ITERATIONS, free_start=True, explore=EXPLORE_ITERATIONS
        )
        start_cpu.append(time.process_time() - c0)
        n_goals.append(len(goals))
        warm = {name: plans for name in names[:2]}
        for k, i in enumerate(prediction_waypoints(n, dt, args.every_s)):
            out = {}
            for name in names:
                previous = warm.get(name)
                # the first update starts from V_g(ξ_0)'s plans and the quintic, as infer_reach and predict do
                iterations = FRESH_ITERATIONS if k == 0 or previous is None else WARM_ITERATIONS
                t0, c0 = time.perf_counter(), time.process_time()
                out[name] = infer_goal(
                    q[: i + 1], goals, n, w, ctx, dt, iterations=iterations, v_start=v0, held=held,
                    warm=previous, restart=name == "restart" or (k == 0 and previous is not None),
                )  # fmt: skip
                times[name][0].append(time.perf_counter() - t0)
                times[name][1].append(time.process_time() - c0)
            for name in names[:2]:
                warm[name] = out[name].completions
                same[name].append(out[name].best == out["fresh"].best)
                gap[name].append(np.abs(out[name].regret - out["fresh"].regret).max())
    for name, (wall, cpu) in times.items():
        print(
            f"{name:>8}: {len(wall)} updates of {min(n_goals)}-{max(n_goals)} goals: median {np.median(wall) * 1e3:.0f} ms "
            f"wall, {np.median(cpu) * 1e3:.0f} ms CPU per update"
        )

    def ratio(a: str, b: str, k: int) -> float:
        return float(np.median(times[a][k]) / np.median(times[b][k]))

    for name in names[:2]:
        median_cpu = np.median(times[name][1])
        print(
            f"{name} / fresh: time {ratio(name, 'fresh', 0):.3f} (wall), {ratio(name, 'fresh', 1):.3f} (CPU); the fresh "
            f"goal chosen in {np.mean(same[name]):.0%} of updates, median max |Δ regret| {np.median(gap[name]):.3g}; "
            f"one update {median_cpu * 1e3:.0f} ms CPU: {'within' if median_cpu <= TARGET_S else 'OVER'} the "
            f"{TARGET_S:g} s of 10 Hz"
        )
    print(
        f"restart / streamed: time {ratio('restart', 'streamed', 0):.3f} (wall), {ratio('restart', 'streamed', 1):.3f} "
        f"(CPU); V_g(ξ_0) once per reach: median {np.median(start_cpu):.2f} s CPU"
    )


if __name__ == "__main__":
    main()
