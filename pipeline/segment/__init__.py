"""Segmentation: reaches from rest to grasp, receding-horizon demonstrations and their contexts."""

from pipeline.segment.context import (
    context_objects,
    context_passive,
    marker_centroids,
    object_tracks,
)
from pipeline.segment.detection import (
    DetectionSettings,
    Movement,
    detect_movements,
    detect_reaches,
    hand_speed,
    relative_boundaries,
)
from pipeline.segment.receding import cut_offsets, resample
from pipeline.segment.reference import Alignment, align_reference, boundary_errors
from pipeline.segment.splits import validate_splits
from pipeline.segment.tables import SegmentSettings, segment

__all__ = [
    "Alignment",
    "DetectionSettings",
    "Movement",
    "SegmentSettings",
    "align_reference",
    "boundary_errors",
    "context_objects",
    "context_passive",
    "cut_offsets",
    "detect_movements",
    "detect_reaches",
    "hand_speed",
    "marker_centroids",
    "object_tracks",
    "relative_boundaries",
    "resample",
    "segment",
    "validate_splits",
]
