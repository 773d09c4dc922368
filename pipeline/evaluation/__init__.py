"""How close planned reaches come to what people did: DTW between joint-centre paths, wrist and goal errors,
the replanning of demonstrations by the learned cost and the baselines, the evaluation figure, and a run's
summary (its medians, cosine to the truth and bootstrap width, as the report prints them)."""

import lazy_loader as lazy

__getattr__, __dir__, __all__ = lazy.attach_stub(__name__, __file__)
