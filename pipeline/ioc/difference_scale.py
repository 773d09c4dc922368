"""Per-feature scale of the feature differences ΔΦ_{d,k} = Φ_{d,k} − Φ_d.

Features live in unrelated units (metres, radians, squared accelerations); PI-IRL compares them only
through ΔΦ, so each feature is divided by the spread of its own differences before learning. A feature
whose differences are all (numerically) zero never changes across the samples: the data say nothing about
its weight, so it is flagged as not identifiable instead of being divided by ~0.
"""

from __future__ import annotations

import numpy as np

from pipeline.errors import InputError


def difference_normaliser(
    delta_phi: np.ndarray, *, magnitude: np.ndarray | None = None, rtol: float = 1e-12
) -> tuple[np.ndarray, np.ndarray]:
    """Spread n_f = sqrt(mean_{d,k} ΔΦ_{d,k,f}²) of each feature's differences, and which features change.

    The root mean square (not the standard deviation) is used so that a feature shifted by the same amount
    in every sample still counts as changing: that shift is seen by the likelihood.

    Args:
        delta_phi: (D, K, F) feature differences, samples minus their demonstration.
        magnitude: (F,) typical size of each feature's values Φ (e.g. their RMS). A feature is then
            identifiable when n_f > rtol · magnitude_f: the floor absorbs the round-off of Φ_{d,k} − Φ_d
            of a feature that does not really change. The test is per feature, never against other
            features, whose units are unrelated (a jerk's differences dwarf a distance's). Without
            it, a feature is identifiable when any difference is non-zero.

    Returns:
        normaliser: (F,) n_f, set to 1 for features that are not identifiable.
        identifiable: (F,) bool.
    """
    delta_phi = np.asarray(delta_phi, dtype=np.float64)
    if delta_phi.ndim != 3:
        raise InputError(f"delta_phi: expected shape (D, K, F), got {delta_phi.shape}")
    if delta_phi.shape[0] * delta_phi.shape[1] == 0:
        raise InputError(f"delta_phi: no demonstrations or no samples, shape {delta_phi.shape}")
    flat = delta_phi.reshape(-1, delta_phi.shape[2])
    rms = np.sqrt(np.einsum("nf,nf->f", flat, flat) / flat.shape[0])
    floor = 0.0 if magnitude is None else rtol * np.abs(np.asarray(magnitude, dtype=np.float64))
    identifiable = rms > floor
    return np.where(identifiable, rms, 1.0), identifiable
