import numpy as np
from numpy.testing import assert_allclose

from pipeline.planning.polish import finite_difference_gradient, polish


def _cost(q: np.ndarray) -> np.ndarray:
    """A per-waypoint cost with the polish stencil (waypoints m−1 … m+2) and a joint coupling."""
    acc = np.zeros(q.shape[:2])
    acc[:, 1:-1] = np.square(q[:, 2:] - 2 * q[:, 1:-1] + q[:, :-2]).sum(axis=2)
    jerk = np.zeros(q.shape[:2])
    jerk[:, 1:-2] = np.square(q[:, 3:] - 3 * q[:, 2:-1] + 3 * q[:, 1:-2] - q[:, :-3]).sum(axis=2)
    return acc + 0.1 * jerk + np.sin(q[..., 0] * q[..., 2])


def test_the_gradient_of_some_joints_is_the_full_gradients_columns():
    rng = np.random.default_rng(0)
    theta = rng.normal(size=(20, 5))
    free = np.arange(1, 19)
    h = np.full(5, 1e-6)
    full = finite_difference_gradient(theta, _cost, free, h)
    joints = np.array([0, 3, 4])
    part = finite_difference_gradient(theta, _cost, free, h, joints)
    assert_allclose(part[:, joints], full[:, joints], rtol=0, atol=0)
    assert not part[:, [1, 2]].any()
    # and the full one is the derivative of the total cost
    e = np.zeros_like(theta)
    e[7, 3] = 1e-5
    numeric = (_cost((theta + e)[None]).sum() - _cost((theta - e)[None]).sum()) / 2e-5
    assert_allclose(full[7, 3], numeric, rtol=1e-5)


def test_polish_moves_only_the_active_joints_and_lowers_the_cost():
    rng = np.random.default_rng(1)
    theta = np.cumsum(rng.normal(0, 0.1, size=(20, 5)), axis=0)
    active = np.array([True, False, True, True, False])
    result = polish(theta, _cost, active=active, max_iter=50)
    assert result.cost < result.initial_cost
    assert_allclose(result.trajectory[:, ~active], theta[:, ~active], rtol=0, atol=0)
    assert_allclose(result.trajectory[[0, -1]], theta[[0, -1]], rtol=0, atol=0)
