# The names segment/__init__.py exports, for type checkers and for lazy_loader, which loads each
# submodule on first use so that importing one does not import its siblings.
from .context import context_objects, context_passive, marker_centroids, object_tracks
from .detection import Movement, detect_movements, detect_reaches, hand_speed
from .receding import cut_offsets, resample
from .settings import DetectionSettings, SegmentSettings
from .splits import validate_splits
from .tables import segment

__all__ = [
    "DetectionSettings", "Movement", "SegmentSettings", "context_objects", "context_passive", "cut_offsets",
    "detect_movements", "detect_reaches", "hand_speed", "marker_centroids", "object_tracks", "resample", "segment",
    "validate_splits",
]
