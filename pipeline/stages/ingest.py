"""Ingest: MCAP logs + take manifest → the ``markers``, ``bodies`` and ``static_markers`` tables
(``pipeline/schemas/markers.yaml``, ``bodies.yaml``, ``static_markers.yaml``).

A take's static (calibration) trial, named by its manifest (``static:``, relative to the manifest file or to
the log that embeds it) or by ``--static``, is read like a log (an MCAP, or a Vicon Nexus CSV) into
``static_markers``: the markers table's columns, ``take`` being the motion take it calibrates (a static
trial named by several takes is repeated under each). A log given that is the static trial of another log
given is not a take of its own.

Per log (one take): samples are assigned to subjects by the manifest (or by naming conventions without one),
timed in nanoseconds since the log's earliest sample, sorted, de-duplicated (the first sample of a marker or
body at a given time is kept), normalised to metres and z up, and checked for plausibility (persons).
Markers are made dense: every marker of the take has a row in every frame, ``occluded`` where it was missing
from the frame's message or NaN. What was lost, skipped, dropped or sorted is counted in the report.

The stage holds one log's samples at a time: each log's rows wait in a scratch file until every log is read
(the tables' provenance records every log's manifest), then are written one log after another, the bytes of
the whole tables.

y-up logs are turned z-up by R = rotation of +90° about x: (x, y, z) → (x, −z, y), and q ← q_R ⊗ q.
"""

from __future__ import annotations

import argparse
import re
import sys
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from pipeline.errors import InputError
from pipeline.io import yaml_safe
from pipeline.io.lab_recording import Recording
from pipeline.io.manifest import (
    METRES_PER_UNIT,
    Manifest,
    guess_body,
    guess_marker,
    load_manifest,
    manifest_from_dict,
)
from pipeline.io.message_schemas import MANIFEST_METADATA
from pipeline.io.nexus_csv import read_nexus_csv
from pipeline.stages.params import add_params_arguments, params_from_args

if TYPE_CHECKING:  # numba (the reader) and pyarrow load where a log is read, so that `ingest --help` starts at once
    import pyarrow as pa

    from pipeline.io.mcap_reader import LogContent, MarkerSamples, PoseSamples

_Q_Y_UP_TO_Z_UP = np.array([np.sqrt(0.5), 0.0, 0.0, np.sqrt(0.5)])  # (x, y, z, w): +90° about x
_UNIT_WORDS = {"m": "metres", "cm": "centimetres", "mm": "millimetres"}
PERSON_SPAN_M = (0.05, 3.0)  # extent of a person's markers outside this range is not a person
UPRIGHT_MARGIN_M = 0.03
# Landmarks found by name, with their level on a standing or seated person: each is above any of a lower
# level. The names are those of the marker sets in pipeline/schemas/markersets/ and the common exports: Plug-in Gait
# (C7, CLAV, STRN, T10, *SHO), the paper's set (Sternum = jugular notch, Chest = xiphoid, *Shoulder*), the
# cluster sets (RSHO1..4), OptiTrack skeletons (head, neck, chest, ab, hip) and the pyomeca arm set.
_LANDMARKS = {
    "head": (3, re.compile(r"head|^[lr]?[fb]hd$", re.IGNORECASE)),
    "shoulder": (2, re.compile(r"sho(?!e)|acro", re.IGNORECASE)),
    "upper sternum": (2, re.compile(r"^ster[lr]?$|^sternum$|clav|jugul|manub|^c7$|^t1$|^neck$|^ij$", re.IGNORECASE)),
    "lower sternum": (1, re.compile(r"xiph|strn|^chest$|^t[0-9]$|^t1[0-2]$|^ab$", re.IGNORECASE)),
    "pelvis": (0, re.compile(r"pelvis|hip|sacr|^[lr]?[ap]sis?[lr]?$", re.IGNORECASE)),
}


@dataclass
class IngestResult:
    markers: pa.Table
    bodies: pa.Table
    report: dict
    static_markers: pa.Table | None = None
    manifests: dict[str, dict] = field(default_factory=dict)  # take → the manifest its own log embedded


def y_up_to_z_up(xyz: np.ndarray) -> np.ndarray:
    """R·p for R = +90° about x: (x, y, z) → (x, −z, y)."""
    return np.stack([xyz[..., 0], -xyz[..., 2], xyz[..., 1]], axis=-1)


def quaternion_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product a ⊗ b of (x, y, z, w) quaternions, broadcast over leading axes."""
    ax, ay, az, aw = np.moveaxis(a, -1, 0)
    bx, by, bz, bw = np.moveaxis(b, -1, 0)
    return np.stack(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ],
        axis=-1,
    )


def _strings(index: np.ndarray, values: list[str]) -> pa.Array:
    import pyarrow as pa

    if not values:
        return pa.array([], pa.string())
    codes = pa.array(index.astype(np.int32))
    return pa.DictionaryArray.from_arrays(codes, pa.array(values, pa.string())).dictionary_decode()


def _empty_markers() -> pa.Table:
    import pyarrow as pa

    return pa.table(
        {
            "take": pa.array([], pa.string()),
            "time_ns": pa.array([], pa.int64()),
            "frame": pa.array([], pa.int64()),
            "subject": pa.array([], pa.string()),
            "marker": pa.array([], pa.string()),
            **{k: pa.array([], pa.float64()) for k in "xyz"},
            "occluded": pa.array([], pa.bool_()),
        }
    )


def _empty_bodies() -> pa.Table:
    import pyarrow as pa

    return pa.table(
        {
            "take": pa.array([], pa.string()),
            "time_ns": pa.array([], pa.int64()),
            "subject": pa.array([], pa.string()),
            "body": pa.array([], pa.string()),
            **{k: pa.array([], pa.float64()) for k in ("x", "y", "z", "qx", "qy", "qz", "qw")},
        }
    )


def _series(keys: list[tuple[str, str] | None]) -> tuple[np.ndarray, list[tuple[str, str]]]:
    """Sorted distinct (subject, name) pairs, and each key's index among them (-1 for None)."""
    distinct = sorted({k for k in keys if k is not None})
    where = {k: i for i, k in enumerate(distinct)}
    return np.array([where[k] if k is not None else -1 for k in keys], np.int64), distinct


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


def landmark_groups(names: list[str]) -> dict[str, list[int]]:
    """Which of ``names`` (their indices) are landmarks of each level group (head, shoulder, …)."""
    groups = {
        group: [i for i, n in enumerate(names) if pattern.search(n)] for group, (_, pattern) in _LANDMARKS.items()
    }
    return {group: cols for group, cols in groups.items() if cols}


def landmark_levels(names: list[str]) -> set[int]:
    """The levels (0 pelvis … 3 head) found among ``names``; the up axis is checked with two or more."""
    return {_LANDMARKS[group][0] for group in landmark_groups(names)}


def _landmark_heights(names: list[str], points: np.ndarray) -> dict[str, np.ndarray]:
    """Median position (3,) of each landmark group found by name."""
    out = {}
    for group, cols in landmark_groups(names).items():
        if cols:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                centre = np.nanmedian(np.nanmean(points[:, cols], axis=1), axis=0)
            if not np.isnan(centre).any():
                out[group] = centre
    return out


def _upright_along(heights: dict[str, np.ndarray], axis: np.ndarray) -> bool:
    """Every landmark above every one two or more levels lower along ``axis``, by a clear margin and mostly
    vertically (within 60°: a side-by-side pair such as acromion and xiphoid would otherwise pass on a lying
    person); of adjacent levels, the upper one above the lower (a sternum marker high on the sternum sits
    barely below the shoulder markers of a seated person: 2 cm in the UE ADL set)."""
    for upper, p_upper in heights.items():
        for lower, p_lower in heights.items():
            gap = _LANDMARKS[upper][0] - _LANDMARKS[lower][0]
            if gap <= 0:
                continue
            rise = (p_upper - p_lower) @ axis
            needed = max(UPRIGHT_MARGIN_M, 0.5 * np.linalg.norm(p_upper - p_lower)) if gap >= 2 else 0.0
            if rise < needed:
                return False
    return True


def check_person(
    where: str,
    name: str,
    labels: list[str] | list[list[str]],
    points: np.ndarray | list[np.ndarray],
    units: str,
    up_axis: str,
) -> str | None:
    """Raise InputError naming the likely mistake if a person's points (F, M, 3; metres, z up) are implausible.

    ``labels`` and ``points`` may be lists, one entry per source (markers, body origins): each is checked for
    its size, and their landmarks together for the up axis. Returns a note if the up axis could not be
    checked (too few landmarks recognised by name).
    """
    if isinstance(points, np.ndarray):
        labels, points = [labels], [points]
    heights = {}
    for source_labels, source_points in zip(labels, points):
        span = _span(source_points)
        if not np.isnan(span) and not PERSON_SPAN_M[0] <= span <= PERSON_SPAN_M[1]:
            raise InputError(
                f"{where}: person {name!r} spans {span:.3g} m, not a person's size: {_units_mistake(span, units)}"
            )
        heights |= _landmark_heights(source_labels, source_points)
    if len({_LANDMARKS[g][0] for g in heights}) < 2:
        return (
            f"{where}: person {name!r}: fewer than two levels of head/shoulder/sternum/pelvis landmarks "
            "recognised by name; up axis not checked"
        )
    if _upright_along(heights, np.array([0.0, 0.0, 1.0])):
        return None
    # Which axis of the log, as recorded, is the person upright along?
    log_axes = {
        "z": {"+x": [1, 0, 0], "-x": [-1, 0, 0], "+y": [0, 1, 0], "-y": [0, -1, 0], "+z": [0, 0, 1], "-z": [0, 0, -1]},
        "y": {"+x": [1, 0, 0], "-x": [-1, 0, 0], "+y": [0, 0, 1], "-y": [0, 0, -1], "+z": [0, -1, 0], "-z": [0, 1, 0]},
    }[up_axis]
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
    return manifest_from_dict(yaml_safe.loads(record["yaml"], source), source), "embedded"


@dataclass
class _Frame:
    """How a log's samples are brought into the tables' frame: t ← t − start, p ← R·(scale·p)."""

    start: int
    scale: float
    up_axis: str

    def positions(self, p: np.ndarray) -> np.ndarray:
        p = p if self.scale == 1.0 else p * self.scale
        return y_up_to_z_up(p) if self.up_axis == "y" else p

    def orientations(self, q: np.ndarray) -> np.ndarray:
        return quaternion_multiply(_Q_Y_UP_TO_Z_UP, q) if self.up_axis == "y" else q


@dataclass
class _Markers:
    """Dense marker grid of one take: F frames × S (subject, marker) series."""

    frame_times: np.ndarray  # (F,) int64, ns since the log start
    series: list[tuple[str, str]]
    xyz: np.ndarray  # (F·S, 3), frame-major
    occluded: np.ndarray  # (F·S,)
    stats: dict
    unassigned: list[str]

    def of_subject(self, subject: str) -> tuple[list[str], np.ndarray]:
        cols = [i for i, (s, _) in enumerate(self.series) if s == subject]
        grid = self.xyz.reshape(self.frame_times.size, len(self.series), 3)
        return [self.series[i][1] for i in cols], grid[:: max(1, self.frame_times.size // 500)][:, cols]


@dataclass
class _Bodies:
    """Sorted, de-duplicated body poses of one take."""

    series: list[tuple[str, str]]
    index: np.ndarray  # (N,) into series
    time_ns: np.ndarray  # (N,) ns since the log start
    position: np.ndarray  # (N, 3)
    quaternion: np.ndarray  # (N, 4)
    stats: dict
    unassigned: list[str]

    def of_subject(self, subject: str) -> tuple[list[str], np.ndarray]:
        """The subject's body origins on a common time grid (F, B, 3)."""
        bodies = [i for i, (s, _) in enumerate(self.series) if s == subject]
        mask = np.isin(self.index, bodies)
        times, row = np.unique(self.time_ns[mask], return_inverse=True)
        pts = np.full((times.size, len(bodies), 3), np.nan)
        pts[row, np.searchsorted(np.array(bodies), self.index[mask])] = self.position[mask]
        return [self.series[i][1] for i in bodies], pts[:: max(1, times.size // 500)]


def _dense_markers(m: MarkerSamples, manifest: Manifest | None, frame: _Frame) -> _Markers:
    from pipeline.io.marker_grid import scatter_first

    keys = [
        manifest.assign_marker(topic, name) if manifest else guess_marker(topic, name)
        for topic, name in zip(m.name_topic, m.names)
    ]
    unassigned = [f"{topic}: {name}" for topic, name, key in zip(m.name_topic, m.names, keys) if key is None]
    name_series, series = _series(keys)
    frame_times, frame_of_message = np.unique(m.message_time - frame.start, return_inverse=True)
    n_frames, n_series = frame_times.size, len(series)
    grid, observed, duplicates, nan_in_messages = scatter_first(
        name_series, frame_of_message.astype(np.int64), m.message, m.name, m.xyz, n_frames, n_series
    )
    grid = frame.positions(grid)
    occluded = np.isnan(grid).any(axis=1)
    grid[occluded] = np.nan
    seen = observed.reshape(n_frames, n_series).any(axis=1)
    n_observed = int(observed.sum())
    if not seen.all():
        # Frames whose messages held no marker of any subject (only unassigned ones) are not frames of the take.
        frame_times = frame_times[seen]
        grid = grid.reshape(n_frames, n_series, 3)[seen].reshape(-1, 3)
        occluded = occluded.reshape(n_frames, n_series)[seen].ravel()
    rows = frame_times.size * n_series
    stats = {
        "series": n_series,
        "rows": int(rows),
        "occluded": int(occluded.sum()),
        "missing_from_messages": int(rows - n_observed),
        "nan_in_messages": int(nan_in_messages),
        "duplicates_dropped": int(duplicates),
    }
    return _Markers(frame_times, series, grid, occluded, stats, unassigned)


def _sorted_bodies(p: PoseSamples, manifest: Manifest | None, frame: _Frame) -> _Bodies:
    from pipeline.io.mcap_reader import POSE_KINDS

    n_t, n_n = max(len(p.topics), 1), max(len(p.names), 1)
    triple, triple_index = np.unique((p.kind * n_t + p.topic) * n_n + p.name, return_inverse=True)
    keys, unassigned = [], []
    for code in triple.tolist():
        kind, rest = POSE_KINDS[code // (n_t * n_n)], code % (n_t * n_n)
        topic, name = p.topics[rest // n_n], p.names[rest % n_n]
        key = manifest.assign_body(kind, topic, name) if manifest else guess_body(kind, topic, name)
        keys.append(key)
        if key is None:
            unassigned.append(f"{topic}: {name}")
    triple_series, series = _series(keys)
    index = triple_series[triple_index] if triple.size else np.zeros(0, np.int64)
    finite = ~(np.isnan(p.position).any(axis=1) | np.isnan(p.quaternion).any(axis=1))
    nan_dropped = int((~finite & (index >= 0)).sum())
    keep = (index >= 0) & finite
    index, t = index[keep], p.time_ns[keep] - frame.start
    order = np.lexsort((t, index))  # stable: of samples at the same time, the first to arrive comes first
    index, t = index[order], t[order]
    distinct = np.ones(t.size, bool)
    distinct[1:] = (index[1:] != index[:-1]) | (t[1:] != t[:-1])
    rows = np.flatnonzero(keep)[order][distinct]
    stats = {
        "series": len(series),
        "rows": int(rows.size),
        "nan_dropped": nan_dropped,
        "duplicates_dropped": int((~distinct).sum()),
    }
    return _Bodies(
        series,
        index[distinct],
        t[distinct],
        frame.positions(p.position[rows]),
        frame.orientations(p.quaternion[rows]),
        stats,
        unassigned,
    )


def _check_persons(where: str, manifest: Manifest, markers: _Markers, bodies: _Bodies) -> list[str]:
    notes = []
    found = {s for s, _ in markers.series} | {s for s, _ in bodies.series}
    for subject in manifest.subjects:
        if subject.name not in found:
            notes.append(f"{where}: manifest subject {subject.name!r} matched nothing in the log")
        if subject.role != "person":
            continue
        sources = [data.of_subject(subject.name) for data in (markers, bodies)]
        sources = [(labels, points) for labels, points in sources if labels]
        if sources:
            note = check_person(
                where,
                subject.name,
                [lb for lb, _ in sources],
                [pt for _, pt in sources],
                manifest.units,
                manifest.up_axis,
            )
            if note:
                notes.append(note)
    return notes


def _markers_table(take: str, markers: _Markers) -> pa.Table:
    import pyarrow as pa

    n_frames, n_series = markers.frame_times.size, len(markers.series)
    if not n_frames * n_series:
        return _empty_markers()
    frame = np.repeat(np.arange(n_frames, dtype=np.int64), n_series)
    series = np.tile(np.arange(n_series), n_frames)
    subjects = sorted({s for s, _ in markers.series})
    subject_of = np.array([subjects.index(s) for s, _ in markers.series], np.int64)
    return pa.table(
        {
            "take": _strings(np.zeros(frame.size, np.int64), [take]),
            "time_ns": markers.frame_times[frame],
            "frame": frame,
            "subject": _strings(subject_of[series], subjects),
            "marker": _strings(series, [n for _, n in markers.series]),
            "x": markers.xyz[:, 0],
            "y": markers.xyz[:, 1],
            "z": markers.xyz[:, 2],
            "occluded": markers.occluded,
        }
    )


def _bodies_table(take: str, bodies: _Bodies) -> pa.Table:
    import pyarrow as pa

    if not bodies.time_ns.size:
        return _empty_bodies()
    subjects = sorted({s for s, _ in bodies.series})
    subject_of = np.array([subjects.index(s) for s, _ in bodies.series], np.int64)
    p, q = bodies.position, bodies.quaternion
    return pa.table(
        {
            "take": _strings(np.zeros(bodies.time_ns.size, np.int64), [take]),
            "time_ns": bodies.time_ns,
            "subject": _strings(subject_of[bodies.index], subjects),
            "body": _strings(bodies.index, [b for _, b in bodies.series]),
            "x": p[:, 0],
            "y": p[:, 1],
            "z": p[:, 2],
            "qx": q[:, 0],
            "qy": q[:, 1],
            "qz": q[:, 2],
            "qw": q[:, 3],
        }
    )


def _listing(items: list[str], limit: int = 8) -> str:
    return ", ".join(items[:limit]) + (" …" if len(items) > limit else "")


def _ingest_log(content: LogContent, manifest: Manifest | None, take: str, where: str):
    """The tables of one log, its report section and its warnings."""
    m, p = content.markers, content.poses
    times = np.concatenate([m.message_time, p.time_ns])
    if not times.size:
        truncated = content.report["truncated"]
        raise InputError(
            f"{where}: no marker or pose messages of a known type could be read"
            + (f" (truncated at byte {truncated['file_bytes']})" if truncated else "")
            + (
                f"; unknown types: {sorted({u['schema'] for u in content.report['unknown_schemas']})}"
                if content.report["unknown_schemas"]
                else ""
            )
        )
    units = manifest.units if manifest else "m"
    frame = _Frame(int(times.min()), METRES_PER_UNIT[units], manifest.up_axis if manifest else "z")
    markers = _dense_markers(m, manifest, frame)
    bodies = _sorted_bodies(p, manifest, frame)
    unseen = markers.occluded.reshape(-1, max(len(markers.series), 1)).all(axis=0)
    markers.stats["never_seen"] = [f"{s}/{n}" for (s, n), gone in zip(markers.series, unseen) if gone]
    if markers.series and unseen.all() and not bodies.stats["rows"]:
        raise InputError(
            f"{where}: no marker is ever seen (every position missing, NaN or ±inf) and no body pose "
            f"was read: nothing to ingest"
        )

    if manifest:
        notes = _check_persons(where, manifest, markers, bodies)
    else:
        notes = [f"{where}: no manifest: subjects from naming conventions, units m, z up, plausibility not checked"]
    if markers.unassigned:
        notes.append(
            f"{where}: {len(markers.unassigned)} marker names belong to no subject, skipped: "
            + _listing(markers.unassigned)
        )
    if bodies.unassigned:
        notes.append(
            f"{where}: {len(bodies.unassigned)} bodies belong to no subject, skipped: " + _listing(bodies.unassigned)
        )
    if markers.stats["never_seen"]:
        notes.append(
            f"{where}: {len(markers.stats['never_seen'])} markers never seen in any frame: "
            + _listing(markers.stats["never_seen"])
        )
    out_of_order = int(sum(content.report["out_of_order_messages"].values()))
    if out_of_order:
        notes.append(f"{where}: {out_of_order} messages arrived out of time order; sorted")
    dropped = markers.stats["duplicates_dropped"], bodies.stats["duplicates_dropped"]
    if any(dropped):
        notes.append(
            f"{where}: duplicated timestamps: {dropped[0]} marker and {dropped[1]} body samples dropped "
            "(the first of each kept)"
        )

    roles = {s.name: s.role for s in manifest.subjects} if manifest else {}
    subjects = sorted({s for s, _ in markers.series} | {s for s, _ in bodies.series})
    report = {
        "take": take,
        "start_time_ns": frame.start,
        "duration_s": float((times.max() - frame.start) / 1e9),
        "units": units,
        "metres_per_unit": frame.scale,
        "up_axis": frame.up_axis,
        "frames": int(markers.frame_times.size),
        "markers": markers.stats,
        "bodies": bodies.stats,
        "out_of_order_messages": out_of_order,
        "unassigned": {"markers": markers.unassigned, "bodies": bodies.unassigned},
        "subjects": {
            s: {
                "role": roles.get(s),
                "markers": sum(x == s for x, _ in markers.series),
                "bodies": sum(x == s for x, _ in bodies.series),
            }
            for s in subjects
        },
    }
    return _markers_table(take, markers), _bodies_table(take, bodies), report, notes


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
    markers, _, report, notes = _ingest_log(content, static_manifest, take, str(path))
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
        markers, bodies, report, log_warnings = _ingest_log(content, log_manifest, take, str(path))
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
        pa.concat_tables(static_tables) if static_tables else _empty_markers(),
        manifests,
        sum(marker_rows[t] for t in kept),
        sum(body_rows[t] for t in kept),
        schemas,
    )


# -- command line ------------------------------------------------------------------------------------------


def write_outputs(result: IngestResult, out_dir: Path, *, params: dict, inputs: list[Path]) -> list[Path]:
    """Write markers.parquet, bodies.parquet, static_markers.parquet and ingest_report.json into ``out_dir``,
    all or nothing."""
    from pipeline.io.store import publish

    static = result.static_markers if result.static_markers is not None else _empty_markers()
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
    """A ``hold`` for :func:`ingest_takes` that writes each log's table to a file in ``folder`` and reads it
    back when it is published."""
    import pyarrow.parquet as pq

    def hold(kind: str, index: int, table: pa.Table) -> Callable[[], pa.Table]:
        path = folder / f"{index}.{kind}.parquet"
        pq.write_table(table, path)
        return lambda: pq.read_table(path)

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
