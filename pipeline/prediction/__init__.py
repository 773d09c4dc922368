"""Using the learned cost while a reach happens: goal inference (``goal``)."""

from pipeline.prediction.goal import GoalInference, direction_scores, goal_configurations, infer_goal

__all__ = ["GoalInference", "direction_scores", "goal_configurations", "infer_goal"]
