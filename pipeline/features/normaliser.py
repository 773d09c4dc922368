"""Feature normalisers: each feature's spread, so that learned weights are comparable.

The spread of a per-waypoint rate φ_k is its standard deviation over random configurations of the
active person (body joints uniform within the joint limits, the pelvis where ``base_q`` puts it),
and, for the smoothness features, which vanish on a single configuration, over the waypoints of
random smooth reaches between such configurations. A feature that never changes (a distance pair
that stays beyond 0.8 m) has zero spread and gets the normaliser 1. The result is aligned with
FEATURE_NAMES and is stored beside each learned weight.
"""

from __future__ import annotations

import numpy as np

from pipeline.features import FAMILIES, waypoint_features
from pipeline.features.context import Context
from pipeline.human.joints import BODY_JOINTS, LOWER, NQ, REST, UPPER


def random_configurations(rng: np.random.Generator, n: int, base_q: np.ndarray = REST) -> np.ndarray:
    """n configurations ``(n, 15)``: base_q's pelvis pose, body joints uniform within the limits."""
    q = np.tile(np.asarray(base_q, dtype=np.float64), (n, 1))
    q[:, BODY_JOINTS] = rng.uniform(LOWER[BODY_JOINTS], UPPER[BODY_JOINTS], (n, BODY_JOINTS.size))
    return q


def random_smooth_trajectories(
    rng: np.random.Generator, n: int, n_waypoints: int, base_q: np.ndarray = REST
) -> np.ndarray:
    """n reaches ``(n, N, 15)``: a minimum-jerk blend between two random configurations plus a
    half-sine detour of up to a quarter of each joint's range, clipped to the limits."""
    start = random_configurations(rng, n, base_q)
    goal = random_configurations(rng, n, base_q)
    s = np.linspace(0.0, 1.0, n_waypoints)[None, :, None]
    blend = 10 * s**3 - 15 * s**4 + 6 * s**5
    detour = np.zeros((n, 1, NQ))
    detour[:, 0, BODY_JOINTS] = rng.uniform(-0.25, 0.25, (n, BODY_JOINTS.size)) * (UPPER - LOWER)[BODY_JOINTS]
    q = start[:, None] + (goal - start)[:, None] * blend + np.sin(np.pi * s) * detour
    return np.clip(q, LOWER, UPPER)


def _spread(phi: np.ndarray) -> np.ndarray:
    phi = phi.reshape(-1, phi.shape[-1])
    constant = phi.max(axis=0) == phi.min(axis=0)  # std of a constant is rounding noise, not 0
    return np.where(constant, 1.0, phi.std(axis=0))


def random_configuration_normaliser(
    ctx: Context,
    rng: np.random.Generator,
    n: int = 20_000,
    *,
    base_q: np.ndarray = REST,
    dt: float = 0.01,
    n_waypoints: int = 100,
    n_trajectories: int = 200,
) -> np.ndarray:
    """Spread of each feature's rate φ_k, ``(34,)`` in the order of FEATURE_NAMES (zero spread → 1).

    ``n`` random configurations give the distance, visibility and effort spreads;
    ``n_trajectories`` random smooth reaches of ``n_waypoints`` waypoints ``dt`` apart give the
    smoothness spreads.
    """
    scale = _spread(waypoint_features(random_configurations(rng, n, base_q)[:, None], ctx, dt))
    reaches = random_smooth_trajectories(rng, n_trajectories, n_waypoints, base_q)
    smooth = FAMILIES["smoothness"]
    scale[smooth] = _spread(waypoint_features(reaches, ctx, dt)[..., smooth])
    return scale
