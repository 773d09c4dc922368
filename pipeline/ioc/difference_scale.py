"""Per-feature scale of the feature differences ΔΦ_{d,k} = Φ_{d,k} − Φ_d.

Features live in unrelated units (metres, radians, squared accelerations); PI-IRL compares them only
through ΔΦ, so each feature is divided by the spread of its own differences before learning. A feature
whose differences are all (numerically) zero never changes across the samples: the data say nothing about
its weight, so it is flagged as not identifiable instead of being divided by ~0.
"""

from __future__ import annotations

from dataclasses import dataclass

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
    return _scale(np.sqrt(np.einsum("nf,nf->f", flat, flat) / flat.shape[0]), magnitude, rtol)


def _scale(rms: np.ndarray, magnitude: np.ndarray | None, rtol: float) -> tuple[np.ndarray, np.ndarray]:
    """n_f = ``rms`` where it exceeds rtol · |magnitude_f| (or 0 without a magnitude), else 1; and that test."""
    floor = 0.0 if magnitude is None else rtol * np.abs(np.asarray(magnitude, dtype=np.float64))
    identifiable = rms > floor
    return np.where(identifiable, rms, 1.0), identifiable


@dataclass(frozen=True)
class DifferenceMoments:
    """What the normaliser of :func:`difference_normaliser` needs of Φ (D, K+1, F), summed over demonstrations:
    Σ_{d,k} ΔΦ_{d,k,f}² over ``differences`` pairs and Σ_{d,k} Φ_{d,k,f}² over ``values`` samples, so that a
    table read take by take never holds every take's Φ (:func:`difference_moments`)."""

    difference_squares: np.ndarray
    differences: int
    value_squares: np.ndarray
    values: int

    def normaliser(self, rtol: float = 1e-12) -> tuple[np.ndarray, np.ndarray]:
        """n_f and which features are identifiable, as :func:`difference_normaliser` with ``magnitude`` the
        RMS of Φ."""
        if self.differences == 0:
            raise InputError("delta_phi: no demonstrations or no samples")
        rms = np.sqrt(self.difference_squares / self.differences)
        return _scale(rms, np.sqrt(self.value_squares / self.values), rtol)


def running_sum(before: np.ndarray | None, rows: np.ndarray) -> np.ndarray:
    """Σ over the rows (n, F) after ``before``, added row after row as numpy's reduction over the first axis of
    one array adds them: blocks summed so, in order, give the bits of the whole array's sum."""
    return np.add.reduce(rows if before is None else np.concatenate([before[None], rows]), axis=0)


def difference_moments(phi: np.ndarray, before: DifferenceMoments | None = None) -> DifferenceMoments:
    """The moments of Φ (D, K+1, F) (sample 0 the demonstration) added to ``before``, the moments of the
    demonstrations that come before these."""
    phi = np.asarray(phi, dtype=np.float64)
    if phi.ndim != 3 or phi.shape[1] < 2 or phi.shape[2] < 1:
        raise InputError(f"phi: expected shape (D, K+1, F) with K ≥ 1 samples, F ≥ 1 features, got {phi.shape}")
    if not np.isfinite(phi).all():
        d, k, f = np.argwhere(~np.isfinite(phi))[0]
        raise InputError(f"phi: non-finite value at demonstration {d}, sample {k}, feature {f}")
    f = phi.shape[2]
    delta = (phi[:, 1:, :] - phi[:, :1, :]).reshape(-1, f)
    values = phi.reshape(-1, f)
    return DifferenceMoments(
        running_sum(None if before is None else before.difference_squares, delta * delta),
        (0 if before is None else before.differences) + delta.shape[0],
        running_sum(None if before is None else before.value_squares, values**2),
        (0 if before is None else before.values) + values.shape[0],
    )
