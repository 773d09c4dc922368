"""Retargeting one take: markers and body poses of each person → their subjects row and joints rows.

Per subject: gather the followed points on one time line (markers by name; tracked bodies as virtual markers),
reflect the world for a left-arm reacher (the joints are then those of the right-arm model in the mirrored
world, as ``pipeline.human.mirror`` says), bridge short gaps, calibrate, and solve the IK of every frame.
A frame is valid when enough of the marker set is seen (``min_seen_fraction`` of its weight, and at least
one point on every segment the take tracks at all), and the IK residual is at most ``max_rms_m``.

A cluster marker set (``joint_centres`` in the set) calibrates on the take's static trial: the joint centres are
built there from the landmarks and carried into every motion frame by their clusters (``pipeline.retarget.cast``).
A body with no pelvis markers has its torso joints held at rest (the thorax pose is carried by the pelvis joints),
and the joints table says per frame which joints its markers observed. A subject fails with an InputError when
a fitted segment lies outside its anthropometric bounds (``pipeline.human.body.segment_bounds``) or fewer than
``min_valid_fraction`` of its frames are valid; a motion residual far above the calibration's is flagged
``overfit``.

:func:`retarget_take` is pure (data frames in, data frames out), so takes can be farmed out in parallel.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np
import pandas as pd

from pipeline.errors import InputError
from pipeline.human.body import LENGTH_FRACTIONS, implausible_segments, segment_bounds
from pipeline.human.joints import JOINT_NAMES, NQ, REST
from pipeline.human.markersets import LENGTH_NAMES, SEGMENT_FRAMES, MarkerSet, available_markersets, load_markerset
from pipeline.human.mirror import mirror_points
from pipeline.retarget.calibration import FOREARM_FRAME, calibrate, find_window
from pipeline.retarget.cast import joint_centre_tracks
from pipeline.retarget.frames import frame_points
from pipeline.retarget.gaps import bridge_gaps
from pipeline.retarget.marker_ik import solve_ik
from pipeline.retarget.settings import CalibrationParams, RetargetParams
from pipeline.retarget.virtual_markers import PointModel, body_points, point_model

SIDES = ("right", "left", "auto")
JOINT_COLUMNS = list(JOINT_NAMES)
REST_COLUMNS = [f"rest_{name}" for name in JOINT_NAMES]
SUBJECT_COLUMNS = [
    "take",
    "subject",
    *LENGTH_NAMES,
    "mass",
    *REST_COLUMNS,
    "calibration_rms_m",
    "scaling_rms_m",
    "markerset",
    "side",
    "calibration_start_ns",
    "calibration_end_ns",
    "calibration_kind",
    "marker_offsets",
    "marker_residuals_m",
    "valid_fraction",
    "stature_m",
    "motion_rms_m",
    "overfit",
    "unobserved_segments",
    "held_joints",
    "cluster_rigidity_m",
    "calibration_posture",
]
OBSERVED_COLUMNS = [f"observed_{name}" for name in JOINT_NAMES]
JOINTS_TABLE_COLUMNS = [
    "take",
    "time_ns",
    "frame",
    "subject",
    *JOINT_COLUMNS,
    "ik_rms_m",
    "valid",
    *OBSERVED_COLUMNS,
    "cluster_rms_m",
]
#: the torso joints, held at rest when no pelvis marker tells them from the pelvis pose.
TORSO = np.array([JOINT_NAMES.index(n) for n in ("torso_flexion", "torso_bend", "torso_rotation")])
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
    segment_lengths: dict[str, float] = field(default_factory=dict)  # measured lengths (m): priors and bounds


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
            return name[len(subject) + 1 :]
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
        rename = {k: swap.get(v, v) for k, v in rename.items()} | {k: v for k, v in swap.items() if k not in rename}
    return rename


def gather_points(
    markers: pd.DataFrame,
    bodies: pd.DataFrame,
    subject: str,
    names: tuple[str, ...],
    rename: dict[str, str],
    mirrored: bool,
) -> SubjectData:
    """Points (n, P, 3) of ``names`` on the subject's time line: its marker frames, or its body pose times."""
    m = markers[markers["subject"] == subject]
    b = bodies[bodies["subject"] == subject]
    index = {name: i for i, name in enumerate(names)}
    if len(m):
        times = m[["time_ns", "frame"]].drop_duplicates("time_ns").sort_values("time_ns")
        time_ns, frame = times["time_ns"].to_numpy(np.int64), times["frame"].to_numpy(np.int64)
    else:
        time_ns = np.unique(b["time_ns"].to_numpy(np.int64))
        frame = np.arange(time_ns.size, dtype=np.int64)
    x = np.full((time_ns.size, len(names), 3), np.nan)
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
    return SubjectData(time_ns=time_ns, frame=frame, x=x, present=np.asarray(np.isfinite(x).all(axis=-1).any(axis=0)))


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

    right = gather_points(markers, bodies, subject, model.names, {}, mirrored=False)
    left = gather_points(markers, bodies, subject, model.names, swap, mirrored=False)
    return "left" if travel(left) > travel(right) else "right"


def _valid(
    x: np.ndarray, model: PointModel, present: np.ndarray, rms: np.ndarray, params: RetargetParams
) -> np.ndarray:
    seen = np.isfinite(x).all(axis=-1) & present & (model.weights > 0)
    w = np.where(present, model.weights, 0.0)
    fraction = (seen * w).sum(axis=1) / max(w.sum(), 1e-12)
    ok = (fraction >= params.min_seen_fraction) & (rms <= params.max_rms_m)
    for f in np.unique(model.frames[present & (model.weights > 0)]):
        on = present & (model.frames == f) & (model.weights > 0)
        ok &= seen[:, on].any(axis=1)
    return ok


def arm_lengths(segment_lengths: dict[str, float], side: str) -> dict[str, float]:
    """The measured lengths of the model's segments: ``upper_arm`` etc. are the right arm's, ``upper_arm_left`` etc.
    the left's (the manifest's convention), and a left reach is modelled with the left arm."""
    out = {k: float(v) for k, v in segment_lengths.items() if not k.endswith("_left")}
    if side == "left":
        out.update({k.removesuffix("_left"): float(v) for k, v in segment_lengths.items() if k.endswith("_left")})
    unknown = set(out) - set(LENGTH_NAMES)
    if unknown:
        raise InputError(
            f"segment_lengths: unknown segment(s) {', '.join(sorted(unknown))}; known: "
            f"{', '.join(LENGTH_NAMES)} (and upper_arm_left, forearm_left, hand_left)"
        )
    return out


def _point_segments(ms: MarkerSet, model: PointModel) -> list[str]:
    """The model segment of each followed point."""
    of = {spec.name: spec.segment for spec in (*ms.markers, *ms.joint_centres, *ms.bodies)}
    return [of[name.split("/")[0]] for name in model.names]


def observed_joints(seen_on: dict[int, np.ndarray], held: np.ndarray) -> np.ndarray:
    """Per frame, which joints the markers observe (n, 15): a joint is observed when the segments on both sides
    of it are seen (the pelvis pose: when the pelvis is) and it is not held by the prior."""
    n = next(iter(seen_on.values())).shape[0] if seen_on else 0
    none = np.zeros(n, bool)
    pelvis, thorax = seen_on.get(SEGMENT_FRAMES["pelvis"], none), seen_on.get(SEGMENT_FRAMES["thorax"], none)
    upper, fore = seen_on.get(SEGMENT_FRAMES["upper_arm"], none), seen_on.get(SEGMENT_FRAMES["forearm"], none)
    hand = seen_on.get(SEGMENT_FRAMES["hand"], none)
    per_joint = [pelvis] * 6 + [pelvis & thorax] * 3 + [thorax & upper] * 3 + [upper & fore] + [fore & hand] * 2
    return np.stack(per_joint, axis=1) & ~held[None]


def _cast(
    ms: MarkerSet,
    model: PointModel,
    static: pd.DataFrame,
    spec: SubjectSpec,
    take: str,
    rename: dict[str, str],
    mirrored: bool,
    x: np.ndarray,
) -> tuple[SubjectData, np.ndarray, dict]:
    """The static trial's points with the joint centres built, and the motion's (x with them filled in)."""
    if static is None or not (static["subject"] == spec.name).any():
        raise InputError(
            f"take {take!r}, subject {spec.name!r}: marker set {ms.name!r} builds its joint centres "
            "from landmarks of a static trial, and the take has none; name it in the manifest "
            "(static: PATH) or on the ingest command line (--static PATH)"
        )
    names = tuple(dict.fromkeys([*model.names, *ms.landmarks]))
    no_bodies = pd.DataFrame(columns=["take", "time_ns", "subject", "body", "x", "y", "z", "qx", "qy", "qz", "qw"])
    st = gather_points(static, no_bodies, spec.name, names, rename, mirrored)
    index = {n: i for i, n in enumerate(names)}
    centres = [
        (c.name, c.parts, np.array(c.shift) * (np.array([1.0, -1.0, 1.0]) if mirrored else 1.0), c.cluster)
        for c in ms.joint_centres
    ]
    try:
        on_static, on_motion, rigidity = joint_centre_tracks(
            {n: st.x[:, i] for n, i in index.items()},
            {n: x[:, i] for i, n in enumerate(model.names)},
            ms.clusters,
            centres,
        )
    except ValueError as exc:
        raise InputError(f"take {take!r}, subject {spec.name!r}, static trial: {exc}") from exc
    xs = st.x[:, : len(model.names)].copy()
    x = x.copy()
    for name in on_static:
        xs[:, index[name]] = on_static[name]
        x[:, index[name]] = on_motion[name]
    return SubjectData(st.time_ns, st.frame, xs, np.isfinite(xs).all(axis=-1).any(axis=0)), x, rigidity


#: static calibrations by their inputs: ingest repeats a person's static trial for every take that names it, and
#: the same inputs give the same calibration, so each is fitted once per process.
_STATIC_CALIBRATIONS: dict[str, object] = {}


def _static_calibration(
    static_data: SubjectData,
    model: PointModel,
    set_name: str,
    cal_params: CalibrationParams,
    ik_params,
    held: np.ndarray,
):
    key = hashlib.sha256(
        b"".join(
            [
                static_data.x.tobytes(),
                static_data.time_ns.tobytes(),
                held.tobytes(),
                repr((set_name, model.names, cal_params, ik_params)).encode(),
            ]
        )
    ).hexdigest()
    if key not in _STATIC_CALIBRATIONS:
        if len(_STATIC_CALIBRATIONS) >= 64:
            _STATIC_CALIBRATIONS.pop(next(iter(_STATIC_CALIBRATIONS)))
        cal = calibrate(
            static_data.x,
            static_data.time_ns,
            model,
            cal_params,
            window=(0, static_data.x.shape[0]),
            ik_params=ik_params,
            held=held,
        )
        _STATIC_CALIBRATIONS[key] = replace(cal, window_kind="static")
    return _STATIC_CALIBRATIONS[key]


def _check_body(cal, spec: SubjectSpec, take: str, params: RetargetParams, measured_segments: tuple[str, ...]) -> float:
    """The stature the bounds use; raises InputError naming each fitted segment outside its bounds."""
    # without a given stature, the median of the statures the measured segments imply: one wrong segment does
    # not move it (the scaling fit's own H drifts where the markers leave it free)
    implied = [getattr(cal.body, k) / LENGTH_FRACTIONS[k] for k in measured_segments]
    stature = spec.stature or (float(np.median(implied)) if implied else cal.stature)
    bounds = segment_bounds(stature, spec.segment_lengths, params.length_tolerance)
    bad = implausible_segments(cal.body, bounds, measured_segments)
    if bad:
        given = "given" if spec.stature else "implied by the fitted segments, none given"
        raise InputError(
            f"take {take!r}, subject {spec.name!r}: implausible body (stature {stature:.2f} m {given}): "
            f"{'; '.join(bad)}; check the marker labels, the marker set, the units and the stature"
        )
    return stature


def _measured_segments(model: PointModel, present: np.ndarray) -> tuple[str, ...]:
    """The segment lengths the seen points at known places measure (not only the priors)."""
    known = present & ~model.measured & (model.weights > 0)
    maps = model.offset_maps[known]
    frames = model.frames[known]
    out = set()
    for k, name in enumerate(LENGTH_NAMES):
        if np.any(maps[:, :, k] != 0):
            out.add(name)
    # a joint's length shows as the distance between points on the frames on either side of it
    if (frames == SEGMENT_FRAMES["upper_arm"]).any() and (frames == SEGMENT_FRAMES["forearm"]).any():
        out.add("upper_arm")
    if (frames == SEGMENT_FRAMES["forearm"]).any() and (frames == SEGMENT_FRAMES["hand"]).any():
        out.add("forearm")
    if not (model.frames[present] == SEGMENT_FRAMES["pelvis"]).any():
        out -= {"lumbar", "trunk"}  # the thorax frame's origin, where they end, is then seen by nothing
    return tuple(n for n in LENGTH_NAMES if n in out)


def _worst(rigidity: dict[str, np.ndarray], n: int) -> np.ndarray:
    """Per frame, the largest rigidity residual over the clusters fitted (NaN where none is)."""
    stack = np.stack([np.where(np.isfinite(r), r, -np.inf) for r in rigidity.values()]) if rigidity else None
    if stack is None:
        return np.full(n, np.nan)
    worst = stack.max(axis=0)
    return np.where(np.isfinite(worst), worst, np.nan)


def retarget_subject(
    markers: pd.DataFrame,
    bodies: pd.DataFrame,
    take: str,
    spec: SubjectSpec,
    params: RetargetParams,
    static: pd.DataFrame | None = None,
) -> tuple[dict, pd.DataFrame]:
    """One subject's subjects row (a dict) and joints rows; ``static`` holds the take's static-trial markers."""
    names = _subject_names(markers, bodies, spec.name)
    set_name = spec.markerset or best_markerset(names)
    if set_name is None:
        raise InputError(
            f"take {take!r}, subject {spec.name!r}: no marker set matches its names "
            f"({', '.join(sorted(names)[:8])}…); name one in the manifest"
        )
    if spec.side not in SIDES:
        raise InputError(f"take {take!r}, subject {spec.name!r}: side {spec.side!r} is not one of {', '.join(SIDES)}")
    ms = load_markerset(set_name)
    set_name = ms.name
    model = point_model(ms)
    side = reaching_side(markers, bodies, spec.name, ms, model) if spec.side == "auto" else spec.side
    rename = _rename_map(ms, spec, side == "left")
    data = gather_points(markers, bodies, spec.name, model.names, rename, side == "left")
    x, _ = bridge_gaps(data.x, data.time_ns, params.max_gap_s)
    rigidity: dict[str, np.ndarray] = {}
    static_data = None
    if ms.joint_centres:
        static_data, x, rigidity = _cast(ms, model, static, spec, take, rename, side == "left", x)
    present = np.isfinite(x).all(axis=-1).any(axis=0)
    if present.sum() < 6:
        raise InputError(
            f"take {take!r}, subject {spec.name!r}: only {int(present.sum())} points of marker set "
            f"{set_name!r} appear in the take ({', '.join(sorted(names)[:8])}…)"
        )
    segment_of = _point_segments(ms, model)
    unobserved = [seg for seg in SEGMENT_FRAMES if not any(p and s == seg for p, s in zip(present, segment_of))]
    held = np.zeros(NQ, bool)
    if "pelvis" in unobserved:
        held[TORSO] = True
    measured = arm_lengths(spec.segment_lengths, side)
    spec = replace(spec, segment_lengths=measured)
    cal_params = replace(
        params.calibration,
        stature=spec.stature or params.calibration.stature,
        mass=spec.mass,
        measured_lengths=tuple(sorted(measured.items())),
    )
    if static_data is not None:
        cal = _static_calibration(static_data, model, set_name, cal_params, params.ik, held)
    else:
        window = None
        if spec.calibration_ns is not None:
            a, b = np.searchsorted(data.time_ns, spec.calibration_ns)
            window = (int(a), int(b))
        try:
            cal = calibrate(x, data.time_ns, model, cal_params, window=window, ik_params=params.ik, held=held)
        except InputError as exc:
            raise InputError(f"take {take!r}, subject {spec.name!r}: {exc}") from exc
    stature = _check_body(cal, spec, take, params, _measured_segments(model, present))
    result = solve_ik(
        x, model.weights, cal.body, model.frames, cal.offsets, params=params.ik, q_rest=cal.rest, held=held
    )
    rest = cal.rest
    if static_data is not None:  # the static posture is not a rest: the take's stillest stretch is
        try:
            a, b, _ = find_window(x, data.time_ns, model, params.calibration.window_s, kinds=("rest", "still"))
            rest = np.where(held, REST, np.median(result.q[a:b], axis=0))
        except InputError:
            pass
    valid = _valid(x, model, present, result.rms, params)
    residual = np.linalg.norm(frame_points(result.q, cal.body, model.frames, cal.offsets) - x, axis=-1)
    per_point = np.full(len(model.names), np.nan)
    per_point[present] = np.nanmedian(residual[:, present], axis=0)
    seen = np.isfinite(x).all(axis=-1) & (model.weights > 0)
    observed = observed_joints({int(f): seen[:, model.frames == f].any(axis=1) for f in np.unique(model.frames)}, held)
    motion_rms = float(np.sqrt(np.nanmean(result.rms**2))) if np.isfinite(result.rms).any() else float("nan")
    valid_fraction = float(valid.mean()) if valid.size else 0.0
    if valid_fraction < params.min_valid_fraction:
        raise InputError(
            f"take {take!r}, subject {spec.name!r}: only {valid_fraction:.0%} of {valid.size} frames valid "
            f"(median IK residual {np.nanmedian(result.rms) * 100:.1f} cm, limit max_rms_m "
            f"{params.max_rms_m}); below retarget.min_valid_fraction {params.min_valid_fraction} "
            "(lower it to accept the subject)"
        )

    joints = pd.DataFrame({"take": take, "time_ns": data.time_ns, "frame": data.frame, "subject": spec.name})
    joints[JOINT_COLUMNS] = result.q
    joints["ik_rms_m"] = result.rms
    joints["valid"] = valid
    joints[OBSERVED_COLUMNS] = observed
    joints["cluster_rms_m"] = _worst(rigidity, len(joints))
    row = {
        "take": take,
        "subject": spec.name,
        **{k: getattr(cal.body, k) for k in LENGTH_NAMES},
        "mass": cal.body.mass,
        **dict(zip(REST_COLUMNS, map(float, rest))),
        "calibration_rms_m": cal.rms,
        "scaling_rms_m": cal.scaling_rms,
        "markerset": set_name,
        "side": side,
        "calibration_start_ns": int((static_data or data).time_ns[cal.window[0]]),
        "calibration_end_ns": int((static_data or data).time_ns[cal.window[1] - 1]),
        "calibration_kind": cal.window_kind,
        "marker_offsets": json.dumps({n: [round(float(v), 6) for v in o] for n, o in zip(model.names, cal.offsets)}),
        "marker_residuals_m": json.dumps(
            {n: round(float(r), 4) for n, r in zip(model.names, per_point) if np.isfinite(r)}
        ),
        "valid_fraction": valid_fraction,
        "stature_m": float(stature),
        "motion_rms_m": motion_rms,
        "overfit": bool(motion_rms > params.overfit_ratio * cal.rms and motion_rms > 0.01),
        "unobserved_segments": ",".join(unobserved),
        "held_joints": ",".join(np.array(JOINT_NAMES)[held]),
        "cluster_rigidity_m": json.dumps(
            {c: round(float(np.nanmedian(r)), 5) for c, r in rigidity.items() if np.isfinite(r).any()}
        ),
        "calibration_posture": json.dumps({n: round(float(v), 6) for n, v in zip(JOINT_NAMES, cal.q_calibration)}),
    }
    return row, joints


def people(markers: pd.DataFrame, bodies: pd.DataFrame, specs: dict[str, SubjectSpec]) -> list[SubjectSpec]:
    """The subjects to retarget: those the specs name, else every subject a marker set fits."""
    if specs:
        return list(specs.values())
    found = sorted(set(markers["subject"].unique()) | set(bodies["subject"].unique()))
    return [SubjectSpec(s) for s in found if best_markerset(_subject_names(markers, bodies, s))]


def retarget_take(
    markers: pd.DataFrame,
    bodies: pd.DataFrame,
    subject_specs: dict[str, SubjectSpec],
    params: RetargetParams = RetargetParams(),
    progress: Callable[[str], None] | None = None,
    static: pd.DataFrame | None = None,
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The subjects and joints tables of one take (``markers``, ``bodies`` and ``static``, its static trial's
    markers, hold only that take's rows)."""
    takes = set(markers["take"].unique()) | set(bodies["take"].unique())
    if len(takes) != 1:
        raise InputError(f"retarget_take: expected the rows of one take, got {len(takes)} ({', '.join(sorted(takes))})")
    take = takes.pop()
    rows, joints = [], []
    for spec in people(markers, bodies, subject_specs):
        row, j = retarget_subject(markers, bodies, take, spec, params, static)
        rows.append(row)
        joints.append(j)
        if progress:
            progress(spec.name)
    if not rows:
        return pd.DataFrame(columns=SUBJECT_COLUMNS), pd.DataFrame(columns=JOINTS_TABLE_COLUMNS)
    return pd.DataFrame(rows)[SUBJECT_COLUMNS], pd.concat(joints, ignore_index=True)[JOINTS_TABLE_COLUMNS]
