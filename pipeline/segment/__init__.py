"""Segmentation: reaches from rest to grasp, receding-horizon demonstrations and their contexts."""

import lazy_loader as lazy

__getattr__, __dir__, __all__ = lazy.attach_stub(__name__, __file__)
