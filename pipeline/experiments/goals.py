"""Goal inference on segmented reaches: which goal is the person reaching for, from the first 25/50/75 %?

For every whole reach (cut 0) and observed fraction f, the posterior over its candidate goals
(``pipeline.prediction.goal.infer_goal``, the learned cost as the likelihood) and the baselines that read
the hand's direction (``pipeline.prediction.goal.direction_scores``). Candidate goals:

* ``objects``: the objects of the reach's context (the fixtures: several per session); the true goal is the
  reaches table's ``object``;
* ``training_ends``: a set without objects (the UE ADL reaches: one target per task, touched with the
  fingertip, no object recorded) takes as candidates the training reaches' ends: for each task (``F`` forward,
  ``A`` across the body, the letter after the person in the take name ``ADL001FR1``) the mean hand
  displacement from the start of the training people's reaches of that task and side, added to the
  reach's own start; the true goal is the reach's own task.

The cost is one learned cost (a ``learn`` output) or, with ``by_person``, a cost learned without each person
(leave-one-person-out, as ``pipeline.experiments.people`` learns it) for that person's reaches.
"""

from __future__ import annotations

import re
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pandas as pd

from pipeline.errors import InputError
from pipeline.experiments.people import held_out_people, matching_settings, person_of_reach
from pipeline.ioc.trajectory_matching import fit_matching, whole_reaches

FRACTIONS = (0.25, 0.5, 0.75)
#: the take names of the UE ADL set: person, task (F forward, A across), side (L, R), repetition
_ADL_TAKE = re.compile(r"^(?P<person>.*?)(?P<task>[FA])(?P<side>[LR])(?P<rep>\d+)$")


@dataclass(frozen=True)
class FoldCost:
    """A cost's weights, normalisers and identifiable flags ``(34,)`` and the seconds its learning took."""

    weights: np.ndarray
    normaliser: np.ndarray
    identifiable: np.ndarray
    learn_s: float = 0.0


def fold_costs(
    demos: pd.DataFrame,
    contexts: pd.DataFrame,
    reaches: pd.DataFrame,
    features: tuple[np.ndarray, np.ndarray, np.ndarray],
    learn: dict,
    planner: dict,
    by: str = "active",
    sources: tuple[str, str, str] = ("demos", "contexts", "reaches"),
    progress: Callable[[str], None] | None = None,
) -> dict[str, FoldCost]:
    """person → the cost learned by trajectory matching on everyone else's whole reaches (the folds of
    ``experiment people``, without its replanning)."""
    person, people = held_out_people(reaches, by, sources[2], "leave-one-person-out")
    _, feature_reach, phi = features
    out = {}
    for p in people:
        if progress is not None:
            progress(p)
        held = np.array(sorted(person.index[person == p]), dtype=np.int64)
        train, heldout = whole_reaches(demos, contexts, reaches, held, sources)
        t0 = time.perf_counter()
        result = fit_matching(phi[~np.isin(feature_reach, held)], train, heldout, matching_settings(learn, planner))
        out[p] = FoldCost(result.weights, result.normaliser, result.identifiable, time.perf_counter() - t0)
    return out


@dataclass(frozen=True)
class Candidates:
    """A reach's candidate goals: ``names`` (G,), hand ``targets`` (G, 3) in m and the true goal's index."""

    names: list[str]
    targets: np.ndarray
    truth: int


def reach_task(take: str) -> str | None:
    """The task letter of a UE ADL take name (``ADL001FR1`` → ``F``), None for another name."""
    m = _ADL_TAKE.match(str(take))
    return m["task"] if m else None


def object_candidates(objects: tuple[list[str], np.ndarray], true_object: str, where: str) -> Candidates:
    """The objects of a reach's context as its candidates, the reaches table's ``object`` the true one."""
    names, positions = objects
    if str(true_object) not in names:
        raise InputError(f"{where}: object {true_object!r} is not among the context's objects ({', '.join(names)})")
    return Candidates(list(names), np.asarray(positions, dtype=float), names.index(str(true_object)))


def end_candidates(start: np.ndarray, task: str, mirrored: bool, training: pd.DataFrame) -> Candidates:
    """The candidates of a reach without objects: its start hand position (3,) plus the mean hand displacement
    of the ``training`` reaches (columns task, mirrored, dx, dy, dz) of each task on the same side."""
    side = training[training["mirrored"] == mirrored]
    mean = side.groupby("task")[["dx", "dy", "dz"]].mean().sort_index()
    names = list(mean.index)
    if task not in names or len(names) < 2:
        raise InputError(
            f"training reaches: need reaches of every task on the reach's side, have {', '.join(names) or 'none'}"
        )
    return Candidates(names, np.asarray(start, dtype=float) + mean.to_numpy(), names.index(task))


def temperature_fit(regrets: list[np.ndarray], truths: list[int], grid: np.ndarray | None = None) -> float:
    """T maximising Σ log P(true goal) over the inferences ``regrets`` (each (G,)) with true goals ``truths``
    (the posterior's scale; the argmax does not depend on it): the best of a log-spaced grid, by default
    10⁻³ … 10³ times the regrets' median spread (max − min): the regrets are in the cost's units, which a
    learned normaliser sets (the fixtures' learned cost puts them in the thousands, and a fixed grid to 10⁴
    ended at its edge)."""
    from pipeline.prediction.goal import goal_posterior

    if not regrets:
        return 1.0
    if grid is None:
        spread = float(np.median([np.ptp(r) for r in regrets]))
        grid = (spread if spread > 0 else 1.0) * np.logspace(-3, 3, 61)
    loglik = [sum(np.log(max(goal_posterior(r, t)[k], 1e-300)) for r, k in zip(regrets, truths)) for t in grid]
    return float(grid[int(np.argmax(loglik))])


def infer_reach(
    q: np.ndarray,
    dt: float,
    ctx,
    candidates: Candidates,
    w: np.ndarray,
    fractions: tuple[float, ...],
    iterations: int,
    window: int = 40,
    every_s: float = 0.0,
    warm_iterations: int = 3,
    restart: bool = False,
    rest: bool = False,
    anchor_s: float = 0.0,
    start_s: float = 0.0,
    free_start: bool = False,
    explore: int = 0,
) -> list[dict]:
    """Rows (one per fraction and candidate) of one reach ``q`` (N, 15): the regret of the learned cost, the
    direction baselines' cosines and the seconds each inference took (V_g(ξ_0), computed once, apart).
    With ``every_s`` > 0 the inference streams as in ``predict``: an update every ``every_s`` s of the reach
    (and at each fraction), each warm-started from the previous one and polished ``warm_iterations`` times
    (the first from the quintic, ``iterations`` times); ``infer_s`` is then the median seconds of an update up
    to that fraction; ``restart``: each update also polishes the quintic ``warm_iterations`` times and keeps the
    cheaper completion (``infer_goal``); ``rest``: the completions end at rest at their goals; ``anchor_s``: the
    regret is V_g(ξ_t) − V_g(ξ_s) from the state s ≈ ``anchor_s`` s into the reach (0: from rest at ξ_0);
    ``start_s`` > 0: V_g(ξ_0) leaves ξ_0 with the state the reach's first ``start_s`` s show (``start_state``); ``free_start``: V_g(ξ_0) is the cheapest whole reach from ξ_0, its start velocity free; ``explore``: STOMP
    iterations before the polish of each V_g(ξ_0) plan (``start_plans``). The first update (each fraction's,
    with ``every_s`` 0) starts from both the V_g(ξ_0) plans and the quintic, and keeps the cheaper completion.
    With ``every_s`` 0, each fraction is inferred afresh, ``iterations`` times."""
    from pipeline.prediction.goal import (
        direction_scores,
        goal_configurations,
        hand_path,
        held_in,
        infer_goal,
        start_plans,
    )
    from pipeline.prediction.receding import prediction_waypoints

    n = len(q)
    held = held_in(q)
    goals, residual = goal_configurations(candidates.targets, q[0], ctx.active_body, held)
    t0 = time.perf_counter()
    anchor = min(int(round(anchor_s / dt)), n - 2)
    if start_s > 0:
        m = min(max(3, int(round(start_s / dt)) + 1), n - 1)
        v0, plans = start_plans(q[:m], goals, n, w, ctx, dt, held, iterations, rest, start_window=m, explore=explore)
    elif free_start:
        v0, plans = start_plans(q[0], goals, n, w, ctx, dt, held, iterations, rest, free_start=True, explore=explore)
    else:
        v0, plans = start_plans(q[: anchor + 1], goals, n, w, ctx, dt, held, iterations, rest, explore=explore)
    start_s = time.perf_counter() - t0
    hand = hand_path(q, ctx.active_body)
    at = {f: int(round(f * (n - 1))) for f in fractions}
    results, update_s = {}, {}
    if every_s > 0:
        last, warm, first = max(at.values()), plans, True
        schedule = sorted({int(i) for i in prediction_waypoints(n, dt, every_s) if i <= last} | set(at.values()))
        for t in schedule:
            t0 = time.perf_counter()
            result = infer_goal(
                q[: t + 1], goals, n, w, ctx, dt, iterations=iterations if first else warm_iterations,
                v_start=v0, held=held, window=window, warm=warm, restart=restart or first, rest=rest,
            )  # fmt: skip
            update_s[t], results[t], warm, first = time.perf_counter() - t0, result, result.completions, False
    else:
        for t in sorted(set(at.values())):
            t0 = time.perf_counter()
            results[t] = infer_goal(
                q[: t + 1], goals, n, w, ctx, dt, iterations=iterations, v_start=v0, held=held, window=window,
                warm=plans, restart=True, rest=rest,
            )  # fmt: skip
            update_s[t] = time.perf_counter() - t0
    rows = []
    for f in fractions:
        t = at[f]
        result = results[t]
        seconds = float(np.median([s for u, s in update_s.items() if u <= t]))
        displacement = direction_scores(hand[: t + 1], candidates.targets)
        velocity = direction_scores(hand[: t + 1], candidates.targets, velocity=True)
        for g, name in enumerate(candidates.names):
            rows.append(
                {
                    "fraction": float(f),
                    "waypoint": t,
                    "candidate": name,
                    "target_x": candidates.targets[g, 0],
                    "target_y": candidates.targets[g, 1],
                    "target_z": candidates.targets[g, 2],
                    "ik_residual_m": float(residual[g]),
                    "true_goal": g == candidates.truth,
                    "regret": float(result.regret[g]),
                    "direction_cosine": float(displacement[g]),
                    "velocity_cosine": float(velocity[g]),
                    "infer_s": seconds,
                    "start_s": start_s,
                }
            )
    return rows


@dataclass
class GoalsResult:
    """table: one row per reach, fraction and candidate (the ``goals`` contract); summary: accuracy per role,
    fraction and method; temperatures: fold → T fitted on its training rows."""

    table: pd.DataFrame
    summary: pd.DataFrame
    temperatures: dict[str, float]


METHODS = ("learned_cost", "direction", "velocity")


def _infer_job(job: tuple[tuple, dict]) -> list[dict]:
    args, options = job
    return infer_reach(*args, **options)


def _map(jobs: list[tuple], workers: int, progress: Callable[[int], None] | None):
    """infer_reach of every job, in order, in ``workers`` processes (BLAS single-threaded in each: its
    products are small and threads only contend)."""
    from threadpoolctl import threadpool_limits

    if workers <= 1 or len(jobs) <= 1:
        with threadpool_limits(limits=1, user_api="blas"):
            for job in jobs:
                out = _infer_job(job)
                if progress is not None:
                    progress(1)
                yield out
        return
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(max_workers=workers, initializer=_single_thread) as pool:
        for out in pool.map(_infer_job, jobs):
            if progress is not None:
                progress(1)
            yield out


def _single_thread() -> None:
    from threadpoolctl import threadpool_limits

    from pipeline.parallel import exit_with_parent

    exit_with_parent()
    threadpool_limits(limits=1, user_api="blas")


def _spread(items: list, k: int) -> list:
    """At most k of ``items``, evenly spaced (deterministic)."""
    if len(items) <= k:
        return list(items)
    return [items[i] for i in np.linspace(0, len(items) - 1, k).round().astype(int)]


def goal_experiment(
    demos: pd.DataFrame,
    contexts: pd.DataFrame,
    reaches: pd.DataFrame,
    costs: dict[str, FoldCost],
    *,
    heldout: set[int] | None = None,
    by: str = "active",
    fractions: tuple[float, ...] = FRACTIONS,
    iterations: int = 50,
    calibration: int = 8,
    window: int = 40,
    every_s: float = 0.0,
    warm_iterations: int = 3,
    restart: bool = False,
    rest: bool = False,
    anchor_s: float = 0.0,
    start_s: float = 0.0,
    free_start: bool = False,
    explore: int = 0,
    workers: int = 1,
    sources: tuple[str, str, str] = ("demos", "contexts", "reaches"),
    progress: Callable[[int], None] | None = None,
) -> GoalsResult:
    """Goal inference on every whole reach. ``costs``: {"all": one cost} with ``heldout`` its held-out
    reach ids (the others are its training reaches), or person → the cost learned without them (``fold_costs``;
    each person's reaches are held out, up to ``calibration`` of the others' are its training rows). The
    temperature of each fold is fitted on its training rows only; candidates as the module says. ``workers``
    processes share the reaches (the result does not depend on how many); ``every_s``, ``warm_iterations``, ``restart``,
    ``rest``, ``anchor_s``, ``start_s``, ``free_start``, ``explore``: the inference of ``infer_reach`` (``every_s`` 0: each fraction afresh)."""
    from pipeline.prediction.goal import goal_posterior, hand_path
    from pipeline.segment.context_table import context_objects, contexts_by_demo
    from pipeline.segment.tables import demo_arrays

    whole = demos[demos["cut"] == 0]
    if whole.empty:
        raise InputError(f"{sources[0]}: no whole reach (cut 0)")
    ids, reach_ids, q, dt = demo_arrays(whole, sources[0])
    ctx = contexts_by_demo(contexts, sources[1])
    rows_by_demo = contexts.set_index("demo_id")
    info = reaches.set_index("reach_id")
    person = person_of_reach(reaches, by)
    keep = [i for i, d in enumerate(ids) if ctx.get(int(d)) is not None]
    index = {int(reach_ids[i]): i for i in keep}
    ends = pd.DataFrame(
        [
            {
                "reach_id": int(reach_ids[i]),
                "task": reach_task(info.loc[int(reach_ids[i]), "take"]),
                "mirrored": bool(rows_by_demo.loc[int(ids[i]), "mirrored"]),
                **dict(
                    zip(("dx", "dy", "dz"), *np.diff(hand_path(q[i][[0, -1]], ctx[int(ids[i])].active_body), axis=0))
                ),
            }
            for i in keep
        ]
    )
    if set(costs) == {"all"}:
        held = set(map(int, heldout or ()))
        folds = {"all": ([r for r in index if r in held], [r for r in index if r not in held])}
    else:
        folds = {}
        for p in costs:
            mine = [r for r in index if person.get(r) == p]
            others = [r for r in index if person.get(r) != p]
            folds[p] = (mine, others)
    # by name: infer_reach's options are many, and a tuple shifted by one would pass silently
    options = {
        "window": window,
        "every_s": every_s,
        "warm_iterations": warm_iterations,
        "restart": restart,
        "rest": rest,
        "anchor_s": anchor_s,
        "start_s": start_s,
        "free_start": free_start,
        "explore": explore,
    }
    rows, temperatures = [], {}
    for fold, (evaluated, training) in folds.items():
        cost = costs[fold]
        w = cost.weights / cost.normaliser
        train_ends = ends[ends["reach_id"].isin(training)]
        scored = [(r, "heldout") for r in evaluated]
        if fold == "all":
            scored += [(r, "train") for r in training]
        else:
            scored += [(r, "train") for r in _spread(training, calibration)]
        jobs, meta = [], []
        for r, role in scored:
            i = index[r]
            demo_id = int(ids[i])
            names, objects = context_objects(rows_by_demo.loc[demo_id].to_dict())
            where = f"{sources[2]}: reach {r}"
            if names:
                cand = object_candidates((names, objects), info.loc[r, "object"], where)
            else:
                task = reach_task(info.loc[r, "take"])
                if task is None:
                    raise InputError(
                        f"{where}: no objects in its context and take {info.loc[r, 'take']!r} names no task "
                        "(F|A as in ADL001FR1): no candidate goals"
                    )
                start = hand_path(q[i][:1], ctx[demo_id].active_body)[0]
                # a reach's own end is never its candidate: the training reaches of the fold exclude it
                mirrored = bool(rows_by_demo.loc[demo_id, "mirrored"])
                cand = end_candidates(start, task, mirrored, train_ends[train_ends["reach_id"] != r])
            jobs.append(((q[i], float(dt[i]), ctx[demo_id], cand, w, fractions, iterations), options))
            meta.append(
                {"reach_id": r, "demo_id": demo_id, "take": str(info.loc[r, "take"]), "person": str(person.get(r))}
                | {"fold": fold, "role": role}
            )
        fold_rows = []
        for m, rows_of_reach in zip(meta, _map(jobs, workers, progress)):
            fold_rows += [m | row for row in rows_of_reach]
        frame = pd.DataFrame(fold_rows)
        groups = list(frame.groupby(["reach_id", "fraction"], sort=False))
        train = [
            (g["regret"].to_numpy(), int(np.argmax(g["true_goal"].to_numpy())))
            for (_, _), g in groups
            if g["role"].iloc[0] == "train"
        ]
        temperatures[fold] = temperature_fit([a for a, _ in train], [b for _, b in train])
        posterior = np.zeros(len(frame))
        chosen = np.zeros(len(frame), dtype=bool)
        for (_, _), g in groups:
            p = goal_posterior(g["regret"].to_numpy(), temperatures[fold])
            posterior[frame.index.get_indexer(g.index)] = p
            chosen[frame.index.get_indexer(g.index[[int(np.argmax(p))]])] = True
        frame["temperature"] = temperatures[fold]
        frame["posterior"] = posterior
        frame["chosen"] = chosen
        rows.append(frame)
    table = pd.concat(rows, ignore_index=True)
    return GoalsResult(table, summarise_goals(table), temperatures)


def _argmax_is_true(rows: pd.DataFrame, column: str) -> bool:
    return bool(rows["true_goal"].to_numpy()[int(np.argmax(rows[column].to_numpy()))])


def summarise_goals(table: pd.DataFrame) -> pd.DataFrame:
    """Per role (with one cost also ``all``: every reach), fraction and method: reaches, accuracy (the argmax is the true goal), chance (mean 1/G) and,
    for the learned cost, the mean log posterior and mean posterior of the true goal and the median seconds of
    one inference."""
    out = []
    groups = list(table.groupby(["role", "fraction"], sort=True))
    if "fold" in table and set(table["fold"]) == {"all"} and table["role"].nunique() > 1:
        # one cost: its training and held-out reaches together (each reach once)
        groups += [(("all", f), g) for f, g in table.groupby("fraction", sort=True)]
    for (role, fraction), g in groups:
        # a training reach calibrates several folds: one inference per fold and reach
        per = g.groupby(["fold", "reach_id"] if "fold" in g else ["reach_id"], sort=False)
        n = per.ngroups
        chance = float(per.size().rdiv(1.0).mean())
        for method, column in (
            ("learned_cost", "posterior"),
            ("direction", "direction_cosine"),
            ("velocity", "velocity_cosine"),
        ):
            right = per.apply(_argmax_is_true, column=column)
            row = {
                "role": role,
                "fraction": fraction,
                "method": method,
                "reaches": n,
                "accuracy": float(right.mean()),
                "chance": chance,
            }
            if method == "learned_cost":
                row["mean_log_p_true"] = float(np.log(np.maximum(g.loc[g["true_goal"], "posterior"], 1e-300)).mean())
                # calibration: equal to the accuracy on average when the posterior is calibrated
                row["mean_p_true"] = float(g.loc[g["true_goal"], "posterior"].mean())
                row["median_infer_s"] = float(per["infer_s"].first().median())
            out.append(row)
    return pd.DataFrame(out)
