"""How close planned reaches come to what people did: DTW between joint-centre paths, wrist and goal errors."""

import lazy_loader as lazy

__getattr__, __dir__, __all__ = lazy.attach_stub(__name__, __file__)
