"""Retargeting one take: markers and body poses of each person → their subjects row and joints rows.

Per subject: gather the followed points on one time line (markers by name; tracked bodies as virtual markers),
reflect the world for a left-arm reacher (the joints are then those of the right-arm model in the mirrored
world, as ``pipeline.human.mirror`` says), bridge short gaps, calibrate, and solve the IK of every frame.
A frame is valid when enough of the marker set is seen (``min_seen_fraction`` of its weight, and at least
one point on every segment the take tracks at all), and the IK residual is at most ``max_rms_m``.

:func:`retarget_take` is pure (data frames in, data frames out), so takes can be farmed out in parallel.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np
import pandas as pd

from pipeline.errors import InputError
from pipeline.human.joints import JOINT_NAMES
from pipeline.human.markersets import LENGTH_NAMES, MarkerSet, available_markersets, load_markerset
from pipeline.human.mirror import mirror_points
from pipeline.retarget.calibration import FOREARM_FRAME, calibrate
from pipeline.retarget.frames import frame_points
from pipeline.retarget.gaps import bridge_gaps
from pipeline.retarget.ik import solve_ik
from pipeline.retarget.settings import RetargetParams
from pipeline.retarget.virtual_markers import PointModel, body_points, point_model

SIDES = ("right", "left", "auto")
JOINT_COLUMNS = list(JOINT_NAMES)
REST_COLUMNS = [f"rest_{name}" for name in JOINT_NAMES]
SUBJECT_COLUMNS = ["take", "subject", *LENGTH_NAMES, "mass", *REST_COLUMNS, "calibration_rms_m", "scaling_rms_m",
                   "markerset", "side", "calibration_start_ns", "calibration_end_ns", "calibration_kind",
                   "marker_offsets", "marker_residuals_m", "valid_fraction"]
JOINTS_TABLE_COLUMNS = ["take", "time_ns", "frame", "subject", *JOINT_COLUMNS, "ik_rms_m", "valid"]
#: a subject is retargeted with a guessed marker set if at least this fraction of the set's names appear.
GUESS_COVERAGE = 0.6


@dataclass(frozen=True)
class SubjectSpec:
    """What the manifest (or the caller) says about one person."""

    name: str
    markerset: str | None = None  # None: the set whose names the data cover best
    side: str = "auto"  # the reaching arm: right, left, or auto (the arm that travels further)
    stature: float | None = None
    mass: float = 75.0
    calibration_ns: tuple[int, int] | None = None  # [start, end) time window; None: found automatically
    segments: dict[str, str] = field(default_factory=dict)  # model segment → the take's body name


@dataclass
class SubjectData:
    """One subject's followed points on its time line."""

    time_ns: np.ndarray  # (n,)
    frame: np.ndarray  # (n,)
    x: np.ndarray  # (n, P, 3), NaN where missing
    present: np.ndarray  # (P,) the point appears in the take at all


def best_markerset(names: set[str]) -> str | None:
    """The marker set whose markers and bodies the take's names cover best (at least ``GUESS_COVERAGE``)."""
    best, best_cover = None, GUESS_COVERAGE
    for set_name in available_markersets():
        ms = load_markerset(set_name)
        wanted = [*ms.marker_names, *ms.body_names]
        cover = sum(n in names for n in wanted) / len(wanted)
        if cover >= best_cover:
            best, best_cover = set_name, cover
    return best


def _strip_subject(name: str, subject: str) -> str:
    for sep in ("_", "/", ":"):
        if name.startswith(subject + sep):
            return name[len(subject) + 1:]
    return name


def _subject_names(markers: pd.DataFrame, bodies: pd.DataFrame, subject: str) -> set[str]:
    names = set(markers.loc[markers["subject"] == subject, "marker"].unique())
    return names | {_strip_subject(b, subject) for b in bodies.loc[bodies["subject"] == subject, "body"].unique()}


def _rename_map(ms: MarkerSet, spec: SubjectSpec, mirrored: bool) -> dict[str, str]:
    """The take's marker/body name → the set's name: segment aliases from the manifest, then mirroring."""
    rename = {}
    for segment, take_name in spec.segments.items():
        on_segment = [b.name for b in ms.bodies if b.segment == segment]
        if len(on_segment) == 1:
            rename[take_name] = on_segment[0]
    if mirrored:
        swap = ms.mirror_names()
        rename = {k: swap.get(v, v) for k, v in rename.items()} | {
            k: v for k, v in swap.items() if k not in rename}
    return rename


def gather_points(markers: pd.DataFrame, bodies: pd.DataFrame, subject: str, model: PointModel,
                  rename: dict[str, str], mirrored: bool) -> SubjectData:
    """Points (n, P, 3) on the subject's time line: its marker frames, or its body pose times."""
    m = markers[markers["subject"] == subject]
    b = bodies[bodies["subject"] == subject]
    index = {name: i for i, name in enumerate(model.names)}
    if len(m):
        times = m[["time_ns", "frame"]].drop_duplicates("time_ns").sort_values("time_ns")
        time_ns, frame = times["time_ns"].to_numpy(np.int64), times["frame"].to_numpy(np.int64)
    else:
        time_ns = np.unique(b["time_ns"].to_numpy(np.int64))
        frame = np.arange(time_ns.size, dtype=np.int64)
    x = np.full((time_ns.size, len(model.names), 3), np.nan)
    if len(m):
        col = _columns(m["marker"], lambda s: rename.get(s, s), index)
        keep = (col >= 0) & ~m["occluded"].to_numpy(bool)
        row = np.searchsorted(time_ns, m["time_ns"].to_numpy(np.int64)[keep])
        x[row, col[keep]] = m[["x", "y", "z"]].to_numpy(float)[keep]
    if len(b):
        col = _columns(b["body"], lambda s: rename.get(_strip_subject(s, subject), _strip_subject(s, subject)), index)
        keep = col >= 0
        t = b["time_ns"].to_numpy(np.int64)[keep]
        row, on_line = _nearest_frame(time_ns, t)
        pts = body_points(b[["x", "y", "z"]].to_numpy(float)[keep], b[["qx", "qy", "qz", "qw"]].to_numpy(float)[keep])
        c = col[keep]
        for k in range(4):
            x[row[on_line], c[on_line] + k] = pts[on_line, k]
    if mirrored:
        x = mirror_points(x)
    return SubjectData(time_ns=time_ns, frame=frame, x=x, present=np.isfinite(x).all(axis=-1).any(axis=0))


def _columns(names: pd.Series, to_set_name: Callable[[str], str], index: dict[str, int]) -> np.ndarray:
    """Each row's point index in the model (−1 for names the set does not follow), mapping distinct names once."""
    codes, uniques = pd.factorize(names)
    lookup = np.array([index.get(to_set_name(str(u)), -1) for u in uniques] + [-1], dtype=np.int64)
    return lookup[codes]


def _nearest_frame(time_ns: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each time's nearest frame of the time line, and whether it lies within half a frame period of it."""
    hi = np.clip(np.searchsorted(time_ns, t), 1, max(time_ns.size - 1, 1))
    lo = hi - 1
    if time_ns.size == 1:
        return np.zeros(t.size, np.int64), t == time_ns[0]
    row = np.where(np.abs(time_ns[hi] - t) < np.abs(t - time_ns[lo]), hi, lo)
    half = 0.5 * float(np.median(np.diff(time_ns)))
    return row, np.abs(time_ns[row] - t) <= half


def reaching_side(markers: pd.DataFrame, bodies: pd.DataFrame, subject: str, ms: MarkerSet, model: PointModel) -> str:
    """The arm whose distal markers travel further over the take (only one arm tracked: that one)."""
    distal = np.flatnonzero((model.frames >= FOREARM_FRAME) & ~np.array(["/" in n for n in model.names]))
    swap = ms.mirror_names()
    if all(swap.get(model.names[i], model.names[i]) == model.names[i] for i in distal):
        return "right"  # the set names no left-arm counterparts: its arm markers are on whichever arm reaches

    def travel(d: SubjectData) -> float:
        steps = np.linalg.norm(np.diff(d.x[:, distal], axis=0), axis=-1)
        return float(np.where(np.isfinite(steps), steps, 0.0).sum())

    right = gather_points(markers, bodies, subject, model, {}, mirrored=False)
    left = gather_points(markers, bodies, subject, model, swap, mirrored=False)
    return "left" if travel(left) > travel(right) else "right"


def _valid(x: np.ndarray, model: PointModel, present: np.ndarray, rms: np.ndarray, params: RetargetParams) -> np.ndarray:
    seen = np.isfinite(x).all(axis=-1) & present & (model.weights > 0)
    w = np.where(present, model.weights, 0.0)
    fraction = (seen * w).sum(axis=1) / max(w.sum(), 1e-12)
    ok = (fraction >= params.min_seen_fraction) & (rms <= params.max_rms_m)
    for f in np.unique(model.frames[present & (model.weights > 0)]):
        on = present & (model.frames == f) & (model.weights > 0)
        ok &= seen[:, on].any(axis=1)
    return ok


def retarget_subject(markers: pd.DataFrame, bodies: pd.DataFrame, take: str, spec: SubjectSpec,
                     params: RetargetParams) -> tuple[dict, pd.DataFrame]:
    """One subject's subjects row (a dict) and joints rows."""
    names = _subject_names(markers, bodies, spec.name)
    set_name = spec.markerset or best_markerset(names)
    if set_name is None:
        raise InputError(f"take {take!r}, subject {spec.name!r}: no marker set matches its names "
                         f"({', '.join(sorted(names)[:8])}…); name one in the manifest")
    if spec.side not in SIDES:
        raise InputError(f"take {take!r}, subject {spec.name!r}: side {spec.side!r} is not one of {', '.join(SIDES)}")
    ms = load_markerset(set_name)
    set_name = ms.name
    model = point_model(ms)
    side = reaching_side(markers, bodies, spec.name, ms, model) if spec.side == "auto" else spec.side
    data = gather_points(markers, bodies, spec.name, model, _rename_map(ms, spec, side == "left"), side == "left")
    if data.present.sum() < 6:
        raise InputError(f"take {take!r}, subject {spec.name!r}: only {int(data.present.sum())} points of marker set "
                         f"{set_name!r} appear in the take ({', '.join(sorted(names)[:8])}…)")
    x, _ = bridge_gaps(data.x, data.time_ns, params.max_gap_s)
    window = None
    if spec.calibration_ns is not None:
        a, b = np.searchsorted(data.time_ns, spec.calibration_ns)
        window = (int(a), int(b))
    cal_params = replace(params.calibration, stature=spec.stature or params.calibration.stature, mass=spec.mass)
    cal = calibrate(x, data.time_ns, model, cal_params, window=window, ik_params=params.ik)
    result = solve_ik(x, model.weights, cal.body, model.frames, cal.offsets, params=params.ik, q_rest=cal.rest)
    valid = _valid(x, model, data.present, result.rms, params)
    residual = np.linalg.norm(frame_points(result.q, cal.body, model.frames, cal.offsets) - x, axis=-1)
    per_point = np.full(len(model.names), np.nan)
    per_point[data.present] = np.nanmedian(residual[:, data.present], axis=0)

    joints = pd.DataFrame({"take": take, "time_ns": data.time_ns, "frame": data.frame, "subject": spec.name})
    joints[JOINT_COLUMNS] = result.q
    joints["ik_rms_m"] = result.rms
    joints["valid"] = valid
    row = {"take": take, "subject": spec.name, **{k: getattr(cal.body, k) for k in LENGTH_NAMES}, "mass": cal.body.mass,
           **dict(zip(REST_COLUMNS, map(float, cal.rest))),
           "calibration_rms_m": cal.rms, "scaling_rms_m": cal.scaling_rms, "markerset": set_name, "side": side,
           "calibration_start_ns": int(data.time_ns[cal.window[0]]),
           "calibration_end_ns": int(data.time_ns[cal.window[1] - 1]), "calibration_kind": cal.window_kind,
           "marker_offsets": json.dumps({n: [round(float(v), 6) for v in o] for n, o in zip(model.names, cal.offsets)}),
           "marker_residuals_m": json.dumps({n: round(float(r), 4) for n, r in zip(model.names, per_point)
                                             if np.isfinite(r)}),
           "valid_fraction": float(valid.mean())}
    return row, joints


def people(markers: pd.DataFrame, bodies: pd.DataFrame, specs: dict[str, SubjectSpec]) -> list[SubjectSpec]:
    """The subjects to retarget: those the specs name, else every subject a marker set fits."""
    if specs:
        return list(specs.values())
    found = sorted(set(markers["subject"].unique()) | set(bodies["subject"].unique()))
    return [SubjectSpec(s) for s in found if best_markerset(_subject_names(markers, bodies, s))]


def retarget_take(markers: pd.DataFrame, bodies: pd.DataFrame, subject_specs: dict[str, SubjectSpec],
                  params: RetargetParams = RetargetParams(),
                  progress: Callable[[str], None] | None = None) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The subjects and joints tables of one take (``markers`` and ``bodies`` hold only that take's rows)."""
    takes = set(markers["take"].unique()) | set(bodies["take"].unique())
    if len(takes) != 1:
        raise InputError(f"retarget_take: expected the rows of one take, got {len(takes)} ({', '.join(sorted(takes))})")
    take = takes.pop()
    rows, joints = [], []
    for spec in people(markers, bodies, subject_specs):
        row, j = retarget_subject(markers, bodies, take, spec, params)
        rows.append(row)
        joints.append(j)
        if progress:
            progress(spec.name)
    if not rows:
        return pd.DataFrame(columns=SUBJECT_COLUMNS), pd.DataFrame(columns=JOINTS_TABLE_COLUMNS)
    return pd.DataFrame(rows)[SUBJECT_COLUMNS], pd.concat(joints, ignore_index=True)[JOINTS_TABLE_COLUMNS]
