"""A neutral in-memory recording: what an importer reads from a lab file before it is written to MCAP.

Lengths in metres, time as int64 nanoseconds since the recording's start, quaternions (x, y, z, w).
A missing or occluded marker is NaN in ``xyz``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class MarkerStream:
    """Labelled markers of one subject (a person or an object), F frames × M markers."""

    subject: str
    names: list[str]
    time_ns: np.ndarray  # (F,) int64
    xyz: np.ndarray  # (F, M, 3) float64, NaN where occluded


@dataclass
class PoseStream:
    """The pose of one rigid body (a segment of a person's skeleton, or an object) over F frames."""

    subject: str
    body: str
    time_ns: np.ndarray  # (F,) int64
    position: np.ndarray  # (F, 3) float64
    quaternion: np.ndarray  # (F, 4) float64, (x, y, z, w)


@dataclass
class Recording:
    """Everything read from one lab file; ``warnings`` says what could not be read."""

    source: str
    markers: list[MarkerStream] = field(default_factory=list)
    poses: list[PoseStream] = field(default_factory=list)
    metadata: dict[str, str] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)
