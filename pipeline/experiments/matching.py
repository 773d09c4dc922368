"""Trajectory matching (``pipeline.ioc.matching``) on a segment output, scored against known weights.

It learns from the same demonstrations as the ``learn`` stage would — the training reaches of
``learn``'s split, in ``learn``'s normaliser and identifiable features (read from a learn output) — but
only the whole reaches (cut 0): the receding-horizon sub-demonstrations fit worse (their J at the true
weights is ~45 % above the whole reaches'). Speed-based boundaries run a few frames past the end of the
motion into the hold, and a window longer than the motion is not a plan of any cost, so ``trim``
waypoints are dropped at each end first.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from pipeline.errors import InputError
from pipeline.features import FEATURE_NAMES
from pipeline.io.store import read_table
from pipeline.ioc.matching import MatchingResult, build_demo, fit_matching, freeze_pelvis, noise_std
from pipeline.stages.learn import split_reaches
from pipeline.stages.sample import contexts_by_demo, demo_arrays

#: the starts of the multi-start search: uniform weights and each smoothness feature alone (a start on
#: one feature reaches other minima than uniform weights; the lowest J decides).
START_FEATURES = tuple(name for name in FEATURE_NAMES if name.startswith("smoothness/"))


def matching_from_segment(segment: Path, learn: Path, holdout: float, seed: int, trim: tuple[int, int] = (2, 6),
                          max_iter: int = 150, progress=None) -> tuple[MatchingResult, pd.DataFrame]:
    """The matching fit on ``segment``'s whole training reaches, and the learn output's weights table
    whose normaliser and identifiable features it used."""
    demos = read_table(segment / "demos.parquet").to_pandas()
    demos = demos[demos["cut"] == 0]
    contexts = contexts_by_demo(read_table(segment / "contexts.parquet").to_pandas(), str(segment / "contexts.parquet"))
    reaches = read_table(segment / "reaches.parquet").to_pandas().set_index("reach_id")
    weights = read_table(learn / "weights.parquet").to_pandas()
    ids, reach, q, dt = demo_arrays(demos, str(segment / "demos.parquet"))
    keep = np.flatnonzero([contexts[int(i)] is not None for i in ids])
    keep = keep[~np.isin(reach[keep], split_reaches(reach[keep], holdout, seed))]
    if len(keep) == 0:
        raise InputError(f"{segment}: no whole training reach with a partner to learn from")
    lo, hi = trim
    q = np.stack([freeze_pelvis(x[lo: x.shape[0] - hi]) for x in q[keep]])
    identifiable = weights["identifiable"].to_numpy(dtype=bool)
    normaliser = weights["normaliser"].to_numpy(dtype=float)
    features = np.flatnonzero(identifiable)
    noise_var = noise_std(list(q)) ** 2
    subject_keys = [(reaches.loc[int(r), "take"], reaches.loc[int(r), "active"]) for r in reach[keep]]
    subjects = sorted(set(subject_keys))
    models = []
    for x, i, key in zip(q, keep, subject_keys):
        models.append(build_demo(x, contexts[int(ids[i])], float(dt[i]), features, normaliser[features],
                                 subjects.index(key), noise_var))
        if progress:
            progress("model", None)
    starts = {"uniform": np.ones(len(features))}
    starts |= {name: np.eye(len(features))[list(features).index(FEATURE_NAMES.index(name))] + 1e-2
               for name in START_FEATURES if FEATURE_NAMES.index(name) in features}
    result = fit_matching(models, noise_var, len(subjects), starts, max_iter=max_iter, progress=progress)
    return result, weights


def with_weights(weights: pd.DataFrame, learned: np.ndarray) -> pd.DataFrame:
    """``weights`` (a learn output's table) with its identifiable features' weights set to ``learned``."""
    out = weights.copy()
    out["weight"] = 0.0
    out.loc[out["identifiable"].to_numpy(dtype=bool), "weight"] = learned
    return out
