"""Feature differences of demonstrations that are exact local optima of a known linear cost w*ᵀΦ.

Around demonstration d each feature is quadratic in the perturbation ε ∈ ℝⁿ,

    ΔΦ_{d,k,f} = J_{d,f} ε_k + ½ ε_kᵀ H_{d,f} ε_k,

with w*ᵀJ_d = 0 (no first-order change of the cost: a stationary point) and Σ_f w*_f H_{d,f} ⪰ 0 (a
minimum), so w*ᵀΔΦ_{d,k} ≥ 0 for every sample. Feature 0 plays the smoothness term: its Hessian is
positive definite and carries the curvature that makes the demonstrations minima. Features get unrelated
units, and the last ``n_constant`` features never change (like a distance pair that stays out of range),
so their weights are not identifiable. Used by the tests and the benchmark of :mod:`pipeline.ioc.pi_irl`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class LocallyOptimalProblem:
    """delta_phi (D, K, F) in the features' own units and the true weights in those units."""

    delta_phi: np.ndarray
    true_weights: np.ndarray
    feature_units: np.ndarray


def locally_optimal_problem(
    rng: np.random.Generator,
    *,
    n_demos: int = 20,
    n_samples: int = 300,
    n_features: int = 8,
    n_perturbation: int = 6,
    sigma: float = 0.05,
    n_constant: int = 1,
    unit_spread: float = 3.0,
    suboptimality: float = 0.0,
) -> LocallyOptimalProblem:
    """Sample a problem; sigma is the perturbation's size relative to the features' curvature.

    unit_spread: features are scaled by 10^U(−unit_spread, unit_spread) (weights by its inverse).
    suboptimality: size of the leftover first-order change w*ᵀJ_d of each demonstration relative to ‖J_d‖
        (0: exact optima).
    """
    n_varying = n_features - n_constant
    true_unit = rng.dirichlet(np.full(n_features, 2.0))
    # The smoothness Hessian is lifted by 1/w*_0: a tiny w*_0 would make feature 0 alone separate every
    # sample (the collapse that a too large σ causes), whatever σ is.
    true_unit[0] = max(true_unit[0], 0.5 / n_features)
    true_unit /= true_unit.sum()
    w = true_unit[:n_varying]

    jacobians = rng.standard_normal((n_demos, n_varying, n_perturbation))
    jacobians -= np.einsum("f,dp->dfp", w / (w @ w), np.einsum("f,dfp->dp", w, jacobians))
    jacobians += suboptimality * np.einsum("f,dp->dfp", w / (w @ w), rng.standard_normal((n_demos, n_perturbation)))

    half = rng.standard_normal((n_demos, n_varying, n_perturbation, n_perturbation))
    hessians = 0.5 * (half + half.transpose(0, 1, 3, 2))
    basis = rng.standard_normal((n_demos, n_perturbation, n_perturbation))
    hessians[:, 0] = basis @ basis.transpose(0, 2, 1) / n_perturbation + np.eye(n_perturbation)
    # Lift the smoothness Hessian until the cost Hessian Σ_f w*_f H_f is positive definite.
    cost_hessian_min = np.linalg.eigvalsh(np.einsum("f,dfij->dij", w, hessians))[:, 0]
    lift = np.maximum(0.1 - cost_hessian_min, 0.0) / w[0]
    hessians[:, 0] += lift[:, None, None] * np.eye(n_perturbation)

    eps = sigma * rng.standard_normal((n_demos, n_samples, n_perturbation))
    delta = np.zeros((n_demos, n_samples, n_features))
    delta[..., :n_varying] = np.einsum("dfp,dkp->dkf", jacobians, eps) + 0.5 * np.einsum(
        "dkp,dfpq,dkq->dkf", eps, hessians, eps
    )
    units = 10.0 ** rng.uniform(-unit_spread, unit_spread, n_features)
    return LocallyOptimalProblem(delta_phi=delta * units, true_weights=true_unit / units, feature_units=units)
