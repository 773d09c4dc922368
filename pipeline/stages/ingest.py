"""Ingest: MCAP logs + take manifest → the ``markers`` and ``bodies`` tables (``schemas/markers.yaml``, ``bodies.yaml``).

Per log (one take): samples are assigned to subjects by the manifest (or by naming conventions without one),
timed in nanoseconds since the log's earliest sample, sorted, de-duplicated (the first sample of a marker or
body at a given time is kept), normalised to metres and z up, and checked for plausibility (persons).
Markers are made dense: every marker of the take has a row in every frame, ``occluded`` where it was missing
from the frame's message or NaN. What was lost, skipped, dropped or sorted is counted in the report.

y-up logs are turned z-up by R = rotation of +90° about x: (x, y, z) → (x, −z, y), and q ← q_R ⊗ q.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import sys
import tempfile
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow as pa
import yaml

from pipeline.errors import InputError
from pipeline.io.manifest import METRES_PER_UNIT, Manifest, guess_body, guess_marker, load_manifest, manifest_from_dict
from pipeline.io.mcap_reader import POSE_KINDS, LogContent, read_log
from pipeline.io.mcap_writer import MANIFEST_METADATA
from pipeline.io.store import write_json_atomic, write_table

CONTRACT_VERSION = "1"
_Q_Y_UP_TO_Z_UP = np.array([np.sqrt(0.5), 0.0, 0.0, np.sqrt(0.5)])  # (x, y, z, w): +90° about x
_UNIT_WORDS = {"m": "metres", "cm": "centimetres", "mm": "millimetres"}
PERSON_SPAN_M = (0.05, 3.0)  # extent of a person's markers outside this range is not a person
UPRIGHT_MARGIN_M = 0.03
# Landmarks found by name, with their level on a standing person: each is clearly above any of a lower level.
_LANDMARKS = {
    "head": (3, re.compile(r"head|^[lr]?[fb]hd$", re.I)),
    "shoulder": (2, re.compile(r"sho(?!e)|acro", re.I)),
    "upper sternum": (2, re.compile(r"^ster$|clav|jugul|manub", re.I)),
    "lower sternum": (1, re.compile(r"xiph|strn", re.I)),
    "pelvis": (0, re.compile(r"pelvis|hip|sacr|^[lr]?[ap]sis?$", re.I)),
}


@dataclass
class IngestResult:
    markers: pa.Table
    bodies: pa.Table
    report: dict


def y_up_to_z_up(xyz: np.ndarray) -> np.ndarray:
    """R·p for R = +90° about x: (x, y, z) → (x, −z, y)."""
    return np.stack([xyz[..., 0], -xyz[..., 2], xyz[..., 1]], axis=-1)


def quaternion_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product a ⊗ b of (x, y, z, w) quaternions, broadcast over leading axes."""
    ax, ay, az, aw = np.moveaxis(a, -1, 0)
    bx, by, bz, bw = np.moveaxis(b, -1, 0)
    return np.stack([aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw,
                     aw * bw - ax * bx - ay * by - az * bz], axis=-1)


def _strings(index: np.ndarray, values: list[str]) -> pa.Array:
    if not values:
        return pa.array([], pa.string())
    return pa.DictionaryArray.from_arrays(pa.array(index.astype(np.int32)), pa.array(values, pa.string())).dictionary_decode()


def _empty_markers() -> pa.Table:
    return pa.table({"take": pa.array([], pa.string()), "time_ns": pa.array([], pa.int64()),
                     "frame": pa.array([], pa.int64()), "subject": pa.array([], pa.string()),
                     "marker": pa.array([], pa.string()), **{k: pa.array([], pa.float64()) for k in "xyz"},
                     "occluded": pa.array([], pa.bool_())})


def _empty_bodies() -> pa.Table:
    return pa.table({"take": pa.array([], pa.string()), "time_ns": pa.array([], pa.int64()),
                     "subject": pa.array([], pa.string()), "body": pa.array([], pa.string()),
                     **{k: pa.array([], pa.float64()) for k in ("x", "y", "z", "qx", "qy", "qz", "qw")}})


def _series(keys: list[tuple[str, str] | None]) -> tuple[np.ndarray, list[tuple[str, str]]]:
    """Sorted distinct (subject, name) pairs, and each key's index among them (-1 for None)."""
    distinct = sorted({k for k in keys if k is not None})
    where = {k: i for i, k in enumerate(distinct)}
    return np.array([where[k] if k is not None else -1 for k in keys], np.int64), distinct


def _first_per_cell(cell: np.ndarray) -> np.ndarray | None:
    """Indices of the first occurrence of each distinct cell, in arrival order; None if all are distinct."""
    if not cell.size or np.bincount(cell).max() <= 1:
        return None
    _, first = np.unique(cell, return_index=True)
    return np.sort(first)


# -- plausibility ------------------------------------------------------------------------------------------


def _span(points: np.ndarray) -> float:
    """Median over frames of the largest axis extent of a person's points (F, M, 3)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        extent = np.nanmax(points, axis=1) - np.nanmin(points, axis=1)
        enough = (~np.isnan(points).any(axis=2)).sum(axis=1) >= 2
        spans = np.nanmax(extent[enough], axis=1) if enough.any() else np.array([])
    return float(np.median(spans)) if spans.size else float("nan")


def _units_mistake(span: float, units: str) -> str:
    fits = []
    for true_units, factor in METRES_PER_UNIT.items():
        corrected = span * factor / METRES_PER_UNIT[units]
        if true_units != units and 0.3 <= corrected <= 2.5:
            fits.append((abs(np.log(corrected)), true_units))
    if not fits:
        return f"check the manifest's units (units: {units})"
    return f"{_UNIT_WORDS[min(fits)[1]]} read as {_UNIT_WORDS[units]}? (manifest units: {units})"


def _landmark_heights(names: list[str], points: np.ndarray) -> dict[str, np.ndarray]:
    """Median position (3,) of each landmark group found by name."""
    out = {}
    for group, (_, pattern) in _LANDMARKS.items():
        cols = [i for i, n in enumerate(names) if pattern.search(n)]
        if cols:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                centre = np.nanmedian(np.nanmean(points[:, cols], axis=1), axis=0)
            if not np.isnan(centre).any():
                out[group] = centre
    return out


def _upright_along(heights: dict[str, np.ndarray], axis: np.ndarray) -> bool:
    """Every landmark above every one of a lower level along ``axis``, by a clear margin and mostly vertically
    (within 60°: a side-by-side pair such as acromion and xiphoid would otherwise pass on a lying person)."""
    for a, pa in heights.items():
        for b, pb in heights.items():
            if _LANDMARKS[a][0] > _LANDMARKS[b][0]:
                rise = (pa - pb) @ axis
                if rise < max(UPRIGHT_MARGIN_M, 0.5 * np.linalg.norm(pa - pb)):
                    return False
    return True


def check_person(where: str, name: str, labels: list[str], points: np.ndarray, units: str, up_axis: str) -> str | None:
    """Raise InputError naming the likely mistake if a person's points (F, M, 3; metres, z up) are implausible.

    Returns a note if the up axis could not be checked (too few landmarks recognised by name).
    """
    span = _span(points)
    if not np.isnan(span) and not PERSON_SPAN_M[0] <= span <= PERSON_SPAN_M[1]:
        raise InputError(f"{where}: person {name!r} spans {span:.3g} m, not a person's size: "
                         f"{_units_mistake(span, units)}")
    heights = _landmark_heights(labels, points)
    if len({_LANDMARKS[g][0] for g in heights}) < 2:
        return (f"{where}: person {name!r}: fewer than two levels of head/shoulder/sternum/pelvis landmarks "
                "recognised by name; up axis not checked")
    if _upright_along(heights, np.array([0.0, 0.0, 1.0])):
        return None
    # Which axis of the log, as recorded, is the person upright along?
    log_axes = {"z": {"+x": [1, 0, 0], "-x": [-1, 0, 0], "+y": [0, 1, 0], "-y": [0, -1, 0], "+z": [0, 0, 1],
                      "-z": [0, 0, -1]},
                "y": {"+x": [1, 0, 0], "-x": [-1, 0, 0], "+y": [0, 0, 1], "-y": [0, 0, -1], "+z": [0, -1, 0],
                      "-z": [0, 1, 0]}}[up_axis]
    upright = [axis for axis, v in log_axes.items() if _upright_along(heights, np.array(v, float))]
    found = ", ".join(f"{g} at height {heights[g][2]:.2f} m" for g in _LANDMARKS if g in heights)
    if upright and upright[0][1] in "yz" and upright[0][1] != up_axis:
        hint = f"{upright[0][1]}-up read as {up_axis}-up? (the person stands along the log's {upright[0]} axis)"
    elif upright:
        hint = f"the person stands along the log's {upright[0]} axis, not +{up_axis}: check up_axis and the lab's axes"
    else:
        hint = "landmarks in no upright order: mislabelled markers?"
    raise InputError(f"{where}: person {name!r} is not upright ({found}): {hint}")


# -- one log -----------------------------------------------------------------------------------------------


def _log_manifest(content: LogContent, manifest: Manifest | None) -> tuple[Manifest | None, str | None]:
    if manifest is not None:
        return manifest, "given"
    record = content.metadata.get(MANIFEST_METADATA)
    if record is None:
        return None, None
    source = f"{content.path}: metadata record {MANIFEST_METADATA!r}"
    if "yaml" not in record:
        raise InputError(f"{source}: has no 'yaml' entry")
    try:
        raw = yaml.safe_load(record["yaml"])
    except yaml.YAMLError as exc:
        raise InputError(f"{source}: not valid YAML: {exc}") from exc
    return manifest_from_dict(raw, source), "embedded"


def _ingest_log(content: LogContent, manifest: Manifest | None, take: str, where: str):
    report: dict = {}
    notes: list[str] = []
    m, p = content.markers, content.poses
    times = np.concatenate([m.message_time, p.time_ns])
    if not times.size:
        truncated = content.report["truncated"]
        raise InputError(f"{where}: no marker or pose messages of a known type could be read"
                         + (f" (truncated at byte {truncated['file_bytes']})" if truncated else "")
                         + (f"; unknown types: {sorted({u['schema'] for u in content.report['unknown_schemas']})}"
                            if content.report["unknown_schemas"] else ""))
    start = int(times.min())
    units = manifest.units if manifest else "m"
    up_axis = manifest.up_axis if manifest else "z"
    scale = METRES_PER_UNIT[units]

    # Markers: (topic, name) -> (subject, marker)
    keys = [manifest.assign_marker(topic, name) if manifest else guess_marker(topic, name)
            for topic, name in zip(m.name_topic, m.names)]
    unassigned = [f"{topic}: {name}" for topic, name, key in zip(m.name_topic, m.names, keys) if key is None]
    name_series, marker_series = _series(keys)
    frame_times, frame_of_message = np.unique(m.message_time - start, return_inverse=True)
    series = name_series[m.name] if m.names else np.zeros(0, np.int64)
    keep = series >= 0
    n_frames, n_series = frame_times.size, len(marker_series)
    cell = frame_of_message[m.message[keep]] * n_series + series[keep]
    xyz = m.xyz[keep]
    first = _first_per_cell(cell)
    duplicates_markers = 0
    if first is not None:
        duplicates_markers = int(cell.size - first.size)
        cell, xyz = cell[first], xyz[first]
    grid = np.full((n_frames * n_series, 3), np.nan)
    grid[cell] = xyz if scale == 1.0 else xyz * scale
    nan_in_messages = int(np.isnan(xyz).any(axis=1).sum())
    if up_axis == "y":
        grid = y_up_to_z_up(grid)
    occluded = np.isnan(grid).any(axis=1)
    grid[occluded] = np.nan
    seen = np.zeros(n_frames, bool)
    seen[cell // max(n_series, 1)] = True
    if not seen.all():
        # Frames whose messages held no marker of any subject (only unassigned ones) are not frames of the take.
        frame_times = frame_times[seen]
        grid = grid.reshape(n_frames, n_series, 3)[seen].reshape(-1, 3)
        occluded = occluded.reshape(n_frames, n_series)[seen].ravel()
        n_frames = frame_times.size
    observed = cell.size  # cells in frames that were seen, by construction of ``seen``

    # Bodies: (kind, topic, name) -> (subject, body)
    n_t, n_n = max(len(p.topics), 1), max(len(p.names), 1)
    triple, triple_index = np.unique((p.kind * n_t + p.topic) * n_n + p.name, return_inverse=True)
    body_keys, unassigned_bodies = [], []
    for code in triple.tolist():
        kind, rest = POSE_KINDS[code // (n_t * n_n)], code % (n_t * n_n)
        topic, name = p.topics[rest // n_n], p.names[rest % n_n]
        key = manifest.assign_body(kind, topic, name) if manifest else guess_body(kind, topic, name)
        body_keys.append(key)
        if key is None:
            unassigned_bodies.append(f"{topic}: {name}")
    triple_series, body_series = _series(body_keys)
    b_series = triple_series[triple_index] if triple.size else np.zeros(0, np.int64)
    finite = ~(np.isnan(p.position).any(axis=1) | np.isnan(p.quaternion).any(axis=1))
    nan_poses = int((~finite & (b_series >= 0)).sum())
    keep = (b_series >= 0) & finite
    b_series, b_t = b_series[keep], p.time_ns[keep] - start
    position, quaternion = p.position[keep] * scale, p.quaternion[keep]
    if up_axis == "y":
        position, quaternion = y_up_to_z_up(position), quaternion_multiply(_Q_Y_UP_TO_Z_UP, quaternion)
    order = np.lexsort((b_t, b_series))
    b_series, b_t, position, quaternion = b_series[order], b_t[order], position[order], quaternion[order]
    distinct = np.ones(b_t.size, bool)
    distinct[1:] = (b_series[1:] != b_series[:-1]) | (b_t[1:] != b_t[:-1])
    duplicates_bodies = int((~distinct).sum())
    b_series, b_t, position, quaternion = b_series[distinct], b_t[distinct], position[distinct], quaternion[distinct]

    # Plausibility of persons, on the normalised data.
    subjects_found = {s for s, _ in marker_series} | {s for s, _ in body_series}
    if manifest:
        for subject in manifest.subjects:
            if subject.name not in subjects_found:
                notes.append(f"{where}: manifest subject {subject.name!r} matched nothing in the log")
            if subject.role != "person":
                continue
            cols = [i for i, (s, _) in enumerate(marker_series) if s == subject.name]
            if cols:
                pts = grid.reshape(n_frames, n_series, 3)[:: max(1, n_frames // 500)][:, cols]
                note = check_person(where, subject.name, [marker_series[i][1] for i in cols], pts, units, up_axis)
                if note:
                    notes.append(note)
            bodies = [i for i, (s, _) in enumerate(body_series) if s == subject.name]
            if bodies:
                labels, pts = _body_points(b_series, b_t, position, bodies, body_series)
                note = check_person(where, subject.name, labels, pts, units, up_axis)
                if note:
                    notes.append(note)
    else:
        notes.append(f"{where}: no manifest: subjects from naming conventions, units m, z up, "
                        "plausibility not checked")

    if unassigned:
        notes.append(f"{where}: {len(unassigned)} marker names belong to no subject, skipped: "
                        + ", ".join(unassigned[:8]) + (" …" if len(unassigned) > 8 else ""))
    if unassigned_bodies:
        notes.append(f"{where}: {len(unassigned_bodies)} bodies belong to no subject, skipped: "
                        + ", ".join(unassigned_bodies[:8]) + (" …" if len(unassigned_bodies) > 8 else ""))
    out_of_order = int(sum(content.report["out_of_order_messages"].values()))
    if out_of_order:
        notes.append(f"{where}: {out_of_order} messages arrived out of time order; sorted")
    if duplicates_markers or duplicates_bodies:
        notes.append(f"{where}: duplicated timestamps: {duplicates_markers} marker and {duplicates_bodies} body "
                        "samples dropped (the first of each kept)")

    n_rows = n_frames * n_series
    frame_col = np.repeat(np.arange(n_frames, dtype=np.int64), n_series)
    marker_ids = np.tile(np.arange(n_series), n_frames)
    subjects = sorted({s for s, _ in marker_series})
    subject_of_series = np.array([subjects.index(s) for s, _ in marker_series], np.int64)
    markers = pa.table({
        "take": _strings(np.zeros(n_rows, np.int64), [take]),
        "time_ns": frame_times[frame_col] if n_rows else np.zeros(0, np.int64),
        "frame": frame_col,
        "subject": _strings(subject_of_series[marker_ids] if n_rows else marker_ids, subjects),
        "marker": _strings(marker_ids, [n for _, n in marker_series]),
        "x": grid[:, 0], "y": grid[:, 1], "z": grid[:, 2],
        "occluded": occluded,
    }) if n_rows else _empty_markers()
    body_subjects = sorted({s for s, _ in body_series})
    bodies = pa.table({
        "take": _strings(np.zeros(b_t.size, np.int64), [take]),
        "time_ns": b_t.astype(np.int64),
        "subject": _strings(np.array([body_subjects.index(body_series[i][0]) for i in range(len(body_series))],
                                     np.int64)[b_series], body_subjects),
        "body": _strings(b_series, [b for _, b in body_series]),
        "x": position[:, 0], "y": position[:, 1], "z": position[:, 2],
        "qx": quaternion[:, 0], "qy": quaternion[:, 1], "qz": quaternion[:, 2], "qw": quaternion[:, 3],
    }) if b_t.size else _empty_bodies()

    report.update({
        "take": take,
        "start_time_ns": start,
        "duration_s": float((times.max() - start) / 1e9),
        "units": units, "metres_per_unit": scale, "up_axis": up_axis,
        "frames": int(n_frames),
        "markers": {"series": n_series, "rows": int(n_rows), "occluded": int(occluded.sum()),
                    "missing_from_messages": int(n_rows - observed), "nan_in_messages": nan_in_messages,
                    "duplicates_dropped": duplicates_markers},
        "bodies": {"series": len(body_series), "rows": int(b_t.size), "nan_dropped": nan_poses,
                   "duplicates_dropped": duplicates_bodies},
        "out_of_order_messages": out_of_order,
        "unassigned": {"markers": unassigned, "bodies": unassigned_bodies},
        "subjects": {s: {"role": manifest.subject(s).role if manifest and s in {x.name for x in manifest.subjects}
                         else None,
                         "markers": sum(1 for x, _ in marker_series if x == s),
                         "bodies": sum(1 for x, _ in body_series if x == s)} for s in sorted(subjects_found)},
    })
    return markers, bodies, report, notes


def _body_points(b_series, b_t, position, bodies: list[int], body_series) -> tuple[list[str], np.ndarray]:
    """A person's body origins on a common time grid (F, B, 3), for the plausibility check."""
    mask = np.isin(b_series, bodies)
    times, row = np.unique(b_t[mask], return_inverse=True)
    col = np.searchsorted(np.array(bodies), b_series[mask])
    pts = np.full((times.size, len(bodies), 3), np.nan)
    pts[row, col] = position[mask]
    return [body_series[i][1] for i in bodies], pts[:: max(1, times.size // 500)]


def ingest(logs: list[Path], manifest: Manifest | None, *, progress: bool = False) -> IngestResult:
    """Read ``logs`` (one take each) into the markers and bodies tables, and a report of what happened."""
    if not logs:
        raise InputError("ingest: no logs given")
    marker_tables, body_tables, log_reports, notes, takes = [], [], [], [], {}
    for path in map(Path, logs):
        content = read_log(path, progress=progress)
        log_manifest, origin = _log_manifest(content, manifest)
        own_take = log_manifest is not None and log_manifest.take and (origin == "embedded" or len(logs) == 1)
        take = log_manifest.take if own_take else path.stem
        if take in takes:
            raise InputError(f"{path}: take {take!r} is also the take of {takes[take]}; rename one of the logs")
        takes[take] = path
        markers, bodies, report, log_warnings = _ingest_log(content, log_manifest, take, str(path))
        marker_tables.append(markers)
        body_tables.append(bodies)
        log_reports.append({"log": str(path), "manifest": origin and log_manifest.source, **report,
                            "read": content.report})
        notes += content.report["warnings"] + log_warnings
    return IngestResult(pa.concat_tables(marker_tables), pa.concat_tables(body_tables),
                        {"logs": log_reports, "warnings": notes})


# -- command line ------------------------------------------------------------------------------------------


def write_outputs(result: IngestResult, out_dir: Path, *, params: dict, inputs: list[Path]) -> list[Path]:
    """Write markers.parquet, bodies.parquet and ingest_report.json into ``out_dir``, all or nothing."""
    out_dir.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(dir=out_dir, prefix=".ingest-"))
    try:
        staged = [
            write_table(result.markers, staging / "markers.parquet", contract="markers", version=CONTRACT_VERSION,
                        params=params, inputs=inputs),
            write_table(result.bodies, staging / "bodies.parquet", contract="bodies", version=CONTRACT_VERSION,
                        params=params, inputs=inputs),
            write_json_atomic(result.report, staging / "ingest_report.json"),
        ]
        targets = [out_dir / p.name for p in staged]
        for src, dst in zip(staged, targets):
            os.replace(src, dst)
        return targets
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("logs", nargs="+", type=Path, metavar="LOG.mcap", help="MCAP logs, one take each")
    parser.add_argument("--manifest", type=Path, metavar="TAKE.yaml",
                        help="take manifest (schemas/manifest.md); default: the one embedded in each log, if any")
    parser.add_argument("-o", "--output", type=Path, required=True, metavar="DIR",
                        help="writes DIR/markers.parquet, DIR/bodies.parquet, DIR/ingest_report.json")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    manifest = load_manifest(args.manifest) if args.manifest else None
    result = ingest(args.logs, manifest, progress=not args.quiet)
    for warning in result.report["warnings"]:
        print(f"mocap-ioc ingest: warning: {warning}", file=sys.stderr)
    params = {"manifest": manifest.raw if manifest else None}
    inputs = [*args.logs, *([args.manifest] if args.manifest else [])]
    write_outputs(result, args.output, params=params, inputs=inputs)
    report = result.report["logs"]
    print(f"mocap-ioc ingest: {len(report)} takes, {result.markers.num_rows} marker rows, "
          f"{result.bodies.num_rows} body rows -> {args.output}", file=sys.stderr)
    return 0
