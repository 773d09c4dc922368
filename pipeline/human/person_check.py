"""Is a person's data plausibly a person, in metres and z up? Its size, and its landmarks' order along z.

A person's points spanning less than 5 cm or more than 3 m name the likely units mistake; landmarks found by
name (head, shoulder, sternum, pelvis) out of their upright order name the likely up-axis mistake.
"""

from __future__ import annotations

import re
import warnings
from typing import cast

import numpy as np

from pipeline.errors import InputError
from pipeline.io.manifest import METRES_PER_UNIT

_UNIT_WORDS = {"m": "metres", "cm": "centimetres", "mm": "millimetres"}
PERSON_SPAN_M = (0.05, 3.0)  # extent of a person's markers outside this range is not a person
UPRIGHT_MARGIN_M = 0.03
# Landmarks found by name, with their level on a standing or seated person: each is above any of a lower
# level. The names are those of the marker sets in pipeline/schemas/markersets/ and the common exports: Plug-in Gait
# (C7, CLAV, STRN, T10, *SHO), the paper's set (Sternum = jugular notch, Chest = xiphoid, *Shoulder*), the
# cluster sets (RSHO1..4), OptiTrack skeletons (head, neck, chest, ab, hip) and the pyomeca arm set.
_LANDMARKS = {
    "head": (3, re.compile(r"head|^[lr]?[fb]hd$", re.IGNORECASE)),
    "shoulder": (2, re.compile(r"sho(?!e)|acro", re.IGNORECASE)),
    "upper sternum": (2, re.compile(r"^ster[lr]?$|^sternum$|clav|jugul|manub|^c7$|^t1$|^neck$|^ij$", re.IGNORECASE)),
    "lower sternum": (1, re.compile(r"xiph|strn|^chest$|^t[0-9]$|^t1[0-2]$|^ab$", re.IGNORECASE)),
    "pelvis": (0, re.compile(r"pelvis|hip|sacr|^[lr]?[ap]sis?[lr]?$", re.IGNORECASE)),
}


def _span(points: np.ndarray) -> float:
    """Median over frames of the largest axis extent of a person's points (F, M, 3)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        extent = np.nanmax(points, axis=1) - np.nanmin(points, axis=1)
        enough = (~np.isnan(points).any(axis=2)).sum(axis=1) >= 2
        spans = np.nanmax(extent[enough], axis=1) if enough.any() else np.array([])
    return float(np.median(spans)) if spans.size else float("nan")


def _units_mistake(span: float, units: str) -> str:
    fits = []
    for true_units, factor in METRES_PER_UNIT.items():
        corrected = span * factor / METRES_PER_UNIT[units]
        if true_units != units and 0.3 <= corrected <= 2.5:
            fits.append((abs(np.log(corrected)), true_units))
    if not fits:
        return f"check the manifest's units (units: {units})"
    return f"{_UNIT_WORDS[min(fits)[1]]} read as {_UNIT_WORDS[units]}? (manifest units: {units})"


def landmark_groups(names: list[str]) -> dict[str, list[int]]:
    """Which of ``names`` (their indices) are landmarks of each level group (head, shoulder, …)."""
    groups = {
        group: [i for i, n in enumerate(names) if pattern.search(n)] for group, (_, pattern) in _LANDMARKS.items()
    }
    return {group: cols for group, cols in groups.items() if cols}


def landmark_levels(names: list[str]) -> set[int]:
    """The levels (0 pelvis … 3 head) found among ``names``; the up axis is checked with two or more."""
    return {_LANDMARKS[group][0] for group in landmark_groups(names)}


def _landmark_heights(names: list[str], points: np.ndarray) -> dict[str, np.ndarray]:
    """Median position (3,) of each landmark group found by name."""
    out = {}
    for group, cols in landmark_groups(names).items():
        if cols:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                centre = np.nanmedian(np.nanmean(points[:, cols], axis=1), axis=0)
            if not np.isnan(centre).any():
                out[group] = centre
    return out


def _upright_along(heights: dict[str, np.ndarray], axis: np.ndarray) -> bool:
    """Every landmark above every one two or more levels lower along ``axis``, by a clear margin and mostly
    vertically (within 60°: a side-by-side pair such as acromion and xiphoid would otherwise pass on a lying
    person); of adjacent levels, the upper one above the lower (a sternum marker high on the sternum sits
    barely below the shoulder markers of a seated person: 2 cm in the UE ADL set)."""
    for upper, p_upper in heights.items():
        for lower, p_lower in heights.items():
            gap = _LANDMARKS[upper][0] - _LANDMARKS[lower][0]
            if gap <= 0:
                continue
            rise = (p_upper - p_lower) @ axis
            needed = max(UPRIGHT_MARGIN_M, 0.5 * np.linalg.norm(p_upper - p_lower)) if gap >= 2 else 0.0
            if rise < needed:
                return False
    return True


def check_person(
    where: str,
    name: str,
    labels: list[str] | list[list[str]],
    points: np.ndarray | list[np.ndarray],
    units: str,
    up_axis: str,
) -> str | None:
    """Raise InputError naming the likely mistake if a person's points (F, M, 3; metres, z up) are implausible.

    ``labels`` and ``points`` may be lists, one entry per source (markers, body origins): each is checked for
    its size, and their landmarks together for the up axis. Returns a note if the up axis could not be
    checked (too few landmarks recognised by name).
    """
    sources: list[tuple[list[str], np.ndarray]]
    if isinstance(points, np.ndarray):
        sources = [(cast(list[str], labels), points)]
    else:
        sources = list(zip(cast(list[list[str]], labels), points))
    heights: dict[str, np.ndarray] = {}
    for source_labels, source_points in sources:
        span = _span(source_points)
        if not np.isnan(span) and not PERSON_SPAN_M[0] <= span <= PERSON_SPAN_M[1]:
            raise InputError(
                f"{where}: person {name!r} spans {span:.3g} m, not a person's size: {_units_mistake(span, units)}"
            )
        heights |= _landmark_heights(source_labels, source_points)
    if len({_LANDMARKS[g][0] for g in heights}) < 2:
        return (
            f"{where}: person {name!r}: fewer than two levels of head/shoulder/sternum/pelvis landmarks "
            "recognised by name; up axis not checked"
        )
    if _upright_along(heights, np.array([0.0, 0.0, 1.0])):
        return None
    # Which axis of the log, as recorded, is the person upright along?
    log_axes = {
        "z": {"+x": [1, 0, 0], "-x": [-1, 0, 0], "+y": [0, 1, 0], "-y": [0, -1, 0], "+z": [0, 0, 1], "-z": [0, 0, -1]},
        "y": {"+x": [1, 0, 0], "-x": [-1, 0, 0], "+y": [0, 0, 1], "-y": [0, 0, -1], "+z": [0, -1, 0], "-z": [0, 1, 0]},
    }[up_axis]
    upright = [axis for axis, v in log_axes.items() if _upright_along(heights, np.array(v, float))]
    found = ", ".join(f"{g} at height {heights[g][2]:.2f} m" for g in _LANDMARKS if g in heights)
    if upright and upright[0][1] in "yz" and upright[0][1] != up_axis:
        hint = f"{upright[0][1]}-up read as {up_axis}-up? (the person stands along the log's {upright[0]} axis)"
    elif upright:
        hint = f"the person stands along the log's {upright[0]} axis, not +{up_axis}: check up_axis and the lab's axes"
    else:
        hint = "landmarks in no upright order: mislabelled markers?"
    raise InputError(f"{where}: person {name!r} is not upright ({found}): {hint}")
