"""Trajectory matching as a learner: multi-start search of J, choice among its minima, held-out NLL.

``fit_matching`` is to ``pipeline.ioc.matching`` what ``pi_irl`` is to its loss: from the training
reaches (and the held-out ones, for the NLL) to one set of weights on the simplex.

* Models: each whole reach, trimmed by ``trim`` waypoints and with its pelvis frozen, gets the
  quadratic models of the identifiable features (``matching.build_demo``) in the normaliser's units.
  The error variance S is the demonstrations' white-error estimate, floored at ``noise_floor_deg``.
* Starts: uniform weights and each smoothness feature (nearly) alone; L-BFGS on log v from each
  (``matching.search_starts``). With more than ``start_reaches`` training reaches the starts search J
  of a seeded choice of that many, their minima are compared there (below), and only the one chosen
  goes on, from where it ended, to J of all the reaches: the starts' and the choice's cost stop growing
  with the reaches, and the search on every reach is one, not one per compared minimum.
* Choice: J has local minima within ~0.3 % of each other, some far from the demonstrators' weights.
  Of the minima within ``select_tolerance`` of the lowest J (``compared_minima``), the one whose plans
  (``pipeline.planning.reach``, the planner ``evaluate`` uses) come closest to the *training* reaches
  (mean DTW over at most ``select_max_reaches``) is kept. The plans are most of learn's time, so the
  minima race (``successive_elimination``): all are planned on the same first ``select_min_reaches``
  reaches, then reach by reach, and a minimum whose plans are further than the leader's by more than
  ``select_race_z`` standard errors of their paired differences is planned no more. Nothing here sees a
  true weight.
* NLL: the Gaussian error model's, per joint value, at the training offsets; None without reaches.
* Intervals (``bootstrap`` > 0): J is minimised again on ``bootstrap`` resamples of the training reaches,
  or of the training people when there are ≥ 3 (``pipeline.ioc.bootstrap``), each from the chosen minimum
  and with the error model S and the normaliser of the whole sample; the percentile interval of those
  minima at ``bootstrap_level`` is ``weight_lo``/``weight_hi``. It measures how firmly the data pin the
  chosen minimum, not the uncertainty of the choice among minima.

BLAS runs single-threaded here and in the workers: the work is many small banded solves and
products, which a multi-threaded BLAS slows down by several times on a loaded or 2-core machine.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
import pandas as pd
from threadpoolctl import threadpool_limits

from pipeline.errors import InputError
from pipeline.evaluation import reach_errors
from pipeline.features import FEATURE_NAMES, PARTNER_FEATURES
from pipeline.features.context import Context
from pipeline.ioc.bootstrap import percentile_interval, resample_groups, resampling_unit
from pipeline.ioc.difference_scale import DifferenceMoments, difference_moments
from pipeline.ioc.matching import (
    MatchingRun,
    build_demo,
    freeze_pelvis,
    matching_loss,
    noise_std,
    refit_resamples,
    search_starts,
)
from pipeline.ioc.plan_refinement import Refinement, plan_task, refine_on_plans
from pipeline.ioc.successive_elimination import successive_elimination
from pipeline.parallel import Executor, exit_with_parent, parallel_map
from pipeline.planning.reach import PLANNER_DEFAULTS, plan_reach
from pipeline.segment.context_table import contexts_by_demo
from pipeline.segment.tables import demo_arrays

#: the starts of the multi-start search: uniform weights and each smoothness feature (nearly) alone
START_FEATURES = tuple(name for name in FEATURE_NAMES if name.startswith("smoothness/"))


@dataclass(frozen=True)
class Reaches:
    """Whole reaches: trajectories q ``(N, 15)``, time steps, contexts and subjects (take, active)."""

    q: list[np.ndarray]
    dt: list[float]
    ctx: list[Context]
    subject: list[tuple[str, str]]

    def __len__(self) -> int:
        return len(self.q)


@dataclass(frozen=True)
class MatchingSettings:
    """The learn section's matching parameters (see params.yaml); ``planner``: the selection's planner."""

    trim: tuple[int, int] = (2, 6)
    offset_std_deg: float = 5.0
    noise_floor_deg: float = 0.01
    kink_step: float = 0.01
    iterations: int = 150
    select_tolerance: float = 0.02
    select_max_reaches: int = 20
    select_min_reaches: int = 4
    select_race_z: float = 3.0
    start_reaches: int = 20
    workers: int = 1
    executor: str = "local"
    scheduler: str = ""
    seed: int = 0
    planner: dict = field(default_factory=lambda: dict(PLANNER_DEFAULTS))
    bootstrap: int = 0
    bootstrap_level: float = 0.9
    bootstrap_unit: str = "auto"
    refine: str = "auto"
    refine_iterations: int = 2
    refine_boundary: str = "ends"
    refine_boundary_iterations: int = 6
    refine_polish: int = 60
    refine_max_reaches: int = 60

    @property
    def parallel(self) -> Executor:
        """Where the models, starts and plans run (``pipeline.parallel``)."""
        return Executor(self.executor, self.scheduler, self.workers)


@dataclass(frozen=True)
class MatchingResult:
    """weights ``(F,)`` on the simplex over FEATURE_NAMES in normalised units (0 where not identifiable),
    normaliser and identifiable ``(F,)`` (``difference_normaliser`` of the sampled features); runs: every
    start's search (with more than ``start_reaches`` training reaches: on the subset, but the chosen one
    continued on every reach; each run's ``n_values`` says over how many joint values its J ran); chosen:
    the start kept; planned_dtw: mean training-plan DTW (m) of each compared
    minimum planned, over the first planned_reaches[start] reaches (none planned when one minimum is
    compared); loss: J per joint value there; train/heldout/uniform NLL per joint value (None without
    reaches to score); noise_std ``(9,)`` rad; subjects and their offsets ``(S, 9)`` rad; n_train and
    n_heldout reaches, n_values training joint values (J / n_values is ``loss``); with a bootstrap, the
    interval weight_lo, weight_hi ``(F,)`` (0 where not identifiable), its unit ("reach" or "person") and
    the resamples' weights ``(B, F)``, and their searches."""

    weights: np.ndarray
    normaliser: np.ndarray
    identifiable: np.ndarray
    runs: list[MatchingRun]
    chosen: str
    planned_dtw: dict[str, float]
    loss: float
    train_nll: float
    heldout_nll: float | None
    uniform_nll: float | None
    noise_std: np.ndarray
    subjects: list[tuple[str, str]]
    offsets: np.ndarray
    n_train: int
    n_heldout: int
    n_values: int
    planned_reaches: dict[str, int] = field(default_factory=dict)
    weight_lo: np.ndarray | None = None
    weight_hi: np.ndarray | None = None
    bootstrap_unit: str | None = None
    bootstrap_weights: np.ndarray | None = None
    bootstrap_runs: list[MatchingRun] | None = None
    refinement: Refinement | None = None

    @property
    def run(self) -> MatchingRun:
        return next(r for r in self.runs if r.start == self.chosen)


def whole_reaches(
    demos: pd.DataFrame, contexts: pd.DataFrame, reaches: pd.DataFrame, held: np.ndarray, sources: tuple[str, str, str]
) -> tuple[Reaches, Reaches]:
    """The whole reaches (cut 0) with a partner of the segment tables demos, contexts and reaches (their
    file names in ``sources``, for errors), split into training and held out (reach ids ``held``)."""
    demos_source, contexts_source, reaches_source = sources
    demos = demos[demos["cut"] == 0]
    if demos.empty:
        raise InputError(f"{demos_source}: no whole reach (cut 0) to learn from")
    by_demo = contexts_by_demo(contexts, contexts_source)
    reaches = reaches.set_index("reach_id")
    ids, reach, q, dt = demo_arrays(demos, demos_source)
    ok = np.array([by_demo.get(int(i)) is not None for i in ids])
    unknown = sorted(set(map(int, reach)) - set(reaches.index))
    if unknown:
        raise InputError(f"{reaches_source}: no row for reach_id {unknown[:5]} of {demos_source}")
    subject = [(reaches.loc[int(r), "take"], reaches.loc[int(r), "active"]) for r in reach]
    out = []
    for mask in (ok & ~np.isin(reach, held), ok & np.isin(reach, held)):
        idx = np.flatnonzero(mask)
        out.append(
            Reaches(
                q=list(q[idx]),
                dt=[float(dt[i]) for i in idx],
                ctx=[by_demo[int(ids[i])] for i in idx],
                subject=[subject[i] for i in idx],
            )
        )
    if not len(out[0]):
        raise InputError(f"{demos_source}: no whole training reach with a partner to learn from")
    return out[0], out[1]


def compared_minima(runs: list[MatchingRun], tolerance: float) -> list[MatchingRun]:
    """The runs whose J is within ``tolerance`` (a fraction) of the lowest, lowest J first, one per
    minimum: a run whose weights coincide with a lower one's (cosine > 0.999) reached the same minimum."""
    lowest = min(r.loss for r in runs)
    compared: list[MatchingRun] = []
    for r in sorted(runs, key=lambda r: r.loss):
        same = any(
            r.weights @ c.weights / np.linalg.norm(r.weights) / np.linalg.norm(c.weights) > 0.999 for c in compared
        )
        if r.loss <= lowest + tolerance * abs(lowest) and not same:
            compared.append(r)
    return compared


def _single_threaded() -> None:
    exit_with_parent()
    threadpool_limits(1)


def _plan_dtw(q, w, normaliser, ctx, dt, planner, seed) -> float:
    plan = plan_reach(q, w, normaliser, ctx, dt, planner, np.random.default_rng(seed))
    return reach_errors(plan, q, ctx.active_body)["dtw_m"]


def _pool_map(
    fn: Callable, tasks: list, pool: ProcessPoolExecutor | Executor | None, progress: Callable | None
) -> list:
    """fn over tasks, in order: in the local ``pool``'s processes when there is one and there are several tasks,
    on the Dask cluster when ``pool`` is a dask Executor (its workers persist across calls), else here."""
    out = []
    if isinstance(pool, Executor):
        values: Iterable = parallel_map(fn, tasks, pool, single_threaded=True)
    elif pool is not None and len(tasks) > 1:
        values = pool.map(fn, *zip(*tasks))
    else:
        values = (fn(*task) for task in tasks)
    for value in values:
        out.append(value)
        if progress:
            progress(value)
    return out


def _planned_dtw(
    compared: list[MatchingRun],
    train: Reaches,
    normaliser: np.ndarray,
    features: np.ndarray,
    settings: MatchingSettings,
    pool: ProcessPoolExecutor | Executor | None,
    progress: Callable | None,
) -> tuple[str, dict[str, float], dict[str, int]]:
    """The compared minimum whose plans come closest to the training reaches, by successive elimination;
    the mean DTW (m) between the reaches and the plans of each minimum planned, and on how many reaches."""
    weights = []
    for r in compared:
        w = np.zeros(len(FEATURE_NAMES))
        w[features] = r.weights
        weights.append(w)

    def score(jobs: list[tuple[int, int]]) -> list[float]:
        tasks = [
            (train.q[i], weights[c], normaliser, train.ctx[i], float(train.dt[i]), settings.planner, [settings.seed, i])
            for c, i in jobs
        ]
        return _pool_map(_plan_dtw, tasks, pool, progress)

    chosen, scores = successive_elimination(
        score,
        len(compared),
        min(len(train), settings.select_max_reaches),
        settings.select_race_z,
        settings.select_min_reaches,
        batch_jobs=settings.workers,
    )
    planned = {r.start: v for r, v in zip(compared, scores) if v}
    return (
        compared[chosen].start,
        {start: float(np.mean(v)) for start, v in planned.items()},
        {start: len(v) for start, v in planned.items()},
    )


def fit_matching(
    phi_train: np.ndarray | DifferenceMoments,
    train: Reaches,
    heldout: Reaches,
    settings: MatchingSettings,
    progress: Callable[[str, int], Callable | None] | None = None,
) -> MatchingResult:
    """Weights by trajectory matching on the whole reaches ``train``, with the normaliser and identifiable
    features of the sampled features ``phi_train`` ``(D, K+1, F)`` of the training demonstrations (or
    their :class:`DifferenceMoments`, summed take by take, which are all the fit needs of them);
    ``heldout`` (may be empty) is only scored. ``progress(stage, total)`` may return a per-item callback
    for the stages "models", "starts" and "plans"."""
    if not len(train):
        raise InputError("trajectory matching needs at least one training reach with a partner")
    # one pool for the models and the plans: the plans race in many small batches, and a worker loads the
    # numba kernels once, not once a batch
    pool: ProcessPoolExecutor | Executor | None = None
    if settings.executor == "dask":
        pool = settings.parallel
    elif settings.workers > 1:
        pool = ProcessPoolExecutor(settings.workers, initializer=_single_threaded)
    try:
        with threadpool_limits(1):
            return _fit(phi_train, train, heldout, settings, pool, progress or (lambda stage, total: None))
    finally:
        if isinstance(pool, ProcessPoolExecutor):
            pool.shutdown()


def _fit(
    phi_train,
    train: Reaches,
    heldout: Reaches,
    settings: MatchingSettings,
    pool: ProcessPoolExecutor | Executor | None,
    progress,
) -> MatchingResult:
    moments = phi_train if isinstance(phi_train, DifferenceMoments) else difference_moments(phi_train)
    normaliser, identifiable = moments.normaliser()
    features = np.flatnonzero(identifiable)
    first, last = settings.trim
    windows = {
        name: [freeze_pelvis(x[first : x.shape[0] - last]) for x in part.q]
        for name, part in (("train", train), ("heldout", heldout))
    }
    # below the floor, the error is the model's (resampling, one Newton step), not the demonstrations'
    noise_var = np.maximum(noise_std(windows["train"]), np.deg2rad(settings.noise_floor_deg)) ** 2
    subjects = sorted(set(train.subject))
    offset_std = np.deg2rad(settings.offset_std_deg)
    tasks = [
        (x, c, float(dt), features, normaliser[features], subjects.index(s), noise_var, 2, settings.kink_step)
        for name, part in (("train", train), ("heldout", heldout))
        for x, c, dt, s in zip(windows[name], part.ctx, part.dt, part.subject)
        if s in subjects
    ]
    models = _pool_map(build_demo, tasks, pool, progress("models", len(tasks)))
    demos, held = models[: len(train)], models[len(train) :]

    starts = {"uniform": np.ones(len(features))}
    starts |= {
        name: np.eye(len(features))[features.tolist().index(FEATURE_NAMES.index(name))] + 1e-2
        for name in START_FEATURES
        if FEATURE_NAMES.index(name) in features
    }
    # with more reaches than start_reaches the starts search J of a seeded subset, and their minima race there:
    # the starts and the race then cost the same at any number of reaches, and only the winner sees them all
    subset = None
    if len(demos) > settings.start_reaches:
        subset = np.sort(np.random.default_rng(settings.seed).choice(len(demos), settings.start_reaches, replace=False))
    runs = search_starts(
        demos if subset is None else [demos[i] for i in subset],
        noise_var,
        len(subjects),
        starts,
        max_iter=settings.iterations,
        offset_std=offset_std,
        workers=settings.parallel,
        progress=progress("starts" if subset is None else "starts on a subset", len(starts)),
    )
    compared = compared_minima(runs, settings.select_tolerance)
    n_plans = len(compared) * min(len(train), settings.select_max_reaches) if len(compared) > 1 else 0
    chosen, dtw, n_planned = _planned_dtw(
        compared, train, normaliser, features, settings, pool, progress("plans", n_plans)
    )
    if subset is not None:
        winner = next(r for r in runs if r.start == chosen)
        (refined,) = search_starts(
            demos,
            noise_var,
            len(subjects),
            # an L-BFGS end may underflow a weight to 0; a start must be positive
            {chosen: np.maximum(winner.weights, 1e-300)},
            max_iter=settings.iterations,
            offset_std=offset_std,
            workers=settings.parallel,
            progress=progress("the chosen minimum on every reach", 1),
        )
        runs = [refined if r.start == chosen else r for r in runs]
    run = next(r for r in runs if r.start == chosen)
    refinement = None
    if refines(settings.refine, features):
        refinement = _refine(
            run, train, normaliser, features, noise_var, subjects, offset_std, settings, pool, progress
        )
        loss, _, _ = matching_loss(np.maximum(refinement.weights, 1e-300), demos, noise_var, len(subjects), offset_std)
        run = replace(run, weights=refinement.weights, loss=loss)
        runs = [run if r.start == chosen else r for r in runs]

    n_train = sum(d.y.size for d in demos)
    _, _, offsets = matching_loss(run.weights, demos, noise_var, len(subjects), offset_std)
    const = 0.5 * float(np.mean(np.log(2 * np.pi * noise_var)))  # the Gaussian's normalising term per value

    def nll(v, scored):  # per joint value, at the training offsets
        if not scored:
            return None
        loss, _, _ = matching_loss(v, scored, noise_var, len(subjects), offset_std, offsets=offsets)
        return 0.5 * (loss - float(np.sum(offsets**2)) / offset_std**2) / sum(d.y.size for d in scored) + const

    weights = np.zeros(len(FEATURE_NAMES))
    weights[features] = run.weights
    interval: dict[str, Any] = {}
    if settings.bootstrap > 0:
        unit = resampling_unit(np.array([active for _, active in train.subject]), settings.bootstrap_unit)
        groups = [active for _, active in train.subject] if unit == "person" else np.arange(len(demos))
        resamples = resample_groups(
            np.asarray(groups), settings.bootstrap, np.random.default_rng([settings.seed, settings.bootstrap])
        )
        refits = refit_resamples(
            demos,
            noise_var,
            len(subjects),
            resamples,
            run.weights,
            max_iter=settings.iterations,
            offset_std=offset_std,
            workers=settings.parallel,
            progress=progress("bootstrap", len(resamples)),
        )
        draws = np.zeros((len(refits), len(FEATURE_NAMES)))
        draws[:, features] = [r.weights for r in refits]
        lo, hi = percentile_interval(draws, settings.bootstrap_level)
        interval = dict(
            weight_lo=lo,
            weight_hi=hi,
            bootstrap_unit=unit,
            bootstrap_weights=draws,
            bootstrap_runs=refits,
        )
    return MatchingResult(
        weights=weights,
        normaliser=normaliser,
        identifiable=identifiable,
        runs=runs,
        chosen=chosen,
        planned_dtw=dtw,
        planned_reaches=n_planned,
        loss=run.loss / n_train,
        train_nll=nll(run.weights, demos),
        heldout_nll=nll(run.weights, held),
        uniform_nll=nll(np.full(len(features), 1.0 / len(features)), held),
        noise_std=np.sqrt(noise_var),
        subjects=subjects,
        offsets=offsets,
        n_train=len(demos),
        n_heldout=len(held),
        n_values=n_train,
        refinement=refinement,
        **interval,
    )


#: ``refine`` values: ``auto`` refines exactly when a partner feature (distance, visibility) is identifiable
REFINES = ("auto", "none", "plans")


def refines(refine: str, features: np.ndarray) -> bool:
    """Whether the chosen minimum is refined on the plans, for ``refine`` and the identifiable ``features``
    (indices into FEATURE_NAMES). ``auto``: when a partner feature is among them. The refinement exists for
    the weights J cannot see, the human-aware ones (its reason: datasets/fixtures/README.md); with no partner
    it can only re-fit the plans' end velocities, which on reaches cut mid-motion are the person's, and on
    the UE ADL set (one person, no partner) it made leave-one-person-out worse (pooled 0.00798 → 0.00971 m)."""
    if refine not in REFINES:
        raise ValueError(f"refine: expected one of {', '.join(REFINES)}, got {refine!r}")
    if refine == "auto":
        return bool(set(np.asarray(features).tolist()) & {FEATURE_NAMES.index(n) for n in PARTNER_FEATURES})
    return refine == "plans"


def refinement_reaches(subject: list, n: int, seed: int) -> np.ndarray:
    """The training reaches the refinement plans, sorted: all of them if there are at most ``n``, else ``n``
    drawn from ``seed``, each person's reaches in a random order and the people taking turns, so that every
    person keeps a share. P(v) is a mean over reaches, and each of its steps plans every reach it holds: a
    subset bounds learn's time at study scale, while the weights it steers are a few dozen numbers."""
    if len(subject) <= n:
        return np.arange(len(subject))
    rng = np.random.default_rng([seed, n])
    people = sorted(set(subject), key=str)
    turns = np.empty(len(subject))  # a reach's place in its person's random order, ties broken at random
    for person in people:
        mine = np.flatnonzero([s == person for s in subject])
        turns[mine] = rng.permutation(len(mine)) + rng.random()
    return np.sort(np.argsort(turns, kind="stable")[:n])


def _refine(
    run: MatchingRun,
    train: Reaches,
    normaliser: np.ndarray,
    features: np.ndarray,
    noise_var: np.ndarray,
    subjects: list,
    offset_std: float,
    settings: MatchingSettings,
    pool: ProcessPoolExecutor | Executor | None,
    progress,
) -> Refinement:
    """The chosen minimum refined on the planner's plans of the training reaches (``plan_refinement``): first
    with the planner's boundary for ``refine_iterations`` steps, then with ``refine_boundary`` for
    ``refine_boundary_iterations``; on at most ``refine_max_reaches`` of the training reaches
    (:func:`refinement_reaches`)."""
    # its own polish: 60 iterations cost 3.5x less than the planner's 200 and move a plan's DTW by <= 2.5 %
    planner = dict(settings.planner, polish_iterations=settings.refine_polish)
    first = str(planner.get("boundary", PLANNER_DEFAULTS["boundary"]))
    stages = [(first, settings.refine_iterations)]
    if settings.refine_boundary != first:
        stages.append((settings.refine_boundary, settings.refine_boundary_iterations))
    tick = progress("refinement plans", 0)
    chosen = refinement_reaches(list(train.subject), settings.refine_max_reaches, settings.seed)

    def plan_map(v, boundary, sensitivity):
        tasks = [
            (
                train.q[i],
                v,
                features,
                normaliser,
                train.ctx[i],
                float(train.dt[i]),
                planner,
                [settings.seed, i],
                boundary,
                sensitivity,
            )
            for i in chosen
        ]
        return _pool_map(plan_task, tasks, pool, tick)

    return refine_on_plans(
        np.maximum(run.weights, 0.0),
        [train.q[i] for i in chosen],
        np.array([subjects.index(train.subject[i]) for i in chosen]),
        len(subjects),
        np.sqrt(noise_var),
        offset_std,
        stages,
        plan_map,
    )
