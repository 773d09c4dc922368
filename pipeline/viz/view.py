"""`mocap-ioc view DIR [--save FILE.rrd]`: open a Rerun viewer on a stage's output, or save it as a recording."""

from __future__ import annotations

import argparse

from pipeline.viz.recording import save_stage_rrd, spawn_stage_viewer


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("directory", metavar="DIR", help="a stage's output folder (or a run folder holding several)")
    parser.add_argument("--save", metavar="FILE.rrd", help="write the recording here instead of opening a viewer")


def run(args: argparse.Namespace) -> int:
    if args.save:
        path = save_stage_rrd(args.directory, args.save)
        print(f"wrote {path}")
    else:
        spawn_stage_viewer(args.directory)
    return 0
