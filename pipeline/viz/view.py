"""`mocap-ioc view DIR [--with DIR…] [--save FILE.rrd]`: open a Rerun viewer on a stage's output, or save it as a
recording; ``--with`` lends other stages' lookup tables (e.g. ``view run/sample --with run/segment --with run/learn``
colours the samples by the learned cost and draws them with the person's own segment lengths)."""

from __future__ import annotations

import argparse


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("directory", metavar="DIR", help="a stage's output folder (or a run folder holding several)")
    parser.add_argument("--save", metavar="FILE.rrd", help="write the recording here instead of opening a viewer")
    parser.add_argument(
        "--with",
        dest="context",
        metavar="DIR",
        action="append",
        default=[],
        help="another stage's folder to look segment lengths, contexts, weights and features up in "
        "(not drawn); repeatable",
    )


def run(args: argparse.Namespace) -> int:
    from pipeline.viz.stage_outputs import save_stage_rrd, spawn_stage_viewer

    if args.save:
        path = save_stage_rrd(args.directory, args.save, args.context)
        print(f"wrote {path}")
    else:
        spawn_stage_viewer(args.directory, args.context)
    return 0
