"""mocap-ioc: learn a human-aware reaching cost from motion capture; ``Cost`` is the learned cost as a planner
loads it (``pipeline.cost``)."""

from pipeline.cost import Cost

__version__ = "0.1.0"

__all__ = ["Cost", "__version__"]
