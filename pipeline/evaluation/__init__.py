"""How close planned reaches come to what people did: DTW between joint-centre paths, wrist and goal errors,
the replanning of demonstrations by the learned cost and the baselines, and the evaluation figure."""

import lazy_loader as lazy

__getattr__, __dir__, __all__ = lazy.attach_stub(__name__, __file__)
