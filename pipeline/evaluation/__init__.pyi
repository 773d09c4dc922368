# The names evaluation/__init__.py exports, for type checkers and for lazy_loader, which loads each
# submodule on first use so that importing one does not import its siblings.
from .dtw import dtw_distance
from .figure import evaluation_figure, example_reaches, wrist_paths
from .metrics import JOINT_CENTRES, reach_errors
from .replan import METHODS, Replanned, paths_frame, replan, replan_reaches
from .truth import weight_cosine

__all__ = [
    "JOINT_CENTRES",
    "METHODS",
    "Replanned",
    "dtw_distance",
    "evaluation_figure",
    "example_reaches",
    "paths_frame",
    "reach_errors",
    "replan",
    "replan_reaches",
    "weight_cosine",
    "wrist_paths",
]
