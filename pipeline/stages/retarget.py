"""Retarget: ``DIR/markers.parquet`` + ``DIR/bodies.parquet`` → ``DIR2/subjects.parquet`` + ``DIR2/joints.parquet``.

Who is who comes from the take manifest: ``--manifest TAKE.yaml``, else the manifest ingest stored in the
markers table's provenance; each person's marker set from it (or the set the names fit best). Per-subject
overrides on the command line: ``--side``, ``--markerset``, ``--stature``, ``--calibration`` (seconds).
Parameters: the ``retarget`` section of ``--params params.yaml``, with ``--set KEY=VALUE`` overrides.
Both tables are staged and moved into place together; a failed run leaves earlier outputs as they were.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

from pipeline.errors import InputError
from pipeline.io.manifest import Manifest, load_manifest, manifest_from_dict
from pipeline.retarget.settings import CalibrationParams, IKParams, RetargetParams
from pipeline.stages.params import add_params_arguments, params_from_args

if TYPE_CHECKING:
    import pandas as pd

    from pipeline.retarget.take import SubjectSpec

CONTRACT_VERSION = "1"

#: this stage's section of params.yaml: key → (the part of RetargetParams it sets, its default).
_PARAMS = {
    "max_gap_s": ("", RetargetParams.max_gap_s),
    "min_seen_fraction": ("", RetargetParams.min_seen_fraction),
    "max_rms_m": ("", RetargetParams.max_rms_m),
    "window_s": ("calibration", CalibrationParams.window_s),
    "length_prior": ("calibration", CalibrationParams.length_prior),
    "lumbar_prior": ("calibration", CalibrationParams.lumbar_prior),
    "move_markers": ("calibration", CalibrationParams.move_markers),
    "prior_weight": ("ik", IKParams.prior_weight),
    "restart_rms": ("ik", IKParams.restart_rms),
    "threads": ("ik", IKParams.threads),
}
#: worker processes, one take each (per-take work is independent; IK threads run inside each)
DEFAULTS = {**{k: v for k, (_, v) in _PARAMS.items()}, "workers": 1}


def retarget_params(values: dict) -> RetargetParams:
    """RetargetParams from this stage's flat parameter section (``DEFAULTS`` keys)."""
    groups: dict[str, dict] = {"": {}, "calibration": {}, "ik": {}}
    for key, value in values.items():
        if key in _PARAMS:
            groups[_PARAMS[key][0]][key] = value
    return RetargetParams(**groups[""], calibration=CalibrationParams(**groups["calibration"]),
                          ik=IKParams(**groups["ik"]))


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
                specs[s.name] = SubjectSpec(s.name, markerset=s.markerset, segments=dict(s.segments))
    overrides = {
        "side": _pairs(args.side, "--side"), "markerset": _pairs(args.markerset, "--markerset"),
        "stature": _pairs(args.stature, "--stature"), "calibration_ns": _pairs(args.calibration, "--calibration"),
    }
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


def _retarget_one(task):
    from pipeline.retarget.take import retarget_take

    markers, bodies, specs, params = task
    return retarget_take(markers, bodies, specs, params)


def retarget_dir(in_dir: Path, specs: dict[str, SubjectSpec], params: RetargetParams,
                 progress: bool = True, workers: int = 1) -> tuple[pd.DataFrame, pd.DataFrame]:
    from concurrent.futures import ProcessPoolExecutor

    import pandas as pd
    from tqdm import tqdm

    from pipeline.io.store import read_table
    from pipeline.retarget.take import JOINTS_TABLE_COLUMNS, SUBJECT_COLUMNS, retarget_take

    markers = read_table(in_dir / "markers.parquet", contract="markers").to_pandas()
    bodies_path = in_dir / "bodies.parquet"
    bodies = read_table(bodies_path, contract="bodies").to_pandas() if bodies_path.exists() else pd.DataFrame(
        columns=["take", "time_ns", "subject", "body", "x", "y", "z", "qx", "qy", "qz", "qw"])
    takes = sorted(set(markers["take"]) | set(bodies["take"]))
    subjects, joints = [], []
    bar = tqdm(total=len(takes), desc="retarget", unit="take", file=sys.stderr, disable=not progress)
    tasks = []
    for take in takes:
        m, b = markers[markers["take"] == take], bodies[bodies["take"] == take]
        take_specs = {k: v for k, v in specs.items() if k in set(m["subject"]) | set(b["subject"])}
        tasks.append((m, b, take_specs, params))
    if workers > 1 and len(tasks) > 1:
        with ProcessPoolExecutor(max_workers=min(workers, len(tasks))) as pool:
            for s, j in pool.map(_retarget_one, tasks):  # in take order, whatever finishes first
                subjects.append(s)
                joints.append(j)
                bar.update()
    else:
        for take, (m, b, take_specs, _) in zip(takes, tasks):
            s, j = retarget_take(m, b, take_specs, params,
                                 progress=lambda name, take=take: bar.set_postfix_str(f"{take}/{name}"))
            subjects.append(s)
            joints.append(j)
            bar.update()
    bar.close()
    subjects_df = pd.concat(subjects, ignore_index=True) if subjects else pd.DataFrame(columns=SUBJECT_COLUMNS)
    joints_df = pd.concat(joints, ignore_index=True) if joints else pd.DataFrame(columns=JOINTS_TABLE_COLUMNS)
    return (subjects_df.sort_values(["take", "subject"], ignore_index=True),
            joints_df.sort_values(["take", "subject", "frame"], ignore_index=True))


def write_outputs(subjects: pd.DataFrame, joints: pd.DataFrame, out_dir: Path, *, params: dict,
                  inputs: list[Path]) -> list[Path]:
    """Write subjects.parquet and joints.parquet into ``out_dir``, both or neither."""
    from pipeline.io.store import published_together, write_table

    with published_together(out_dir, "retarget") as staging:
        staged = [
            write_table(subjects, staging / "subjects.parquet", contract="subjects", version=CONTRACT_VERSION,
                        params=params, inputs=inputs),
            write_table(joints, staging / "joints.parquet", contract="joints", version=CONTRACT_VERSION,
                        params=params, inputs=inputs),
        ]
    return [out_dir / p.name for p in staged]


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("input", type=Path, metavar="DIR", help="folder with markers.parquet (and bodies.parquet)")
    parser.add_argument("-o", "--output", type=Path, required=True, metavar="DIR2",
                        help="writes DIR2/subjects.parquet and DIR2/joints.parquet")
    parser.add_argument("--manifest", type=Path, metavar="TAKE.yaml",
                        help="take manifest; default: the one ingest stored with the markers table")
    parser.add_argument("--side", action="append", metavar="SUBJECT=right|left|auto", help="the reaching arm")
    parser.add_argument("--markerset", action="append", metavar="SUBJECT=NAME", help="marker set (schemas/markersets/)")
    parser.add_argument("--stature", action="append", metavar="SUBJECT=METRES", help="stature prior")
    parser.add_argument("--calibration", action="append", metavar="SUBJECT=START_S:END_S",
                        help="calibration window in seconds (default: found automatically)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    add_params_arguments(parser, DEFAULTS)


def run(args: argparse.Namespace) -> int:
    markers_path = args.input / "markers.parquet"
    if not markers_path.exists():
        raise InputError(f"{args.input}: no markers.parquet (run `mocap-ioc ingest` first)")
    manifest = load_manifest(args.manifest) if args.manifest else _stored_manifest(markers_path)
    specs = subject_specs(manifest, args)
    section = params_from_args(args, DEFAULTS, "retarget")
    params = retarget_params(section)
    subjects, joints = retarget_dir(args.input, specs, params, progress=not args.quiet,
                                    workers=int(section["workers"]))
    inputs = [p for p in (markers_path, args.input / "bodies.parquet", args.manifest) if p and Path(p).exists()]
    record = {"params": params.as_dict(), "subjects": {k: repr(v) for k, v in specs.items()}}
    write_outputs(subjects, joints, args.output, params=record, inputs=inputs)
    print(f"mocap-ioc retarget: {len(subjects)} subjects, {len(joints)} joint rows "
          f"({joints['valid'].mean() if len(joints) else 0:.1%} valid) → {args.output}", file=sys.stderr)
    return 0
