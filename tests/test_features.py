import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from pipeline.errors import InputError
from pipeline.features import (
    FAMILIES,
    FEATURE_NAMES,
    Context,
    reference_waypoint_features,
    trajectory_features,
    waypoint_cost,
    waypoint_features,
)
from pipeline.features.normaliser import random_configuration_normaliser, random_smooth_trajectories
from pipeline.human.joints import REST

DT = 0.02


def _passive(x: float = 1.0, yaw: float = np.pi) -> np.ndarray:
    q = REST.copy()
    q[0], q[3] = x, yaw
    return q


@pytest.fixture(scope="module")
def reaches() -> np.ndarray:
    return random_smooth_trajectories(np.random.default_rng(1), 5, 12)


def test_names_and_families():
    assert len(FEATURE_NAMES) == 34 == len(set(FEATURE_NAMES))
    assert {f: s.stop - s.start for f, s in FAMILIES.items()} == {
        "distance": 16, "visibility": 7, "effort": 3, "smoothness": 8}
    for family, s in FAMILIES.items():
        assert all(name.startswith(family + "/") for name in FEATURE_NAMES[s])
    for name in ("distance/wrist-pelvis", "visibility/wrist_r", "effort/displacement", "effort/potential",
                 "effort/discomfort", "smoothness/joint-length", "smoothness/joint-velocity",
                 "smoothness/wrist-jerk"):
        assert name in FEATURE_NAMES


def test_shapes_and_trajectory_sum(reaches):
    ctx = Context(_passive(0.7))
    phi = waypoint_features(reaches, ctx, DT)
    assert phi.shape == (5, 12, 34)
    assert_allclose(trajectory_features(reaches, ctx, DT), phi.sum(axis=1) * DT)


def test_trajectories_do_not_interact(reaches):
    ctx = Context(_passive(0.7))
    assert_allclose(waypoint_features(reaches[2:3], ctx, DT), waypoint_features(reaches, ctx, DT)[2:3])


def test_waypoint_cost_is_the_weighted_rate_times_dt(reaches):
    ctx = Context(_passive(0.7))
    w = np.random.default_rng(2).uniform(size=34)
    cost = waypoint_cost(w, ctx, DT)(reaches)
    assert cost.shape == (5, 12)
    assert_allclose(cost.sum(axis=1), trajectory_features(reaches, ctx, DT) @ w)


def test_bad_input_names_the_field():
    ctx = Context(_passive())
    with pytest.raises(InputError, match="q must have shape"):
        waypoint_features(np.zeros((4, 15)), ctx, DT)
    with pytest.raises(InputError, match="dt"):
        waypoint_features(np.zeros((1, 4, 15)), ctx, 0.0)
    with pytest.raises(InputError, match="w must have shape"):
        waypoint_cost(np.ones(3), ctx, DT)
    with pytest.raises(InputError, match="passive_q"):
        Context(np.zeros(14))


def test_context_caches_the_passive_head_and_gaze():
    ctx = Context(_passive(1.0))
    assert_allclose(ctx.passive_gaze, [-1.0, 0.0, 0.0], atol=1e-15)
    assert_allclose(ctx.passive_head[:2], [1.0, 0.0], atol=1e-15)
    assert ctx.passive_points is ctx.passive_points
    assert ctx.objects.shape == (0, 3)


def test_normaliser_spreads_and_constant_features():
    far = Context(_passive(4.0))
    scale = random_configuration_normaliser(far, np.random.default_rng(0), n=2000, n_trajectories=20)
    assert scale.shape == (34,)
    assert np.all(scale > 0)
    assert_array_equal(scale[FAMILIES["distance"]], 1.0)  # never within 0.8 m
    assert scale[FEATURE_NAMES.index("visibility/pelvis")] == 1.0  # the pelvis does not move
    assert np.all(scale[FAMILIES["smoothness"]] != 1.0)
    near = Context(_passive(0.6))
    scale = random_configuration_normaliser(near, np.random.default_rng(0), n=2000, n_trajectories=20)
    assert scale[FEATURE_NAMES.index("distance/wrist-pelvis")] != 1.0
