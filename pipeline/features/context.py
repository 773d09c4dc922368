"""The context of a demonstration: the passive person's configuration and the objects on the table.

Everything a feature needs from the context is fixed for the whole trajectory, so the passive
person's points and gaze axis are computed once, by forward kinematics, when the context is made.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from pipeline.errors import InputError
from pipeline.human.body import DEFAULT_BODY, Body
from pipeline.human.joints import NQ
from pipeline.human.kinematics import POINT_INDEX, forward_kinematics


@dataclass(frozen=True, eq=False)
class Context:
    """Passive configuration ``passive_q`` (15,), object positions ``objects`` (M, 3) in metres,
    and the two people's bodies. ``has_partner`` False: a person alone (``without_partner``), whose
    features that need a partner (distance, visibility) are not identifiable and read 0."""

    passive_q: np.ndarray
    objects: np.ndarray = field(default_factory=lambda: np.empty((0, 3)))
    active_body: Body = DEFAULT_BODY
    passive_body: Body = DEFAULT_BODY
    has_partner: bool = True

    @classmethod
    def without_partner(cls, objects: np.ndarray | None = None, active_body: Body = DEFAULT_BODY) -> Context:
        """The context of a reach made alone: no partner (its configuration a placeholder at rest)."""
        return cls(
            np.zeros(NQ), np.empty((0, 3)) if objects is None else objects, active_body, DEFAULT_BODY, has_partner=False
        )

    def __post_init__(self) -> None:
        passive_q = np.array(self.passive_q, dtype=np.float64)
        objects = np.array(self.objects, dtype=np.float64).reshape(-1, 3) if np.size(self.objects) else np.empty((0, 3))
        if passive_q.shape != (NQ,):
            raise InputError(f"Context.passive_q must have shape ({NQ},), got {passive_q.shape}")
        if not np.all(np.isfinite(passive_q)):
            raise InputError("Context.passive_q has non-finite entries")
        passive_q.setflags(write=False)
        objects.setflags(write=False)
        object.__setattr__(self, "passive_q", passive_q)
        object.__setattr__(self, "objects", objects)

    @cached_property
    def _passive_fk(self) -> tuple[np.ndarray, np.ndarray]:
        points, gaze = forward_kinematics(self.passive_q, self.passive_body)
        points.setflags(write=False)
        gaze.setflags(write=False)
        return points, gaze

    @property
    def passive_points(self) -> np.ndarray:
        """The passive person's POINT_NAMES in the world frame, (P, 3)."""
        return self._passive_fk[0]

    @property
    def passive_head(self) -> np.ndarray:
        """Origin of the passive person's gaze axis (the head centre), (3,)."""
        return self._passive_fk[0][POINT_INDEX["head"]]

    @property
    def passive_gaze(self) -> np.ndarray:
        """Unit gaze axis g of the passive person, (3,)."""
        return self._passive_fk[1]
