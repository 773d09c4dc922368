"""The segment stage's science: joints, subjects and bodies tables → reaches, demos and contexts.

Per take and person, the wrist's path comes from forward kinematics of the joints table (or a marker's,
``speed_marker``, e.g. the fingertip a lab cuts its reaches by); reaches are
found by speed (:mod:`pipeline.segment.detection`) or taken from a splits table, against the take's
objects and the partner's hand. Each reach is cut into receding-horizon sub-demonstrations
(:mod:`pipeline.segment.receding`), each with the context at its own start
(:mod:`pipeline.segment.context_table`), expressed like the demo in the active person's model world (mirrored
y → −y for a subject whose ``side`` is left, as retargeting left it). Frames marked invalid by retargeting are bridged for detection;
a reach that contains one is left out, since its demonstration would be made up.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from pipeline.errors import InputError
from pipeline.human.body import Body
from pipeline.human.joints import JOINT_NAMES
from pipeline.human.kinematics import POINT_INDEX, forward_kinematics
from pipeline.human.mirror import mirror_configuration, mirror_points
from pipeline.segment.context_table import BODY_FIELDS, body_from_lengths, context_row, object_tracks
from pipeline.segment.demo_blocks import demo_blocks
from pipeline.segment.detection import detect_reaches
from pipeline.segment.receding import cut_offsets, resample
from pipeline.segment.settings import SegmentSettings

PARTNER_HAND = "partner_hand"
JOINT_COLUMNS = ("take", "time_ns", "frame", "subject", *JOINT_NAMES)
SUBJECT_COLUMNS = ("take", "subject", *(f for f in BODY_FIELDS if f != "mass"))
BODY_COLUMNS = ("take", "time_ns", "body", "x", "y", "z")
NUMERIC_COLUMNS = frozenset({"demo_id", "reach_id", "i", "time_ns", "frame", *JOINT_NAMES, *BODY_FIELDS, "x", "y", "z"})
REACH_COLUMNS = (
    "reach_id",
    "take",
    "active",
    "passive",
    "object",
    "frame_start",
    "frame_end",
    "t_start",
    "t_end",
    "method",
)


@dataclass
class Person:
    """One subject's frames in one take, and the points the segmenter looks at."""

    name: str
    frame: np.ndarray  # (T,) int64
    time_ns: np.ndarray  # (T,) int64
    q: np.ndarray  # (T, 15)
    valid: np.ndarray  # (T,) bool
    body: Body
    points: np.ndarray  # (T, P, 3) in the world, NaN where invalid
    left: bool  # retargeted by mirroring: q is the right-arm model in the world mirrored y → −y


def require_columns(table: pd.DataFrame, columns: tuple[str, ...], source: str) -> None:
    """The columns present, and those the segmenter computes with numbers (a column of strings was a ValueError
    traceback where it was first converted)."""
    import pandas as pd

    missing = [c for c in columns if c not in table.columns]
    if missing:
        raise InputError(f"{source}: missing column(s) {', '.join(missing)}")
    text = [c for c in columns if c in NUMERIC_COLUMNS and not pd.api.types.is_numeric_dtype(table[c])]
    if text:
        raise InputError(f"{source}: column {text[0]!r} holds {table[text[0]].dtype}, expected numbers")


def _people(joints: pd.DataFrame, subjects: pd.DataFrame, take: str) -> dict[str, Person]:
    people = {}
    lengths = subjects[subjects["take"] == take].set_index("subject")
    for name, rows in joints[joints["take"] == take].groupby("subject", sort=True):
        name = str(name)
        if name not in lengths.index:
            raise InputError(f"subjects: no row for take {take!r}, subject {name!r} (needed for its segment lengths)")
        rows = rows.sort_values("frame")
        q = rows[list(JOINT_NAMES)].to_numpy(dtype=float)
        valid = np.isfinite(q).all(axis=1)
        if "valid" in rows:
            valid &= rows["valid"].to_numpy(dtype=bool)
        body = body_from_lengths(lengths.loc[name])
        left = str(lengths.loc[name].get("side", "right")) == "left"
        points, _ = forward_kinematics(np.where(valid[:, None], q, 0.0), body)
        points = mirror_points(points) if left else points
        points[~valid] = np.nan
        people[name] = Person(
            name, rows["frame"].to_numpy(np.int64), rows["time_ns"].to_numpy(np.int64), q, valid, body, points, left
        )
    return people


def _at_times(person: Person, time_ns: np.ndarray) -> np.ndarray:
    """Row index of ``person``'s frame nearest to each time."""
    i = np.clip(np.searchsorted(person.time_ns, time_ns), 1, max(len(person.time_ns) - 1, 1))
    if len(person.time_ns) == 1:
        return np.zeros(len(time_ns), dtype=np.int64)
    return np.where(np.abs(person.time_ns[i - 1] - time_ns) <= np.abs(person.time_ns[i] - time_ns), i - 1, i)


def _partner(active: Person, others: list[Person]) -> Person | None:
    """The other person nearest to the active one (pelvis to pelvis, over the take)."""
    if not others:
        return None
    pelvis = POINT_INDEX["pelvis"]

    def gap(o: Person) -> float:
        d = np.linalg.norm(o.points[_at_times(o, active.time_ns), pelvis] - active.points[:, pelvis], axis=-1)
        return float(np.nanmedian(d)) if np.isfinite(d).any() else np.inf

    return min(others, key=gap)


def _dt(person: Person, take: str) -> float:
    steps = np.diff(person.time_ns)
    if len(steps) == 0 or np.any(steps <= 0):
        raise InputError(f"joints: take {take!r}, subject {person.name!r}: time_ns must increase with frame")
    return float(np.median(steps)) * 1e-9


def _frames_to_rows(person: Person, frames: np.ndarray, take: str) -> np.ndarray:
    rows = np.searchsorted(person.frame, frames)
    ok = (rows < len(person.frame)) & (person.frame[np.minimum(rows, len(person.frame) - 1)] == frames)
    if not ok.all():
        raise InputError(
            f"splits: take {take!r}, subject {person.name!r}: frame {frames[~ok][0]} is not in the joints table"
        )
    return rows


def side_marker(name: str, left: bool) -> str:
    """``name`` for a right-armed subject; for a left-armed one, with a leading R/r turned L/l."""
    if left and name[:1] in ("R", "r"):
        return ("L" if name[0] == "R" else "l") + name[1:]
    return name


def marker_track(markers: pd.DataFrame, take: str, person: Person, name: str) -> np.ndarray:
    """The marker ``name`` of ``person`` in ``take`` at the person's frames ``(T, 3)``, NaN where occluded."""
    rows = markers[(markers["take"] == take) & (markers["subject"] == person.name) & (markers["marker"] == name)]
    if rows.empty:
        raise InputError(
            f"markers: take {take!r}, subject {person.name!r} has no marker {name!r} (segment.speed_marker)"
        )
    xyz = rows[["x", "y", "z"]].to_numpy(dtype=float, copy=True)
    if "occluded" in rows:
        xyz[rows["occluded"].to_numpy(dtype=bool)] = np.nan
    track = np.full((len(person.frame), 3), np.nan)
    at = np.searchsorted(person.frame, rows["frame"].to_numpy(np.int64))
    ok = (at < len(person.frame)) & (person.frame[np.minimum(at, len(person.frame) - 1)] == rows["frame"].to_numpy())
    track[at[ok]] = xyz[ok]
    return track


@dataclass
class SegmentRows:
    """The rows of the reaches, demos and contexts tables, gathered take after take: a take's reach and demo ids
    start at the counts of the takes before it, so the takes can be segmented one at a time, in take order."""

    reaches: list[dict] = field(default_factory=list)
    demos: list[pd.DataFrame] = field(default_factory=list)
    contexts: list[dict] = field(default_factory=list)

    def tables(self, n_waypoints: int) -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame]:
        """Reaches, demos and contexts (the contracts of DESIGN.md)."""
        return _reach_table(self.reaches), _demo_table(self.demos, n_waypoints), _context_table(self.contexts)


def _check_inputs(
    joints: pd.DataFrame,
    subjects: pd.DataFrame,
    bodies: pd.DataFrame,
    settings: SegmentSettings,
    markers: pd.DataFrame | None,
) -> None:
    if settings.speed_marker and markers is None:
        raise InputError(f"segment.speed_marker={settings.speed_marker!r} needs the markers table")
    require_columns(joints, JOINT_COLUMNS, "joints")
    require_columns(subjects, SUBJECT_COLUMNS, "subjects")
    require_columns(bodies, BODY_COLUMNS, "bodies")


def segment(
    joints: pd.DataFrame,
    subjects: pd.DataFrame,
    bodies: pd.DataFrame,
    splits: pd.DataFrame | None = None,
    settings: SegmentSettings = SegmentSettings(),
    markers: pd.DataFrame | None = None,
) -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame]:
    """Reaches, demos and contexts (the contracts of DESIGN.md) of every take in ``joints``: each take in turn
    (:func:`segment_take`).

    Takes (and subjects) named in ``splits`` use its boundaries (method ``"splits"``); the others are
    detected by speed (method ``"speed"``), of ``settings.speed_marker`` in ``markers`` when it is set.
    """
    _check_inputs(joints, subjects, bodies, settings, markers)
    rows = SegmentRows()
    for take in sorted(joints["take"].unique()):
        segment_take(rows, str(take), joints, subjects, bodies, splits, settings, markers)
    return rows.tables(settings.n_waypoints)


def segment_take(
    rows: SegmentRows,
    take: str,
    joints: pd.DataFrame,
    subjects: pd.DataFrame,
    bodies: pd.DataFrame,
    splits: pd.DataFrame | None = None,
    settings: SegmentSettings = SegmentSettings(),
    markers: pd.DataFrame | None = None,
) -> None:
    """Add to ``rows`` the reaches, demos and contexts of ``take``, the takes before it already added; the
    tables may hold that take's rows only, or more."""
    _check_inputs(joints, subjects, bodies, settings, markers)
    people = _people(joints, subjects, take)
    take_bodies = bodies[bodies["take"] == take]
    found = []  # (t_start, person, partner, partner rows, object names, objects, start, end, target, method)
    for person in people.values():
        partner = _partner(person, [p for p in people.values() if p is not person])
        names, objects = object_tracks(take_bodies, set(people), person.time_ns)
        if partner is not None:
            partner_rows = _at_times(partner, person.time_ns)
            partner_hand = partner.points[partner_rows, POINT_INDEX["hand_r"]][:, None]
        else:
            partner_rows = None
            partner_hand = np.full((len(person.time_ns), 1, 3), np.nan)
        targets = np.concatenate([objects, partner_hand], axis=1)
        speed_track = (
            marker_track(markers, take, person, side_marker(settings.speed_marker, person.left))
            if settings.speed_marker
            else None
        )
        for start, end, target, method in _reach_bounds(person, targets, take, splits, settings, speed_track):
            if person.valid[start : end + 1].all():
                object_name = [*names, PARTNER_HAND][target] if target >= 0 else ""
                found.append(
                    (
                        int(person.time_ns[start]),
                        person.name,
                        partner,
                        partner_rows,
                        names,
                        objects,
                        start,
                        end,
                        object_name,
                        method,
                    )
                )
    for t_start, name, partner, partner_rows, names, objects, start, end, object_name, method in sorted(
        found, key=lambda f: (f[0], f[1])
    ):
        person = people[name]
        reach_id = len(rows.reaches)
        rows.reaches.append(
            {
                "reach_id": reach_id,
                "take": take,
                "active": person.name,
                "passive": partner.name if partner else "",
                "object": object_name,
                "frame_start": int(person.frame[start]),
                "frame_end": int(person.frame[end]),
                "t_start": t_start,
                "t_end": int(person.time_ns[end]),
                "method": method,
            }
        )
        for cut in cut_offsets(end - start + 1, settings.step, settings.min_remaining):
            demo_id = len(rows.contexts)
            first = start + int(cut)
            time_w, q_w = resample(person.time_ns[first : end + 1], person.q[first : end + 1], settings.n_waypoints)
            block = pd.DataFrame(q_w, columns=list(JOINT_NAMES))
            block.insert(0, "time_ns", time_w)
            block.insert(0, "i", np.arange(settings.n_waypoints, dtype=np.int64))
            block.insert(0, "cut", np.int64(cut))
            block.insert(0, "reach_id", np.int64(reach_id))
            block.insert(0, "demo_id", np.int64(demo_id))
            rows.demos.append(block)
            # the context in the active person's model world (mirrored for a left-arm reach)
            passive_q = None
            if partner is not None and partner_rows is not None:
                passive_q = partner.q[partner_rows[first]]
                if partner.left != person.left:
                    passive_q = mirror_configuration(passive_q)
            here = mirror_points(objects[first]) if person.left else objects[first]
            row: dict[str, object] = {
                "demo_id": demo_id,
                "reach_id": reach_id,
                "time_ns": int(person.time_ns[first]),
                "mirrored": person.left,
            }
            row.update(context_row(passive_q, here, names, person.body, partner.body if partner else None))
            rows.contexts.append(row)


_INT = "int64"
_REACH_TYPES = {
    "reach_id": _INT,
    "take": "str",
    "active": "str",
    "passive": "str",
    "object": "str",
    "frame_start": _INT,
    "frame_end": _INT,
    "t_start": _INT,
    "t_end": _INT,
    "method": "str",
}


def _reach_table(rows: list[dict]) -> pd.DataFrame:
    return pd.DataFrame(rows, columns=list(REACH_COLUMNS)).astype(_REACH_TYPES)


def _demo_table(blocks: list[pd.DataFrame], n_waypoints: int) -> pd.DataFrame:
    if blocks:
        return pd.concat(blocks, ignore_index=True)
    ids = {c: pd.Series(dtype=_INT) for c in ("demo_id", "reach_id", "cut", "i", "time_ns")}
    return pd.DataFrame({**ids, **{j: pd.Series(dtype=float) for j in JOINT_NAMES}})


def _context_table(rows: list[dict]) -> pd.DataFrame:
    if rows:
        return pd.DataFrame(rows)
    empty = context_row(None, np.empty((0, 3)), [], Body.from_stature(), None)
    return pd.DataFrame(
        {
            **{c: pd.Series(dtype=_INT) for c in ("demo_id", "reach_id", "time_ns")},
            "mirrored": pd.Series(dtype=bool),
            **{c: pd.Series(dtype=float) for c in empty},
        }
    )


def _reach_bounds(
    person: Person,
    targets: np.ndarray,
    take: str,
    splits: pd.DataFrame | None,
    settings: SegmentSettings,
    speed_track: np.ndarray | None = None,
):
    """``(start row, end row, target index, method)`` of each reach of one person."""
    grasp = person.points[:, POINT_INDEX[settings.grasp_point]]
    if splits is not None and take in set(splits["take"]):
        mine = splits[(splits["take"] == take) & (splits["subject"] == person.name)]
        starts = _frames_to_rows(person, mine["start_frame"].to_numpy(np.int64), take)
        ends = _frames_to_rows(person, mine["end_frame"].to_numpy(np.int64), take)
        for s, e in zip(starts, ends):
            d = np.linalg.norm(targets[e] - grasp[e], axis=-1)
            yield int(s), int(e), int(np.nanargmin(d)) if np.isfinite(d).any() else -1, "splits"
        return
    x = person.points[:, POINT_INDEX[settings.speed_point]] if speed_track is None else speed_track
    for m in detect_reaches(x, targets, _dt(person, take), settings.detection, grasp=grasp):
        yield m.start, m.end, m.target, "speed"


def demo_arrays(demos: pd.DataFrame, source: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """demo ids (D,), reach ids (D,), trajectories (D, N, 15) and time steps (D,) from the demos table."""
    require_columns(demos, ("demo_id", "reach_id", "i", "time_ns", *JOINT_NAMES), source)
    demos, ids, n = demo_blocks(demos, "i", "waypoints", source)
    q = demos[list(JOINT_NAMES)].to_numpy(dtype=float).reshape(len(ids), n, len(JOINT_NAMES))
    if not np.isfinite(q).all():
        bad = ids[~np.isfinite(q).all(axis=(1, 2))][0]
        raise InputError(f"{source}: demo {bad} has non-finite joint values")
    t = demos["time_ns"].to_numpy(dtype=np.int64).reshape(len(ids), n)
    dt = (t[:, -1] - t[:, 0]) / (n - 1) * 1e-9
    if np.any(dt <= 0):
        raise InputError(f"{source}: demo {ids[np.argmax(dt <= 0)]} does not advance in time")
    reach = demos["reach_id"].to_numpy().reshape(len(ids), n)[:, 0]
    return ids, reach, q, dt
