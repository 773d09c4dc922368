"""Trajectory planning: finite-difference matrices, smooth noise, STOMP, and the classic baselines."""

import lazy_loader as lazy

__getattr__, __dir__, __all__ = lazy.attach_stub(__name__, __file__)
