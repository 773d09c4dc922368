"""MCAP logs (one take each) and their take manifests → the ``markers``, ``bodies`` and ``static_markers`` tables
(``pipeline/schemas/markers.yaml``, ``bodies.yaml``, ``static_markers.yaml``) and the ingest report.

A take's static (calibration) trial, named by its manifest (``static:``, relative to the manifest file or to
the log that embeds it) or by ``static``, is read like a log (an MCAP, or a Vicon Nexus CSV) into
``static_markers``: the markers table's columns, ``take`` being the motion take it calibrates (a static
trial named by several takes is repeated under each). A log given that is the static trial of another log
given is not a take of its own. Each log becomes its tables as :mod:`pipeline.io.log_tables` says.

One log's samples are held at a time: each log's rows are handed to ``hold`` as they are read (the stage
keeps them in a scratch file until every log is read, since the tables' provenance records every log's
manifest).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from pipeline.errors import InputError
from pipeline.io import yaml_safe
from pipeline.io.lab_recording import Recording
from pipeline.io.log_tables import empty_markers, tables_of_log
from pipeline.io.manifest import Manifest, manifest_from_dict
from pipeline.io.message_schemas import MANIFEST_METADATA
from pipeline.io.nexus_csv import read_nexus_csv

if TYPE_CHECKING:  # numba (the reader) and pyarrow load where a log is read
    import pyarrow as pa

    from pipeline.io.mcap_reader import LogContent


@dataclass
class IngestResult:
    markers: pa.Table
    bodies: pa.Table
    report: dict
    static_markers: pa.Table | None = None
    manifests: dict[str, dict] = field(default_factory=dict)  # take → the manifest its own log embedded


def _log_manifest(content: LogContent, manifest: Manifest | None) -> tuple[Manifest | None, str | None]:
    if manifest is not None:
        return manifest, "given"
    record = content.metadata.get(MANIFEST_METADATA)
    if record is None:
        return None, None
    source = f"{content.path}: metadata record {MANIFEST_METADATA!r}"
    if "yaml" not in record:
        raise InputError(f"{source}: has no 'yaml' entry")
    return manifest_from_dict(yaml_safe.loads(record["yaml"], source), source), "embedded"


def _content_of_recording(recording: Recording, path: Path) -> LogContent:
    """A Nexus CSV read as if it were a log: one Markers message per frame, names ``Subject:Marker`` (the
    file's subjects share its frames)."""
    from pipeline.io.mcap_reader import LogContent, MarkerSamples, PoseSamples

    time_ns = recording.markers[0].time_ns
    names = [f"{st.subject}:{n}" if st.subject else n for st in recording.markers for n in st.names]
    xyz = np.concatenate([st.xyz for st in recording.markers], axis=1)  # (F, M, 3)
    frames, columns = np.meshgrid(np.arange(len(time_ns)), np.arange(len(names)), indexing="ij")
    markers = MarkerSamples(
        time_ns.astype(np.int64),
        frames.ravel().astype(np.int64),
        columns.ravel().astype(np.int64),
        xyz.reshape(-1, 3),
        names,
        ["/markers"] * len(names),
    )
    empty = np.zeros(0, np.int64)
    poses = PoseSamples(empty, empty, empty, empty, np.zeros((0, 3)), np.zeros((0, 4)), [], [])
    report = {"truncated": None, "unknown_schemas": [], "out_of_order_messages": {}, "warnings": recording.warnings}
    return LogContent(path, markers, poses, {}, report)


def read_static(path: Path, take: str, manifest: Manifest | None, where: str) -> tuple[pa.Table, dict, list[str]]:
    """The static trial ``path`` (MCAP or Nexus CSV) as markers rows of ``take``, its report and notes.

    An MCAP's embedded manifest says whose its markers are; otherwise the take's manifest does (a CSV is
    read in metres, whatever units the take's log has)."""
    from pipeline.io.mcap_reader import read_log

    if not path.is_file():
        raise InputError(f"{where}: static trial {path}: no such file")
    if path.suffix.lower() == ".csv":
        content = _content_of_recording(read_nexus_csv(path), path)
        static_manifest = replace(manifest, units="m") if manifest is not None else None
    else:
        content = read_log(path)
        static_manifest, _ = _log_manifest(content, None)
        static_manifest = static_manifest or manifest
    markers, _, report, notes = tables_of_log(content, static_manifest, take, str(path))
    return (
        markers,
        {"path": str(path), "frames": report["frames"], "markers": report["markers"]},
        [*content.report["warnings"], *notes],
    )


@dataclass
class IngestRun:
    """What :func:`ingest_takes` read: per take kept, in the order of the logs, a way to get its markers and
    bodies rows back (:func:`ingest_takes`'s ``hold``); the static trials, the report and each log's manifest."""

    markers: list[Callable[[], pa.Table]]
    bodies: list[Callable[[], pa.Table]]
    report: dict
    static_markers: pa.Table
    manifests: dict[str, dict]
    marker_rows: int
    body_rows: int
    schemas: dict[str, pa.Schema]  # of the markers and bodies tables: an empty table's when no log has rows


def _in_memory(kind: str, index: int, table: pa.Table) -> Callable[[], pa.Table]:
    return lambda: table


def ingest(
    logs: list[Path], manifest: Manifest | None, *, progress: bool = False, static: Path | None = None
) -> IngestResult:
    """Read ``logs`` (one take each) into the markers, bodies and static_markers tables, and a report.

    ``static`` is the static trial of every log (overriding their manifests')."""
    import pyarrow as pa

    run = ingest_takes(logs, manifest, progress=progress, static=static)
    return IngestResult(
        pa.concat_tables([rows() for rows in run.markers]),
        pa.concat_tables([rows() for rows in run.bodies]),
        run.report,
        run.static_markers,
        run.manifests,
    )


def ingest_takes(
    logs: list[Path],
    manifest: Manifest | None,
    *,
    progress: bool = False,
    static: Path | None = None,
    hold: Callable[[str, int, pa.Table], Callable[[], pa.Table]] = _in_memory,
) -> IngestRun:
    """As :func:`ingest`, each log's markers and bodies handed to ``hold(kind, index, table)`` as it is read,
    which returns how to get them back (kept in memory by default; written to a scratch file by the stage, so
    that no more than one log's rows are held)."""
    import pyarrow as pa

    from pipeline.io.mcap_reader import read_log

    if not logs:
        raise InputError("ingest: no logs given")
    takes_read = []  # (path, take, markers, bodies, report, notes, static path, manifest)
    takes: dict[str, Path] = {}
    marker_rows, body_rows = {}, {}
    for index, path in enumerate(map(Path, logs)):
        content = read_log(path, progress=progress)
        log_manifest, origin = _log_manifest(content, manifest)
        own_take = log_manifest is not None and log_manifest.take and (origin == "embedded" or len(logs) == 1)
        take = log_manifest.take if own_take else path.stem
        if take in takes:
            raise InputError(f"{path}: take {take!r} is also the take of {takes[take]}; rename one of the logs")
        takes[take] = path
        markers, bodies, report, log_warnings = tables_of_log(content, log_manifest, take, str(path))
        content_report, content_warnings = content.report, content.report["warnings"]
        del content  # one log's samples at a time
        marker_rows[take], body_rows[take] = markers.num_rows, bodies.num_rows
        schemas = {"markers": markers.schema, "bodies": bodies.schema}
        markers, bodies = hold("markers", index, markers), hold("bodies", index, bodies)
        static_path = static
        if static_path is None and log_manifest is not None:
            static_path = log_manifest.static_path(Path(log_manifest.source) if origin == "given" else path)
        takes_read.append(
            (
                path,
                take,
                markers,
                bodies,
                {"log": str(path), "manifest": origin and log_manifest.source, **report, "read": content_report},
                content_warnings + log_warnings,
                static_path,
                log_manifest,
            )
        )
    statics = {p.resolve() for *_, p, _ in takes_read if p is not None}
    marker_tables, body_tables, static_tables, log_reports, notes, kept = [], [], [], [], [], []
    manifests: dict[str, dict] = {}
    for path, take, markers, bodies, report, log_notes, static_path, log_manifest in takes_read:
        if path.resolve() in statics:
            notes.append(f"{path}: the static trial of another log given; not a take of its own")
            continue
        if log_manifest is not None and manifest is None:
            manifests[take] = log_manifest.raw
        if static_path is not None:
            table, report["static"], static_notes = read_static(static_path, take, log_manifest, str(path))
            static_tables.append(table)
            log_notes = log_notes + static_notes
        else:
            report["static"] = None
        marker_tables.append(markers)
        body_tables.append(bodies)
        kept.append(take)
        log_reports.append(report)
        notes += log_notes
    if not marker_tables:
        raise InputError("ingest: every log given is the static trial of another; no takes left")
    return IngestRun(
        marker_tables,
        body_tables,
        {"logs": log_reports, "warnings": notes},
        pa.concat_tables(static_tables) if static_tables else empty_markers(),
        manifests,
        sum(marker_rows[t] for t in kept),
        sum(body_rows[t] for t in kept),
        schemas,
    )
