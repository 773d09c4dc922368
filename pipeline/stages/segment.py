"""Segment: joints (and subjects, bodies) → reaches, demos and contexts.

``mocap-ioc segment DIR2 -o DIR3 [--bodies FILE] [--markers FILE] [--splits FILE.csv] [--params params.yaml]
[--set key=value]`` reads ``DIR2/joints.parquet`` and ``DIR2/subjects.parquet`` (from ``mocap-ioc retarget``)
and the objects from ingest's tables: rigid bodies from ``--bodies`` (default ``DIR2/bodies.parquet``) and
marker centroids of object subjects from ``--markers`` (default ``DIR2/markers.parquet``), whichever exist
(at least one must). Writes ``DIR3/reaches.parquet``, ``DIR3/demos.parquet``, ``DIR3/contexts.parquet``.
Parameters (section ``segment``): the fields of :class:`DetectionSettings` and of :class:`SegmentSettings`,
and ``partitioned`` (of section ``parallel``): the three tables as datasets with one file per take.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import asdict, fields
from pathlib import Path
from typing import TYPE_CHECKING

from pipeline.errors import InputError
from pipeline.segment.settings import DetectionSettings, SegmentSettings
from pipeline.stages.params import add_params_arguments, params_from_args

if TYPE_CHECKING:
    import pandas as pd

_DETECTION = tuple(f.name for f in fields(DetectionSettings))
DEFAULTS = {
    **asdict(DetectionSettings()),
    **{k: v for k, v in asdict(SegmentSettings()).items() if k != "detection"},
    "partitioned": False,
}
#: where the tables are written, not what they hold: not a setting of the science
_LAYOUT = ("partitioned",)


def settings_from_params(params: dict) -> SegmentSettings:
    try:
        detection = DetectionSettings(**{k: float(params[k]) for k in _DETECTION})
        rest = {k: v for k, v in params.items() if k not in _DETECTION and k not in _LAYOUT}
        return SegmentSettings(detection=detection, **rest)
    except (TypeError, ValueError) as exc:
        raise InputError(f"segment parameters: {exc}") from exc


def _read(path: Path) -> pd.DataFrame:
    from pipeline.io.store import read_table

    if not path.exists():
        raise InputError(f"{path}: no such table")
    return read_table(path).to_pandas()


def _read_splits(path: Path) -> pd.DataFrame:
    import pandas as pd

    from pipeline.segment.splits import validate_splits

    try:
        table = pd.read_csv(path)
    except (OSError, UnicodeDecodeError, pd.errors.ParserError, pd.errors.EmptyDataError) as exc:
        raise InputError(f"{path}: not a readable CSV ({exc})") from exc
    return validate_splits(table, str(path))


def _segment_by_take(
    joints_path: Path,
    subjects: pd.DataFrame,
    bodies_path: Path,
    markers_path: Path,
    splits: pd.DataFrame | None,
    settings: SegmentSettings,
) -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame]:
    """The three tables, each take's joints, bodies and markers read and segmented in turn (in take order, which
    numbers the reaches and demos), so no more than one take's rows are held (the subjects, one row a person
    and take, are read whole)."""
    import pandas as pd

    from pipeline.io.store import column_values, read_take, record_table, table_schema
    from pipeline.segment.context_table import marker_centroids
    from pipeline.segment.tables import BODY_COLUMNS, JOINT_COLUMNS, SegmentRows, require_columns, segment_take

    tables = [p for p in (joints_path, bodies_path, markers_path) if p.exists()]
    for path in tables:  # hashed for the provenance once; their rows are read take by take
        record_table(path)
    require_columns(table_schema(joints_path).empty_table().to_pandas(), JOINT_COLUMNS, str(joints_path))
    if bodies_path.exists():  # named here: past this point the bodies and the markers' centroids are one table
        require_columns(table_schema(bodies_path).empty_table().to_pandas(), BODY_COLUMNS, str(bodies_path))
    people = {str(s) for s in column_values(joints_path, "subject")}
    rows = SegmentRows()
    takes = column_values(joints_path, "take")
    if not takes:
        raise InputError(f"{joints_path}: no rows")
    for take in takes:
        joints = read_take(joints_path, take).to_pandas()
        objects = [read_take(bodies_path, take).to_pandas()] if bodies_path.exists() else []
        markers = read_take(markers_path, take).to_pandas() if markers_path.exists() else None
        if markers is not None:
            objects.append(marker_centroids(markers, people, str(markers_path)))
        segment_take(rows, take, joints, subjects, pd.concat(objects, ignore_index=True), splits, settings, markers)
    return rows.tables(settings.n_waypoints)


def write_outputs(
    reaches: pd.DataFrame,
    demos: pd.DataFrame,
    contexts: pd.DataFrame,
    out_dir: Path,
    *,
    params: dict,
    inputs: list[Path],
    partitioned: bool = False,
) -> None:
    """Write reaches.parquet, demos.parquet and contexts.parquet into ``out_dir``, all or nothing; ``partitioned``:
    each a dataset by the take of its reach."""
    from pipeline.io.store import publish

    take = dict(zip(reaches["reach_id"], reaches["take"].astype(str)))
    publish(
        out_dir,
        {"reaches": reaches, "demos": demos, "contexts": contexts},
        params=params,
        inputs=inputs,
        partitioned=partitioned,
        by={"reaches": "take", "demos": demos["reach_id"].map(take), "contexts": contexts["reach_id"].map(take)},
    )


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("input", type=Path, metavar="DIR2", help="folder with joints.parquet and subjects.parquet")
    parser.add_argument(
        "-o",
        "--output",
        type=Path,
        required=True,
        metavar="DIR3",
        help="writes DIR3/reaches.parquet, demos.parquet, contexts.parquet",
    )
    parser.add_argument(
        "--bodies", type=Path, metavar="FILE", help="ingest's bodies table (default DIR2/bodies.parquet)"
    )
    parser.add_argument(
        "--markers",
        type=Path,
        metavar="FILE",
        help="ingest's markers table, for objects tracked by markers (default DIR2/markers.parquet)",
    )
    parser.add_argument(
        "--splits",
        type=Path,
        metavar="FILE.csv",
        help="reach boundaries by hand: take, subject, start_frame, end_frame (replaces detection for its takes)",
    )
    add_params_arguments(parser, DEFAULTS)


def run(args: argparse.Namespace) -> int:
    section = params_from_args(args, DEFAULTS, "segment")
    settings = settings_from_params(section)
    joints_path, subjects_path = args.input / "joints.parquet", args.input / "subjects.parquet"
    bodies_path = args.bodies or args.input / "bodies.parquet"
    markers_path = args.markers or args.input / "markers.parquet"
    for given in (args.bodies, args.markers):
        if given is not None and not given.exists():
            raise InputError(f"{given}: no such table")
    object_sources = [p for p in (bodies_path, markers_path) if p.exists()]
    if not object_sources:
        raise InputError(
            f"{bodies_path}: no bodies table and no markers table {markers_path} "
            "(give ingest's output with --bodies FILE or --markers FILE)"
        )
    splits = _read_splits(args.splits) if args.splits else None
    if settings.speed_marker and not markers_path.exists():
        raise InputError(f"{markers_path}: no markers table, needed for segment.speed_marker (give --markers FILE)")
    if not joints_path.exists():
        raise InputError(f"{joints_path}: no such table")
    subjects = _read(subjects_path)
    try:
        reaches, demos, contexts = _segment_by_take(joints_path, subjects, bodies_path, markers_path, splits, settings)
    except InputError as exc:  # named by the folder unless it names its file already
        files = tuple(str(p) for p in (joints_path, bodies_path, markers_path))
        raise InputError(str(exc) if str(exc).startswith(files) else f"{args.input}: {exc}") from exc
    inputs = [joints_path, subjects_path, *object_sources, *([args.splits] if args.splits else [])]
    params = {**asdict(settings), "splits": str(args.splits) if args.splits else None}
    write_outputs(
        reaches, demos, contexts, args.output, params=params, inputs=inputs, partitioned=section["partitioned"]
    )
    print(f"mocap-ioc segment: {len(reaches)} reaches, {len(contexts)} demos -> {args.output}", file=sys.stderr)
    return 0
