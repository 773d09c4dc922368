"""Trajectory planning: finite-difference matrices, smooth noise, STOMP, and the classic baselines."""

from pipeline.planning.baselines import (
    min_jerk_hand,
    min_jerk_joint,
    min_jerk_profile,
    weight_baselines,
)
from pipeline.planning.finite_difference import (
    difference_matrix,
    differences,
    free_waypoints,
    precision_matrix,
    rest_to_rest,
    row_waypoints,
    stencil,
)
from pipeline.planning.noise import SmoothNoise
from pipeline.planning.stomp import (
    StateCost,
    StompResult,
    StompSettings,
    smoothing_matrix,
    stomp,
)

__all__ = [
    "SmoothNoise",
    "StateCost",
    "StompResult",
    "StompSettings",
    "difference_matrix",
    "differences",
    "free_waypoints",
    "min_jerk_hand",
    "min_jerk_joint",
    "min_jerk_profile",
    "precision_matrix",
    "rest_to_rest",
    "row_waypoints",
    "smoothing_matrix",
    "stencil",
    "stomp",
    "weight_baselines",
]
