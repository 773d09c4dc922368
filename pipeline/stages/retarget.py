"""Retarget: ``DIR/markers.parquet`` + ``DIR/bodies.parquet`` → ``DIR2/subjects.parquet`` + ``DIR2/joints.parquet``.

Who is who comes from the take manifest: ``--manifest TAKE.yaml``, else the manifests ingest stored in the
markers table's provenance (one for all takes, ``params.manifest``, or each log's own, ``params.manifests``); each person's marker set, stature, mass and measured segment lengths from it (or the
set the names fit best). Per-subject overrides on the command line: ``--side``, ``--markerset``, ``--stature``,
``--calibration`` (seconds). ``DIR/static_markers.parquet`` (written by ingest) holds the static trials that
cluster marker sets calibrate on. Prints one summary line per subject (calibration and motion RMS, valid
fraction, segment lengths, segments without markers) and a warning for each over-fit calibration.
Parameters: the ``retarget`` section of ``--params params.yaml``, with ``--set KEY=VALUE`` overrides.
Each take is retargeted by a task that reads that take's rows alone (no process holds every take's markers).
Each take's subjects and joints are written as the take is done, in take order (the bytes of the whole
tables: no process holds every take's joints); both tables are staged and moved into place together, and a
failed run leaves earlier outputs as they were. With
``partitioned`` (section ``parallel``) each is a dataset by take, and a rerun retargets only the takes whose
markers, bodies, static trials or subject specs changed, keeping the others' files as they are.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Iterable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING

from pipeline.errors import InputError
from pipeline.io.manifest import Manifest, load_manifest, manifest_from_dict
from pipeline.io.params_spec import check_subject_overrides, defaults
from pipeline.parallel import Executor
from pipeline.retarget.settings import CalibrationParams, IKParams, RetargetParams
from pipeline.retarget.takes import plan_takes, retarget_each
from pipeline.stages.params import add_params_arguments, params_from_args

if TYPE_CHECKING:
    import pandas as pd

    from pipeline.retarget.take import SubjectSpec

#: this stage's section of params.yaml: key → the part of RetargetParams it sets ("": RetargetParams itself)
_PARAMS = {
    **dict.fromkeys(
        ("max_gap_s", "min_seen_fraction", "max_rms_m", "min_valid_fraction", "length_tolerance", "overfit_ratio"), ""
    ),
    **dict.fromkeys(("window_s", "length_prior", "lumbar_prior", "move_markers"), "calibration"),
    **dict.fromkeys(("prior_weight", "restart_rms", "restart_factor", "threads"), "ik"),
}
#: the section's defaults, those of the settings dataclasses, and ``workers`` (processes, one take each)
DEFAULTS = defaults("retarget")


def retarget_params(values: dict) -> RetargetParams:
    """RetargetParams from this stage's flat parameter section (``DEFAULTS`` keys)."""
    groups: dict[str, dict] = {"": {}, "calibration": {}, "ik": {}}
    for key, value in values.items():
        if key in _PARAMS:
            groups[_PARAMS[key]][key] = value
    return RetargetParams(
        **groups[""], calibration=CalibrationParams(**groups["calibration"]), ik=IKParams(**groups["ik"])
    )


def _pairs(values: list[str], option: str) -> dict[str, str]:
    out = {}
    for v in values or []:
        subject, sep, value = v.partition("=")
        if not sep or not subject or not value:
            raise InputError(f"{option} {v!r}: expected SUBJECT=VALUE")
        out[subject] = value
    return out


def subject_specs(manifest: Manifest | None, args: argparse.Namespace) -> dict[str, SubjectSpec]:
    """Specs of the persons: the manifest's, with the command line's overrides."""
    from pipeline.retarget.take import SubjectSpec

    specs = {}
    if manifest is not None:
        for s in manifest.subjects:
            if s.role == "person":
                body = {"stature": s.stature_m, "segment_lengths": dict(s.segment_lengths)}
                if s.mass_kg is not None:
                    body["mass"] = s.mass_kg
                specs[s.name] = SubjectSpec(s.name, markerset=s.markerset, segments=dict(s.segments), **body)
    overrides = {
        "side": _pairs(args.side, "--side"),
        "markerset": _pairs(args.markerset, "--markerset"),
        "stature": _pairs(args.stature, "--stature"),
        "calibration_ns": _pairs(args.calibration, "--calibration"),
    }
    check_subject_overrides(overrides, {s.name for s in manifest.subjects if s.role == "person"} if manifest else None)
    for field, per_subject in overrides.items():
        for subject, value in per_subject.items():
            if field == "stature":
                value = float(value)
            elif field == "calibration_ns":
                start, sep, end = value.partition(":")
                if not sep:
                    raise InputError(f"--calibration {subject}={value}: expected START_S:END_S")
                value = (int(float(start) * 1e9), int(float(end) * 1e9))
            specs[subject] = replace(specs.get(subject, SubjectSpec(subject)), **{field: value})
    return specs


def _stored_manifest(markers_path: Path) -> Manifest | None:
    from pipeline.io.store import table_metadata

    raw = (table_metadata(markers_path).get("params") or {}).get("manifest")
    return manifest_from_dict(raw, f"{markers_path} (manifest stored by ingest)") if raw else None


def _stored_take_manifests(markers_path: Path) -> dict[str, Manifest]:
    """Per take, the manifest its log embedded, where ingest stored them (``params.manifests``: take → manifest)."""
    from pipeline.io.store import table_metadata

    raw = (table_metadata(markers_path).get("params") or {}).get("manifests") or {}
    return {
        take: manifest_from_dict(m, f"{markers_path} (manifest of take {take!r} stored by ingest)")
        for take, m in raw.items()
        if m
    }


def summary_lines(subjects: pd.DataFrame) -> list[str]:
    """One line per subject for the user, and a warning line for each over-fit calibration."""
    lines = []
    for row in subjects.itertuples(index=False):
        missing = f"; no markers on {row.unobserved_segments.replace(',', ', ')}" if row.unobserved_segments else ""
        held = f" (held at rest: {row.held_joints.replace(',', ', ')})" if row.held_joints else ""
        lines.append(
            f"  {row.take}/{row.subject} [{row.markerset}, {row.side}, calibration {row.calibration_kind}]: "
            f"calibration RMS {row.calibration_rms_m * 1e3:.1f} mm, motion RMS {row.motion_rms_m * 1e3:.1f} mm, "
            f"{row.valid_fraction:.0%} valid; upper arm {row.upper_arm:.3f} m, forearm {row.forearm:.3f} m, "
            f"hand {row.hand:.3f} m, shoulder width {row.shoulder_width:.3f} m{missing}{held}"
        )
        if row.overfit:
            lines.append(
                f"  WARNING {row.take}/{row.subject}: the calibration fits far better than the motion "
                f"({row.calibration_rms_m * 1e3:.1f} mm against {row.motion_rms_m * 1e3:.1f} mm): an over-fit "
                "calibration window, or markers that move on their segments; check the segment lengths"
            )
    return lines


def write_outputs(
    subjects: pd.DataFrame,
    joints: pd.DataFrame,
    out_dir: Path,
    *,
    params: dict,
    inputs: list[Path],
    partitioned: bool = False,
    digests: dict[str, str] | None = None,
    kept: set[str] | None = None,
) -> list[Path]:
    """Write subjects.parquet and joints.parquet into ``out_dir``, both or neither (``partitioned``: each a
    dataset by take, recording each take's input ``digests``, the published takes ``kept`` left as they are).
    As one file, the joints are a row group per take (of at most 2^20 rows): a reader of one take decodes its
    rows only, and :func:`publish_takes` holds no more than a take's."""
    from pipeline.io.store import publish, publishing

    tables = {"subjects": subjects, "joints": joints}
    if not partitioned or digests is None:
        by = {"subjects": "take", "joints": "take"}
        return publish(
            out_dir, tables, params=params, inputs=inputs, partitioned=partitioned, by=by, group_by={"joints": "take"}
        )
    with publishing(out_dir, params, inputs, partitioned=True) as pub:
        return [out_dir / pub.dataset(n, t, digests=digests, keep=kept or set()).name for n, t in tables.items()]


@dataclass(frozen=True)
class Published:
    """What a streamed publication wrote: the subjects (a row a person), and the joint rows and valid ones."""

    subjects: pd.DataFrame
    joint_rows: int
    valid_rows: int


def publish_takes(
    results: Iterable[tuple[pd.DataFrame, pd.DataFrame]],
    out_dir: Path,
    *,
    params: dict,
    inputs: list[Path],
    partitioned: bool = False,
    digests: dict[str, str] | None = None,
    kept: set[str] | None = None,
) -> Published:
    """As :func:`write_outputs`, from each take's subjects and joints in take order (:func:`pipeline.retarget.takes.retarget_each`),
    each take's rows written as they arrive (the same bytes): the parent holds no more of the joints than the last
    take's, until the next take's arrive. A take that fails leaves the published tables as they were."""
    import pandas as pd

    from pipeline.io.store import publishing
    from pipeline.retarget.take import JOINTS_TABLE_COLUMNS, SUBJECT_COLUMNS

    by, keep = ("take", kept or set()) if partitioned and digests is not None else ("take", None)
    digests = digests if partitioned else None
    subjects, rows, valid = [], 0, 0
    with (
        publishing(out_dir, params, inputs, partitioned=partitioned) as pub,
        pub.parts("subjects", pd.DataFrame(columns=SUBJECT_COLUMNS), by=by, digests=digests, keep=keep) as add_s,
        pub.parts(
            "joints", pd.DataFrame(columns=JOINTS_TABLE_COLUMNS), by=by, digests=digests, keep=keep, group_by="take"
        ) as add_j,
    ):
        for s, j in results:
            add_s(s)
            add_j(j)
            subjects.append(s)
            rows += len(j)
            valid += int(j["valid"].sum()) if len(j) else 0
    frame = pd.concat(subjects, ignore_index=True) if subjects else pd.DataFrame(columns=SUBJECT_COLUMNS)
    return Published(frame, rows, valid)


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("input", type=Path, metavar="DIR", help="folder with markers.parquet (and bodies.parquet)")
    parser.add_argument(
        "-o",
        "--output",
        type=Path,
        required=True,
        metavar="DIR2",
        help="writes DIR2/subjects.parquet and DIR2/joints.parquet",
    )
    parser.add_argument(
        "--manifest",
        type=Path,
        metavar="TAKE.yaml",
        help="take manifest; default: the one ingest stored with the markers table",
    )
    parser.add_argument("--side", action="append", metavar="SUBJECT=right|left|auto", help="the reaching arm")
    parser.add_argument(
        "--markerset", action="append", metavar="SUBJECT=NAME", help="marker set (pipeline/schemas/markersets/)"
    )
    parser.add_argument(
        "--stature",
        action="append",
        metavar="SUBJECT=METRES",
        help="stature: the segment lengths' prior and the scale of their anthropometric bounds",
    )
    parser.add_argument(
        "--calibration",
        action="append",
        metavar="SUBJECT=START_S:END_S",
        help="calibration window in seconds (default: found automatically; cluster marker sets "
        "calibrate on the static trial)",
    )
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    add_params_arguments(parser, DEFAULTS)


def run(args: argparse.Namespace) -> int:
    markers_path = args.input / "markers.parquet"
    if not markers_path.exists():
        raise InputError(f"{args.input}: no markers.parquet (run `mocap-ioc ingest` first)")
    manifest = load_manifest(args.manifest) if args.manifest else _stored_manifest(markers_path)
    specs = subject_specs(manifest, args)
    per_take = (
        {}
        if args.manifest
        else {take: subject_specs(m, args) for take, m in _stored_take_manifests(markers_path).items()}
    )
    section = params_from_args(args, DEFAULTS, "retarget")
    params = retarget_params(section)
    record = {"params": params.as_dict(), "subjects": {k: repr(v) for k, v in specs.items()}}

    def current(digests: dict[str, str]) -> set[str]:  # the takes both of whose published partitions stay
        from pipeline.io.store import current_partitions

        joints_kept = current_partitions(args.output / "joints.parquet", "joints", record, digests)
        return joints_kept & current_partitions(args.output / "subjects.parquet", "subjects", record, digests)

    plan = plan_takes(args.input, specs, per_take, current if section["partitioned"] else None)
    inputs = [
        p
        for p in (markers_path, args.input / "bodies.parquet", args.input / "static_markers.parquet", args.manifest)
        if p and Path(p).exists()
    ]
    done = publish_takes(
        retarget_each(plan, params, progress=not args.quiet, workers=Executor.from_params(section)),
        args.output,
        params=record,
        inputs=inputs,
        partitioned=section["partitioned"],
        digests=plan.digests if section["partitioned"] else None,
        kept=plan.kept,
    )
    if plan.kept:
        print(f"  {len(plan.kept)} takes kept as they were: their inputs did not change", file=sys.stderr)
    for line in summary_lines(done.subjects):
        print(line, file=sys.stderr)
    print(
        f"mocap-ioc retarget: {len(done.subjects)} subjects, {done.joint_rows} joint rows "
        f"({done.valid_rows / done.joint_rows if done.joint_rows else 0:.1%} valid) → {args.output}",
        file=sys.stderr,
    )
    return 0
