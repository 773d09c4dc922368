"""Ingest: MCAP logs + take manifest → the ``markers``, ``bodies`` and ``static_markers`` tables and the ingest
report (:mod:`pipeline.io.log_ingest`), published all or nothing.

Each log's rows wait in a scratch file until every log is read (the tables' provenance records every log's
manifest), then are written one log after another, the bytes of the whole tables.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from pipeline.io.manifest import load_manifest
from pipeline.stages.params import add_params_arguments, params_from_args

if TYPE_CHECKING:  # numba (the reader) and pyarrow load where a log is read, so that `ingest --help` starts at once
    import pyarrow as pa

    from pipeline.io.log_ingest import IngestResult, IngestRun


def write_outputs(result: IngestResult, out_dir: Path, *, params: dict, inputs: list[Path]) -> list[Path]:
    """Write markers.parquet, bodies.parquet, static_markers.parquet and ingest_report.json into ``out_dir``,
    all or nothing."""
    from pipeline.io.log_tables import empty_markers
    from pipeline.io.store import publish

    static = result.static_markers if result.static_markers is not None else empty_markers()
    return publish(
        out_dir,
        {"markers": result.markers, "bodies": result.bodies, "static_markers": static},
        {"ingest_report.json": result.report},
        params=params,
        inputs=inputs,
    )


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("logs", nargs="+", type=Path, metavar="LOG.mcap", help="MCAP logs, one take each")
    parser.add_argument(
        "--manifest",
        type=Path,
        metavar="TAKE.yaml",
        help="take manifest (pipeline/schemas/manifest.md); default: the one embedded in each log, if any",
    )
    parser.add_argument(
        "-o",
        "--output",
        type=Path,
        required=True,
        metavar="DIR",
        help="writes DIR/markers.parquet, DIR/bodies.parquet, DIR/static_markers.parquet, DIR/ingest_report.json",
    )
    parser.add_argument(
        "--static",
        type=Path,
        metavar="FILE",
        help="the static (calibration) trial of every log given, an MCAP or a Nexus CSV "
        "(default: the one each manifest names, if any)",
    )
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    add_params_arguments(parser)


def _spill(folder: Path) -> Callable[[str, int, pa.Table], Callable[[], pa.Table]]:
    """A ``hold`` for :func:`ingest_takes` that writes each log's table to an Arrow IPC file in ``folder`` and
    maps it back when it is published."""
    import pyarrow as pa

    # IPC keeps the table's chunks as they were read (a Parquet scratch re-chunks them, and where pyarrow's
    # dictionary encoding of a float column falls back depends on the chunks: other bytes on a large log), and
    # the mapped read costs no copy
    def hold(kind: str, index: int, table: pa.Table) -> Callable[[], pa.Table]:
        path = folder / f"{index}.{kind}.arrow"
        with pa.OSFile(str(path), "wb") as sink, pa.ipc.new_file(sink, table.schema) as writer:
            writer.write_table(table)
        return lambda: pa.ipc.open_file(pa.memory_map(str(path), "r")).read_all()

    return hold


def publish_takes(run: IngestRun, out_dir: Path, *, params: dict, inputs: list[Path]) -> list[Path]:
    """As :func:`write_outputs`, the markers and bodies written one log's rows after another (the same bytes
    as the whole tables: ``Publication.parts``), all or nothing."""
    from pipeline.io.store import publishing

    names = []
    with publishing(out_dir, params, inputs) as pub:
        for contract, parts in (("markers", run.markers), ("bodies", run.bodies)):
            with pub.parts(contract, run.schemas[contract].empty_table()) as add:
                for rows in parts:
                    add(rows())
            names.append(f"{contract}.parquet")
        names.append(pub.table("static_markers", run.static_markers).name)
        names.append(pub.file("ingest_report.json", run.report).name)
    return [Path(out_dir) / name for name in names]


def run(args: argparse.Namespace) -> int:
    import tempfile

    from pipeline.io.log_ingest import ingest_takes

    params_from_args(args, {}, "ingest")  # ingest has no parameters yet; refuse unknown ones
    manifest = load_manifest(args.manifest) if args.manifest else None
    # each log's rows wait on disk, not in memory, until every log is read: the tables' provenance records
    # every log's manifest, so none can be written before the last log is read
    with tempfile.TemporaryDirectory(prefix="mocap-ioc-ingest-") as scratch:
        result = ingest_takes(
            args.logs, manifest, progress=not args.quiet, static=args.static, hold=_spill(Path(scratch))
        )
        for warning in result.report["warnings"]:
            print(f"mocap-ioc ingest: warning: {warning}", file=sys.stderr)
        # retarget reads each take's own manifest from here (stature, mass, measured lengths, marker set)
        params = {"manifest": manifest.raw if manifest else None, "manifests": result.manifests}
        statics = sorted({r["static"]["path"] for r in result.report["logs"] if r["static"]})
        inputs = [*args.logs, *([args.manifest] if args.manifest else []), *statics]
        publish_takes(result, args.output, params=params, inputs=inputs)
    report = result.report["logs"]
    print(
        f"mocap-ioc ingest: {len(report)} takes, {result.marker_rows} marker rows, "
        f"{result.body_rows} body rows, {result.static_markers.num_rows} static marker rows "
        f"({len(statics)} static trials) -> {args.output}",
        file=sys.stderr,
    )
    return 0
