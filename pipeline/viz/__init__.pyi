# The names viz/__init__.py exports, for type checkers and for lazy_loader, which loads each
# submodule on first use so that importing one does not import its siblings.
from . import log
from .blueprint import Contents, stage_blueprint
from .stage_outputs import find_tables, log_stage_dir, new_recording, save_stage_rrd, table_kind

__all__ = [
    "Contents",
    "log",
    "stage_blueprint",
    "find_tables",
    "log_stage_dir",
    "new_recording",
    "save_stage_rrd",
    "table_kind",
]
