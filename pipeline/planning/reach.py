"""Replanning a demonstrated reach: STOMP from the minimum-jerk reach between its ends, then ``polish``.

Used by ``evaluate`` (the learned weights against baselines on held-out reaches) and by ``learn``
(trajectory matching keeps, among the local minima of its loss, the weights whose plans reproduce the
training reaches best).

The plan starts from the joint-space minimum-jerk reach (``baselines.min_jerk_joint``), at rest at both ends,
not from the uniformly timed straight line: the smoothness features are unpadded (a path at constant speed has
no acceleration), so no feature charges a reach that starts or ends moving, and the planner fixes only the end
positions. From the line, STOMP and ``polish`` kept the line's constant speed: on the UE ADL set's held-out
reaches under learned wrist-acceleration weights its plans had the lower cost (0.130 against 0.146 on one reach)
and were 0.014 m DTW from the people, against 0.010 m from the rest-to-rest start. Held joints (the pelvis)
follow the start, so they too move on the minimum-jerk profile.

A plan runs with BLAS single-threaded: its products are small (100 × 100 smoothing, 15-joint
kinematics), and on this project's 2-core machine OpenBLAS's threads made a plan ~4× more CPU.
"""

from __future__ import annotations

from functools import cache

import numpy as np
from threadpoolctl import ThreadpoolController

from pipeline.features import waypoint_cost
from pipeline.human.joints import LOWER, MOTION_RANGE, UPPER
from pipeline.planning.baselines import min_jerk_joint
from pipeline.planning.polish import polish
from pipeline.planning.settings import PLANNER_DEFAULTS  # noqa: F401 - learn imports it from here
from pipeline.planning.stomp import StompSettings, stomp


def straight_line(demo: np.ndarray) -> np.ndarray:
    """The straight line in joint space from demo[0] to demo[-1], as many waypoints as ``demo``."""
    return np.linspace(0.0, 1.0, len(demo))[:, None] * (demo[-1] - demo[0]) + demo[0]


def held_joints(demo: np.ndarray) -> np.ndarray:
    """The joints ``(15,)`` bool the planner holds: the pelvis (the person reaches without stepping) and every
    joint the demonstration ``(N, 15)`` never moves: a partial-body retarget holds a segment without markers at
    rest (the UE ADL set's torso: arm and sternum markers only), and that rest value is no measurement a
    plan could be compared with; moving it would move the shoulder and be scored as the plan's error."""
    held = np.ptp(np.asarray(demo), axis=0) == 0.0
    held[:6] = True
    return held


@cache
def _blas() -> ThreadpoolController:
    return ThreadpoolController()  # found once: looking up the loaded libraries takes milliseconds


def plan_reach(
    demo: np.ndarray, w: np.ndarray, normaliser: np.ndarray, ctx, dt: float, params: dict, rng: np.random.Generator
) -> np.ndarray:
    """The plan ``(N, 15)`` from demo[0] to demo[-1] under the cost Σ_f (w_f / normaliser_f) Φ_f, started from
    the minimum-jerk reach, the pelvis and the joints the demonstration never moves held (``held_joints``)."""
    with _blas().limit(limits=1, user_api="blas"):
        return _plan(demo, w, normaliser, ctx, dt, params, rng)


def _plan(demo, w, normaliser, ctx, dt, params, rng) -> np.ndarray:
    cost = waypoint_cost(w / normaliser, ctx, dt)
    held = held_joints(demo)
    sigma = float(params["stomp_sigma"]) * MOTION_RANGE
    sigma[held] = 0.0
    settings = StompSettings(
        n_rollouts=int(params["stomp_rollouts"]),
        n_iterations=int(params["stomp_iterations"]),
        sigma=sigma,
        control_weight=float(params["control_weight"]),
    )
    lower, upper = LOWER.copy(), UPPER.copy()
    # a held joint follows the demonstration's ends, within limits or not: the limits bound what the planner
    # chooses, and clipping a pelvis height measured from a lab's table top (UE ADL: −0.16 m, below the
    # model's 0.3 m bound) lifted the whole person 0.45 m
    lower[held], upper[held] = -np.inf, np.inf
    start = min_jerk_joint(demo[0], demo[-1], len(demo))
    explored = stomp(start, cost, settings, rng, lower=lower, upper=upper).trajectory
    if not np.any(w):
        return explored
    return polish(
        explored, cost, scale=MOTION_RANGE, active=sigma > 0, max_iter=int(params["polish_iterations"])
    ).trajectory
