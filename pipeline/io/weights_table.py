"""The `weights` table as the planner's arrays, in ``FEATURE_NAMES`` order, checked row by row.

evaluate and predict plan with it; a row missing, repeated or with a weight that is not a finite number ≥ 0
is refused naming the table and the feature (NaN reached the planner, which stopped with a traceback).
"""

from __future__ import annotations

import numpy as np

from pipeline.errors import InputError


def weight_arrays(table: dict, where: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(weight, identifiable, normaliser)`` of a `weights` table given as columns (lists)."""
    from pipeline.features import FEATURE_NAMES

    names = [str(n) for n in table["feature"]]
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise InputError(f"{where}: feature(s) given twice: {', '.join(repeated)}")
    unknown = sorted(set(names) - set(FEATURE_NAMES))
    if unknown:
        raise InputError(f"{where}: unknown feature(s) {', '.join(unknown)}")
    missing = [n for n in FEATURE_NAMES if n not in names]
    if missing:
        more = f" (and {len(missing) - 3} more)" if len(missing) > 3 else ""
        raise InputError(f"{where}: missing feature(s) {', '.join(missing[:3])}{more}")
    row = [names.index(n) for n in FEATURE_NAMES]
    weight = np.asarray(table["weight"], dtype=float)[row]
    normaliser = np.asarray(table["normaliser"], dtype=float)[row]
    identifiable = np.asarray(table["identifiable"], dtype=bool)[row]
    for column, values, ok in (
        ("weight", weight, np.isfinite(weight) & (weight >= 0)),
        ("normaliser", normaliser, np.isfinite(normaliser) & (normaliser > 0)),
    ):
        if not ok.all():
            k = int(np.argmin(ok))
            bound = "≥ 0" if column == "weight" else "> 0"
            raise InputError(
                f"{where}: feature {FEATURE_NAMES[k]}: {column} {values[k]:g}, expected a finite number {bound}"
            )
    return weight, identifiable, normaliser
