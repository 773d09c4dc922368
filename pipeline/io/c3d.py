"""C3D marker files (Vicon, OptiTrack, Qualisys exports) read through ezc3d into a :class:`Recording`.

A label ``"Subject:Marker"`` puts the marker in subject ``Subject``'s stream (Vicon Nexus and Motive both
prefix labels this way); a label without a colon goes to subject ``""``. Lengths are scaled from
``POINT:UNITS`` to metres. A point is an occlusion (NaN) when its residual is negative (the C3D convention
for "not reconstructed"), when it is NaN, or when all three coordinates are exactly zero (what some
exporters write instead). Model outputs stored as points (``POINT:ANGLES``, ``FORCES``, ``MOMENTS``,
``POWERS``, ``SCALARS``, ``REACTIONS``) are not markers and are left out.
"""

from __future__ import annotations

from pathlib import Path

import ezc3d
import numpy as np

from pipeline.errors import InputError
from pipeline.io.lab_recording import MarkerStream, Recording

METRES_PER_UNIT: dict[str, float] = {"m": 1.0, "cm": 1e-2, "mm": 1e-3}

_MODEL_OUTPUT_GROUPS = ("ANGLES", "FORCES", "MOMENTS", "POWERS", "SCALARS", "REACTIONS")


def metres_per_unit(units: str, where: str) -> float:
    """The scale from ``units`` (m, cm, mm) to metres; ``where`` names the file and field for the error."""
    try:
        return METRES_PER_UNIT[units.strip().lower()]
    except KeyError:
        raise InputError(f"{where}: unknown length unit {units!r} (expected one of m, cm, mm)") from None


def split_label(label: str) -> tuple[str, str]:
    """``"Daphnee:STER"`` → ``("Daphnee", "STER")``; a label without a prefix belongs to subject ``""``."""
    subject, sep, name = label.strip().partition(":")
    return (subject, name) if sep else ("", subject)


def marker_streams(labels: list[str], time_ns: np.ndarray, xyz: np.ndarray) -> list[MarkerStream]:
    """One :class:`MarkerStream` per label prefix, in order of first appearance; ``xyz`` is (F, M, 3)."""
    columns: dict[str, list[int]] = {}
    names: dict[str, list[str]] = {}
    for i, label in enumerate(labels):
        subject, name = split_label(label)
        columns.setdefault(subject, []).append(i)
        names.setdefault(subject, []).append(name)
    return [
        MarkerStream(subject=s, names=names[s], time_ns=time_ns.copy(), xyz=np.ascontiguousarray(xyz[:, cols]))
        for s, cols in columns.items()
    ]


def _labels(point: dict, count: int) -> list[str]:
    # More than 255 points spill into LABELS2, LABELS3, … (C3D parameter values hold at most 255 entries).
    labels = list(point["LABELS"]["value"])
    k = 2
    while len(labels) < count and f"LABELS{k}" in point:
        labels += list(point[f"LABELS{k}"]["value"])
        k += 1
    return labels[:count]


def read_c3d(path: str | Path, units: str | None = None) -> Recording:
    """Read a C3D file's labelled markers; ``units`` overrides ``POINT:UNITS`` when the file has it wrong."""
    path = Path(path)
    try:
        c3d = ezc3d.c3d(str(path))
    except (RuntimeError, OSError, ValueError) as exc:
        raise InputError(f"{path}: not a readable C3D file ({exc})") from exc
    point = c3d["parameters"]["POINT"]
    points = c3d["data"]["points"]  # (4, M, F), homogeneous
    residuals = c3d["data"]["meta_points"]["residuals"][0]  # (M, F)
    n_points, n_frames = points.shape[1], points.shape[2]
    labels = _labels(point, n_points)
    if len(labels) != n_points:
        raise InputError(f"{path}: POINT:LABELS names {len(labels)} points, the data has {n_points}")
    rate = float(c3d["header"]["points"]["frame_rate"])
    if not rate > 0:
        raise InputError(f"{path}: point frame rate is {rate}, expected > 0")
    file_units = point["UNITS"]["value"][0] if "UNITS" in point and point["UNITS"]["value"] else ""
    if units is None and not file_units:
        raise InputError(f"{path}: POINT:UNITS is missing; give the units explicitly")
    scale = metres_per_unit(units or file_units, f"{path}: POINT:UNITS")

    model_outputs = {
        label.strip() for group in _MODEL_OUTPUT_GROUPS if group in point for label in point[group]["value"]
    }
    keep = [i for i, label in enumerate(labels) if label.strip() not in model_outputs]

    xyz = np.transpose(points[:3, keep], (2, 1, 0)) * scale  # (F, M, 3)
    occluded = (residuals[keep].T < 0) | np.isnan(xyz).any(axis=2) | (xyz == 0).all(axis=2)
    xyz[occluded] = np.nan
    time_ns = np.round(np.arange(n_frames) * (1e9 / rate)).astype(np.int64)

    recording = Recording(
        source=str(path),
        markers=marker_streams([labels[i] for i in keep], time_ns, xyz),
        metadata={
            "format": "c3d",
            "rate_hz": f"{rate:g}",
            "file_units": file_units,
            "first_frame": str(c3d["header"]["points"]["first_frame"]),
        },
    )
    if units is not None and file_units and units.strip().lower() != file_units.strip().lower():
        recording.warnings.append(f"{path}: POINT:UNITS says {file_units!r}, read as {units!r} as asked")
    if len(keep) < n_points:
        recording.warnings.append(f"{path}: {n_points - len(keep)} model outputs (angles, forces, …) left out")
    return recording
