"""OptiTrack/Motive segment-pose CSV folders (the KTH handover layout) into a :class:`Recording`.

One file per rigid body, ``<subject>_<segment>_pose_saved.csv`` (a skeleton segment, e.g.
``giver_LFArm``) or ``<object>_pose_saved.csv`` (e.g. ``baton``, its own subject with one body), each with
the header ``x,y,z,q0,q1,q2,q3`` and one row per frame, in metres. The files carry no time column: frames
are at ``rate_hz`` (120 Hz in the KTH recordings).

Quaternion order. The files do not say it; the data does: ``(q0, q1, q2, q3) = (x, y, z, w)``. Every row
has unit norm either way, so the norm cannot tell; the kinematic chain can. A bone is rigid, so a child
segment's origin expressed in its parent's frame, ``R_parentᵀ (p_child − p_parent)``, is constant over the
take. Read as (x, y, z, w) it is: over the 801 frames of the KTH sample its standard deviation is
< 0.05 mm (the files' rounding) for hip→ab, chest→neck, neck→head, chest→shoulders, shoulder→upper arm
and upper arm→forearm of both people (≤ 3.5 mm for ab→chest and ≤ 14 mm for forearm→hand, where Motive's
skeleton lets the joint slide), against 2.6–94 mm for the same pairs read as (w, x, y, z) — as large as
the spread of the world-frame offsets, i.e. no better than no rotation at all
(``tests/test_optitrack_csv.py`` checks this).

Other CSV files in the folder (the force/torque ``Wrench_*_saved.csv``) are not poses; they are left out
with a note in ``Recording.warnings``. Empty cells or a zero quaternion (Motive's "not tracked") become
NaN in both position and quaternion.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from pipeline.errors import InputError
from pipeline.io.c3d import metres_per_unit
from pipeline.io.lab_recording import PoseStream, Recording

POSE_SUFFIX = "_pose_saved.csv"
COLUMNS = ["x", "y", "z", "q0", "q1", "q2", "q3"]


def split_pose_filename(name: str) -> tuple[str, str]:
    """``"giver_LFArm_pose_saved.csv"`` → ``("giver", "LFArm")``; ``"baton_pose_saved.csv"`` → ``("baton", "baton")``."""
    stem = name[: -len(POSE_SUFFIX)]
    subject, sep, body = stem.partition("_")
    return (subject, body) if sep else (stem, stem)


def _read_pose_csv(path: Path, scale: float) -> tuple[np.ndarray, np.ndarray, int]:
    try:
        table = pd.read_csv(path)
    except (OSError, UnicodeDecodeError, pd.errors.ParserError, pd.errors.EmptyDataError) as exc:
        raise InputError(f"{path}: not a readable CSV ({exc})") from exc
    if list(table.columns) != COLUMNS:
        raise InputError(f"{path}: line 1: expected header {','.join(COLUMNS)}, found {','.join(table.columns)}")
    if table.empty:
        raise InputError(f"{path}: line 2: no data rows")
    numeric = table.apply(pd.to_numeric, errors="coerce")
    bad = (numeric.isna() & table.notna()).to_numpy()
    if bad.any():
        row, col = np.argwhere(bad)[0]
        cell = table.iat[row, col]
        raise InputError(f"{path}: line {row + 2}, column {COLUMNS[col]}: {cell!r} is not a number")
    values = numeric.to_numpy(dtype=np.float64)
    position = values[:, :3] * scale
    quaternion = values[:, 3:].copy()  # (x, y, z, w), see the module docstring
    lost = np.isnan(values).any(axis=1) | (np.abs(quaternion).sum(axis=1) == 0)
    position[lost] = np.nan
    quaternion[lost] = np.nan
    return position, quaternion, int(lost.sum())


def read_optitrack_folder(path: str | Path, rate_hz: float = 120.0, units: str = "m") -> Recording:
    """Read every ``*_pose_saved.csv`` in the folder ``path``: one :class:`PoseStream` per (subject, body)."""
    path = Path(path)
    if not path.is_dir():
        raise InputError(f"{path}: not a folder of OptiTrack pose CSVs")
    if not 0 < rate_hz < np.inf:  # inf would stamp every frame at 0
        raise InputError(f"{path}: rate {rate_hz} Hz, expected a finite number > 0")
    scale = metres_per_unit(units, f"{path}: units")
    recording = Recording(
        source=str(path), metadata={"format": "optitrack_csv", "rate_hz": f"{rate_hz:g}", "file_units": units}
    )
    for file in sorted(path.glob("*.csv")):
        if not file.name.endswith(POSE_SUFFIX):
            recording.warnings.append(f"{file}: not a pose file (force/torque or other), left out")
            continue
        subject, body = split_pose_filename(file.name)
        position, quaternion, lost = _read_pose_csv(file, scale)
        time_ns = np.round(np.arange(len(position)) * (1e9 / rate_hz)).astype(np.int64)
        recording.poses.append(PoseStream(subject, body, time_ns, position, quaternion))
        if lost:
            recording.warnings.append(f"{file}: {lost} of {len(position)} frames not tracked (NaN)")
    if not recording.poses:
        raise InputError(f"{path}: no *{POSE_SUFFIX} files in this folder")
    lengths = {len(p.time_ns) for p in recording.poses}
    if len(lengths) > 1:
        recording.warnings.append(f"{path}: pose files differ in length ({min(lengths)}–{max(lengths)} frames)")
    return recording
