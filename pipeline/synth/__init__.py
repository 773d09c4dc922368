"""Synthetic two-person sessions with known reach boundaries and a known cost (for tests and fixtures)."""

from pipeline.synth.markers import model_point_markers
from pipeline.synth.session import TRUE_WEIGHTS, Session, SessionSettings, TrueReach, generate_session

__all__ = ["TRUE_WEIGHTS", "Session", "SessionSettings", "TrueReach", "generate_session", "model_point_markers"]
