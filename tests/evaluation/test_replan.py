"""Replanning demonstrations by every method, and the choice of the figure's example reaches."""

import numpy as np
from numpy.testing import assert_allclose

from pipeline.evaluation import METHODS, example_reaches, replan_reaches
from pipeline.features import NF, Context
from pipeline.human.joints import JOINT_INDEX, REST
from pipeline.planning.baselines import min_jerk_joint

PLANNER = {
    "seed": 0,
    "stomp_iterations": 5,
    "stomp_rollouts": 8,
    "stomp_sigma": 0.05,
    "control_weight": 1e-6,
    "polish_iterations": 5,
}


def _demos(n: int = 16) -> np.ndarray:
    """Two forward reaches, slightly curved so that no baseline reproduces them exactly."""
    out = []
    for flexion, elbow in ((60.0, 40.0), (80.0, 30.0)):
        q1 = REST.copy()
        q1[JOINT_INDEX["shoulder_flexion"]] = np.deg2rad(flexion)
        q1[JOINT_INDEX["elbow_flexion"]] = np.deg2rad(elbow)
        demo = min_jerk_joint(REST, q1, n)
        demo[:, JOINT_INDEX["shoulder_abduction"]] += 0.2 * np.sin(np.linspace(0, np.pi, n))
        out.append(demo)
    return np.stack(out)


def test_every_method_plans_between_the_demo_ends_with_finite_errors():
    q = _demos()
    partner = REST.copy()
    partner[0], partner[3] = 1.2, np.pi
    ctx = Context(partner)
    learned = np.random.default_rng(0).dirichlet(np.ones(NF))
    result = replan_reaches(
        np.array([7, 9]),
        np.array([3, 4]),
        q,
        np.array([0.05, 0.05]),
        [ctx, ctx],
        learned,
        np.ones(NF, dtype=bool),
        np.ones(NF),
        PLANNER,
    )
    assert [r["method"] for r in result.rows] == list(METHODS) * 2
    assert {"learned", "smoothness_only", "zero", "min_jerk_joint", "min_jerk_hand"} <= set(METHODS)
    for row in result.rows:
        assert np.isfinite([row["dtw_m"], row["wrist_error_m"], row["goal_error_m"]]).all()
        assert row["goal_error_m"] < 1e-6  # every method ends at the demonstration's end
    for demo_id, demo in zip((7, 9), q):
        plans = result.plans[demo_id]
        assert set(plans) == {"human", *METHODS}
        for plan in plans.values():
            assert plan.shape == demo.shape
            assert_allclose(plan[[0, -1]], demo[[0, -1]], atol=1e-9)
    assert result.hand_ik_residual_m < 1e-3
    # the curved demonstrations are not reproduced by any of the classic models
    assert min(r["dtw_m"] for r in result.rows if r["method"] in ("straight", "min_jerk_joint", "min_jerk_hand")) > 1e-3


def test_example_reaches_are_the_best_the_median_and_the_worst():
    dtw = {10: 0.5, 11: 0.1, 12: 0.3, 13: 0.9, 14: 0.2}
    assert example_reaches(dtw) == [(11, "demo 11 (best)"), (12, "demo 12 (median)"), (13, "demo 13 (worst)")]
    assert [d for d, _ in example_reaches({1: 0.2, 2: 0.1})] == [2, 1]
