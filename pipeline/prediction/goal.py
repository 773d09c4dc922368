"""Goal inference: a posterior over candidate goals from the observed prefix of a reach, the learned cost
as the likelihood (Dragan & Srinivasa 2013; Mainprice et al. 2016):

    P(g | ξ_0→t) ∝ P(g) · exp(−[C(ξ_0→t) + V_g(ξ_t)] / T) / exp(−V_g(ξ_0) / T)

C(ξ) = Σ_f w_f Φ_f(ξ) / n_f is the learned cost (``pipeline.cost``), V_g(x) the cost-to-go of the optimal
plan from x to goal g, T a temperature (1: the cost itself; a scale chosen on training people only). The
prefix's own cost C(ξ_0→t) is the same for every goal and cancels in the normalisation, so the posterior is
∝ P(g) exp(−regret_g / T) with ``regret_g = V_g(ξ_t) − V_g(ξ_0)``: what reaching g still costs from where
the person is, against what it cost from the start. A person heading for g has made progress towards it.

The cost has smoothness terms (velocity, acceleration, jerk) whose stencils span the junction at ξ_t, so
V_g(ξ_t) is not the cost of a plan from rest at ξ_t: it is the cost of the completion ξ*_t→g that leaves
ξ_t with the person's velocity and acceleration (``cost_to_go``), and a prefix moving away from g pays what
turning towards g costs. That state is fitted to the prefix's last waypoints (``junction``): the raw
differences of measured joints are noise, and a jerk cost amplifies it by δt⁻⁵. V_g(ξ_0) leaves ξ_0 at rest, or
with ``free_start`` (what ``experiment goals`` and ``predict`` take) its start velocity free, as the cost's
unpadded features leave it and as the fixtures' generator plans (its reaches leave rest moving).
The completion runs on the reach's time grid to its last waypoint (the reach's duration is known, as when
"50 % observed" is); a goal is a configuration, the IK of a hand target with a posture prior
(``goal_configurations``). ``cost_to_go`` minimises the cost by ``pipeline.planning.polish`` (L-BFGS-B in
STOMP's smooth coordinates) from the quintic that leaves the junction state and stops at the goal;
``iterations=0`` keeps the quintic (a cheap upper bound on V_g). With ``rest`` the completion ends at rest, its
last two waypoints the goal, as the replan ``predict`` makes (``receding.replan_rest``) does; by default only the
goal's position is held (the smoothness features are unpadded, so the completion may arrive moving). Measured on
the fixtures, whose reaches arrive at their peak speed (the generator's optimum, ``datasets/fixtures``), at rest
the inference fell from 17 to 9 of 19 reaches right at 50 % observed (README).

Streaming, as ``predict`` replans every 0.1 s: the completions of the previous update are the warm start of
the next (``warm_completion``: the old completion from the new ξ_t on, corrected by the quintic that takes the
old state there to the new junction state and fades to nothing at the goal), and a few polish iterations
(``WARM_ITERATIONS``) take it back to the optimum, which moves little in 0.1 s (on the fixtures the answers equal
the fresh ones; under the real set's wrist-jerk costs the stream stays in a costlier local optimum than the
quintic's polish finds, README). V_g(ξ_0) depends on the start and the goals alone: it is computed once per reach
(``start_plans``). Its plans are the first update's warm starts. The partner's distance and visibility terms make
the cost multi-modal, and a polish from the quintic stays in the basin it starts in: on the fixtures' exact plans
under the true weights, V_g(ξ_0) of the object next to the partner came out at 12.0 where the person's own plan
costs 7.9, and that goal won every reach of that person. So STOMP explores each plan of V_g(ξ_0) first
(``explore``, ``EXPLORE_ITERATIONS``) and the cheaper of its polish and the quintic's is kept.

The baseline (``direction_scores``) picks the goal whose direction from the start best matches the hand's
displacement so far (cosine), or, with ``velocity``, whose direction from the hand now best matches its
velocity.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.features import waypoint_cost
from pipeline.human.joints import LOWER, MOTION_RANGE, NQ, UPPER
from pipeline.human.kinematics import POINT_INDEX, forward_kinematics
from pipeline.human.reach_goal import reach_configuration
from pipeline.planning.boundary import HELD
from pipeline.planning.polish import polish
from pipeline.planning.stomp import StompSettings, stomp

#: the body point put on a goal (the fixtures' hand ends within 5 mm of its object)
GOAL_POINT = "hand_r"
#: prefix waypoints before ξ_t whose stencils reach into the completion (widest smoothness stencil: i−1 … i+2)
_JUNCTION = 3
#: waypoints of the prefix the junction state is fitted to (40 % of the 100-waypoint demonstrations). Chosen on
#: six fixture reaches at 50 % observed (windows 5, 10, 20, 40: 4 of 6 right at 40, 3 at 20): the fixtures'
#: measured joints carry ~1° of noise, and the jerk and acceleration costs of a shorter fit's junction swamp
#: the goal's signal. On two synthetic sessions that are not the fixtures (20 reaches, streamed), 40 with 3 warm
#: iterations and 20 with 5 were right at 50 % on 19 of 20, 40 with 5 on 18; 40 was better at 25 % (0.55, 0.50)
WINDOW = 40
#: polish iterations of a warm-started update (``warm_completion``). Chosen on two synthetic sessions that are
#: not the fixtures (seeds 3, 4; 20 reaches, the fixtures' learned cost): right at 50 % on 19 of 20 with 3, 18 with
#: 5 and 18 with 50 fresh iterations per update
WARM_ITERATIONS = 3
#: STOMP iterations that explore each goal's plan from the start before its polish (``start_plans``). The
#: partner's distance and visibility terms make the cost multi-modal: on the fixtures' exact plans under the
#: true weights, the quintic's polish from rest to the object next to the partner ended at a cost of 12.0
#: (300 iterations: 11.5), the person's own plan costs 7.9, and STOMP then polish found 7.9 (README)
EXPLORE_ITERATIONS = 60
#: STOMP's exploration noise, a fraction of each joint's range (the planner section's ``stomp_sigma``)
EXPLORE_SIGMA = 0.05


@dataclass(frozen=True)
class GoalInference:
    """``posterior`` (G,) over the candidate goals, ``best`` its argmax, ``regret`` (G,) = C(ξ_0→t ⊕ ξ*_t→g) −
    C(ξ*_0→g), and the completions ξ*_t→g (G, N − t, 15) (their first waypoint is ξ_t)."""

    posterior: np.ndarray
    best: int
    regret: np.ndarray
    completions: np.ndarray


def held_in(prefix: np.ndarray) -> np.ndarray:
    """The joints ``(15,)`` bool no plan moves: the pelvis (no stepping) and every joint the observed prefix
    never moves (a partial-body retarget holds a segment without markers, ``planning.reach.held_joints``)."""
    held = np.ptp(np.asarray(prefix), axis=0) == 0.0
    held[:6] = True
    return held


def goal_configurations(
    targets: np.ndarray, q_ref: np.ndarray, body, held: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """The configurations ``(G, 15)`` that put ``GOAL_POINT`` on each target ``(G, 3)`` (m), from the
    reference posture ``q_ref`` (15,) (the reach's start), the ``held`` joints (15,) at their q_ref values,
    and each IK residual (G,) in metres."""
    active = ~(np.zeros(NQ, dtype=bool) if held is None else np.asarray(held, dtype=bool))
    active[:6] = False
    out = [reach_configuration(t, q_ref, body, point=GOAL_POINT, active=active) for t in np.atleast_2d(targets)]
    return np.array([q for q, _ in out]), np.array([e for _, e in out])


def junction(prefix: np.ndarray, dt: float, window: int = WINDOW) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The state the completion leaves from, robust to measurement noise: a quadratic in time fitted by least
    squares to the last ``window`` waypoints of ``prefix`` (t + 1, 15) (all of them if fewer); returns its
    value at t − 3, t − 2, t − 1 (the ``_JUNCTION`` history ``(3, 15)`` the completion's first stencils read),
    at t (15,) and its velocity and acceleration at t ``(2, 15)``. A prefix of one waypoint is at rest there."""
    prefix = np.asarray(prefix, dtype=float)
    if len(prefix) < 3:
        x = prefix[-1]
        return np.repeat(x[None], _JUNCTION, axis=0), x, np.zeros((2, len(x)))
    part = prefix[-window:]
    return _quadratic_state(part, np.arange(1 - len(part), 1, dtype=float), dt)  # waypoints relative to t


def start_state(prefix: np.ndarray, dt: float, window: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The observed state at the reach's start ξ_0, as ``junction``'s at ξ_t: the quadratic fitted to the
    first ``window`` waypoints of ``prefix`` (at least 3 of them; fewer: at rest), its value at waypoints
    −3, −2, −1 (the history a plan leaving it reads), at 0 and its velocity and acceleration there."""
    prefix = np.asarray(prefix, dtype=float)
    part = prefix[:window]
    if len(part) < 3:
        return junction(prefix[:1], dt)
    return _quadratic_state(part, np.arange(len(part), dtype=float), dt)


def _quadratic_state(part: np.ndarray, s: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The least-squares quadratic through ``part`` (m, 15) at waypoints ``s`` (m,) relative to the state's:
    its history at −3 … −1, its value, velocity and acceleration at 0."""
    c = np.polynomial.polynomial.polyfit(s, part, 2)  # (3, 15): value, slope, half curvature at 0
    back = np.arange(-_JUNCTION, 0, dtype=float)
    history = c[0] + back[:, None] * c[1] + back[:, None] ** 2 * c[2]
    return history, c[0], np.stack([c[1] / dt, 2 * c[2] / dt**2])


def quintic_completion(x0: np.ndarray, rate: np.ndarray, q_goal: np.ndarray, n: int, dt: float) -> np.ndarray:
    """The quintic ``(n, 15)`` from ``x0`` (15,) with velocity and acceleration ``rate`` (2, 15) to ``q_goal``
    at rest, over (n − 1)·dt seconds."""
    duration = (n - 1) * dt
    s = np.linspace(0.0, 1.0, n)[:, None]
    # Hermite quintic in τ ∈ [0, 1]: position, velocity·T and acceleration·T² at τ = 0, rest at the goal
    d, v, a = np.asarray(q_goal, dtype=float) - x0, rate[0] * duration, rate[1] * duration**2
    c3 = 10 * d - 6 * v - 1.5 * a
    c4 = -15 * d + 8 * v + 1.5 * a
    c5 = 6 * d - 3 * v - 0.5 * a
    return x0 + v * s + 0.5 * a * s**2 + c3 * s**3 + c4 * s**4 + c5 * s**5


def warm_completion(previous: np.ndarray, x0: np.ndarray, rate: np.ndarray, n: int, dt: float) -> np.ndarray:
    """The warm start ``(n, 15)`` of a completion from the junction state ``x0`` (15,), ``rate`` (2, 15) from a
    ``previous`` completion ``(m >= n, 15)`` to the same goal: its last n waypoints plus the quintic that takes
    their first waypoint's position, velocity and acceleration (one-sided differences) to the new state's and
    fades to zero, at rest, at the goal (the completion is linear in its boundary state)."""
    previous = np.asarray(previous, dtype=float)
    if len(previous) < n:
        raise ValueError(f"a warm start of {len(previous)} waypoints cannot cover a completion of {n}")
    part = previous[len(previous) - n :]
    if n < 4:
        return np.concatenate([x0[None], part[1:]])
    # one-sided second-order differences: the derivatives at the first waypoint, as ``rate`` is
    old = np.stack(
        [(-3 * part[0] + 4 * part[1] - part[2]) / (2 * dt), (2 * part[0] - 5 * part[1] + 4 * part[2] - part[3]) / dt**2]
    )
    return part + quintic_completion(x0 - part[0], rate - old, np.zeros_like(x0), n, dt)


def cost_to_go(
    prefix: np.ndarray,
    q_goal: np.ndarray,
    n_total: int,
    w: np.ndarray,
    ctx,
    dt: float,
    held: np.ndarray | None = None,
    iterations: int = 50,
    window: int = WINDOW,
    warm: np.ndarray | None = None,
    restart: bool = False,
    rest: bool = False,
    state: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
    free_start: bool = False,
    explore: int = 0,
    seed: int = 0,
) -> tuple[float, np.ndarray]:
    """V_g(ξ_t) and ξ*_t→g ``(N − t, 15)``: the completion of the observed ``prefix`` (t + 1, 15) to ``q_goal``
    on a reach of ``n_total`` waypoints every ``dt`` s that minimises the cost under the weights ``w`` (34,)
    on the features in their own units (w_f / n_f), leaving the ``junction`` state, ending at ``q_goal`` (with
    ``rest`` at rest there: its last ``HELD`` waypoints ``q_goal``), the ``held`` joints fixed;
    V_g sums the per-waypoint costs that the completion changes (from ξ_t − 1 on). ``warm``: a completion to
    the same goal from an earlier update (``warm_completion``), polished ``iterations`` times instead of the
    quintic; with ``restart`` the quintic is polished as many times too, and the cheaper completion kept.
    ``state``: the (history (3, 15), ξ_t, rate (2, 15)) the completion leaves from instead of the prefix's
    ``junction`` (``start_state``); ``free_start``: no history, the completion's cost that of a whole reach (its
    features unpadded at ξ_t, its velocity there free). ``explore`` > 0: STOMP also explores from the quintic
    for that many iterations (noise ``EXPLORE_SIGMA`` of each joint's range, seeded by ``seed``) and its plan
    is polished too; the cheapest of the polished guesses is kept (a local descent from the quintic stays in the
    basin it starts in)."""
    prefix = np.asarray(prefix, dtype=float)
    held = held_in(prefix) if held is None else np.asarray(held, dtype=bool)
    n = n_total - len(prefix) + 1
    if n < 2:
        raise ValueError(f"the prefix ({len(prefix)} waypoints) leaves nothing of a {n_total}-waypoint reach")
    history, x0, rate = junction(prefix, dt, window) if state is None else tuple(np.array(v) for v in state)
    # a held joint is held at the reach's start, where the goals' IK holds it: the retarget's pelvis wanders
    # 2-4° within a fixture reach (the truth's is fixed), and holding it at ξ_t made each goal's completion
    # start from another body pose than V_g(ξ_0) and the goal configuration (README)
    history[:, held], x0 = prefix[0, held], np.where(held, prefix[0], x0)
    rate[:, held] = 0.0
    goal = np.where(held, prefix[0], q_goal)
    guesses = [] if warm is None else [warm_completion(warm, x0, rate, n, dt)]
    if warm is None or restart:
        guesses.append(quintic_completion(x0, rate, goal, n, dt))
    for guess in guesses:
        guess[:, held], guess[-1] = prefix[0, held], goal
        if rest and n >= 3:
            guess[-HELD:] = goal
    rate_fn = waypoint_cost(w, ctx, dt)
    k = len(history)

    def cost(theta: np.ndarray) -> np.ndarray:
        if free_start:
            return rate_fn(theta)
        # the history and ξ_t are fixed; their costs, which the completion's first waypoints change, are
        # counted on ξ_t's (fixed too), so polish's colouring of the stencils stays exact
        c = rate_fn(np.concatenate([np.broadcast_to(history, (len(theta), *history.shape)), theta], axis=1))
        return np.concatenate([c[:, k - 1 : k + 1].sum(axis=1, keepdims=True), c[:, k + 1 :]], axis=1)

    def before_rest(theta: np.ndarray) -> np.ndarray:
        # the completion but its last waypoint, the goal repeated after it: polish holds both (its last row
        # fixed), and the goal's own cost, which only the held rows change, is counted on the one before
        c = cost(np.concatenate([theta, np.broadcast_to(goal, (len(theta), 1, len(goal)))], axis=1))
        return np.concatenate([c[:, :-2], c[:, -2:].sum(axis=1, keepdims=True)], axis=1)

    def polished(guess: np.ndarray) -> np.ndarray:
        if iterations == 0 or n < 3 or (rest and n < 4):
            return guess
        if not rest:
            return polish(guess, cost, scale=MOTION_RANGE, active=~held, max_iter=iterations).trajectory
        head = polish(guess[:-1], before_rest, scale=MOTION_RANGE, active=~held, max_iter=iterations).trajectory
        return np.concatenate([head, goal[None]])

    if explore > 0 and n >= 3:
        guesses.append(_explored(quintic_completion(x0, rate, goal, n, dt), cost, held, explore, seed))
        if rest:
            guesses[-1][-HELD:] = goal
    values = [(float(cost(xi[None]).sum()), xi) for xi in map(polished, guesses)]
    return min(values, key=lambda v: v[0])


def _explored(guess: np.ndarray, cost, held: np.ndarray, iterations: int, seed: int) -> np.ndarray:
    """STOMP's plan from ``guess`` (n, 15) under the per-waypoint ``cost``, its ends and the ``held`` joints
    fixed, within the joint limits (a held joint at its measured value, within them or not)."""
    sigma = EXPLORE_SIGMA * MOTION_RANGE
    sigma[held] = 0.0
    lower, upper = LOWER.copy(), UPPER.copy()
    lower[held], upper[held] = -np.inf, np.inf
    settings = StompSettings(n_rollouts=15, n_iterations=iterations, sigma=sigma)
    return stomp(guess, cost, settings, np.random.default_rng(seed), lower=lower, upper=upper).trajectory


def infer_goal(
    prefix: np.ndarray,
    goals: np.ndarray,
    n_total: int,
    w: np.ndarray,
    ctx,
    dt: float,
    *,
    temperature: float = 1.0,
    prior: np.ndarray | None = None,
    iterations: int = 50,
    v_start: np.ndarray | None = None,
    held: np.ndarray | None = None,
    window: int = WINDOW,
    warm: np.ndarray | None = None,
    restart: bool = False,
    rest: bool = False,
) -> GoalInference:
    """P(g | ξ_0→t) over the goal configurations ``goals`` (G, 15) from the observed ``prefix`` (t + 1, 15)
        of a reach of ``n_total`` waypoints every ``dt`` s, under the learned cost with weights ``w`` (34,) in
        the features' own units (``Cost.original_weights``) in context ``ctx``; ``prior`` (G,) P(g), uniform by
        default; ``v_start`` (G,): V_g(ξ_0) if already known (it depends on the start alone: compute it once
        per reach with ``start_values``); ``held`` (15,): the joints no completion moves (default ``held_in(prefix)``;
    a joint the prefix has not moved yet may still move, so pass what the tracking says: the pelvis and the
    segments without markers); ``window``: the prefix waypoints the junction state is fitted to; ``warm``: the
    ``completions`` of an earlier update of the same reach ``(G, m, 15)``, each polished ``iterations`` times
    from there (``WARM_ITERATIONS`` suffice every 0.1 s); ``restart``: with ``warm``, also polish each goal's
    quintic as many times and keep the cheaper completion (a costlier local optimum the stream settled in is
    left when the quintic's is cheaper); ``rest``: each completion ends at rest at its goal (``cost_to_go``;
    pass the same to ``start_values``). Returns the posterior, its argmax, the regrets and the completions.

        >>> import numpy as np
        >>> from pipeline import Cost
        >>> from pipeline.human.joints import REST
        >>> cost = Cost.uniform()
        >>> ctx = cost.context()                                   # a person alone
        >>> goals = np.array([REST, REST]); goals[0, 9] += 0.6; goals[1, 9] -= 0.6   # shoulder forward, back
        >>> reach = REST + np.linspace(0, 1, 60)[:, None] * (goals[0] - REST)       # heading for goal 0
        >>> r = infer_goal(reach[:30], goals, 60, cost.original_weights, ctx, dt=0.02, iterations=0)
        >>> r.best, bool(r.posterior[0] > 0.5)
        (0, True)
    """
    prefix = np.asarray(prefix, dtype=float)
    goals = np.atleast_2d(np.asarray(goals, dtype=float))
    held = held_in(prefix) if held is None else np.asarray(held, dtype=bool)
    if v_start is None:
        v_start = start_values(prefix[0], goals, n_total, w, ctx, dt, held, iterations, rest)
    warm = [None] * len(goals) if warm is None else list(warm)
    if len(warm) != len(goals):
        raise ValueError(f"{len(warm)} warm completions for {len(goals)} goals")
    out = [
        cost_to_go(prefix, g, n_total, w, ctx, dt, held, iterations, window, x, restart, rest)
        for g, x in zip(goals, warm)
    ]
    regret = np.array([v for v, _ in out]) - np.asarray(v_start, dtype=float)
    posterior = goal_posterior(regret, temperature, prior)
    return GoalInference(posterior, int(np.argmax(posterior)), regret, np.array([x for _, x in out]))


def start_values(
    start: np.ndarray,
    goals: np.ndarray,
    n_total: int,
    w: np.ndarray,
    ctx,
    dt: float,
    held: np.ndarray,
    iterations: int = 50,
    rest: bool = False,
    start_window: int = 0,
    free_start: bool = False,
    explore: int = 0,
    seed: int = 0,
) -> np.ndarray:
    """V_g(ξ_0) ``(G,)``: the values of ``start_plans`` (the same arguments), without the plans."""
    return start_plans(
        start, goals, n_total, w, ctx, dt, held, iterations, rest, start_window, free_start, explore, seed
    )[0]


def start_plans(
    start: np.ndarray,
    goals: np.ndarray,
    n_total: int,
    w: np.ndarray,
    ctx,
    dt: float,
    held: np.ndarray,
    iterations: int = 50,
    rest: bool = False,
    start_window: int = 0,
    free_start: bool = False,
    explore: int = 0,
    seed: int = 0,
) -> tuple[np.ndarray, np.ndarray]:
    """V_g(ξ_0) ``(G,)`` and its plans ``(G, N, 15)``: the cost of the optimal reach from rest at ``start`` (15,)
    to each goal (G, 15) (with ``rest``, to rest there); given a prefix ``start`` (s + 1, 15), V_g(ξ_s) from its
    last state instead (the anchor of the regret, ``infer_goal``'s ``v_start``); with ``start_window`` > 0,
    V_g(ξ_0) from the state the first ``start_window`` waypoints of the prefix ``start`` show at ξ_0
    (``start_state``: the velocity and acceleration a reach that does not leave rest leaves with), the
    completions' boundary at the goal; with ``free_start``, V_g(ξ_0) is the cheapest whole reach from ξ_0 under
    the cost's unpadded features, its start velocity free (``cost_to_go``); ``explore``: STOMP iterations
    before each plan's polish (``EXPLORE_ITERATIONS``), goal g's seeded by ``seed`` + g. The plans are the first
    update's warm starts (``infer_goal``'s ``warm``)."""
    prefix = np.atleast_2d(np.asarray(start, dtype=float))
    state = None
    if start_window > 0:
        state, prefix = start_state(prefix, dt, start_window), prefix[:1]
    out = [
        cost_to_go(
            prefix, g, n_total, w, ctx, dt, held, iterations, rest=rest, state=state, free_start=free_start,
            explore=explore, seed=seed + k,
        )
        for k, g in enumerate(goals)
    ]  # fmt: skip
    return np.array([v for v, _ in out]), np.array([xi for _, xi in out])


def goal_posterior(regret: np.ndarray, temperature: float = 1.0, prior: np.ndarray | None = None) -> np.ndarray:
    """P(g) ∝ prior_g exp(−regret_g / T), normalised (log-sum-exp)."""
    if not temperature > 0:
        raise ValueError(f"temperature must be > 0, got {temperature}")
    log_p = -np.asarray(regret, dtype=float) / temperature
    if prior is not None:
        log_p = log_p + np.log(np.asarray(prior, dtype=float))
    log_p -= log_p.max()
    p = np.exp(log_p)
    return p / p.sum()


def hand_path(q: np.ndarray, body) -> np.ndarray:
    """The ``GOAL_POINT`` positions ``(N, 3)`` of configurations q (N, 15)."""
    points, _ = forward_kinematics(np.asarray(q, dtype=float), body)
    return points[:, POINT_INDEX[GOAL_POINT]]


def direction_scores(hand: np.ndarray, targets: np.ndarray, velocity: bool = False) -> np.ndarray:
    """The baseline's scores (G,): the cosine between the direction from the start hand[0] to each target
    ``(G, 3)`` and the hand's displacement hand[-1] − hand[0] so far (``hand`` (t + 1, 3)); with ``velocity``,
    between the direction from the hand now to each target and its last velocity. Argmax is the choice."""
    hand, targets = np.asarray(hand, dtype=float), np.atleast_2d(np.asarray(targets, dtype=float))
    if velocity:
        origin, motion = hand[-1], hand[-1] - hand[-2]
    else:
        origin, motion = hand[0], hand[-1] - hand[0]
    to_goal = targets - origin
    norms = np.linalg.norm(to_goal, axis=1) * np.linalg.norm(motion)
    return np.divide(to_goal @ motion, norms, out=np.zeros(len(targets)), where=norms > 0)


__all__ = [
    "GOAL_POINT",
    "GoalInference",
    "cost_to_go",
    "direction_scores",
    "goal_configurations",
    "goal_posterior",
    "hand_path",
    "held_in",
    "infer_goal",
    "junction",
    "start_plans",
    "start_state",
    "start_values",
    "EXPLORE_ITERATIONS",
    "quintic_completion",
    "warm_completion",
    "WARM_ITERATIONS",
]
