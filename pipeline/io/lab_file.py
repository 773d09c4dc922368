"""A lab file read by its kind (C3D, TRC, Vicon Nexus CSV, a folder of OptiTrack pose CSVs), and which CSVs of
a folder are Nexus exports."""

from __future__ import annotations

from pathlib import Path

from pipeline.errors import InputError
from pipeline.io.c3d import read_c3d
from pipeline.io.lab_recording import Recording
from pipeline.io.nexus_csv import is_nexus_csv, read_nexus_csv
from pipeline.io.trc import read_trc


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


def is_trial_folder(path: Path) -> bool:
    """A folder holding Vicon Nexus CSV exports (imported trial by trial, not as one OptiTrack recording)."""
    return path.is_dir() and bool(nexus_csvs(path)[0])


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
