"""The samples PI-IRL learns from: K smooth perturbations of each demonstration and their features.

τ_{d,k} = τ_d + ε_k with ε ~ N(0, σ_j² R⁻¹) (zero at the start and the grasp); Φ_{d,0} is the
demonstration's own feature count, so the table's sample 0 is the demonstration.

Perturbing in the smoothest modes only (``SmoothNoise(n, n_modes=m)``: ε in the span of the m
eigenvectors of R⁻¹ with the largest variances) is what the ``sample`` stage does by default (m = 10).
At the small σ PI-IRL needs, a sample's feature change is first order, ∇Φ·ε, so ε only reads the
demonstration's gradient along the modes it spans. A recorded demonstration's error (resampling to
waypoints, a boundary a frame off, marker noise) is rough, and the smoothness features' gradients
amplify rough error by up to the fourth or sixth power of its frequency; the dropped modes carry little
of a smooth reach and most of that error. Measured on the fixtures' true
configurations (20 reaches, K = 300, σ = 1e-5): cosine to the true weights 0.934 → 0.987 on whole
reaches and 0.779 → 0.951 with the receding-horizon cuts; with 0.01° of white noise added to the
joints, 0.11 → 0.83 (``mocap-ioc experiment acceptance`` reproduces these).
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
