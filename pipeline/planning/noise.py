"""Smooth noise: ε ~ N(0, σ_j² Σ) per joint j, Σ = R⁻¹ / max(R⁻¹), zero at the fixed waypoints.

R is the precision matrix of ``finite_difference.precision_matrix`` (squared accelerations or
jerks, ends at rest), so ε is smooth and vanishes at the start and at the grasp (the grasp is free
with ``free_end``).

Scale: R⁻¹ is normalised so that its largest entry is 1. That entry is the variance of the
waypoint that moves most (the middle one, or the free end), so σ_j is the standard deviation of
joint j at that waypoint, in the joint's own unit: σ means what it says. Unnormalised R⁻¹ is
``covariance() * peak_variance``. STOMP's update matrix M (columns of R⁻¹ scaled to a maximum of
1/N) does not depend on this scale.

Draws solve Uε = z with z ~ N(0, I) and R = UᵀU the banded Cholesky factor, so cov ε = R⁻¹; the
banded back substitution costs O(N · order) per joint and sample, and drawing z dominates.

``n_modes`` trades exactness for fewer normal draws: ε is then drawn in the span of the ``n_modes``
eigenvectors of R⁻¹ with the largest variances (for N = 100 and order 2, 20 modes hold all but
0.02 % of the variance, for order 3 all but 3·10⁻⁶). The dropped modes are the rough ones; STOMP's
update M damps them by a further factor of their variance, so a planner loses nothing it uses,
while the squared accelerations of a draw (an equal share per mode in expectation) do lose the dropped
modes' share. That share is a second-order change of the smoothness features; PI-IRL at small σ reads
first-order changes, and perturbs in the smoothest modes on purpose (see ``pipeline.ioc.sampling``).
"""

from __future__ import annotations

import numba
import numpy as np
from scipy.linalg import cho_solve_banded, cholesky_banded

from pipeline.errors import InputError
from pipeline.planning.finite_difference import free_waypoints, precision_matrix


@numba.njit(cache=True, nogil=True)
def _back_substitute(diagonal: np.ndarray, upper: np.ndarray, x: np.ndarray) -> None:
    """Solve U x = z in place (x holds z on entry): x (n, m), one column per sample and joint.

    U is upper banded: U[i, i] = diagonal[i], U[i, i + j] = upper[j − 1, i] for j = 1 … bandwidth.
    """
    n, m = x.shape
    bandwidth = upper.shape[0]
    for i in range(n - 1, -1, -1):
        row = x[i]
        for j in range(1, min(bandwidth, n - 1 - i) + 1):
            u = upper[j - 1, i]
            below = x[i + j]
            for c in range(m):
                row[c] -= u * below[c]
        inverse = 1.0 / diagonal[i]
        for c in range(m):
            row[c] *= inverse


class SmoothNoise:
    """Sampler of smooth trajectory noise for one (n_waypoints, order, free_end); build once, draw often."""

    def __init__(self, n_waypoints: int, order: int = 2, free_end: bool = False, n_modes: int | None = None) -> None:
        self.n_waypoints = n_waypoints
        self.order = order
        self.free_end = free_end
        self.free = free_waypoints(n_waypoints, free_end)
        r = precision_matrix(n_waypoints, order, free_end)
        n_free = r.shape[0]
        # R is banded with bandwidth = order; LAPACK upper banded storage: ab[order + i − j, j] = R[i, j].
        bandwidth = min(order, n_free - 1)
        banded = np.zeros((bandwidth + 1, n_free))
        for j in range(bandwidth + 1):
            banded[bandwidth - j, j:] = np.diagonal(r, j)
        factor = cholesky_banded(banded, lower=False)
        self._diagonal = np.ascontiguousarray(factor[bandwidth])
        # upper[j − 1, i] = U[i, i + j], stored at factor[bandwidth − j, i + j].
        self._upper = np.zeros((bandwidth, n_free))
        for j in range(1, bandwidth + 1):
            self._upper[j - 1, : n_free - j] = factor[bandwidth - j, j:]
        self._precision_inverse = cho_solve_banded((factor, False), np.eye(n_free))
        self.peak_variance = float(self._precision_inverse.max())
        """max(R⁻¹): the normalisation of the covariance (see the module docstring)."""
        self.n_modes = n_modes
        self._modes: np.ndarray | None = None  # (n_free, n_modes): v / sqrt(λ · peak) for R v = λ v
        if n_modes is not None:
            if not 1 <= n_modes <= n_free:
                raise InputError(f"n_modes: expected 1 … {n_free} (the free waypoints), got {n_modes}")
            eigenvalues, eigenvectors = np.linalg.eigh(r)  # ascending λ of R: descending variance 1/λ
            self._modes = eigenvectors[:, :n_modes] / np.sqrt(eigenvalues[:n_modes] * self.peak_variance)

    @property
    def n_free(self) -> int:
        return self._diagonal.shape[0]

    def covariance(self) -> np.ndarray:
        """Σ = R⁻¹ / max(R⁻¹), the covariance of the draws (truncated to ``n_modes`` if set), embedded
        in (N, N) with zero rows and columns at the fixed waypoints."""
        out = np.zeros((self.n_waypoints, self.n_waypoints))
        if self._modes is None:
            out[self.free, self.free] = self._precision_inverse / self.peak_variance
        else:
            out[self.free, self.free] = self._modes @ self._modes.T
        return out

    def precision_inverse(self) -> np.ndarray:
        """R⁻¹ over the free waypoints, unnormalised, shape (n_free, n_free)."""
        return self._precision_inverse.copy()

    def sample(
        self,
        rng: np.random.Generator,
        n_samples: int,
        sigma: np.ndarray,
        out: np.ndarray | None = None,
    ) -> np.ndarray:
        """ε, shape (n_samples, N, D): ε[:, :, j] ~ N(0, σ_j² Σ), exactly zero at the fixed waypoints.

        ``sigma`` (D,) is the per-joint standard deviation at the waypoint that moves most.
        ``out`` (n_samples, N, D), if given, is filled and returned.
        """
        sigma = np.asarray(sigma, dtype=float)
        if sigma.ndim != 1 or not np.all(np.isfinite(sigma)) or np.any(sigma < 0):
            raise InputError(f"sigma: expected a 1-D array of finite non-negative standard deviations, got {sigma!r}")
        shape = (n_samples, self.n_waypoints, sigma.shape[0])
        if out is None:
            out = np.empty(shape)
        elif out.shape != shape:
            raise InputError(f"out: expected shape {shape}, got {out.shape}")
        self.draw_into(rng, sigma, out)
        return out

    def draw_into(self, rng: np.random.Generator, sigma: np.ndarray, out: np.ndarray) -> None:
        """``sample`` without its checks, for hot loops: fills ``out`` (n_samples, N, D) given a
        valid float ``sigma`` (D,)."""
        n_samples, _, n_joints = out.shape
        out[:, : self.free.start] = 0.0
        out[:, self.free.stop :] = 0.0
        # Waypoint- (or mode-) major, so both paths act on contiguous rows of n_samples · D columns.
        if self._modes is None:
            x = rng.standard_normal((self.n_free, n_samples, n_joints))
            x *= sigma / np.sqrt(self.peak_variance)
            _back_substitute(self._diagonal, self._upper, x.reshape(self.n_free, -1))
        else:
            z = rng.standard_normal((self._modes.shape[1], n_samples, n_joints))
            z *= sigma
            x = (self._modes @ z.reshape(z.shape[0], -1)).reshape(self.n_free, n_samples, n_joints)
        out[:, self.free] = x.transpose(1, 0, 2)
