"""The tables' frame: a log's samples timed from its start, in metres and z up.

y-up logs are turned z-up by R = rotation of +90° about x: (x, y, z) → (x, −z, y), and q ← q_R ⊗ q.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

_Q_Y_UP_TO_Z_UP = np.array([np.sqrt(0.5), 0.0, 0.0, np.sqrt(0.5)])  # (x, y, z, w): +90° about x


def y_up_to_z_up(xyz: np.ndarray) -> np.ndarray:
    """R·p for R = +90° about x: (x, y, z) → (x, −z, y)."""
    return np.stack([xyz[..., 0], -xyz[..., 2], xyz[..., 1]], axis=-1)


def quaternion_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product a ⊗ b of (x, y, z, w) quaternions, broadcast over leading axes."""
    ax, ay, az, aw = np.moveaxis(a, -1, 0)
    bx, by, bz, bw = np.moveaxis(b, -1, 0)
    return np.stack(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ],
        axis=-1,
    )


@dataclass
class LogFrame:
    """How a log's samples are brought into the tables' frame: t ← t − start, p ← R·(scale·p)."""

    start: int
    scale: float
    up_axis: str

    def positions(self, p: np.ndarray) -> np.ndarray:
        p = p if self.scale == 1.0 else p * self.scale
        return y_up_to_z_up(p) if self.up_axis == "y" else p

    def orientations(self, q: np.ndarray) -> np.ndarray:
        return quaternion_multiply(_Q_Y_UP_TO_Z_UP, q) if self.up_axis == "y" else q
