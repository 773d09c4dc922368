"""Vicon Nexus CSV exports ("Trajectories" and friends) into a :class:`Recording`.

Layout (Nexus 2.x "Export CSV"): one or more sections, each a title line (``Devices``, ``Trajectories``,
``Model Outputs``, ``Joints``, ``Segments``), its rate in Hz on the next line, a names row (``Subject:Marker``
in the first of each marker's three columns), a column row ``Frame,Sub Frame,X,Y,Z,X,Y,Z,…``, a units row
(``,,mm,mm,mm,…``) and one row per frame, up to a blank line or the end of the file. A UTF-8 byte-order mark
may precede the first title. An empty cell is an occlusion (NaN). Only the ``Trajectories`` section holds
markers; the others are skipped and named in ``Recording.warnings``.

Time comes from the ``Frame`` column, ``(frame − first frame) / rate``, so a gap in the frame numbers stays a
gap. The first frame number is kept in the metadata (``first_frame``): a trial cropped in Nexus starts there.

Nothing is dropped silently: a data row with fewer cells than the columns promise (a cut file) keeps its
complete markers, the rest read as occluded, and a warning names the line; any cell that is not a number, a
malformed header or a frame number that does not increase is an :class:`InputError` naming the line and the
column (1-based, as a spreadsheet shows them).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from pipeline.errors import InputError
from pipeline.io.c3d import marker_streams, metres_per_unit
from pipeline.io.lab_recording import Recording

TRAJECTORIES = "Trajectories"
KNOWN_SECTIONS = ("Devices", "Trajectories", "Model Outputs", "Joints", "Segments")
_BOM = "\ufeff"


@dataclass
class Trajectories:
    """The ``Trajectories`` section: F frames × M markers in the file's units."""

    rate_hz: float
    labels: list[str]  #: ``Subject:Marker`` as written
    frames: np.ndarray  #: (F,) int64, the ``Frame`` column
    xyz: np.ndarray  #: (F, M, 3) float64, NaN where empty
    units: str
    skipped: list[tuple[str, int]] = field(default_factory=list)  #: (title, line) of the other sections
    warnings: list[str] = field(default_factory=list)


def _cells(line: str) -> list[str]:
    return [c.strip() for c in line.rstrip("\r\n").split(",")]


def _blank(line: str) -> bool:
    return not any(_cells(line))


def is_nexus_csv(text_start: str) -> bool:
    """Whether the first line of a file is a Nexus section title."""
    first = text_start.lstrip(_BOM).splitlines()[0].strip().rstrip(",") if text_start.strip() else ""
    return first in KNOWN_SECTIONS


def _sections(lines: list[str], source: str) -> list[tuple[str, int, int]]:
    """``(title, first line index, end index)`` of each section; sections are separated by blank lines."""
    sections, i, n = [], 0, len(lines)
    while i < n:
        if _blank(lines[i]):
            i += 1
            continue
        title = lines[i].strip().rstrip(",").strip()
        if not title or title[0].isdigit() or title.startswith(","):
            raise InputError(
                f"{source}: line {i + 1}, column 1: expected a section title "
                f"({', '.join(KNOWN_SECTIONS)}), found {lines[i][:40]!r}"
            )
        j = i + 1
        while j < n and not _blank(lines[j]):
            j += 1
        sections.append((title, i, j))
        i = j
    return sections


def _rate(lines: list[str], i: int, source: str) -> float:
    if i >= len(lines):
        raise InputError(f"{source}: line {i + 1}: the file ends before the section's rate")
    cell = _cells(lines[i])[0]
    try:
        rate = float(cell)
    except ValueError:
        raise InputError(f"{source}: line {i + 1}, column 1: rate {cell!r} is not a number") from None
    if not 0 < rate < np.inf:  # inf would stamp every frame at 0
        raise InputError(f"{source}: line {i + 1}, column 1: rate {rate:g} Hz, expected a finite number > 0")
    return rate


def _labels(cells: list[str], line: int, source: str) -> list[str]:
    """Marker labels from a names row: one in the first of every three columns after ``Frame, Sub Frame``."""
    if any(cells[:2]):
        raise InputError(
            f"{source}: line {line}, column 1: the names row starts with two empty cells, found {cells[:2]}"
        )
    while cells and not cells[-1]:
        cells = cells[:-1]
    labels = []
    for col in range(2, len(cells), 3):
        if not cells[col]:
            raise InputError(f"{source}: line {line}, column {col + 1}: marker name missing")
        for extra in (col + 1, col + 2):
            if extra < len(cells) and cells[extra]:
                raise InputError(
                    f"{source}: line {line}, column {extra + 1}: {cells[extra]!r} where the names row "
                    f"has the empty Y/Z cells of {cells[col]!r}"
                )
        if cells[col] in labels:
            raise InputError(f"{source}: line {line}, column {col + 1}: marker {cells[col]!r} named twice")
        labels.append(cells[col])
    if not labels:
        raise InputError(f"{source}: line {line}: no marker names in the Trajectories names row")
    return labels


def _check_columns(cells: list[str], n_markers: int, line: int, source: str) -> None:
    if cells[:2] != ["Frame", "Sub Frame"]:
        raise InputError(f"{source}: line {line}, column 1: expected 'Frame,Sub Frame', found {','.join(cells[:2])!r}")
    for k in range(n_markers):
        for a, axis in enumerate("XYZ"):
            col = 2 + 3 * k + a
            found = cells[col] if col < len(cells) else ""
            if found.upper() != axis:
                raise InputError(f"{source}: line {line}, column {col + 1}: expected {axis!r}, found {found!r}")


def _units(cells: list[str], n_markers: int, line: int, source: str) -> str:
    units = {}
    for col in range(2, 2 + 3 * n_markers):
        unit = cells[col] if col < len(cells) else ""
        metres_per_unit(unit, f"{source}: line {line}, column {col + 1}")
        units.setdefault(unit, col)
    if len(units) > 1:
        (first, _), (other, col) = list(units.items())[:2]
        raise InputError(f"{source}: line {line}, column {col + 1}: unit {other!r} differs from {first!r}")
    return next(iter(units))


def _number_error(cells: list[str], line: int, source: str) -> InputError:
    for col, cell in enumerate(cells):
        if cell:
            try:
                float(cell)
            except ValueError:
                return InputError(f"{source}: line {line}, column {col + 1}: {cell!r} is not a number")
    return InputError(f"{source}: line {line}: unreadable row")


def parse_trajectories(text: str, source: str) -> Trajectories:
    """Parse the text of a Nexus CSV export; ``source`` names it in errors and warnings."""
    lines = text.lstrip(_BOM).splitlines()
    sections = _sections(lines, source)
    found = [s for s in sections if s[0] == TRAJECTORIES]
    if not found:
        titles = ", ".join(t for t, _, _ in sections) or "none"
        raise InputError(f"{source}: line 1: no 'Trajectories' section (sections found: {titles})")
    if len(found) > 1:
        raise InputError(f"{source}: line {found[1][1] + 1}: a second 'Trajectories' section")
    _, top, end = found[0]
    if end - top < 5:
        raise InputError(f"{source}: line {end + 1}: the Trajectories section ends inside its 5-line header")
    rate = _rate(lines, top + 1, source)
    labels = _labels(_cells(lines[top + 2]), top + 3, source)
    n_markers = len(labels)
    _check_columns(_cells(lines[top + 3]), n_markers, top + 4, source)
    units = _units(_cells(lines[top + 4]), n_markers, top + 5, source)

    width = 2 + 3 * n_markers
    data = np.full((end - top - 5, width), np.nan)
    warnings = []
    for r, i in enumerate(range(top + 5, end)):
        cells = lines[i].rstrip("\r\n").split(",")  # float() ignores the spaces _cells would strip
        if len(cells) > width and any(c.strip() for c in cells[width:]):
            col = width + next(k for k, c in enumerate(cells[width:]) if c.strip())
            raise InputError(
                f"{source}: line {i + 1}, column {col + 1}: {cells[col - 1]!r} beyond the {width} columns of the header"
            )
        if len(cells) < width:
            complete = max(0, (len(cells) - 2) // 3)  # markers whose three cells are all there
            lost = labels[complete:]
            warnings.append(
                f"{source}: line {i + 1}: row has {len(cells)} of {width} cells (file cut?); "
                f"{len(lost)} markers read as occluded there ({', '.join(lost[:3])}"
                f"{' …' if len(lost) > 3 else ''})"
            )
            cells = cells[: 2 + 3 * complete] if complete else cells[:2]
        try:
            data[r, : len(cells)] = [float(c) if c else np.nan for c in cells[:width]]
        except ValueError:
            cells = [c.strip() for c in cells]
            try:  # cells of spaces only are empty
                data[r, : len(cells)] = [float(c) if c else np.nan for c in cells[:width]]
            except ValueError:
                raise _number_error(cells, i + 1, source) from None
    if not len(data):
        raise InputError(f"{source}: line {top + 6}: no data rows in the Trajectories section")
    frame_col = data[:, 0]
    bad = np.flatnonzero(np.isnan(frame_col) | (frame_col != np.round(frame_col)))
    if bad.size:
        raise InputError(f"{source}: line {top + 6 + bad[0]}, column 1: frame number missing or not an integer")
    steps = np.diff(frame_col)
    if (steps <= 0).any():
        k = int(np.argmax(steps <= 0)) + 1
        raise InputError(
            f"{source}: line {top + 6 + k}, column 1: frame {frame_col[k]:g} does not follow frame {frame_col[k - 1]:g}"
        )
    gaps = int((steps > 1).sum())
    if gaps:
        warnings.append(
            f"{source}: {int((steps - 1).sum())} frame numbers missing in {gaps} gaps (kept as gaps in time)"
        )
    skipped = [(title, first + 1) for title, first, _ in sections if title != TRAJECTORIES]
    return Trajectories(
        rate, labels, frame_col.astype(np.int64), data[:, 2:].reshape(len(data), n_markers, 3), units, skipped, warnings
    )


def read_nexus_csv(path: str | Path, units: str | None = None) -> Recording:
    """Read the markers of a Nexus CSV export; ``units`` overrides the units row when the file has it wrong."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InputError(f"{path}: byte {exc.start}: not UTF-8 text (a Nexus CSV export?)") from None
    except OSError as exc:
        raise InputError(f"{path}: cannot read ({exc.strerror})") from exc
    traj = parse_trajectories(text, str(path))
    scale = metres_per_unit(units or traj.units, f"{path}: units")
    time_ns = np.round((traj.frames - traj.frames[0]) * (1e9 / traj.rate_hz)).astype(np.int64)
    recording = Recording(
        source=str(path),
        markers=marker_streams(traj.labels, time_ns, traj.xyz * scale),
        metadata={
            "format": "nexus_csv",
            "rate_hz": f"{traj.rate_hz:g}",
            "file_units": traj.units,
            "first_frame": str(int(traj.frames[0])),
        },
        warnings=list(traj.warnings),
    )
    empty = [label for k, label in enumerate(traj.labels) if np.isnan(traj.xyz[:, k]).all()]
    if empty:
        recording.warnings.append(
            f"{path}: {len(empty)} markers empty in every frame (landmarks of a static "
            f"trial?): {', '.join(empty[:6])}{' …' if len(empty) > 6 else ''}"
        )
    if traj.skipped:
        recording.warnings.append(
            f"{path}: sections skipped (not marker trajectories): "
            + ", ".join(f"{t} (line {line})" for t, line in traj.skipped)
        )
    if units is not None and units.strip().lower() != traj.units.lower():
        recording.warnings.append(f"{path}: units row says {traj.units!r}, read as {units!r} as asked")
    return recording
