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

Holding the waypoint next to each end fixed as well (:class:`PerturbationNoise`, ``held = 2``, the
stage's default) makes R exactly the Hessian of the joint-acceleration feature over the perturbed
waypoints: that feature has no term centred on an end waypoint, so with only the ends fixed its
Hessian lacks the corner entries that R's ends-at-rest padding adds, and R's modes are not its
eigenvectors; a perturbation then reads rough demonstration error through the corners. Measured as
above (10 modes): 0.951 → 0.988 from the true configurations, 0.196 → 0.22 from the retargeted ones.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from pipeline.errors import InputError
from pipeline.features import FEATURE_NAMES, Context, trajectory_features
from pipeline.planning import SmoothNoise
from pipeline.segment.demo_blocks import demo_blocks


class PerturbationNoise:
    """Smooth perturbations ε (n_samples, N, D) that keep ``held`` waypoints fixed at each end.

    ε is :class:`~pipeline.planning.SmoothNoise` over waypoints held − 1 … N − held (its own ends, zero),
    so waypoints 0 … held − 1 and N − held … N − 1 do not move; ``held = 1`` is SmoothNoise itself.
    """

    def __init__(self, n_waypoints: int, n_modes: int | None = None, held: int = 2) -> None:
        if n_modes is not None and (isinstance(n_modes, bool) or not isinstance(n_modes, int) or n_modes < 1):
            raise InputError(f"n_modes: expected a positive whole number of modes or null, got {n_modes!r}")
        if isinstance(held, bool) or not isinstance(held, int) or held < 1:
            raise InputError(f"held: expected a whole number of waypoints ≥ 1, got {held!r}")
        inner = n_waypoints - 2 * (held - 1)
        if inner < 3:
            raise InputError(f"held: {held} waypoints at each end leave nothing to perturb of {n_waypoints}")
        self.n_waypoints, self.held = n_waypoints, held
        self.noise = SmoothNoise(inner, n_modes=None if n_modes is None else min(n_modes, inner - 2))

    def sample(self, rng: np.random.Generator, n_samples: int, sigma: np.ndarray) -> np.ndarray:
        out = np.zeros((n_samples, self.n_waypoints, len(sigma)))
        out[:, self.held - 1 : self.n_waypoints - self.held + 1] = self.noise.sample(rng, n_samples, sigma)
        return out


def perturbation_features(
    demo: np.ndarray,
    ctx: Context,
    dt: float,
    k: int,
    sigma: np.ndarray,
    rng: np.random.Generator,
    noise: SmoothNoise | PerturbationNoise | None = None,
    keep_samples: bool = False,
) -> tuple[np.ndarray, np.ndarray | None]:
    """Φ of the demonstration and its K perturbations, ``(K + 1, F)``; the perturbed trajectories too if asked."""
    noise = noise or SmoothNoise(len(demo))
    samples = np.empty((k + 1, *demo.shape))
    samples[0] = demo
    samples[1:] = demo + noise.sample(rng, k, sigma)
    phi = trajectory_features(samples, ctx, dt)
    return phi, (samples if keep_samples else None)


def features_array(features: pd.DataFrame, source: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """demo ids (D,), reach ids (D,), Φ (D, K+1, F) from the features table."""
    missing = [c for c in ("demo_id", "reach_id", "sample", *FEATURE_NAMES) if c not in features.columns]
    if missing:
        raise InputError(f"{source}: missing column(s) {', '.join(missing[:5])}")
    features, ids, n = demo_blocks(features, "sample", "samples", source)
    if features["sample"].to_numpy().reshape(len(ids), -1)[:, 0].any():
        raise InputError(f"{source}: every demo needs its sample 0 (the demonstration)")
    phi = features[list(FEATURE_NAMES)].to_numpy(dtype=float).reshape(len(ids), n, len(FEATURE_NAMES))
    if not np.isfinite(phi).all():  # sample writes finite features only; a NaN reached the learner unnoticed
        d, k, f = np.argwhere(~np.isfinite(phi))[0]
        raise InputError(f"{source}: demo {ids[d]}, sample {k}: feature {FEATURE_NAMES[f]} is {phi[d, k, f]}")
    reach = features["reach_id"].to_numpy().reshape(len(ids), -1)[:, 0]
    return ids, reach, phi
