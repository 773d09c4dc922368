"""Goal inference: the junction state, the completion's boundaries, the posterior, and the inference itself
on reaches whose goal is known because they are the cost's own optimal reaches."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from pipeline import Cost
from pipeline.human.joints import JOINT_INDEX, REST
from pipeline.prediction.goal import (
    cost_to_go,
    direction_scores,
    goal_configurations,
    goal_posterior,
    hand_path,
    held_in,
    infer_goal,
    junction,
    quintic_completion,
    start_values,
)

DT = 0.02
N = 40


def _goals() -> np.ndarray:
    """Three arm postures apart: shoulder flexed forward, abducted, and flexed with the elbow bent."""
    goals = np.repeat(REST[None], 3, axis=0)
    goals[0, JOINT_INDEX["shoulder_flexion"]] += 0.7
    goals[1, JOINT_INDEX["shoulder_abduction"]] += 0.7
    goals[2, JOINT_INDEX["shoulder_flexion"]] += 0.4
    goals[2, JOINT_INDEX["elbow_flexion"]] += 0.8
    return goals


def test_the_quintic_leaves_with_the_given_velocity_and_acceleration_and_stops_at_the_goal():
    rng = np.random.default_rng(1)
    x0, goal = rng.normal(size=15), rng.normal(size=15)
    rate = rng.normal(size=(2, 15))
    n, dt = 2001, 1e-3
    path = quintic_completion(x0, rate, goal, n, dt)
    assert_allclose(path[0], x0)
    assert_allclose(path[-1], goal, atol=1e-12)
    assert_allclose((path[1] - path[0]) / dt, rate[0], atol=2e-3 * (1 + np.abs(rate).max()))
    assert_allclose((path[2] - 2 * path[1] + path[0]) / dt**2, rate[1], rtol=0.05, atol=0.05)
    assert_allclose((path[-1] - path[-2]) / dt, 0.0, atol=1e-3)
    assert_allclose((path[-1] - 2 * path[-2] + path[-3]) / dt**2, 0.0, atol=0.1)


def test_the_junction_recovers_a_quadratic_exactly_and_averages_noise_away():
    s = np.arange(30, dtype=float)[:, None] * DT
    v, a = np.linspace(-1, 1, 15), np.linspace(2, -2, 15)
    path = 0.3 + v * s + 0.5 * a * s**2
    history, x, rate = junction(path, DT)
    assert_allclose(x, path[-1], atol=1e-12)
    assert_allclose(rate[0], v + a * s[-1], atol=1e-9)
    assert_allclose(rate[1], a, atol=1e-6)
    assert_allclose(history, path[-4:-1], atol=1e-12)
    noisy = path + np.random.default_rng(0).normal(scale=1e-3, size=path.shape)
    _, _, noisy_rate = junction(noisy, DT)
    raw = (noisy[-1] - noisy[-2]) / DT
    truth = v + a * s[-1]
    assert np.abs(noisy_rate[0] - truth).mean() < 0.5 * np.abs(raw - truth).mean()


def test_a_single_waypoint_is_at_rest():
    history, x, rate = junction(REST[None], DT)
    assert_allclose(history, np.repeat(REST[None], 3, axis=0))
    assert_allclose(x, REST)
    assert not rate.any()


def test_the_posterior_is_normalised_follows_the_prior_and_sharpens_as_t_falls():
    regret = np.array([3.0, 1.0, 2.0])
    p = goal_posterior(regret)
    assert_allclose(p.sum(), 1.0)
    assert np.argmax(p) == 1
    assert_allclose(p, np.exp(-regret) / np.exp(-regret).sum())
    assert goal_posterior(regret, 0.1)[1] > p[1] > goal_posterior(regret, 10.0)[1]
    assert np.argmax(goal_posterior(regret, 1.0, prior=np.array([0.98, 0.01, 0.01]))) == 0
    assert_allclose(goal_posterior(regret + 1e6), p)  # log-sum-exp: no overflow
    with pytest.raises(ValueError, match="temperature"):
        goal_posterior(regret, 0.0)


def test_the_direction_baseline_picks_the_target_the_hand_moves_towards():
    targets = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
    hand = np.linspace([0.0, 0.0, 0.0], [0.05, 0.3, 0.0], 10)
    assert np.argmax(direction_scores(hand, targets)) == 1
    assert np.argmax(direction_scores(hand, targets, velocity=True)) == 1
    assert_allclose(direction_scores(hand[:1], targets), 0.0)  # no motion yet: no preference


def test_goal_configurations_put_the_hand_on_each_target():
    cost = Cost.uniform()
    targets = hand_path(_goals(), cost.body)
    q, residual = goal_configurations(targets, REST, cost.body)
    assert np.all(residual < 1e-4)
    assert_allclose(hand_path(q, cost.body), targets, atol=1e-4)
    assert_allclose(q[:, :6], REST[None, :6].repeat(3, axis=0))  # the pelvis is held


def test_polishing_the_completion_lowers_its_cost_and_keeps_its_ends():
    cost = Cost.uniform()
    ctx, w = cost.context(), cost.original_weights
    prefix = quintic_completion(REST, np.zeros((2, 15)), _goals()[0], N, DT)[:15]
    held = np.arange(15) < 6
    rough, xi0 = cost_to_go(prefix, _goals()[1], N, w, ctx, DT, held=held, iterations=0)
    fine, xi = cost_to_go(prefix, _goals()[1], N, w, ctx, DT, held=held, iterations=30)
    assert fine < rough
    assert xi.shape == (N - 14, 15)
    assert_allclose(xi[0], junction(prefix, DT)[1], atol=1e-12)  # the fitted state, not the raw last waypoint
    assert_allclose(xi[0], prefix[-1], atol=1e-3)
    assert_allclose(xi[-1], _goals()[1], atol=1e-12)
    assert_allclose(xi[:, :6], np.repeat(prefix[-1:, :6], len(xi), axis=0))  # the pelvis never moves
    assert held_in(prefix)[JOINT_INDEX["shoulder_abduction"]]  # unmoved so far: why infer_goal takes ``held``


@pytest.mark.parametrize("true", [0, 1, 2])
def test_the_cost_s_own_optimal_reach_is_inferred_from_its_first_half(true):
    """Known truth: each demonstration is the optimal reach under the cost to one of three goals, so its
    prefix costs the least still to go (regret ≈ −C(prefix)) towards that goal and more towards the others."""
    cost = Cost.uniform()
    ctx, w = cost.context(), cost.original_weights
    goals = _goals()
    held = np.arange(15) < 6
    _, reach = cost_to_go(REST[None], goals[true], N, w, ctx, DT, held=held, iterations=40)
    v0 = start_values(REST, goals, N, w, ctx, DT, held, iterations=40)
    result = infer_goal(reach[: N // 2], goals, N, w, ctx, DT, iterations=40, v_start=v0, held=held)
    assert result.best == true
    assert result.posterior[true] > 0.5
    assert_allclose(result.posterior.sum(), 1.0)
    # the earlier the prefix, the less sure: the true goal's margin over the runner-up grows with t
    early = infer_goal(reach[: N // 5], goals, N, w, ctx, DT, iterations=40, v_start=v0, held=held)
    margin = lambda r: np.sort(r.regret)[1] - r.regret[true]  # noqa: E731
    assert margin(result) > margin(early) > -1e-9


def test_a_prefix_that_fills_the_reach_is_refused():
    cost = Cost.uniform()
    with pytest.raises(ValueError, match="leaves nothing"):
        cost_to_go(np.repeat(REST[None], N + 1, axis=0), REST, N, cost.original_weights, cost.context(), DT)


def test_the_docstring_example_of_infer_goal_runs():
    import doctest

    import pipeline.prediction.goal

    result = doctest.testmod(pipeline.prediction.goal, verbose=False)
    assert result.attempted > 0
    assert result.failed == 0


def test_a_held_joint_is_held_at_the_start_where_the_prefix_moves_it():
    # a retargeted pelvis wanders within a reach: every completion holds it where V_g(ξ_0) and the goals' IK do
    cost = Cost.uniform()
    w, ctx = cost.original_weights, cost.context()
    goal = _goals()[0]
    prefix = REST + np.linspace(0, 0.4, 15)[:, None] * (goal - REST)
    prefix[:, JOINT_INDEX["pelvis_pitch"]] += np.linspace(0.0, 0.05, 15)  # 3° of drift
    held = held_in(prefix)
    assert held[JOINT_INDEX["pelvis_pitch"]]
    _, xi = cost_to_go(prefix, goal, N, w, ctx, DT, held=held, iterations=5)
    assert_allclose(xi[:, held], np.broadcast_to(prefix[0, held], (len(xi), held.sum())))
    assert_allclose(xi[-1, ~held], goal[~held])
