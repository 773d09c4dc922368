"""Import: a lab file (C3D, TRC, Vicon Nexus CSV, or a folder of OptiTrack pose CSVs or of Nexus CSVs) → MCAP
with its take manifest (:mod:`pipeline.io.lab_import`), published all or nothing: a folder's logs and static
trials (or a file's log and its static trial) are staged and moved into place together."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from pipeline.errors import InputError
from pipeline.io.lab_import import ImportResult
from pipeline.io.message_schemas import MARKERS_SCHEMA, POSES_SCHEMA
from pipeline.io.subject_roles import UNPREFIXED_SUBJECT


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
    from pipeline.io.lab_file import is_trial_folder
    from pipeline.io.lab_import import import_lab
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
    folder = is_trial_folder(args.file)
    if folder and args.output.exists() and not args.output.is_dir():
        raise InputError(f"{args.output}: not a folder (a folder of Nexus CSVs imports into a folder)")
    if not folder and not args.output.parent.is_dir():
        raise InputError(f"{args.output}: the folder {args.output.parent} does not exist")
    out_dir = args.output if folder else args.output.parent
    with publishing_files(out_dir, own=folder) as staging:
        results, other = import_lab(
            args.file, staging / args.output.name if not folder else staging, take=args.take, **options
        )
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
