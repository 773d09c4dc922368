"""How close planned reaches come to what people did: DTW between joint-centre paths, wrist and goal errors."""

from pipeline.evaluation.dtw import dtw_distance
from pipeline.evaluation.metrics import JOINT_CENTRES, reach_errors

__all__ = ["dtw_distance", "reach_errors", "JOINT_CENTRES"]
