"""Bridging short occlusions of a marker by interpolation; longer gaps stay missing.

A gap is a run of frames where a point is missing between two frames where it is seen. If the missing span,
from the last sighting to the next minus one frame period, is at most ``max_gap_s``, the point is
interpolated linearly across it; a marker moves little in 0.1 s and a straight line is what IK would
otherwise infer from the other markers with less certainty. Gaps at the start or end of a take are not bridged.
"""

from __future__ import annotations

import numpy as np


def bridge_gaps(x: np.ndarray, time_ns: np.ndarray, max_gap_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Points (n, P, 3) with NaN where missing → (bridged points, (n, P) mask of the frames filled in)."""
    x = np.array(x, dtype=float, copy=True)
    t = np.asarray(time_ns, dtype=np.int64)
    n, p = x.shape[:2]
    filled = np.zeros((n, p), dtype=bool)
    if n < 3:
        return x, filled
    period = float(np.median(np.diff(t)))
    seen = np.isfinite(x).all(axis=-1)
    for m in range(p):
        s = seen[:, m]
        if s.all() or not s.any():
            continue
        idx = np.flatnonzero(s)
        before, after = idx[:-1], idx[1:]
        gap = after - before > 1
        before, after = before[gap], after[gap]
        span = (t[after] - t[before] - period) * 1e-9
        for a, b in zip(before[span <= max_gap_s + 1e-9], after[span <= max_gap_s + 1e-9]):
            u = ((t[a + 1 : b] - t[a]) / (t[b] - t[a]))[:, None]
            x[a + 1 : b, m] = (1 - u) * x[a, m] + u * x[b, m]
            filled[a + 1 : b, m] = True
    return x, filled
