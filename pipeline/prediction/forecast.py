"""Predicting held-out reaches while they happen: every method at every prediction time, and its errors.

For each reach (N waypoints δt apart, its goal the demonstrated end q_{N−1}), at the waypoints i nearest to
every ``every_s`` seconds of observed motion (``receding.prediction_waypoints``), the state is estimated from
the observed prefix q_0 … q_i (``receding.current_state``) and the rest i … N − 1 is predicted by:

* the cost-based methods, replanned from the state (``receding.replan_rest``): ``learned`` and the weight
  baselines of ``evaluate`` (``pipeline.planning.baselines.weight_baselines``: ``uniform``, ``distance``,
  ``zero`` = minimum joint acceleration, ``smoothness_only``), each warm-started from its previous replan;
* ``constant_velocity`` and ``min_jerk`` (to the goal from the state), ``extrapolation``.

The time left to the goal is the demonstrated one. The goal is the demonstrated end (``goal: known``) or,
with ``goal: inferred``, the MAP goal of the posterior over the reach's candidate goals (their IK
configurations, ``goal.goal_configurations``) under the learned cost, updated at every prediction time from
the observed prefix (``goal.infer_goal``, each update warm-started from the previous one, the first from the
plans of V_g(ξ_0), the cheapest whole reaches from the start, which STOMP explores before their polish:
``goal.start_plans``); every method then
plans to that goal, and the rows record it and its probability.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from pipeline.parallel import Executor, parallel_map
from pipeline.planning.baselines import weight_baselines
from pipeline.prediction.extrapolation import constant_velocity, min_jerk_from_state
from pipeline.prediction.goal import EXPLORE_ITERATIONS, goal_configurations, held_in, infer_goal, start_plans
from pipeline.prediction.methods import METHODS, STREAMS
from pipeline.prediction.receding import current_state, prediction_waypoints, replan_rest
from pipeline.prediction.scoring import prediction_errors


@dataclass
class Forecasts:
    """``rows``: one dict per reach, prediction time and method (demo_id, reach_id, method, i_observed, time_ns,
    observed_fraction, horizon_s, n_waypoints, the errors of ``scoring.prediction_errors``);
    ``paths``: (demo_id, i, method) → predicted rest ``(N − i, 15)``; ``posteriors`` (goal inferred):
    (demo_id, i) → {candidate: P(g | ξ_0→i)}."""

    rows: list[dict] = field(default_factory=list)
    paths: dict[tuple[int, int, str], np.ndarray] = field(default_factory=dict)
    posteriors: dict[tuple[int, int], dict[str, float]] = field(default_factory=dict)


def forecast_reaches(
    ids: np.ndarray,
    reaches: np.ndarray,
    q: np.ndarray,
    time_ns: np.ndarray,
    dt: np.ndarray,
    contexts: list,
    learned: np.ndarray,
    identifiable: np.ndarray,
    normaliser: np.ndarray,
    params: dict,
    progress: Callable[[int], None] | None = None,
    candidates: list[tuple[list[str], np.ndarray]] | None = None,
    executor: Executor | None = None,
) -> Forecasts:
    """Predict reaches ``q`` (R, N, 15) with ids ``ids`` (R,), reach ids ``reaches`` (R,), waypoint times
    ``time_ns`` (R, N), steps ``dt`` (R,) and contexts (R,) by ``params["methods"]`` (of METHODS; a list or
    comma-separated);
    ``learned``, ``identifiable``, ``normaliser`` (34,) from the weights table; ``params``: the planner's,
    ``seed``, ``every_s`` and ``state_window_s``, and ``goal`` (``known`` or ``inferred``, default known) with
    ``goal_temperature``, ``goal_iterations`` (V_g(ξ_0) and the first update) and ``goal_warm_iterations``.
    ``candidates`` (R,): each reach's candidate goals (names, hand targets (G, 3) m), needed when inferred.
    ``progress`` is called with 1 after each reach; ``executor`` (pipeline.parallel) says where the reaches run
    (default: here, one after another)."""
    methods = params["methods"]
    methods = [m.strip() for m in methods.split(",")] if isinstance(methods, str) else list(methods)
    unknown = sorted(set(methods) - set(METHODS))
    if unknown:
        raise ValueError(f"unknown prediction methods {unknown}; known: {list(METHODS)}")
    inferred = params.get("goal", "known") == "inferred"
    if inferred and (candidates is None or len(candidates) != len(ids)):
        raise ValueError("goal inferred: need the candidate goals of every reach")
    weights = {"learned": np.asarray(learned, dtype=float), **weight_baselines(learned, identifiable)}
    normaliser = np.asarray(normaliser, dtype=float)
    tasks = [
        (demo_id, reach_id, demo, stamps, float(step), ctx, candidates[r] if inferred else None)
        for r, (demo_id, reach_id, demo, stamps, step, ctx) in enumerate(zip(ids, reaches, q, time_ns, dt, contexts))
    ]
    out = Forecasts()
    shared = (methods, weights, normaliser, params)
    # each reach's random streams are seeded by its demo id, so where a reach runs does not change its rows
    for one in parallel_map(forecast_reach, tasks, executor, shared=shared, single_threaded=True):
        out.rows += one.rows
        out.paths.update(one.paths)
        out.posteriors.update(one.posteriors)
        if progress is not None:
            progress(1)
    return out


def forecast_reach(
    methods: list[str],
    weights: dict[str, np.ndarray],
    normaliser: np.ndarray,
    params: dict,
    demo_id: int,
    reach_id: int,
    demo: np.ndarray,
    stamps: np.ndarray,
    step: float,
    ctx,
    candidates: tuple[list[str], np.ndarray] | None = None,
) -> Forecasts:
    """One reach of ``forecast_reaches``: ``demo`` (N, 15) δt = ``step`` apart, by ``methods`` with ``weights``
    (method → (34,)); ``candidates`` its candidate goals when the goal is inferred."""
    out = Forecasts()
    inferred = candidates is not None
    w_goal = weights["learned"] / normaliser
    n = len(demo)
    window = max(2, int(round(float(params["state_window_s"]) / step)) + 1)
    warm: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    rngs = {m: np.random.default_rng([int(params["seed"]), int(demo_id), s]) for m, s in STREAMS.items()}
    goal, goal_row = demo[-1], {"goal": "", "goal_probability": 1.0}
    if candidates is not None:
        names, targets = candidates
        # the joints without markers are a property of the tracking, the same over the whole reach
        held = held_in(demo)
        goal_q, _ = goal_configurations(targets, demo[0], ctx.active_body, held)
        fresh = int(params["goal_iterations"])
        # V_g(ξ_0)'s plans, explored by STOMP, are the first update's warm starts (with the quintic's)
        v_start, completions = start_plans(
            demo[0], goal_q, n, w_goal, ctx, step, held, fresh, free_start=True, explore=EXPLORE_ITERATIONS,
            seed=int(params["seed"]),
        )  # fmt: skip
        first = True
    for i in prediction_waypoints(n, step, float(params["every_s"])):
        if inferred:
            belief = infer_goal(
                demo[: i + 1], goal_q, n, w_goal, ctx, step, temperature=float(params["goal_temperature"]),
                iterations=fresh if first else int(params["goal_warm_iterations"]),
                v_start=v_start, held=held, warm=completions, restart=first,
            )  # fmt: skip
            completions, goal, first = belief.completions, goal_q[belief.best], False
            goal_row = {"goal": str(names[belief.best]), "goal_probability": float(belief.posterior[belief.best])}
            out.posteriors[(int(demo_id), int(i))] = dict(zip(map(str, names), map(float, belief.posterior)))
        state = current_state(demo[: i + 1], step, window)
        actual = demo[i:]
        for method in methods:
            if method == "constant_velocity":
                path = constant_velocity(state.q, state.v, n - i, step)
            elif method == "min_jerk":
                path = min_jerk_from_state(state.q, state.v, goal, n - i, step)
            else:
                previous, previous_goal = warm.get(method, (None, None))
                # a plan to another goal is no warm start: its end would jump to the new goal
                same = previous is not None and np.array_equal(previous_goal, goal)
                guess = previous[len(previous) - (n - i) :] if same else None
                path = replan_rest(
                    state, goal, n - i, weights[method], normaliser, ctx, step, params, rngs[method], guess
                )
                warm[method] = (path, goal)
            out.paths[(int(demo_id), int(i), method)] = path
            out.rows.append(
                {
                    "demo_id": int(demo_id),
                    "reach_id": int(reach_id),
                    "method": method,
                    "i_observed": int(i),
                    "time_ns": int(stamps[i]),
                    "observed_fraction": i / (n - 1),
                    "horizon_s": (n - 1 - i) * step,
                    "n_waypoints": n - i,
                    **goal_row,
                    **prediction_errors(path, actual, step, ctx.active_body),
                }
            )
    return out


__all__ = ["Forecasts", "forecast_reach", "forecast_reaches"]
