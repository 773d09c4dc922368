"""A recording's up axis, from its people's trunks.

The mean of the people's upper-trunk and head landmarks (head, neck, C7, T1, sternum, clavicle, ij, …) minus
the mean of their pelvis and lower-trunk ones (hip, ASIS, PSIS, T10, xiphoid, …); the world axis this vector
points along (its component there positive and at least twice the others) is up. A standing or seated
person's trunk is vertical well within that margin; a lying one is not, and then no axis is detected. On the
real files this gives z for both C3Ds, the truncated TRC and the KTH skeletons, and y for the FLX01 TRC
(OpenSim's y-up thorax frame).
"""

from __future__ import annotations

import re

import numpy as np

from pipeline.io.lab_recording import Recording

UPPER_LANDMARKS = re.compile(r"^(head|neck|c7|t1|ster[lr]?|strn|clav\w*|[lr][fb]hd|ij|centijc7)$", re.IGNORECASE)
LOWER_LANDMARKS = re.compile(
    r"^(hip|pelvis|ab|[lr]?asis?[lr]?|[lr]?psis?[lr]?|sacr|t8|t10|xiph|centpxt8)$", re.IGNORECASE
)
AXES = "xyz"


def _landmark_points(recording: Recording, people: set[str], pattern: re.Pattern) -> list[np.ndarray]:
    points = [
        stream.xyz[:, i]
        for stream in recording.markers
        if stream.subject in people
        for i, name in enumerate(stream.names)
        if pattern.match(name)
    ]
    points += [pose.position for pose in recording.poses if pose.subject in people and pattern.match(pose.body)]
    return points


def detect_up_axis(recording: Recording, roles: dict[str, str]) -> str | None:
    """``"x"``, ``"y"`` or ``"z"`` from the people's trunks, or None when it cannot tell."""
    people = {s for s, r in roles.items() if r == "person"}
    upper = _landmark_points(recording, people, UPPER_LANDMARKS)
    lower = _landmark_points(recording, people, LOWER_LANDMARKS)
    if not upper or not lower:
        return None
    trunk = np.nanmean(np.concatenate(upper), axis=0) - np.nanmean(np.concatenate(lower), axis=0)
    if np.isnan(trunk).any():
        return None
    axis = int(np.argmax(np.abs(trunk)))
    others = np.delete(np.abs(trunk), axis)
    if trunk[axis] <= 0 or np.abs(trunk[axis]) < 2 * others.max():
        return None
    return AXES[axis]
