"""Learned weights against the true ones of a synthetic take.

The learner weighs normalised features Φ/n, so weights w* on the raw features correspond to w* ⊙ n; the
agreement is cos(w, w* ⊙ n) over the identifiable features (the others are not learned).
"""

from __future__ import annotations

import numpy as np


def weight_cosine(learned: np.ndarray, true: np.ndarray, normaliser: np.ndarray, identifiable: np.ndarray) -> float:
    """cos(w, w* ⊙ n) over ``identifiable``; 0 when either side is all zero there."""
    ok = np.asarray(identifiable, dtype=bool)
    w = np.asarray(learned, dtype=float)[ok]
    t = (np.asarray(true, dtype=float) * np.asarray(normaliser, dtype=float))[ok]
    if not np.any(w) or not np.any(t):
        return 0.0
    return float(w @ t / np.linalg.norm(w) / np.linalg.norm(t))
