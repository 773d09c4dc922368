"""Inverse optimal control: learn linear cost weights from demonstrations, by trajectory matching (the default,
``fit_matching``) or by PI-IRL from their sampled perturbations (``pi_irl``)."""

from pipeline.ioc.difference_scale import DifferenceMoments, difference_moments, difference_normaliser
from pipeline.ioc.pi_irl import (
    DEFAULT_LAM,
    IrlResult,
    LambdaSelection,
    feature_differences,
    loss_and_gradient,
    negative_log_likelihood,
    pi_irl,
    pi_irl_from_differences,
    select_lambda,
)
from pipeline.ioc.trajectory_matching import (
    MatchingResult,
    MatchingSettings,
    Reaches,
    fit_matching,
)

__all__ = [
    "DEFAULT_LAM",
    "DifferenceMoments",
    "IrlResult",
    "LambdaSelection",
    "MatchingResult",
    "MatchingSettings",
    "Reaches",
    "difference_moments",
    "difference_normaliser",
    "feature_differences",
    "fit_matching",
    "loss_and_gradient",
    "negative_log_likelihood",
    "pi_irl",
    "pi_irl_from_differences",
    "select_lambda",
]
