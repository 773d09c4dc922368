# The names pipeline/__init__.py exports, for type checkers and for lazy_loader.
from .cost import Cost

__all__ = ["Cost"]
