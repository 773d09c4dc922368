"""Receding-horizon prediction of a reach while it happens: the rest replanned from the current state under
the learned cost, the extrapolation baselines, and the errors against what the person then did."""

from pipeline.prediction.extrapolation import constant_velocity, min_jerk_from_state
from pipeline.prediction.forecast import EXTRAPOLATIONS, METHODS, STREAMS, Forecasts, forecast_reaches
from pipeline.prediction.receding import PREFIX, State, current_state, prediction_waypoints, replan_rest
from pipeline.prediction.scoring import HORIZONS_S, horizon_column, prediction_errors

__all__ = [
    "EXTRAPOLATIONS",
    "HORIZONS_S",
    "METHODS",
    "PREFIX",
    "STREAMS",
    "Forecasts",
    "State",
    "constant_velocity",
    "current_state",
    "forecast_reaches",
    "horizon_column",
    "min_jerk_from_state",
    "prediction_errors",
    "prediction_waypoints",
    "replan_rest",
]
