"""One log's samples → its markers and bodies tables (``pipeline/schemas/markers.yaml``, ``bodies.yaml``), its
report section and its notes.

Samples are assigned to subjects by the manifest (or by naming conventions without one), timed in nanoseconds
since the log's earliest sample, sorted, de-duplicated (the first sample of a marker or body at a given time is
kept), normalised to metres and z up (:mod:`pipeline.io.log_frame`), and checked for plausibility (persons,
:mod:`pipeline.human.person_check`). Markers are made dense: every marker of the take has a row in every frame,
``occluded`` where it was missing from the frame's message or NaN. What was lost, skipped, dropped or sorted is
counted in the report.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from pipeline.errors import InputError
from pipeline.human.person_check import check_person
from pipeline.io.log_frame import LogFrame
from pipeline.io.manifest import METRES_PER_UNIT, Manifest, guess_body, guess_marker

if TYPE_CHECKING:  # numba (the reader) and pyarrow load where a log is read
    import pyarrow as pa

    from pipeline.io.mcap_reader import LogContent, MarkerSamples, PoseSamples


def _strings(index: np.ndarray, values: list[str]) -> pa.Array:
    import pyarrow as pa

    if not values:
        return pa.array([], pa.string())
    codes = pa.array(index.astype(np.int32))
    return pa.DictionaryArray.from_arrays(codes, pa.array(values, pa.string())).dictionary_decode()


def empty_markers() -> pa.Table:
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


def empty_bodies() -> pa.Table:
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


def _dense_markers(m: MarkerSamples, manifest: Manifest | None, frame: LogFrame) -> _Markers:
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


def _sorted_bodies(p: PoseSamples, manifest: Manifest | None, frame: LogFrame) -> _Bodies:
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
        return empty_markers()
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
        return empty_bodies()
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


def tables_of_log(content: LogContent, manifest: Manifest | None, take: str, where: str):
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
    frame = LogFrame(int(times.min()), METRES_PER_UNIT[units], manifest.up_axis if manifest else "z")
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
