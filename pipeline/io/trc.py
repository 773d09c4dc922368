"""OpenSim TRC marker files into a :class:`Recording`.

Layout: line 1 ``PathFileType …``; line 2 the header field names and line 3 their values (``DataRate``,
``NumFrames``, ``NumMarkers``, ``Units`` are required); line 4 ``Frame#, Time`` and one name per marker
(each followed by two empty cells); line 5 the ``X1 Y1 Z1 …`` sub-header; then one row per frame (blank
lines skipped). Cells are tab-separated as the format says, or comma-separated as some exporters write
(the two real files differ). An empty cell is an occlusion (NaN). Exact zeros are kept: in a file
expressed in a segment frame a landmark can be the origin (``ij`` in the thoracoscapular FLX01 trial).

A file cut short reads as far as its last complete row; ``Recording.warnings`` says how many of the
frames the header promised are missing. A broken header or no data rows is an :class:`InputError`
naming the file and line.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pipeline.errors import InputError
from pipeline.io.c3d import marker_streams, metres_per_unit
from pipeline.io.lab_recording import Recording

_REQUIRED = ("DataRate", "NumFrames", "NumMarkers", "Units")


def _cells(line: str, sep: str) -> list[str]:
    return [c.strip() for c in line.rstrip("\r\n").split(sep)]


def _header(path: Path, lines: list[str], sep: str) -> dict[str, str]:
    if len(lines) < 5:
        raise InputError(f"{path}: line {len(lines) + 1}: file ends inside the 5-line TRC header")
    if not lines[0].startswith("PathFileType"):
        raise InputError(f"{path}: line 1: expected 'PathFileType', found {lines[0][:40]!r}")
    keys, values = _cells(lines[1], sep), _cells(lines[2], sep)
    header = {k: v for k, v in zip(keys, values) if k}
    for key in _REQUIRED:
        if not header.get(key):
            raise InputError(f"{path}: line 3: header field {key} is missing or empty")
    return header


def _number(path: Path, header: dict[str, str], key: str, kind: type) -> float | int:
    try:
        value = kind(header[key])
    except ValueError:
        raise InputError(f"{path}: line 3: header field {key}={header[key]!r} is not a number") from None
    if not (np.isfinite(value) and value > 0) and key != "NumFrames":
        raise InputError(f"{path}: line 3: header field {key}={value} must be a positive finite number")
    return value


def read_trc(path: str | Path, units: str | None = None) -> Recording:
    """Read a TRC file; ``units`` overrides the header's ``Units`` when the file has it wrong."""
    path = Path(path)
    try:
        lines = path.read_text(encoding="utf-8", errors="replace").splitlines()
    except OSError as exc:
        raise InputError(f"{path}: cannot read ({exc})") from exc
    sep = "\t" if "\t" in (lines[1] if len(lines) > 1 else "") else ","
    header = _header(path, lines, sep)
    rate = float(_number(path, header, "DataRate", float))
    n_frames = int(_number(path, header, "NumFrames", int))
    n_markers = int(_number(path, header, "NumMarkers", int))
    scale = metres_per_unit(units or header["Units"], f"{path}: line 3: Units")

    names_row = _cells(lines[3], sep)
    if names_row[:2] != ["Frame#", "Time"]:
        raise InputError(f"{path}: line 4: expected 'Frame#' and 'Time' first, found {names_row[:2]}")
    names = [n for n in names_row[2:] if n]
    if len(names) != n_markers:
        raise InputError(f"{path}: line 4: {len(names)} marker names, header NumMarkers says {n_markers}")

    width = 2 + 3 * n_markers
    rows: list[list[float]] = []
    partial_rows = 0
    row_lines: list[int] = []
    for number, line in enumerate(lines[5:], start=6):
        cells = _cells(line, sep)
        if not any(cells):
            continue
        if len(cells) < width:
            partial_rows += 1  # a row cut mid-way: only the cut at the end of a file can cause this
            continue
        try:
            rows.append([float(c) if c else np.nan for c in cells[:width]])
            row_lines.append(number)
        except ValueError:
            bad = next(i for i, c in enumerate(cells[:width]) if c and not _is_float(c))
            raise InputError(f"{path}: line {number}, column {bad + 1}: {cells[bad]!r} is not a number") from None
    if not rows:
        raise InputError(f"{path}: line {len(lines) + 1}: no data rows after the header")

    data = np.asarray(rows)
    time_s = data[:, 1]
    if np.isnan(time_s).any():
        raise InputError(f"{path}: line {row_lines[int(np.argmax(np.isnan(time_s)))]}: empty Time cell")
    # a time past what a log's int32 seconds hold would wrap when stamped; a repeated or earlier one would make
    # two frames one (the second silently lost) or reorder them
    elapsed = time_s - time_s[0]
    bad = ~(np.abs(elapsed) < 2**31) | (np.diff(elapsed, prepend=-np.inf) <= 0)
    if bad.any():
        row = int(np.argmax(bad))
        what = "is not after the previous row's" if np.abs(elapsed[row]) < 2**31 else "is out of range"
        raise InputError(f"{path}: line {row_lines[row]}: Time {time_s[row]:g} {what}")
    time_ns = np.round((time_s - time_s[0]) * 1e9).astype(np.int64)
    xyz = data[:, 2:].reshape(len(rows), n_markers, 3) * scale

    recording = Recording(
        source=str(path),
        markers=marker_streams(names, time_ns, xyz),
        metadata={"format": "trc", "rate_hz": f"{rate:g}", "file_units": header["Units"]},
    )
    missing = n_frames - len(rows)
    if missing > 0:
        recording.warnings.append(
            f"{path}: header says NumFrames={n_frames} but {len(rows)} complete rows follow: "
            f"{missing} frames missing (file truncated?)"
        )
    elif missing < 0:
        recording.warnings.append(f"{path}: header says NumFrames={n_frames}, {len(rows)} rows read")
    if partial_rows:
        recording.warnings.append(f"{path}: {partial_rows} incomplete rows skipped")
    if units is not None and units.strip().lower() != header["Units"].strip().lower():
        recording.warnings.append(f"{path}: header Units says {header['Units']!r}, read as {units!r} as asked")
    return recording


def _is_float(cell: str) -> bool:
    try:
        float(cell)
    except ValueError:
        return False
    return True
