"""mocap-ioc: learn a human-aware reaching cost from motion capture; ``Cost`` is the learned cost as a planner
loads it (``pipeline.cost``), loaded on first use so that ``import pipeline`` stays light."""

import lazy_loader as lazy

__getattr__, __dir__, __all__ = lazy.attach_stub(__name__, __file__)

__version__ = "0.1.0"
