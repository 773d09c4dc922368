"""Replanning a demonstrated reach: STOMP from the minimum-jerk reach between its ends, then ``polish``.

Used by ``evaluate`` (the learned weights against baselines on held-out reaches) and by ``learn``
(trajectory matching keeps, among the local minima of its loss, the weights whose plans reproduce the
training reaches best).

A plan keeps the demonstration's start and end state, position and velocity: STOMP and ``polish`` hold its
first and last ``BOUNDARY`` (2) waypoints at the demonstration's, as trajectory matching's plans x*(v, b) hold
their fitted boundary waypoints b; the rest starts from the joint-space minimum-jerk reach
(``baselines.min_jerk_joint``). The smoothness features are unpadded (a path at constant speed has no
acceleration), so with the end positions alone fixed nothing charged a reach that starts or ends moving: from
the uniformly timed line the plans kept its constant speed, where a segmented reach starts and ends nearly at
rest (it is cut where its speed falls below a threshold). On the UE ADL set's ADL003 fold (learned weights:
wrist acceleration), the first held-out reaches were 0.0140 m DTW from the people from the line, 0.0097–0.0104 m
from the minimum-jerk start with free ends, and 0.0081–0.0091 m held at rest (minimum jerk itself:
0.0106–0.0113 m). Held at rest rather than at the demonstration's boundary, the fixtures' planned reaches (their
generator holds only the end positions) moved from 0.0075 to 0.0127 m mean training DTW and `learn` chose a
wrong minimum. Held joints (the pelvis) follow the start, so they move on the minimum-jerk profile.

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


#: waypoints held at each end at the demonstration's: the end and its neighbour, its position and velocity
BOUNDARY = 2


@cache
def _blas() -> ThreadpoolController:
    return ThreadpoolController()  # found once: looking up the loaded libraries takes milliseconds


def plan_reach(
    demo: np.ndarray, w: np.ndarray, normaliser: np.ndarray, ctx, dt: float, params: dict, rng: np.random.Generator
) -> np.ndarray:
    """The plan ``(N, 15)`` between the demonstration's first and last ``BOUNDARY`` waypoints under the cost
    Σ_f (w_f / normaliser_f) Φ_f, started from the minimum-jerk reach, the pelvis and the joints the demonstration
    never moves held (``held_joints``)."""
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
        n_fixed=BOUNDARY,
    )
    lower, upper = LOWER.copy(), UPPER.copy()
    # a held joint follows the demonstration's ends, within limits or not: the limits bound what the planner
    # chooses, and clipping a pelvis height measured from a lab's table top (UE ADL: −0.16 m, below the
    # model's 0.3 m bound) lifted the whole person 0.45 m
    lower[held], upper[held] = -np.inf, np.inf
    start = min_jerk_joint(demo[0], demo[-1], len(demo))
    start[:BOUNDARY], start[-BOUNDARY:] = demo[:BOUNDARY], demo[-BOUNDARY:]
    explored = stomp(start, cost, settings, rng, lower=lower, upper=upper).trajectory
    if not np.any(w):
        return explored
    return polish(
        explored,
        cost,
        scale=MOTION_RANGE,
        active=sigma > 0,
        n_fixed=BOUNDARY,
        max_iter=int(params["polish_iterations"]),
    ).trajectory
