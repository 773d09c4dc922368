"""Import: a lab file (C3D, TRC, or a folder of OptiTrack pose CSVs) → MCAP, so that every recording goes
through the same ingest.

The MCAP carries the take manifest (``schemas/manifest.md``) as metadata: one subject per marker-label
prefix or pose-file subject, with its role, the marker set it matches, and how ingest recognises its data
(``match``: the marker prefix, and the rigid-body names, frame prefix or topics of the pose family
written); units are always metres (the readers convert), and the up axis is the one given or detected.
The manifest is validated as ingest will read it before anything is written.

Role guess: a subject is an ``object`` when its name says so (``boite``, ``baton``, ``box``, …), when it is a
single rigid body named like its subject (the KTH ``baton_pose_saved.csv``), or when it has at least three
markers whose pairwise distances stay within ``RIGID_TOLERANCE_M`` over the take (a rigid object; the Vicon
box's 8 markers vary by 0.4 mm, a person's by tens of centimetres); otherwise a ``person``. A person's
marker set is the one in ``schemas/markersets/`` whose names are nearly all (``MARKERSET_COVERAGE``) present.

Up axis, when not given: the mean of the people's upper-trunk and head landmarks (head, neck, C7, T1,
sternum, clavicle, ij, …) minus the mean of their pelvis and lower-trunk ones (hip, ASIS, PSIS, T10, xiphoid,
…); the world axis this vector points along (its component there positive and at least twice the others)
is up. A standing or seated person's trunk is vertical well within that margin; a lying one is not, and
then ``z`` is assumed, with a warning. On the real files this gives z for both C3Ds, the truncated TRC and
the KTH skeletons, and y for the FLX01 TRC (OpenSim's y-up thorax frame).
"""

from __future__ import annotations

import argparse
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pipeline.errors import InputError
from pipeline.human.markersets import available_markersets, load_markerset
from pipeline.io.c3d import read_c3d
from pipeline.io.manifest import UP_AXES, manifest_from_dict
from pipeline.io.mcap_writer import MARKERS_SCHEMA, POSES_SCHEMA, write_recording
from pipeline.io.optitrack_csv import read_optitrack_folder
from pipeline.io.recording import MarkerStream, Recording
from pipeline.io.trc import read_trc

RIGID_TOLERANCE_M = 0.005
MARKERSET_COVERAGE = 0.9
UNPREFIXED_SUBJECT = "subject"
OBJECT_NAMES = re.compile(r"^(boite|box|baton|cup|mug|bottle|table|tray|cube|ball|tool|object|obj)\d*$", re.I)
UPPER_LANDMARKS = re.compile(r"^(head|neck|c7|t1|ster[lr]?|strn|clav\w*|[lr][fb]hd|ij|centijc7)$", re.I)
LOWER_LANDMARKS = re.compile(r"^(hip|pelvis|ab|[lr]?asis?[lr]?|[lr]?psis?[lr]?|sacr|t8|t10|xiph|centpxt8)$", re.I)
AXES = "xyz"


def read_recording(path: str | Path, units: str | None = None, rate_hz: float = 120.0) -> Recording:
    """Read a lab file by its kind: ``.c3d``, ``.trc``, or a folder of ``*_pose_saved.csv``."""
    path = Path(path)
    if path.is_dir():
        return read_optitrack_folder(path, rate_hz=rate_hz, units=units or "m")
    if not path.exists():
        raise InputError(f"{path}: no such file or folder")
    suffix = path.suffix.lower()
    if suffix == ".c3d":
        return read_c3d(path, units=units)
    if suffix == ".trc":
        return read_trc(path, units=units)
    raise InputError(f"{path}: unknown kind of file (expected .c3d, .trc or a folder of OptiTrack pose CSVs)")


def name_unprefixed(recording: Recording, subject: str = UNPREFIXED_SUBJECT) -> None:
    """Give markers without a subject prefix a subject: ``<object>_<name>`` (``boite_gauche_ext``, as a TRC
    export flattens ``boite:gauche_ext``) goes to that object, the rest to ``subject``."""
    streams = []
    for stream in recording.markers:
        if stream.subject != "":
            streams.append(stream)
            continue
        groups: dict[str, list[tuple[int, str]]] = {}
        for i, name in enumerate(stream.names):
            head, sep, rest = name.partition("_")
            owner = head if sep and rest and OBJECT_NAMES.match(head) else subject
            groups.setdefault(owner, []).append((i, rest if owner != subject else name))
        for owner, members in groups.items():
            columns = [i for i, _ in members]
            streams.append(MarkerStream(owner, [n for _, n in members], stream.time_ns, stream.xyz[:, columns]))
    recording.markers = streams


def is_rigid(stream: MarkerStream, tolerance_m: float = RIGID_TOLERANCE_M) -> bool:
    """At least three markers whose pairwise distances vary by less than ``tolerance_m`` (std over frames)."""
    if len(stream.names) < 3:
        return False
    xyz = stream.xyz[:: max(1, len(stream.xyz) // 500)]  # a few hundred frames tell rigid from not
    distances = np.linalg.norm(xyz[:, :, None] - xyz[:, None], axis=-1)  # (F, M, M)
    seen = ~np.isnan(distances)
    if seen.sum(axis=0).min() < 2:
        return False
    return bool(np.nanmax(np.nanstd(distances, axis=0)) < tolerance_m)


def subject_roles(recording: Recording) -> dict[str, str]:
    """``person`` or ``object`` per subject (see the module docstring)."""
    roles: dict[str, str] = {}
    for stream in recording.markers:
        rigid = OBJECT_NAMES.match(stream.subject) or is_rigid(stream)
        roles[stream.subject] = "object" if rigid else "person"
    bodies: dict[str, list[str]] = {}
    for pose in recording.poses:
        bodies.setdefault(pose.subject, []).append(pose.body)
    for subject, names in bodies.items():
        own_body = names == [subject]
        roles[subject] = "object" if OBJECT_NAMES.match(subject) or own_body else "person"
    return roles


def _landmark_points(recording: Recording, people: set[str], pattern: re.Pattern) -> list[np.ndarray]:
    points = [
        stream.xyz[:, i]
        for stream in recording.markers
        if stream.subject in people
        for i, name in enumerate(stream.names)
        if pattern.match(name)
    ]
    points += [pose.position for pose in recording.poses if pose.subject in people and pattern.match(pose.body)]
    return points


def detect_up_axis(recording: Recording, roles: dict[str, str]) -> str | None:
    """``"x"``, ``"y"`` or ``"z"`` from the people's trunks, or None when it cannot tell."""
    people = {s for s, r in roles.items() if r == "person"}
    upper = _landmark_points(recording, people, UPPER_LANDMARKS)
    lower = _landmark_points(recording, people, LOWER_LANDMARKS)
    if not upper or not lower:
        return None
    trunk = np.nanmean(np.concatenate(upper), axis=0) - np.nanmean(np.concatenate(lower), axis=0)
    if np.isnan(trunk).any():
        return None
    axis = int(np.argmax(np.abs(trunk)))
    others = np.delete(np.abs(trunk), axis)
    if trunk[axis] <= 0 or np.abs(trunk[axis]) < 2 * others.max():
        return None
    return AXES[axis]


def guess_markerset(names: set[str]) -> str | None:
    """The marker set in ``schemas/markersets/`` whose markers and bodies are (nearly) all in ``names``;
    the largest such set when several are."""
    best, best_size = None, 0
    for set_name in available_markersets():
        markerset = load_markerset(set_name)
        wanted = [spec.name for spec in (*markerset.markers, *markerset.bodies)]
        found = sum(name in names for name in wanted)
        if found >= MARKERSET_COVERAGE * len(wanted) and len(wanted) > best_size:
            best, best_size = set_name, len(wanted)
    return best


def _pose_match(subject: str, bodies: list[str], poses_as: str) -> dict:
    """How ingest finds ``subject``'s bodies in the pose family ``poses_as`` (the writer's naming)."""
    if poses_as in ("mocap4r2_rigidbodies", "mocap_msgs_rigidbodies"):
        return {"rigid_bodies": [subject]} if bodies == [subject] else {"rigid_body_prefix": f"{subject}:"}
    if poses_as in ("tf", "transform_stamped"):
        return {"frame_prefix": f"vicon/{subject}/"}
    if poses_as == "foxglove_frame_transform":
        return {"frame_prefix": f"{subject}/"}
    suffix = {"pose_stamped": "pose", "foxglove_poses_in_frame": "poses"}[poses_as]
    return {"topics": {f"/{subject}/{body}/{suffix}": body for body in bodies}}


def take_manifest(recording: Recording, take: str, up_axis: str, roles: dict[str, str], poses_as: str) -> dict:
    """The take manifest (``schemas/manifest.md``) of ``recording`` as written to MCAP by this import."""
    markers: dict[str, list[str]] = {}
    for stream in recording.markers:
        markers.setdefault(stream.subject, []).extend(stream.names)
    bodies: dict[str, list[str]] = {}
    for pose in recording.poses:
        bodies.setdefault(pose.subject, []).append(pose.body)
    subjects = []
    for name in dict.fromkeys([*markers, *bodies]):
        entry: dict = {"name": name, "role": roles[name]}
        if roles[name] == "person" and (markerset := guess_markerset({*markers.get(name, []), *bodies.get(name, [])})):
            entry["markerset"] = markerset
        match = {"marker_prefix": f"{name}:"} if name in markers else {}
        if name in bodies:
            match |= _pose_match(name, bodies[name], poses_as)
        entry["match"] = match
        subjects.append(entry)
    return {"take": take, "units": "m", "up_axis": up_axis, "subjects": subjects}


@dataclass
class ImportResult:
    """What one import wrote, for the summary."""

    recording: Recording
    manifest: dict
    output: Path


def import_file(
    path: str | Path,
    output: str | Path,
    *,
    units: str | None = None,
    up_axis: str | None = None,
    markers_as: str = "mocap4r2",
    poses_as: str = "mocap4r2_rigidbodies",
    rate_hz: float = 120.0,
    take: str | None = None,
    subject: str = UNPREFIXED_SUBJECT,
) -> ImportResult:
    """Read ``path``, guess roles and the up axis, and write ``output`` (MCAP with the manifest as metadata)."""
    path, output = Path(path), Path(output)
    recording = read_recording(path, units=units, rate_hz=rate_hz)
    name_unprefixed(recording, subject)
    roles = subject_roles(recording)
    detected = detect_up_axis(recording, roles)
    if up_axis is None:
        if detected not in UP_AXES:
            found = f"the trunks point along {detected}, which ingest cannot turn" if detected else "not detected"
            recording.warnings.append(f"up axis {found}; assumed z (pass --up)")
        up_axis = detected if detected in UP_AXES else "z"
    elif detected is not None and detected != up_axis:
        recording.warnings.append(f"up axis given as {up_axis}, but the people's trunks point along {detected}")
    recording.metadata["up_axis"] = up_axis
    recording.metadata["up_axis_detected"] = detected or "none"
    manifest = take_manifest(recording, take or path.stem, up_axis, roles, poses_as)
    manifest_from_dict(manifest, f"{path}: manifest")  # what ingest will read back
    if recording.warnings:  # kept in the log's recording metadata, so a truncated source stays visible later
        recording.metadata["import_warnings"] = "\n".join(recording.warnings)
    if not output.parent.is_dir():
        raise InputError(f"{output}: the folder {output.parent} does not exist")
    write_recording(recording, output, markers_as=markers_as, poses_as=poses_as, manifest=manifest)
    return ImportResult(recording, manifest, output)


def summary(result: ImportResult) -> str:
    """Subjects with their markers or bodies, frames, rate, warnings."""
    rec, manifest = result.recording, result.manifest
    lines = [
        f"{rec.source} -> {result.output}",
        f"take {manifest['take']}: {rec.metadata.get('rate_hz', '?')} Hz, units m "
        f"(file: {rec.metadata.get('file_units', '?')}), up {manifest['up_axis']} "
        f"(detected: {rec.metadata['up_axis_detected']})",
    ]
    roles = {s["name"]: ", ".join([s["role"], *([s["markerset"]] if "markerset" in s else [])])
             for s in manifest["subjects"]}
    for stream in rec.markers:
        occluded = float(np.isnan(stream.xyz[..., 0]).mean()) if stream.xyz.size else 0.0
        lines.append(
            f"  {stream.subject} ({roles[stream.subject]}): {len(stream.names)} markers, "
            f"{len(stream.time_ns)} frames, {occluded:.1%} occluded"
        )
    bodies: dict[str, list[int]] = {}
    for pose in rec.poses:
        bodies.setdefault(pose.subject, []).append(len(pose.time_ns))
    for subject_name, frames in bodies.items():
        lines.append(f"  {subject_name} ({roles[subject_name]}): {len(frames)} bodies, {max(frames)} frames")
    lines += [f"  warning: {w}" for w in rec.warnings]
    return "\n".join(lines)


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", type=Path, help="a .c3d or .trc file, or a folder of OptiTrack *_pose_saved.csv")
    parser.add_argument("-o", "--output", type=Path, required=True, help="the MCAP log to write")
    parser.add_argument("--units", choices=["m", "cm", "mm"], help="the file's length units, if it has them wrong")
    parser.add_argument("--up", choices=["z", "y"], help="the recording's vertical axis (default: detected)")
    parser.add_argument("--markers-as", choices=sorted(MARKERS_SCHEMA), default="mocap4r2", help="marker messages")
    parser.add_argument("--poses-as", choices=sorted(POSES_SCHEMA), default="mocap4r2_rigidbodies",
                        help="rigid-body pose messages")
    parser.add_argument("--rate", type=float, default=120.0, help="frame rate of CSV folders, which have no time")
    parser.add_argument("--take", help="take name in the manifest (default: the file's stem)")
    parser.add_argument("--subject", default=UNPREFIXED_SUBJECT, help="name for markers without a subject prefix")


def run(args: argparse.Namespace) -> int:
    result = import_file(
        args.file, args.output, units=args.units, up_axis=args.up, markers_as=args.markers_as,
        poses_as=args.poses_as, rate_hz=args.rate, take=args.take, subject=args.subject,
    )
    print(summary(result))
    return 0
