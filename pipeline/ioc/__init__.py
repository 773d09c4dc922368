"""Inverse optimal control: learn linear cost weights from demonstrations and their perturbations."""

from pipeline.ioc.normalise import difference_normaliser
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

__all__ = [
    "DEFAULT_LAM",
    "IrlResult",
    "LambdaSelection",
    "difference_normaliser",
    "feature_differences",
    "loss_and_gradient",
    "negative_log_likelihood",
    "pi_irl",
    "pi_irl_from_differences",
    "select_lambda",
]
