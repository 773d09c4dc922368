"""Rerun logging of every stage table, the viewer layout, and the `view` command."""

import lazy_loader as lazy

__getattr__, __dir__, __all__ = lazy.attach_stub(__name__, __file__)
