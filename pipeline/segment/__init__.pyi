# The names segment/__init__.py exports, for type checkers and for lazy_loader, which loads each
# submodule on first use so that importing one does not import its siblings.
from .context_table import context_objects, context_passive, contexts_by_demo, marker_centroids, object_tracks
from .demo_blocks import demo_blocks
from .detection import Movement, detect_movements, detect_reaches, hand_speed, relative_boundaries
from .receding import cut_offsets, resample
from .reference import Alignment, align_reference, boundary_errors
from .settings import DetectionSettings, SegmentSettings
from .splits import validate_splits
from .tables import SegmentRows, demo_arrays, segment, segment_take

__all__ = [
    "Alignment",
    "DetectionSettings",
    "Movement",
    "SegmentRows",
    "SegmentSettings",
    "align_reference",
    "boundary_errors",
    "context_objects",
    "context_passive",
    "contexts_by_demo",
    "cut_offsets",
    "demo_arrays",
    "demo_blocks",
    "detect_movements",
    "detect_reaches",
    "hand_speed",
    "marker_centroids",
    "object_tracks",
    "relative_boundaries",
    "resample",
    "segment",
    "segment_take",
    "validate_splits",
]
