# The names evaluation/__init__.py exports, for type checkers and for lazy_loader, which loads each
# submodule on first use so that importing one does not import its siblings.
from .dtw import dtw_distance
from .figure import evaluation_figure, example_reaches, wrist_paths
from .metrics import JOINT_CENTRES, reach_errors
from .replan import METHODS, Replanned, paths_frame, replan, replan_reaches
from .run_summary import (
    CI_MIN_WEIGHT,
    best_other,
    bootstrap_width,
    flat_metrics,
    method_medians,
    prediction_at_half,
    run_summary,
    truth_cosine,
)
from .truth import weight_cosine

__all__ = [
    "CI_MIN_WEIGHT",
    "JOINT_CENTRES",
    "METHODS",
    "Replanned",
    "best_other",
    "bootstrap_width",
    "dtw_distance",
    "evaluation_figure",
    "example_reaches",
    "flat_metrics",
    "method_medians",
    "paths_frame",
    "prediction_at_half",
    "reach_errors",
    "replan",
    "replan_reaches",
    "run_summary",
    "truth_cosine",
    "weight_cosine",
    "wrist_paths",
]
