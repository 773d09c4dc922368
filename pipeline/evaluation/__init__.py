"""How close planned reaches come to what people did: DTW between joint-centre paths, wrist and goal errors,
the replanning of demonstrations by the learned cost and the baselines, and the evaluation figure."""

from pipeline.evaluation.dtw import dtw_distance
from pipeline.evaluation.figure import evaluation_figure, example_reaches, wrist_paths
from pipeline.evaluation.metrics import JOINT_CENTRES, reach_errors
from pipeline.evaluation.replan import (
           METHODS,
           Replanned,
           paths_frame,
           replan,
           replan_reaches,
)

__all__ = ["JOINT_CENTRES", "METHODS", "Replanned", "dtw_distance", "evaluation_figure", "example_reaches",
           "paths_frame", "reach_errors", "replan", "replan_reaches", "wrist_paths"]
