"""Marker samples as they arrived → a dense frame × series grid, the first sample of a cell kept.

A numba kernel, in a module of its own so that ``pipeline.io.log_tables`` loads numba only when a log is read.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True)
def scatter_first(series_of_name, frame_of_message, message, name, xyz, n_frames, n_series):
    """Dense (F·S, 3) grid of marker positions; of several samples in one cell the first to arrive is kept.

    Returns the grid (NaN where unobserved), which cells were observed, the duplicates dropped and how many
    kept samples were NaN on the wire.
    """
    grid = np.full((n_frames * n_series, 3), np.nan)
    observed = np.zeros(n_frames * n_series, np.bool_)
    duplicates = 0
    nan = 0
    for k in range(name.size):
        s = series_of_name[name[k]]
        if s < 0:
            continue
        cell = frame_of_message[message[k]] * n_series + s
        if observed[cell]:
            duplicates += 1
            continue
        observed[cell] = True
        for j in range(3):
            grid[cell, j] = xyz[k, j]
        if np.isnan(xyz[k, 0]) or np.isnan(xyz[k, 1]) or np.isnan(xyz[k, 2]):
            nan += 1
    return grid, observed, duplicates, nan
