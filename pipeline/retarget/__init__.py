"""Retargeting: marker sets or segment poses onto the 15-DoF model (calibration, batch IK, gap bridging)."""
