"""Finite-difference matrices over a trajectory that is at rest beyond its ends.

A trajectory θ has N waypoints θ_0 … θ_{N−1} (rows) of D joints (columns). θ_0, the start, and
θ_{N−1}, the grasp, are fixed; the interior θ_1 … θ_{N−2} is free. With ``free_end`` the last
waypoint is free as well (a goal-set problem).

Padding: before θ_0 the trajectory is extended by ``order − 1`` copies of θ_0, after θ_{N−1} by
``order − 1`` copies of θ_{N−1}, so the motion starts and ends at rest. A holds every ``order``-th
difference of that padded sequence, N + order − 2 rows, with the padding columns folded onto
columns 0 and N−1, so A acts on the N waypoints directly and ‖Aθ‖² is the sum of squared
accelerations (order 2) or jerks (order 3) including those the ends force. Row r is the stencil
that starts at padded index r, i.e. it spans waypoints r − order + 1 … r + 1 (clipped to 0 … N−1).
For order 2, row r is the acceleration at waypoint r; rows 0 and N−1 are θ_1 − θ_0 and
θ_{N−2} − θ_{N−1}.

Differences are per waypoint (no time step, dt = 1): ‖Aθ‖² is in rad² per step^(2·order).
R = AᵀA restricted to the free waypoints is the precision of STOMP's smooth noise and the matrix of
its control cost ½ θᵀRθ.
"""

from __future__ import annotations

import numpy as np
from scipy.special import comb

from pipeline.errors import InputError


def _check(n_waypoints: int, order: int) -> None:
    if n_waypoints < 3:
        raise InputError(f"n_waypoints: need at least 3 waypoints (start, one free, end), got {n_waypoints}")
    if order < 1:
        raise InputError(f"order: the difference order must be at least 1, got {order}")


def stencil(order: int) -> np.ndarray:
    """Coefficients of the forward difference of this order, e.g. [1, −2, 1] for order 2."""
    k = np.arange(order + 1)
    return (-1.0) ** (order - k) * comb(order, k)


def difference_matrix(n_waypoints: int, order: int = 2) -> np.ndarray:
    """A, shape (N + order − 2, N): the ``order``-th differences of θ held at rest beyond its ends.

    See the module docstring for the padding and which waypoints row r spans.
    """
    _check(n_waypoints, order)
    pad = order - 1
    n_rows = n_waypoints + order - 2
    padded = np.zeros((n_rows, n_waypoints + 2 * pad))
    coefficients = stencil(order)
    for shift, c in enumerate(coefficients):  # order + 1 diagonals, not a loop over waypoints
        padded[np.arange(n_rows), np.arange(n_rows) + shift] = c
    a = padded[:, pad : pad + n_waypoints].copy()
    a[:, 0] += padded[:, :pad].sum(axis=1)
    a[:, -1] += padded[:, pad + n_waypoints :].sum(axis=1)
    return a


def differences(trajectories: np.ndarray, order: int = 2) -> np.ndarray:
    """A θ along the waypoint axis (−2) of ``trajectories`` (…, N, D), without forming A.

    Returns (…, N + order − 2, D); equal to ``difference_matrix(N, order) @ θ``.
    """
    pad = order - 1
    if pad == 0:
        return np.diff(trajectories, n=order, axis=-2)
    first = np.repeat(trajectories[..., :1, :], pad, axis=-2)
    last = np.repeat(trajectories[..., -1:, :], pad, axis=-2)
    return np.diff(np.concatenate([first, trajectories, last], axis=-2), n=order, axis=-2)


def row_waypoints(n_waypoints: int, order: int = 2) -> np.ndarray:
    """The waypoint each row of A is centred on (rounded down, clipped to 0 … N−1), shape (rows,).

    Used to charge a row's squared difference to one waypoint, e.g. for a per-waypoint control cost.
    """
    _check(n_waypoints, order)
    rows = np.arange(n_waypoints + order - 2)
    return np.clip(rows + 1 - (order + 1) // 2, 0, n_waypoints - 1)


def free_waypoints(n_waypoints: int, free_end: bool = False) -> slice:
    """The free waypoints: 1 … N−2, or 1 … N−1 with ``free_end``."""
    return slice(1, n_waypoints if free_end else n_waypoints - 1)


def precision_matrix(n_waypoints: int, order: int = 2, free_end: bool = False) -> np.ndarray:
    """R = AᵀA restricted to the free waypoints, shape (n_free, n_free), symmetric positive definite.

    n_free = N − 2, or N − 1 with ``free_end``; row/column i is waypoint i + 1.
    """
    a = difference_matrix(n_waypoints, order)[:, free_waypoints(n_waypoints, free_end)]
    return a.T @ a


def rest_to_rest(start: np.ndarray, goal: np.ndarray, n_waypoints: int, order: int = 2) -> np.ndarray:
    """The trajectory (N, D) from ``start`` to ``goal`` of least ‖Aθ‖²: minimum acceleration (order 2)
    or jerk (order 3) for a motion at rest at both ends.

    It runs along the straight joint-space line with a smooth time profile, so unlike the uniformly
    timed line it has no kinks where the padding meets the ends.
    """
    start, goal = np.atleast_1d(np.asarray(start, dtype=float)), np.atleast_1d(np.asarray(goal, dtype=float))
    if start.shape != goal.shape or start.ndim != 1:
        raise InputError(f"start, goal: expected two vectors of the same length, got {start.shape} and {goal.shape}")
    a = difference_matrix(n_waypoints, order)
    free = free_waypoints(n_waypoints)
    # Per joint θ = start + s (goal − start) with one profile s: minimise ‖A s‖² with s_0 = 0, s_{N−1} = 1.
    profile = np.zeros(n_waypoints)
    profile[-1] = 1.0
    profile[free] = np.linalg.solve(a[:, free].T @ a[:, free], -a[:, free].T @ a[:, -1])
    return start + profile[:, None] * (goal - start)
