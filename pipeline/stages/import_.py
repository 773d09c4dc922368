"""Import: a lab file (C3D, TRC, Vicon Nexus CSV, or a folder of OptiTrack pose CSVs or of Nexus CSVs) → MCAP,
so that every recording goes through the same ingest.

Nexus CSV trials. A take's static (calibration) trial is the ``--static`` file, or else the ``*_static.csv``
beside the trial whose people are the trial's (the one named like the trial's start when several are); it
is imported too, to ``static/<its stem>.mcap`` beside the take's log, and the take manifest names it
(``static:``, relative to the log). A folder of Nexus CSVs imports every trial (not the static ones, nor the
lab's ``*angles.csv`` and other CSVs that are not Nexus exports, which are listed as left out) into the
folder ``--output``, one ``<stem>.mcap`` each. ``--participants TABLE.csv`` adds each person's stature, mass
and measured segment lengths to the manifest (:mod:`pipeline.io.participants`).

The MCAP carries the take manifest (``pipeline/schemas/manifest.md``) as metadata: one subject per marker-label
prefix or pose-file subject, with its role, the marker set it matches, and how ingest recognises its data
(``match``: the marker prefix, and the rigid-body names, frame prefix or topics of the pose family
written); units are always metres (the readers convert), and the up axis is the one given or detected.
The manifest is validated as ingest will read it before anything is written.

Role guess: a subject is an ``object`` when its name says so (``boite``, ``baton``, ``box``, …), when it is a
single rigid body named like its subject (the KTH ``baton_pose_saved.csv``), or when it has at least three
markers whose pairwise distances stay within ``RIGID_TOLERANCE_M`` over the take (a rigid object; the Vicon
box's 8 markers vary by 0.4 mm, a person's by tens of centimetres); otherwise a ``person``. A person's
marker set is the one in ``pipeline/schemas/markersets/`` whose names are nearly all (``MARKERSET_COVERAGE``) present.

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
from dataclasses import dataclass, replace
from functools import cache
from pathlib import Path

import numpy as np

from pipeline.errors import InputError
from pipeline.io.c3d import read_c3d
from pipeline.io.lab_recording import MarkerStream, Recording
from pipeline.io.manifest import UP_AXES, manifest_from_dict
from pipeline.io.message_schemas import MARKERS_SCHEMA, POSES_SCHEMA
from pipeline.io.nexus_csv import is_nexus_csv, read_nexus_csv
from pipeline.io.trc import read_trc

RIGID_TOLERANCE_M = 0.005
MARKERSET_COVERAGE = 0.9
UNPREFIXED_SUBJECT = "subject"
OBJECT_NAMES = re.compile(r"^(boite|box|baton|cup|mug|bottle|table|tray|cube|ball|tool|object|obj)\d*$", re.IGNORECASE)
UPPER_LANDMARKS = re.compile(r"^(head|neck|c7|t1|ster[lr]?|strn|clav\w*|[lr][fb]hd|ij|centijc7)$", re.IGNORECASE)
LOWER_LANDMARKS = re.compile(
    r"^(hip|pelvis|ab|[lr]?asis?[lr]?|[lr]?psis?[lr]?|sacr|t8|t10|xiph|centpxt8)$", re.IGNORECASE
)
AXES = "xyz"


STATIC_SUFFIX = "_static"
STATIC_FOLDER = "static"


def _file_start(path: Path) -> str:
    try:
        with open(path, encoding="utf-8-sig", errors="replace") as f:
            return f.read(200)
    except OSError as exc:
        raise InputError(f"{path}: cannot read ({exc.strerror})") from exc


def nexus_csvs(folder: Path) -> tuple[list[Path], list[Path]]:
    """The Nexus CSV exports of a folder, and its other CSV files."""
    nexus, other = [], []
    for file in sorted(folder.glob("*.csv")):
        (nexus if is_nexus_csv(_file_start(file)) else other).append(file)
    return nexus, other


def read_recording(path: str | Path, units: str | None = None, rate_hz: float = 120.0) -> Recording:
    """Read a lab file by its kind: ``.c3d``, ``.trc``, a Nexus ``.csv``, or a folder of ``*_pose_saved.csv``."""
    from pipeline.io.optitrack_csv import read_optitrack_folder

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
    if suffix == ".csv":
        if not is_nexus_csv(_file_start(path)):
            raise InputError(
                f"{path}: line 1: not a Vicon Nexus CSV export (it starts with "
                f"{_file_start(path).splitlines()[0][:40] if _file_start(path) else ''!r}, "
                "not a section title such as 'Trajectories')"
            )
        return read_nexus_csv(path, units=units)
    raise InputError(
        f"{path}: unknown kind of file (expected .c3d, .trc, a Nexus .csv, or a folder of "
        "OptiTrack pose CSVs or Nexus CSVs)"
    )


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


@cache
def _markerset_names(set_name: str) -> tuple[str, ...]:
    from pipeline.human.markersets import load_markerset

    # parsing the YAML is most of a small file's import time; a folder of trials asks for every set per trial
    markerset = load_markerset(set_name)
    return tuple(spec.name for spec in (*markerset.markers, *markerset.bodies))


def guess_markerset(names: set[str]) -> str | None:
    """The marker set in ``pipeline/schemas/markersets/`` whose markers and bodies are (nearly) all in ``names``;
    the largest such set when several are."""
    from pipeline.human.markersets import available_markersets

    best, best_size = None, 0
    for set_name in available_markersets():
        wanted = _markerset_names(set_name)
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


def take_manifest(
    recording: Recording,
    take: str,
    up_axis: str,
    roles: dict[str, str],
    poses_as: str,
    static: str | None = None,
    participants: dict[str, dict] | None = None,
) -> dict:
    """The take manifest (``pipeline/schemas/manifest.md``) of ``recording`` as written to MCAP by this import;
    ``static`` is the static trial's path relative to the log, ``participants`` the persons' body fields."""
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
        if roles[name] == "person" and participants and name in participants:
            entry |= participants[name]
        entry["match"] = match
        subjects.append(entry)
    manifest = {"take": take, "units": "m", "up_axis": up_axis, "subjects": subjects}
    if static is not None:
        manifest["static"] = static
    return manifest


@dataclass
class ImportResult:
    """What one import wrote, for the summary."""

    recording: Recording
    manifest: dict
    output: Path
    static: ImportResult | None = None

    def moved(self, staging: Path, out_dir: Path) -> ImportResult:
        """This result with its outputs where publishing moved them from ``staging``."""
        static = self.static.moved(staging, out_dir) if self.static is not None else None
        return replace(self, output=out_dir / self.output.relative_to(staging), static=static)


def _prepare(recording: Recording, up_axis: str | None, subject: str) -> tuple[dict[str, str], str]:
    """Name unprefixed markers, guess the roles and the up axis (warnings into the recording)."""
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
    return roles, up_axis


def _people(recording: Recording, roles: dict[str, str]) -> set[str]:
    return {s.subject for s in recording.markers if roles.get(s.subject) == "person"}


def find_static(trial: Path, people: set[str]) -> Path | None:
    """The ``*_static.csv`` beside ``trial`` recorded of the trial's ``people``: among those beside it, the
    one whose stem starts the trial's name (``ADL001_static`` for ``ADL001FL1``), else the only one there."""
    candidates = sorted(p for p in trial.parent.glob(f"*{STATIC_SUFFIX}.csv") if p != trial)
    if not candidates:
        return None
    named = [p for p in candidates if trial.stem.startswith(p.stem[: -len(STATIC_SUFFIX)])]
    if len(named) == 1:
        return named[0]
    named = [p for p in candidates if p.stem[: -len(STATIC_SUFFIX)] in people]
    if len(named) == 1:
        return named[0]
    return candidates[0] if len(candidates) == 1 else None


def _participants_of(
    recording: Recording, roles: dict[str, str], participants: dict[str, dict] | None, source: str | None
) -> None:
    if participants is None:
        return
    missing = sorted(_people(recording, roles) - set(participants))
    if missing:
        recording.warnings.append(f"{source}: no row for person(s) {', '.join(missing)}: no measured body parameters")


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
    static: str | Path | None = None,
    find_static_beside: bool = True,
    participants: dict[str, dict] | None = None,
    participants_source: str | None = None,
    statics_done: dict[Path, ImportResult] | None = None,
) -> ImportResult:
    """Read ``path``, guess roles and the up axis, and write ``output`` (MCAP with the manifest as metadata).

    A Nexus CSV trial's static trial (``static``, or found beside it) is imported to
    ``<output folder>/static/<stem>.mcap`` and named in the manifest; ``statics_done`` (static path → its
    import) spares importing one static trial again for every trial of a folder.
    """
    from pipeline.io.mcap_writer import write_recording

    path, output = Path(path), Path(output)
    recording = read_recording(path, units=units, rate_hz=rate_hz)
    roles, up_axis = _prepare(recording, up_axis, subject)
    if not output.parent.is_dir():
        raise InputError(f"{output}: the folder {output.parent} does not exist")
    static_path = Path(static) if static is not None else None
    if (
        static_path is None
        and find_static_beside
        and recording.metadata.get("format") == "nexus_csv"
        and not path.stem.endswith(STATIC_SUFFIX)
    ):
        static_path = find_static(path, _people(recording, roles))
    static_result = None
    if static_path is not None:
        static_out = output.parent / STATIC_FOLDER / f"{static_path.stem}.mcap"
        static_result = (statics_done or {}).get(static_path)
        if static_result is None or static_result.output != static_out:
            static_out.parent.mkdir(exist_ok=True)
            static_result = import_file(
                static_path,
                static_out,
                units=units,
                up_axis=up_axis,
                markers_as=markers_as,
                poses_as=poses_as,
                rate_hz=rate_hz,
                subject=subject,
                find_static_beside=False,
                participants=participants,
                participants_source=participants_source,
            )
            if statics_done is not None:
                statics_done[static_path] = static_result
        static_people, trial_people = _people(static_result.recording, roles), _people(recording, roles)
        if static_people != trial_people:
            recording.warnings.append(
                f"static trial {static_path} is of {sorted(static_people)}, the trial of {sorted(trial_people)}"
            )
    _participants_of(recording, roles, participants, participants_source)
    manifest = take_manifest(
        recording,
        take or path.stem,
        up_axis,
        roles,
        poses_as,
        static=f"{STATIC_FOLDER}/{static_path.stem}.mcap" if static_path else None,
        participants=participants,
    )
    manifest_from_dict(manifest, f"{path}: manifest")  # what ingest will read back
    if recording.warnings:  # kept in the log's recording metadata, so a truncated source stays visible later
        recording.metadata["import_warnings"] = "\n".join(recording.warnings)
    write_recording(recording, output, markers_as=markers_as, poses_as=poses_as, manifest=manifest)
    return ImportResult(recording, manifest, output, static_result)


def import_nexus_folder(folder: Path, output: Path, **options) -> tuple[list[ImportResult], list[Path]]:
    """Every Nexus CSV trial of ``folder`` into ``output/<stem>.mcap`` (see the module docstring); returns
    the results and the CSV files left out (not Nexus exports)."""
    trials, other = nexus_csvs(folder)
    trials = [t for t in trials if not t.stem.endswith(STATIC_SUFFIX)]
    if not trials:
        raise InputError(f"{folder}: no Vicon Nexus CSV trials in this folder")
    if output.exists() and not output.is_dir():
        raise InputError(f"{output}: not a folder (a folder of Nexus CSVs imports into a folder)")
    output.mkdir(parents=True, exist_ok=True)
    statics: dict[Path, ImportResult] = {}
    return [import_file(t, output / f"{t.stem}.mcap", statics_done=statics, **options) for t in trials], other


def summary(result: ImportResult) -> str:
    """Subjects with their markers or bodies, frames, rate, warnings."""
    rec, manifest = result.recording, result.manifest
    lines = [
        f"{rec.source} -> {result.output}",
        (
            f"take {manifest['take']}: {rec.metadata.get('rate_hz', '?')} Hz, units m "
            f"(file: {rec.metadata.get('file_units', '?')}), up {manifest['up_axis']} "
            f"(detected: {rec.metadata['up_axis_detected']})"
        ),
    ]
    roles = {
        s["name"]: ", ".join([s["role"], *([s["markerset"]] if "markerset" in s else [])]) for s in manifest["subjects"]
    }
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
    if result.static is not None:
        static = result.static.recording
        frames = max((len(m.time_ns) for m in static.markers), default=0)
        lines.append(f"  static trial: {static.source} -> {result.static.output} ({frames} frames)")
        lines += [f"  warning: {w}" for w in static.warnings]
    if "segment_lengths" in str(manifest):
        for s in manifest["subjects"]:
            body = {k: s[k] for k in ("stature_m", "mass_kg", "segment_lengths") if k in s}
            if body:
                lines.append(f"  {s['name']} measured: {body}")
    lines += [f"  warning: {w}" for w in rec.warnings]
    return "\n".join(lines)


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "file",
        type=Path,
        help="a .c3d, .trc or Vicon Nexus .csv file, or a folder of OptiTrack *_pose_saved.csv or of Nexus CSV trials",
    )
    parser.add_argument(
        "-o",
        "--output",
        type=Path,
        required=True,
        help="the MCAP log to write (a folder, for a folder of Nexus CSV trials)",
    )
    parser.add_argument("--units", choices=["m", "cm", "mm"], help="the file's length units, if it has them wrong")
    parser.add_argument("--up", choices=["z", "y"], help="the recording's vertical axis (default: detected)")
    parser.add_argument("--markers-as", choices=sorted(MARKERS_SCHEMA), default="mocap4r2", help="marker messages")
    parser.add_argument(
        "--poses-as", choices=sorted(POSES_SCHEMA), default="mocap4r2_rigidbodies", help="rigid-body pose messages"
    )
    parser.add_argument("--rate", type=float, default=120.0, help="frame rate of CSV folders, which have no time")
    parser.add_argument("--take", help="take name in the manifest (default: the file's stem)")
    parser.add_argument("--subject", default=UNPREFIXED_SUBJECT, help="name for markers without a subject prefix")
    parser.add_argument(
        "--static",
        type=Path,
        metavar="FILE",
        help="the take's static (calibration) trial (default for a Nexus CSV: the *_static.csv "
        "beside it of the same person)",
    )
    parser.add_argument("--no-static", action="store_true", help="do not look for a static trial beside the file")
    parser.add_argument(
        "--participants",
        type=Path,
        metavar="TABLE.csv",
        help="the lab's participants table: stature, mass, measured segment lengths per person",
    )
    parser.add_argument(
        "--participants-map",
        default="",
        metavar="TARGET=COLUMN,...",
        help="columns of the participants table not recognised by name, e.g. stature_m=height_m,"
        "upper_arm=right_upper_arm_mm (targets: id, stature_m, mass_kg, <segment>[_left])",
    )


def run(args: argparse.Namespace) -> int:
    from pipeline.io.participants import parse_mapping, read_participants
    from pipeline.io.store import publishing_files

    participants = None
    if args.participants is not None:
        mapping = parse_mapping(args.participants_map, "--participants-map")
        participants, notes = read_participants(args.participants, mapping)
        for note in notes:
            print(f"mocap-ioc import: note: {note}")
    elif args.participants_map:
        raise InputError("--participants-map: needs --participants TABLE.csv")
    options = {
        "units": args.units,
        "up_axis": args.up,
        "markers_as": args.markers_as,
        "poses_as": args.poses_as,
        "rate_hz": args.rate,
        "subject": args.subject,
        "static": args.static,
        "find_static_beside": not args.no_static,
        "participants": participants,
        "participants_source": str(args.participants),
    }
    folder = args.file.is_dir() and bool(nexus_csvs(args.file)[0])
    if folder and args.take:
        raise InputError("--take: a folder of trials names each take by its file")
    if folder and args.output.exists() and not args.output.is_dir():
        raise InputError(f"{args.output}: not a folder (a folder of Nexus CSVs imports into a folder)")
    if not folder and not args.output.parent.is_dir():
        raise InputError(f"{args.output}: the folder {args.output.parent} does not exist")
    # every log (and static trial) of the run is staged and moved into place together: a trial that fails
    # leaves the earlier output as it was
    out_dir = args.output if folder else args.output.parent
    with publishing_files(out_dir) as staging:
        if folder:
            results, other = import_nexus_folder(args.file, staging, **options)
        else:
            results, other = [import_file(args.file, staging / args.output.name, take=args.take, **options)], []
    for result in results:
        print(summary(result.moved(staging, out_dir)))
    if folder:
        if other:
            print(
                f"left out {len(other)} CSV files that are not Nexus exports: "
                + ", ".join(p.name for p in other[:6])
                + (" …" if len(other) > 6 else "")
            )
        print(f"{len(results)} takes -> {args.output}")
    return 0
