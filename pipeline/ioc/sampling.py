"""The samples PI-IRL learns from: K smooth perturbations of each demonstration and their features.

τ_{d,k} = τ_d + ε_k with ε ~ N(0, σ_j² R⁻¹) (zero at the start and the grasp); Φ_{d,0} is the
demonstration's own feature count, so the table's sample 0 is the demonstration.
"""

from __future__ import annotations

import numpy as np

from pipeline.features import Context, trajectory_features
from pipeline.planning import SmoothNoise


def perturbation_features(demo: np.ndarray, ctx: Context, dt: float, k: int, sigma: np.ndarray,
                          rng: np.random.Generator, noise: SmoothNoise | None = None,
                          keep_samples: bool = False) -> tuple[np.ndarray, np.ndarray | None]:
    """Φ of the demonstration and its K perturbations, ``(K + 1, F)``; the perturbed trajectories too if asked."""
    noise = noise or SmoothNoise(len(demo))
    samples = np.empty((k + 1, *demo.shape))
    samples[0] = demo
    samples[1:] = demo + noise.sample(rng, k, sigma)
    phi = trajectory_features(samples, ctx, dt)
    return phi, (samples if keep_samples else None)
