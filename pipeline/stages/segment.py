"""Segment: joints (and subjects, bodies) → reaches, demos and contexts.

``mocap-ioc segment DIR2 -o DIR3 [--splits FILE.csv] [--bodies FILE]`` reads ``DIR2/joints.parquet`` and
``DIR2/subjects.parquet`` (from ``mocap-ioc retarget``) and the ``bodies`` table of ingest (``--bodies``, default
``DIR2/bodies.parquet``), and writes ``DIR3/reaches.parquet``, ``DIR3/demos.parquet``, ``DIR3/contexts.parquet``.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import asdict
from pathlib import Path

import pandas as pd

from pipeline.errors import InputError
from pipeline.io.store import read_table, write_table
from pipeline.segment.detection import DetectionSettings
from pipeline.segment.splits import validate_splits
from pipeline.segment.tables import SegmentSettings, segment

VERSION = "1"


def _read(path: Path) -> pd.DataFrame:
    if not path.is_file():
        raise InputError(f"{path}: no such table")
    return read_table(path).to_pandas()


def _read_splits(path: Path) -> pd.DataFrame:
    try:
        table = pd.read_csv(path)
    except (OSError, pd.errors.ParserError, pd.errors.EmptyDataError) as exc:
        raise InputError(f"{path}: not a readable CSV ({exc})") from exc
    return validate_splits(table, str(path))


def configure(parser: argparse.ArgumentParser) -> None:
    d, s = DetectionSettings(), SegmentSettings()
    parser.add_argument("input", type=Path, metavar="DIR2", help="folder with joints.parquet and subjects.parquet")
    parser.add_argument("-o", "--output", type=Path, required=True, metavar="DIR3",
                        help="writes DIR3/reaches.parquet, demos.parquet, contexts.parquet")
    parser.add_argument("--bodies", type=Path, metavar="FILE", help="the bodies table (default DIR2/bodies.parquet)")
    parser.add_argument("--splits", type=Path, metavar="FILE.csv",
                        help="reach boundaries by hand: take, subject, start_frame, end_frame (replaces detection for its takes)")
    parser.add_argument("--speed-on", type=float, default=d.speed_on, help="m/s above which a movement is under way")
    parser.add_argument("--speed-off", type=float, default=d.speed_off, help="m/s below which a movement ends")
    parser.add_argument("--speed-rest", type=float, default=d.speed_rest, help="m/s below which the hand is at rest")
    parser.add_argument("--dwell", type=float, default=d.dwell_s, metavar="S", help="rest needed between movements")
    parser.add_argument("--near", type=float, default=d.near_m, metavar="M", help="hand-to-target distance of a grasp")
    parser.add_argument("--step", type=int, default=s.step, metavar="FRAMES", help="frames between receding-horizon starts")
    parser.add_argument("--min-remaining", type=int, default=s.min_remaining, metavar="FRAMES",
                        help="frames a later start needs before the grasp")
    parser.add_argument("--waypoints", type=int, default=s.n_waypoints, metavar="N", help="waypoints per demo")


def run(args: argparse.Namespace) -> int:
    joints_path, subjects_path = args.input / "joints.parquet", args.input / "subjects.parquet"
    bodies_path = args.bodies or args.input / "bodies.parquet"
    if not bodies_path.is_file():
        raise InputError(f"{bodies_path}: no bodies table (give the ingest output with --bodies FILE)")
    try:
        detection = DetectionSettings(speed_on=args.speed_on, speed_off=args.speed_off, speed_rest=args.speed_rest,
                                      dwell_s=args.dwell, near_m=args.near)
    except ValueError as exc:
        raise InputError(f"detection settings: {exc}") from exc
    settings = SegmentSettings(detection=detection, step=args.step, min_remaining=args.min_remaining,
                               n_waypoints=args.waypoints)
    splits = _read_splits(args.splits) if args.splits else None
    inputs = [joints_path, subjects_path, bodies_path, *([args.splits] if args.splits else [])]
    joints, subjects, bodies = _read(joints_path), _read(subjects_path), _read(bodies_path)
    try:
        reaches, demos, contexts = segment(joints, subjects, bodies, splits, settings)
    except InputError as exc:
        raise InputError(f"{args.input}: {exc}") from exc
    params = {**asdict(settings), "splits": str(args.splits) if args.splits else None}
    for name, table in (("reaches", reaches), ("demos", demos), ("contexts", contexts)):
        write_table(table, args.output / f"{name}.parquet", contract=name, version=VERSION, params=params, inputs=inputs)
    print(f"mocap-ioc segment: {len(reaches)} reaches, {len(contexts)} demos -> {args.output}", file=sys.stderr)
    return 0
