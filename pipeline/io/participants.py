"""A lab's participants table (one row per person: id, height, weight, measured arm lengths) → per-subject
manifest fields ``stature_m``, ``mass_kg`` and ``segment_lengths`` (``pipeline/schemas/manifest.md``).

Columns are recognised by name (case-insensitive), or mapped explicitly (``--participants-map
stature_m=height_m,…``). The unit is the name's suffix (``_m``, ``_cm``, ``_mm``; mass ``_kg``), so a
tape measure in millimetres reaches the manifest in metres:

- the person's id: ``participant``, ``subject``, ``id`` or ``name`` (else the first column);
- ``stature_m``: ``height_<unit>`` or ``stature_<unit>``;
- ``mass_kg``: ``weight_kg`` or ``mass_kg``;
- segment lengths: ``[left_|right_]<segment>_<unit>`` with segment ``upper_arm``, ``forearm`` (or
  ``lower_arm``), ``hand``, ``shoulder_width``, ``trunk``…; the model's arm is the right one, so a right (or
  unsided) length is ``segment_lengths.<segment>`` and a left one ``segment_lengths.<segment>_left``.

Other columns (age, sex, handedness…) are not body parameters and are left out, listed in the notes.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from pipeline.errors import InputError

ID_COLUMNS = ("participant", "subject", "id", "name")
SEGMENT_ALIASES = {"lower_arm": "forearm", "upperarm": "upper_arm", "forearm": "forearm"}
SEGMENTS = ("lumbar", "trunk", "neck", "shoulder_width", "upper_arm", "forearm", "hand")
_UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001}
_LENGTH = re.compile(r"^(?:(left|right)_)?([a-z_]+?)_(m|cm|mm)$")


@dataclass
class ParticipantColumns:
    """Which column holds what: ``target`` (``stature_m``, ``mass_kg``, ``upper_arm``, ``forearm_left``…) →
    (column, metres or kg per unit)."""

    id_column: str
    targets: dict[str, tuple[str, float]] = field(default_factory=dict)
    ignored: list[str] = field(default_factory=list)


def _target_of(column: str) -> tuple[str, float] | None:
    name = column.strip().lower()
    for stem in ("height", "stature"):
        for unit, scale in _UNITS.items():
            if name == f"{stem}_{unit}":
                return "stature_m", scale
    if name in ("weight_kg", "mass_kg"):
        return "mass_kg", 1.0
    match = _LENGTH.match(name)
    if match:
        side, segment, unit = match.groups()
        segment = SEGMENT_ALIASES.get(segment, segment)
        if segment in SEGMENTS:
            return (f"{segment}_left" if side == "left" else segment), _UNITS[unit]
    return None


def parse_mapping(text: str, where: str) -> dict[str, str]:
    """``"stature_m=height,mass_kg=kg"`` → {target: column}."""
    mapping = {}
    for item in filter(None, (s.strip() for s in text.split(","))):
        target, sep, column = item.partition("=")
        if not sep or not target or not column:
            raise InputError(f"{where}: {item!r}: expected target=column (e.g. stature_m=height_m)")
        mapping[target.strip()] = column.strip()
    return mapping


def recognise_columns(columns: list[str], mapping: dict[str, str] | None, source: str) -> ParticipantColumns:
    """Which column is the id and which are body parameters; ``mapping`` (target → column) overrides."""
    lower = {c.strip().lower(): c for c in columns}
    id_column = next((lower[k] for k in ID_COLUMNS if k in lower), columns[0])
    found = ParticipantColumns(id_column)
    for column in columns:
        if column == id_column:
            continue
        target = _target_of(column)
        if target is None:
            found.ignored.append(column)
        else:
            found.targets[target[0]] = (column, target[1])
    for target, column in (mapping or {}).items():
        if column not in columns:
            raise InputError(f"{source}: line 1: no column {column!r} (columns: {', '.join(columns)})")
        base = target.removesuffix("_left")
        if target == "id":
            found.id_column = column
            continue
        if target not in ("stature_m", "mass_kg") and base not in SEGMENTS:
            raise InputError(
                f"{source}: mapping {target}={column}: unknown target (known: id, stature_m, mass_kg, "
                f"{', '.join(SEGMENTS)}, and <segment>_left)"
            )
        unit = _target_of(column)
        scale = unit[1] if unit else 1.0  # a column without a unit suffix is taken in metres / kg
        found.targets[target] = (column, scale)
        if column in found.ignored:
            found.ignored.remove(column)
    return found


def participants_from_table(
    table: pd.DataFrame, source: str, mapping: dict[str, str] | None = None
) -> tuple[dict[str, dict], list[str]]:
    """Per person id, the manifest fields (``stature_m``, ``mass_kg``, ``segment_lengths``); and notes."""
    if table.empty:
        raise InputError(f"{source}: line 2: no participants rows")
    columns = recognise_columns([str(c) for c in table.columns], mapping, source)
    notes = []
    if columns.ignored:
        notes.append(f"{source}: columns not used (not body parameters): {', '.join(columns.ignored)}")
    people: dict[str, dict] = {}
    for row_number, (_, row) in enumerate(table.iterrows(), start=2):
        person = str(row[columns.id_column]).strip()
        if person in people:
            raise InputError(f"{source}: line {row_number}, column {columns.id_column}: {person!r} appears twice")
        entry: dict = {}
        for target, (column, scale) in columns.targets.items():
            value = row[column]
            if pd.isna(value) or str(value).strip() == "":
                continue
            try:
                number = float(value) * scale
            except (TypeError, ValueError):
                raise InputError(f"{source}: line {row_number}, column {column}: {value!r} is not a number") from None
            if target in ("stature_m", "mass_kg"):
                entry[target] = round(number, 6)
            else:
                entry.setdefault("segment_lengths", {})[target] = round(number, 6)
        people[person] = entry
    return people, notes


def read_participants(path: str | Path, mapping: dict[str, str] | None = None) -> tuple[dict[str, dict], list[str]]:
    """Read a participants CSV (see the module docstring)."""
    path = Path(path)
    try:
        table = pd.read_csv(path, dtype=str, encoding="utf-8-sig")
    except (OSError, pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: not a readable CSV ({exc})") from exc
    return participants_from_table(table, str(path), mapping)
