"""The segment stage's parameters: the speed detector's thresholds and the cutting of reaches into
demonstrations (plain dataclasses, apart from the science so that ``--help`` lists them at once)."""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class DetectionSettings:
    """Thresholds of the speed detector (SI units)."""

    speed_on: float = 0.2  #: m/s: a movement is under way once the speed exceeds this
    speed_off: float = 0.05  #: m/s: a movement lasts until the speed falls below this
    speed_rest: float = 0.02  #: m/s: below this the hand is at rest (boundaries are not sought further)
    dwell_s: float = 0.2  #: rest between two movements; a shorter pause continues the movement
    min_duration_s: float = 0.25  #: shorter movements are jitter, not reaches
    near_m: float = 0.2  #: a hand this close to a target is at it (grasp, or still holding)
    still_m: float = 0.002  #: boundaries are refined to where the hand is within this of its rest / hold place
    cutoff_hz: float = 7.0  #: low-pass cut-off applied to positions before differentiation
    relative_threshold: float = 0.0  #: > 0: boundaries at this fraction of each movement's peak speed

    def __post_init__(self) -> None:
        if not 0 < self.speed_off < self.speed_on:
            raise ValueError(f"need 0 < speed_off < speed_on, got {self.speed_off}, {self.speed_on}")
        if not 0 <= self.speed_rest <= self.speed_off:
            raise ValueError(f"need 0 <= speed_rest <= speed_off, got {self.speed_rest}, {self.speed_off}")
        if self.dwell_s < 0 or self.min_duration_s < 0 or self.near_m <= 0 or self.cutoff_hz <= 0 or self.still_m < 0:
            raise ValueError("dwell_s, min_duration_s, still_m must be >= 0; near_m, cutoff_hz > 0")
        if not 0 <= self.relative_threshold < 1:
            raise ValueError(f"need 0 <= relative_threshold < 1, got {self.relative_threshold}")


@dataclass(frozen=True)
class SegmentSettings:
    """Parameters of the segment stage."""

    detection: DetectionSettings = field(default_factory=DetectionSettings)
    step: int = 10  #: frames between receding-horizon starts
    min_remaining: int = 80  #: a later start needs at least this many frames left to the grasp
    n_waypoints: int = 100  #: waypoints of each resampled demonstration
    speed_point: str = "wrist_r"  #: the point whose speed says when a reach starts and ends
    grasp_point: str = "hand_r"  #: the point that must be near the object at the grasp
    #: a marker whose speed says it instead of ``speed_point`` (e.g. ``RFTP``, the fingertip a lab cuts by);
    #: for a subject retargeted as left-armed, its name with a leading R/r turned L/l (``LFTP``)
    speed_marker: str = ""
