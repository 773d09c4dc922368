# The names evaluation/__init__.py exports, for type checkers and for lazy_loader, which loads each
# submodule on first use so that importing one does not import its siblings.
from .dtw import dtw_distance
from .metrics import JOINT_CENTRES, reach_errors
from .truth import weight_cosine

__all__ = ["JOINT_CENTRES", "dtw_distance", "reach_errors", "weight_cosine"]
