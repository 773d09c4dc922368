"""Reach boundaries given by hand: the splits table ``take, subject, start_frame, end_frame``.

The authors segmented their reaches by hand; a splits file carries such boundaries (frames of the
joints table, inclusive) and replaces speed detection for the takes it names.
"""

from __future__ import annotations

import pandas as pd

from pipeline.errors import InputError

SPLIT_COLUMNS = ("take", "subject", "start_frame", "end_frame")


def validate_splits(table: pd.DataFrame, source: str) -> pd.DataFrame:
    """Check a splits table read from ``source``: the four columns, integer frames, start < end.

    Returns the table with ``take``/``subject`` as strings and the frames as int64, sorted.
    """
    missing = [c for c in SPLIT_COLUMNS if c not in table.columns]
    if missing:
        raise InputError(f"{source}: missing column(s) {', '.join(missing)}; expected {', '.join(SPLIT_COLUMNS)}")
    out = table[list(SPLIT_COLUMNS)].copy()
    for col in ("take", "subject"):
        empty = out[col].isna() | (out[col].astype(str).str.strip() == "")
        if empty.any():
            raise InputError(f"{source}: line {int(empty.to_numpy().argmax()) + 2}, column {col}: empty")
        out[col] = out[col].astype(str).str.strip()
    for col in ("start_frame", "end_frame"):
        num = pd.to_numeric(out[col], errors="coerce")
        bad = num.isna() | (num != num.round())
        if bad.any():
            row = int(bad.to_numpy().argmax())
            raise InputError(f"{source}: line {row + 2}, column {col}: {table[col].iloc[row]!r} is not a frame number")
        out[col] = num.astype("int64")
    backwards = out["end_frame"] <= out["start_frame"]
    if backwards.any():
        row = int(backwards.to_numpy().argmax())
        raise InputError(
            f"{source}: line {row + 2}: end_frame {out['end_frame'].iloc[row]} is not after "
            f"start_frame {out['start_frame'].iloc[row]}"
        )
    return out.sort_values(["take", "subject", "start_frame"], ignore_index=True)
