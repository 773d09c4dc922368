"""Rerun logging of every stage table, the viewer layout, and the `view` command."""

from pipeline.viz.blueprint import Contents, stage_blueprint
from pipeline.viz.recording import find_tables, log_stage_dir, new_recording, save_stage_rrd, table_kind

__all__ = ["Contents", "stage_blueprint", "find_tables", "log_stage_dir", "new_recording", "save_stage_rrd",
           "table_kind"]
