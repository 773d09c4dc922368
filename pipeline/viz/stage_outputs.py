"""A recording of whatever stage output a directory holds: find the tables, log each, lay them out.

Tables are recognised by their columns, not their file names, so a stage that renames an output (or a run
directory that nests every stage's folder) still shows. Tables that others need are joined across the tree:
subjects and contexts for segment lengths and the partner, features and weights for the sample costs; other
stages' folders can lend those without being drawn (``context``).
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Callable, Iterable
from pathlib import Path

import pyarrow as pa
import pyarrow.compute as pc
import rerun as rr

from pipeline.errors import InputError
from pipeline.human.joints import JOINT_NAMES
from pipeline.io.store import METADATA_KEY, is_dataset, scan_table, table_rows, table_schema
from pipeline.viz import log
from pipeline.viz.blueprint import Contents, stage_blueprint
from pipeline.viz.prediction_log import log_prediction_paths

APPLICATION_ID = "mocap-ioc"

#: table kind → the columns that identify it (every one must be present); checked in this order.
KINDS: tuple[tuple[str, frozenset[str]], ...] = (
    ("markers", frozenset({"take", "time_ns", "frame", "subject", "marker", "x", "y", "z", "occluded"})),
    ("bodies", frozenset({"take", "time_ns", "body", "x", "y", "z", "qx", "qy", "qz", "qw"})),
    ("joints", frozenset({"take", "time_ns", "frame", "subject", *JOINT_NAMES})),
    ("subjects", frozenset({"take", "subject", *log.SEGMENTS})),
    ("demos", frozenset({"demo_id", "reach_id", "cut", "i", *JOINT_NAMES})),
    ("contexts", frozenset({"demo_id", *(f"passive_{j}" for j in JOINT_NAMES)})),
    ("reaches", frozenset({"reach_id", "take", "active"})),
    ("samples", frozenset({"demo_id", "sample", "i", *JOINT_NAMES})),
    ("prediction_paths", frozenset({"demo_id", "method", "i_observed", "i"})),
    ("predictions", frozenset({"demo_id", "method", "i_observed"})),
    ("evaluation_paths", frozenset({"demo_id", "method", "i"})),
    ("evaluation", frozenset({"demo_id", "method"})),
    ("weights", frozenset({"feature", "weight"})),
    ("features", frozenset({"demo_id", "sample"})),
    ("learning_curve", frozenset({"iteration"})),
)


#: kinds another stage's output may lend to the one shown: looked up, never drawn.
CONTEXT_KINDS = frozenset({"subjects", "contexts", "weights", "features"})


def table_kind(columns: list[str]) -> str | None:
    names = set(columns)
    return next((kind for kind, needed in KINDS if needed <= names), None)


def new_recording(recording_id: str | None = None) -> rr.RecordingStream:
    """A dedicated stream (never the global one), so several recordings can be made in one process.

    Without the automatic ``log_time``: the wall clock of the ``view`` command means nothing here, and on it
    every reach's label and context would play one after another.
    """
    rec = rr.RecordingStream(APPLICATION_ID, recording_id=recording_id)
    rec.set_log_time_enabled(False)
    return rec


def find_tables(directory: str | os.PathLike) -> tuple[dict[str, Path], list[Path], list[Path]]:
    """The tables under ``directory`` by kind, the Parquet files of no known kind, and the JSON files.

    A kind found twice is refused: the recording would not say which one it shows.
    """
    directory = Path(directory)
    if not directory.is_dir():
        raise InputError(f"{directory}: no such directory")
    found: dict[str, Path] = {}
    unknown: list[Path] = []
    parquets, jsons = _walk(directory)
    for path in parquets:
        if path.name == "static_markers.parquet":  # ingest's static trials: the markers' columns, not a second take
            unknown.append(path)
            continue
        try:
            kind = table_kind(table_schema(path).names)
        except (OSError, pa.ArrowInvalid) as exc:
            raise InputError(f"{path}: cannot read Parquet schema: {exc}") from exc
        if kind is None:
            unknown.append(path)
        elif kind in found:
            raise InputError(f"{directory}: two {kind} tables, {found[kind]} and {path}; point at one stage's folder")
        else:
            found[kind] = path
    return found, unknown, jsons


def _sample_costs(found: dict[str, Path], get: Callable[[str], pa.Table | None]):
    """The learned cost of the viewed samples, when the tree holds both the features and the weights; only the
    viewed demos' feature rows are read (the table holds every demo × K samples)."""
    if "features" not in found or "weights" not in found:
        return None
    ids = pc.unique(get("samples").column("demo_id")).to_pylist()
    if not ids:
        return None
    features = scan_table(found["features"], filters=[("demo_id", "in", ids)])
    return log.sample_costs(features, get("weights"))


def _walk(directory: Path) -> tuple[list[Path], list[Path]]:
    """Parquet tables (files, and dataset folders partitioned by take) and JSON files under ``directory``,
    following symlinked folders once, skipping hidden ones."""
    parquets, jsons, seen = [], [], set()
    for root, dirs, files in os.walk(directory, followlinks=True):
        real = os.path.realpath(root)
        if real in seen:
            dirs[:] = []
            continue
        seen.add(real)
        dirs[:] = sorted(d for d in dirs if not d.startswith("."))
        tables = [d for d in dirs if d.endswith(".parquet") and is_dataset(Path(root) / d)]
        parquets += [Path(root) / d for d in tables]  # one table each, not a folder of tables
        dirs[:] = [d for d in dirs if d not in tables]
        for name in sorted(files):
            if name.endswith(".parquet") and not name.startswith("."):
                parquets.append(Path(root) / name)
            elif name.endswith(".json") and not name.startswith("."):
                jsons.append(Path(root) / name)
    return parquets, jsons


def _provenance(path: Path) -> str:
    meta = table_schema(path).metadata or {}
    rows = table_rows(path)
    line = f"- `{path.name}`: {rows} rows" + (" (one file per take)" if is_dataset(path) else "")
    if METADATA_KEY in meta:
        prov = json.loads(meta[METADATA_KEY])
        line += (
            f", contract {prov.get('contract')} v{prov.get('version')}, params {prov.get('params_sha256', '')[:12]}"
            f", package {prov.get('package_version')}"
        )
    return line


def log_stage_dir(
    rec: rr.RecordingStream, directory: str | os.PathLike, context: Iterable[str | os.PathLike] = ()
) -> Contents:
    """Log every known table under ``directory`` to ``rec`` and return what was logged (for the blueprint).

    Tables of the :data:`CONTEXT_KINDS` under the ``context`` folders (other stages' outputs) are not drawn,
    only looked up: segment lengths, contexts, learned weights and features for the sample costs.
    """
    found, unknown, jsons = find_tables(directory)
    if not found and not jsons:
        raise InputError(f"{directory}: no stage tables (Parquet) or metrics (JSON) to show")
    lookup = dict(found)
    for folder in context:
        for kind, path in find_tables(folder)[0].items():
            if kind in CONTEXT_KINDS:
                lookup.setdefault(kind, path)
    tables: dict[str, pa.Table] = {}

    def get(kind: str) -> pa.Table | None:
        if kind in lookup and kind not in tables:
            tables[kind] = scan_table(lookup[kind])
        return tables.get(kind)

    contents = Contents()
    roots = []
    takes: list[str] = []
    for kind in ("markers", "bodies", "joints"):
        table = get(kind)
        if table is not None:
            takes += [str(t) for t in table.column("take").unique().to_pylist()]
    if takes:
        contents.takes = sorted(set(takes))
        roots += [log.entity("world", t) for t in contents.takes]

    steps: list[tuple[str, Callable[[], None]]] = [
        ("markers", lambda: log.log_markers(rec, get("markers"))),
        ("bodies", lambda: log.log_bodies(rec, get("bodies"))),
        ("joints", lambda: log.log_joints(rec, get("joints"), get("subjects"))),
        ("samples", lambda: log.log_samples(rec, get("samples"), get("contexts"), _sample_costs(lookup, get))),
        ("evaluation_paths", lambda: log.log_evaluation_paths(rec, get("evaluation_paths"), get("contexts"))),
        ("evaluation", lambda: log.log_evaluation(rec, get("evaluation"))),
        ("weights", lambda: log.log_weights(rec, get("weights"))),
        ("learning_curve", lambda: log.log_learning_curve(rec, get("learning_curve"))),
    ]
    for kind, step in steps:
        if kind in found:
            step()
    if "prediction_paths" in found:
        contents.reach_timelines = log_prediction_paths(rec, get("prediction_paths"), get("contexts"))
        contents.prediction = True
    if "reaches" in found:
        contents.reach_timelines = log.log_reaches(rec, get("reaches"), get("demos"), get("contexts"), get("subjects"))
        roots.append("/reach")
    contents.ik = "joints" in found and "ik_rms_m" in table_schema(found["joints"]).names
    contents.samples = "samples" in found
    contents.evaluation = "evaluation_paths" in found
    contents.evaluation_metrics = "evaluation" in found
    contents.weights = "weights" in found
    contents.weight_intervals = contents.weights and log.has_intervals(log.as_frame(get("weights"), "weights", ()))
    contents.learning_curve = "learning_curve" in found
    roots += [
        r
        for r, on in (
            ("/samples", contents.samples),
            ("/evaluation", contents.evaluation),
            ("/prediction", contents.prediction),
        )
        if on
    ]

    sections = {"tables": "\n".join(_provenance(p) for p in found.values()) or "(none)"}
    if lookup.keys() - found.keys():
        sections["looked up in other stages' outputs"] = "\n".join(
            f"- {kind}: `{lookup[kind]}`" for kind in sorted(lookup.keys() - found.keys())
        )
    if "subjects" in found:
        sections["subjects (segment lengths, m)"] = log.subjects_markdown(get("subjects"))
    if unknown:
        sections["not shown"] = "\n".join(
            f"- `{p.name}`: columns {', '.join(table_schema(p).names[:8])}" for p in unknown
        )
    for path in jsons:
        try:
            metrics = json.loads(path.read_text())
        except json.JSONDecodeError as exc:
            raise InputError(f"{path}: not JSON: {exc}") from exc
        if not isinstance(metrics, dict):
            continue
        sections[path.name] = log.metrics_markdown(metrics)
    log.log_summary(rec, sections)
    contents.summary = True
    log.log_world_axes(rec, *roots)
    return contents


def save_stage_rrd(
    directory: str | os.PathLike, path: str | os.PathLike, context: Iterable[str | os.PathLike] = ()
) -> Path:
    """Write an ``.rrd`` of ``directory``'s stage output (atomically) with its blueprint; return the path.
    ``context``: other stages' folders to look segment lengths, contexts, weights and features up in."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".rrd")
    os.close(fd)
    rec = new_recording()
    try:
        rec.save(tmp)  # before logging, so nothing is buffered for a sink that does not exist yet
        contents = log_stage_dir(rec, directory, context)
        rec.send_blueprint(stage_blueprint(contents))
        rec.disconnect()  # flushes and writes the footer
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes it private; a recording is shared like any output
        os.replace(tmp, path)
    except BaseException:
        rec.disconnect()
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def spawn_stage_viewer(directory: str | os.PathLike, context: Iterable[str | os.PathLike] = ()) -> Contents:
    """Open a Rerun viewer on ``directory``'s stage output."""
    if not Path(directory).is_dir():  # before looking for a viewer: the folder is the user's first mistake
        raise InputError(f"{directory}: no such directory")
    rec = new_recording()
    try:
        rec.spawn()
    except RuntimeError as exc:  # no `rerun` executable (a headless machine, or rerun-sdk without its viewer)
        reason = str(exc).strip().splitlines()[0]
        raise InputError(f"cannot open a Rerun viewer ({reason}); save a recording instead: --save FILE.rrd") from exc
    contents = log_stage_dir(rec, directory, context)
    rec.send_blueprint(stage_blueprint(contents))
    rec.flush()
    return contents
