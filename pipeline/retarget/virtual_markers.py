"""The points the IK follows: a marker set's markers, plus virtual markers standing for tracked rigid bodies.

A tracked body (a skeleton segment or a rigid-body cluster) gives a pose, not a point. Its origin is followed as
a point, and its orientation through three virtual markers one ``AXIS_LENGTH`` along its axes: a pose target
becomes four point targets, so segment poses and markers enter the same least-squares problem, and the
orientation counts by ``orientation_weight`` in metres of marker error per ``AXIS_LENGTH`` of axis. Where a
body's axes sit in the model segment is not known beforehand (Motive's bone frames are not the model's),
so the axis points' offsets are ``measured``: the calibration sets them from the calibration posture. So are a
cluster's markers and any marker the set declares ``placed``. A set's joint centres (``pipeline.retarget.cast``)
follow the markers, at their exact places on the model.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from pipeline.human.body import Body
from pipeline.human.markersets import MarkerSet

AXIS_LENGTH = 0.1
AXES = ("x", "y", "z")


@dataclass(frozen=True)
class PointModel:
    """P followed points: ``names`` (a marker, a body ``"<body>"`` or one of its axes ``"<body>/x"``), their joint
    frames, offset maps ``(P, 3, 8)`` over ``[lengths, 1]``, weights, and which offsets only calibration can set."""

    names: tuple[str, ...]
    frames: np.ndarray
    offset_maps: np.ndarray
    weights: np.ndarray
    measured: np.ndarray
    n_markers: int
    exact: np.ndarray | None = None  # (P,) joint centres: their offsets are the model's, never moved

    @property
    def is_exact(self) -> np.ndarray:
        return np.zeros(len(self.names), bool) if self.exact is None else self.exact

    def default_offsets(self, body: Body) -> np.ndarray:
        return self.offset_maps @ np.append(body.as_array(), 1.0)

    @property
    def body_names(self) -> tuple[str, ...]:
        return tuple(n for n in self.names[self.n_markers :: 4])


def point_model(markerset: MarkerSet) -> PointModel:
    names, frames, maps, weights, measured = [], [], [], [], []

    def add(name, frame, offset_map, weight, is_measured):
        names.append(name)
        frames.append(frame)
        maps.append(offset_map)
        weights.append(weight)
        measured.append(is_measured)

    for spec in markerset.markers:
        add(spec.name, spec.frame, spec.offset_map, spec.weight, spec.placed)
    for spec in markerset.joint_centres:
        add(spec.name, spec.frame, spec.offset_map, spec.weight, False)
    n_points = len(names)
    for spec in markerset.bodies:
        add(spec.name, spec.frame, spec.offset_map, spec.weight, False)
        for k, axis in enumerate(AXES):
            axis_map = spec.offset_map.copy()
            axis_map[k, -1] += AXIS_LENGTH  # a guess (body axes along the model's); calibration measures it
            add(f"{spec.name}/{axis}", spec.frame, axis_map, spec.weight * spec.orientation_weight, True)
    return PointModel(
        names=tuple(names),
        frames=np.array(frames, dtype=np.int64),
        offset_maps=np.array(maps),
        weights=np.array(weights, dtype=float),
        measured=np.array(measured, dtype=bool),
        n_markers=n_points,
        exact=np.isin(np.arange(len(names)), np.arange(len(markerset.markers), n_points)),
    )


def body_points(position: np.ndarray, quaternion: np.ndarray) -> np.ndarray:
    """Origin and axis points of rigid-body poses: position (..., 3), quaternion (..., 4) as (x, y, z, w) → (..., 4, 3).

    A NaN pose gives NaN points.
    """
    position = np.asarray(position, dtype=float)
    quat = np.asarray(quaternion, dtype=float)
    out = np.full((*position.shape[:-1], 4, 3), np.nan)
    ok = np.isfinite(position).all(axis=-1) & np.isfinite(quat).all(axis=-1) & (np.linalg.norm(quat, axis=-1) > 0)
    R = Rotation.from_quat(quat[ok]).as_matrix()  # (k, 3, 3); columns are the body's axes
    out[ok, 0] = position[ok]
    out[ok, 1:] = position[ok][:, None, :] + AXIS_LENGTH * np.swapaxes(R, -1, -2)
    return out
