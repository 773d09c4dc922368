"""Where a lab's own cut of a reach lies in the trial, and how far detected boundaries are from it.

A lab that publishes its processed reaches (the UE ADL database's ``*angles.csv``: one row per frame of the
cut reach, starting with the fingertip speed) rarely says at which frame of the trial the cut starts. The
speed column says it: the cut is the window of the trial's own fingertip speed ``v`` that matches the lab's
speed ``u`` (length ``n``) best up to a scale ``k`` (the lab's speed need not be in m/s; the UE ADL one is a
central difference in mm, ``k ≈ 0.02 s·mm/m``), i.e. the offset ``o`` minimising
``min_k ‖k·v[o : o+n] − u‖² / ‖u‖²``. The cut's onset is frame ``o``, its offset ``o + n − 1``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Alignment:
    """The lab's cut in trial frames, the scale from the trial's speed to the lab's, and the match's
    relative residual ``‖k·v − u‖ / ‖u‖``."""

    onset: int
    offset: int
    scale: float
    residual: float


def align_reference(speed: np.ndarray, reference: np.ndarray) -> Alignment:
    """Best offset of ``reference (n,)`` (the lab's speed of the cut reach) in ``speed (T,)``, T ≥ n."""
    v, u = np.asarray(speed, dtype=float), np.asarray(reference, dtype=float)
    n = len(u)
    if n == 0 or len(v) < n:
        raise ValueError(f"reference of {n} frames does not fit in a speed signal of {len(v)} frames")
    windows = np.lib.stride_tricks.sliding_window_view(v, n)  # (T − n + 1, n)
    vu, vv = windows @ u, np.einsum("ij,ij->i", windows, windows)
    scale = np.where(vv > 0, vu / np.where(vv > 0, vv, 1.0), 0.0)
    residual = (u @ u - scale * vu) / (u @ u)  # ‖k v − u‖² / ‖u‖² at the best k
    o = int(np.argmin(residual))
    return Alignment(o, o + n - 1, float(scale[o]), float(np.sqrt(max(residual[o], 0.0))))


def boundary_errors(detected: list[tuple[int, int]], reference: tuple[int, int]) -> tuple[int, int] | None:
    """(onset, offset) differences in frames (detected − reference) of the detected movement that overlaps
    the reference most; None if none overlaps it (a missed reach)."""
    best, overlap = None, 0
    for start, end in detected:
        common = min(end, reference[1]) - max(start, reference[0]) + 1
        if common > overlap:
            best, overlap = (start - reference[0], end - reference[1]), common
    return best
