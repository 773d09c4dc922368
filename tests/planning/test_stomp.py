import numpy as np
import pytest
from numpy.testing import assert_array_equal

from pipeline.errors import InputError
from pipeline.planning.polish import polish
from pipeline.planning.stomp import StompSettings, stomp


def _via_point_cost(target: np.ndarray):
    def cost(trajectories: np.ndarray) -> np.ndarray:
        return np.square(trajectories - target).sum(axis=-1)

    return cost


def test_n_fixed_holds_the_neighbours_of_the_ends_and_moves_the_rest():
    n, d = 20, 2
    theta0 = np.zeros((n, d))
    cost = _via_point_cost(np.ones(d))  # pulls every waypoint, the fixed ones included, towards 1
    settings = StompSettings(n_iterations=30, sigma=0.5, n_fixed=2)
    planned = stomp(theta0, cost, settings, np.random.default_rng(0)).trajectory
    assert_array_equal(planned[[0, 1, -2, -1]], theta0[[0, 1, -2, -1]])
    assert np.abs(planned[2:-2]).max() > 0.1
    polished = polish(planned, cost, n_fixed=2, max_iter=50).trajectory
    assert_array_equal(polished[[0, 1, -2, -1]], theta0[[0, 1, -2, -1]])
    assert cost(polished[None]).sum() < cost(planned[None]).sum()


def test_n_fixed_must_leave_the_end_free_when_asked_to():
    with pytest.raises(InputError, match="n_fixed"):
        StompSettings(n_fixed=2, free_end=True)
    with pytest.raises(InputError, match="n_fixed"):
        StompSettings(n_fixed=0)
