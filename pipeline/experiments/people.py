"""Leave-one-person-out: does a cost learned from some people predict how another person reaches?

For each person p of a segment output with at least three people: learn the weights by trajectory matching
(``pipeline.ioc.trajectory_matching.fit_matching``, the default learner) on the whole reaches of everyone
else, with the sampled features of their demonstrations; then replan every whole reach of p by the learned
cost and by every baseline (``pipeline.evaluation.replan``). A person is the reaching (``active``) person's
name, or with ``by="subject"`` one person in one take (take/active), for sets whose people are named only
within a take.

The per-reach table follows the ``evaluation`` contract (plus ``person``); the summary has, per person and
method, the median DTW between joint-centre paths, the median wrist-path error and the median goal error,
with the seconds the fold's learning and replanning took.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from pipeline.errors import InputError
from pipeline.evaluation.replan import METHODS, replan_reaches
from pipeline.ioc.trajectory_matching import (
    MatchingResult,
    MatchingSettings,
    fit_matching,
    whole_reaches,
)
from pipeline.planning.reach import PLANNER_DEFAULTS
from pipeline.segment.context_table import contexts_by_demo
from pipeline.segment.tables import demo_arrays

MIN_PEOPLE = 3


@dataclass
class PeopleResult:
    """per_reach: one row per held-out reach and method; summary: one row per person and method; weights:
    person → the weights learned without them (34,); plans: demo id → method → trajectory (N, 15); fits:
    person → ``fit_diagnostics`` of their fold."""

    per_reach: pd.DataFrame
    summary: pd.DataFrame
    weights: dict[str, np.ndarray]
    plans: dict[int, dict[str, np.ndarray]]
    fits: dict[str, dict] = field(default_factory=dict)


def fit_diagnostics(result: MatchingResult) -> dict:
    """What a fold's learner saw, to tell a bad fit from a bad cost: the start chosen, the mean DTW (m) of the
    compared minima's plans of the training reaches, J per joint value, the white-error std per body joint
    (deg; the floor where the data are smoother) and each training subject's fitted offset (deg)."""
    return {
        "chosen": result.chosen,
        "planned_dtw_train_m": dict(result.planned_dtw),
        "loss_per_value": result.loss,
        "train_nll": result.train_nll,
        "heldout_nll": result.heldout_nll,
        "noise_std_deg": [float(x) for x in np.rad2deg(result.noise_std)],
        "offsets_deg": {
            f"{take}/{active}": [round(float(x), 3) for x in np.rad2deg(o)]
            for (take, active), o in zip(result.subjects, result.offsets)
        },
        "n_train": result.n_train,
    }


def person_of_reach(reaches: pd.DataFrame, by: str = "active") -> pd.Series:
    """The person of each reach (index reach_id): its ``active`` name, or ``take/active`` with by="subject"."""
    if by == "active":
        people = reaches["active"].astype(str)
    elif by == "subject":
        people = reaches["take"].astype(str) + "/" + reaches["active"].astype(str)
    else:
        raise InputError(f"--by: expected 'active' or 'subject', got {by!r}")
    return pd.Series(people.to_numpy(), index=reaches["reach_id"].to_numpy(), name="person")


def held_out_people(reaches: pd.DataFrame, by: str, source: str, what: str) -> tuple[pd.Series, list[str]]:
    """The person of each reach (``person_of_reach``) and the sorted people, or an InputError naming ``source``
    when there are fewer than MIN_PEOPLE to hold out one by one (``what``: the experiment, for the message)."""
    person = person_of_reach(reaches, by)
    people = sorted(person.unique())
    if len(people) < MIN_PEOPLE:
        raise InputError(
            f"{source}: {what} needs at least {MIN_PEOPLE} people, found "
            f"{len(people)} ({', '.join(people)}); with people named per take, try --by subject"
        )
    return person, people


def matching_settings(learn: dict, planner: dict) -> MatchingSettings:
    """The learner's settings from the learn section of params.yaml and the planner section (``planner``)."""
    return MatchingSettings(
        trim=tuple(int(t) for t in learn["trim"]),
        offset_std_deg=float(learn["offset_std_deg"]),
        noise_floor_deg=float(learn["noise_floor_deg"]),
        kink_step=float(learn["kink_step"]),
        iterations=int(learn["matching_iterations"]),
        select_tolerance=float(learn["select_tolerance"]),
        select_max_reaches=int(learn["select_max_reaches"]),
        select_min_reaches=int(learn.get("select_min_reaches", 4)),
        select_race_z=float(learn.get("select_race_z", 3.0)),
        start_reaches=int(learn.get("start_reaches", 20)),
        workers=int(learn["workers"]),
        executor=str(learn.get("executor", "local")),
        scheduler=str(learn.get("scheduler") or ""),
        seed=int(learn["seed"]),
        planner={k: planner.get(k, v) for k, v in PLANNER_DEFAULTS.items()},
        refine=str(learn.get("refine", "auto")),
        refine_iterations=int(learn.get("refine_iterations", 2)),
        refine_boundary_iterations=int(learn.get("refine_boundary_iterations", 6)),
        refine_boundary=str(learn.get("refine_boundary", "ends")),
        refine_polish=int(learn.get("refine_polish", 60)),
        refine_max_reaches=int(learn.get("refine_max_reaches", 60)),
    )


def summarise(per_reach: pd.DataFrame, seconds: dict[str, dict[str, float]]) -> pd.DataFrame:
    """Per person and method: reaches, median DTW, wrist and goal error (m), and the fold's learn and replan
    seconds; methods in METHODS order."""
    summary = (
        per_reach.groupby(["person", "method"], sort=False)
        .agg(
            reaches=("demo_id", "size"),
            dtw_m=("dtw_m", "median"),
            wrist_error_m=("wrist_error_m", "median"),
            goal_error_m=("goal_error_m", "median"),
        )
        .reset_index()
    )
    summary["learn_s"] = summary["person"].map(lambda p: seconds[p]["learn"])
    summary["replan_s"] = summary["person"].map(lambda p: seconds[p]["replan"])
    order = {m: k for k, m in enumerate(METHODS)}
    return summary.sort_values(
        ["person", "method"], key=lambda c: c.map(order) if c.name == "method" else c, kind="stable"
    ).reset_index(drop=True)


def leave_one_person_out(
    demos: pd.DataFrame,
    contexts: pd.DataFrame,
    reaches: pd.DataFrame,
    features: tuple[np.ndarray, np.ndarray, np.ndarray],
    learn: dict,
    planner: dict,
    by: str = "active",
    boundary: str | None = None,
    sources: tuple[str, str, str] = ("demos", "contexts", "reaches"),
    progress: Callable[[str], None] | None = None,
) -> PeopleResult:
    """Every fold of the experiment. ``features``: demo ids (D,), reach ids (D,) and Φ (D, K+1, 34) of the
    sampled features (``pipeline.ioc.sampling.features_array``); ``learn`` and ``planner``: the learn and
    evaluate stages' parameters (each with the planner section's); ``boundary``: what a plan keeps of the
    person's, in learn's selection and in the replanning (``plan_reach``; None: the planner section's own);
    ``sources``: the tables' file names, for errors."""
    person, people = held_out_people(reaches, by, sources[2], "leave-one-person-out")
    if boundary is not None:
        planner = {**planner, "boundary": boundary}
    _, feature_reach, phi = features
    whole = demos[demos["cut"] == 0]
    rows, weights, plans, seconds, fits = [], {}, {}, {}, {}
    for p in people:
        if progress is not None:
            progress(p)
        held = np.array(sorted(person.index[person == p]), dtype=np.int64)
        train, heldout = whole_reaches(demos, contexts, reaches, held, sources)
        t0 = time.perf_counter()
        phi_train = phi[~np.isin(feature_reach, held)]
        settings = matching_settings(learn, planner)
        result = fit_matching(phi_train, train, heldout, settings)
        t1 = time.perf_counter()
        mine = whole[whole["reach_id"].isin(held)]
        if mine.empty:
            raise InputError(f"{sources[0]}: person {p} has no whole reach (cut 0) to replan")
        ids, reach, q, dt = demo_arrays(mine, sources[0])
        ctx = contexts_by_demo(contexts[contexts["demo_id"].isin(ids)], sources[1])
        keep = [i for i, d in enumerate(ids) if ctx.get(int(d)) is not None]
        replanned = replan_reaches(
            ids[keep],
            reach[keep],
            q[keep],
            dt[keep],
            [ctx[int(ids[i])] for i in keep],
            result.weights,
            result.identifiable,
            result.normaliser,
            {**planner, "seed": int(planner.get("seed", 0))},
            executor=settings.parallel,
        )
        t2 = time.perf_counter()
        rows += [{**r, "person": p} for r in replanned.rows]
        plans |= replanned.plans
        weights[p] = result.weights
        fits[p] = fit_diagnostics(result)
        seconds[p] = {"learn": t1 - t0, "replan": t2 - t1}
    per_reach = pd.DataFrame(rows)
    return PeopleResult(
        per_reach=per_reach, summary=summarise(per_reach, seconds), weights=weights, plans=plans, fits=fits
    )


__all__ = [
    "MIN_PEOPLE",
    "held_out_people",
    "PeopleResult",
    "fit_diagnostics",
    "leave_one_person_out",
    "matching_settings",
    "person_of_reach",
    "summarise",
]
