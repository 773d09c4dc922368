"""`mocap-ioc learn DIR4 -o DIR5`: PI-IRL on the `features` table → the `weights` table and metrics.

Demonstrations are split by reach (sub-demonstrations of one reach are not independent): a fraction
``holdout`` of the reaches is held out, scored by negative log-likelihood, and left for ``evaluate``
to replan; the weights are learned on the rest. The split is drawn from ``seed`` alone.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd

from pipeline.errors import InputError
from pipeline.features import FEATURE_NAMES
from pipeline.io.store import read_table, write_json_atomic, write_table
from pipeline.ioc import feature_differences, negative_log_likelihood, pi_irl
from pipeline.stages.params import add_params_arguments, params_from_args

DEFAULTS = {
    "lam": 1e-4,  # λ as a fraction of λ_max (pipeline.ioc.pi_irl.DEFAULT_LAM)
    "holdout": 0.25,  # fraction of reaches held out
    "seed": 0,
    "max_iter": 1000,
}


def split_reaches(reach_ids: np.ndarray, holdout: float, seed: int) -> np.ndarray:
    """The held-out reach ids: a seeded random fraction ``holdout`` of the distinct reaches (at least one
    when there are two or more, none when there is one)."""
    reaches = np.unique(reach_ids)
    if not 0.0 <= holdout < 1.0:
        raise InputError(f"learn.holdout: expected a fraction in [0, 1), got {holdout}")
    n_out = int(round(holdout * len(reaches)))
    if holdout > 0 and len(reaches) >= 2:
        n_out = min(max(n_out, 1), len(reaches) - 1)
    rng = np.random.default_rng(seed)
    return np.sort(rng.choice(reaches, size=n_out, replace=False)) if n_out else np.array([], dtype=reaches.dtype)


def features_array(features: pd.DataFrame, source: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """demo ids (D,), reach ids (D,), Φ (D, K+1, F) from the features table."""
    missing = [c for c in ("demo_id", "reach_id", "sample", *FEATURE_NAMES) if c not in features.columns]
    if missing:
        raise InputError(f"{source}: missing column(s) {', '.join(missing[:5])}")
    features = features.sort_values(["demo_id", "sample"])
    ids, counts = np.unique(features["demo_id"].to_numpy(), return_counts=True)
    if len(ids) == 0:
        raise InputError(f"{source}: no demonstrations")
    if np.any(counts != counts[0]):
        raise InputError(f"{source}: demos have different sample counts ({counts.min()}..{counts.max()})")
    if features["sample"].to_numpy().reshape(len(ids), -1)[:, 0].any():
        raise InputError(f"{source}: every demo needs its sample 0 (the demonstration)")
    phi = features[list(FEATURE_NAMES)].to_numpy(dtype=float).reshape(len(ids), counts[0], len(FEATURE_NAMES))
    reach = features["reach_id"].to_numpy().reshape(len(ids), -1)[:, 0]
    return ids, reach, phi


def learn(features_path: Path, out_dir: Path, params: dict) -> dict:
    ids, reach, phi = features_array(read_table(features_path, contract="features").to_pandas(), str(features_path))
    held = split_reaches(reach, float(params["holdout"]), int(params["seed"]))
    test = np.isin(reach, held)
    if not (~test).any():
        raise InputError(f"{features_path}: no demonstration left to learn from")
    result = pi_irl(phi[~test], lam=float(params["lam"]), max_iter=int(params["max_iter"]))
    w_fit = result.temperature * result.weights_original  # the fitted w in the features' own units
    heldout_nll = float(negative_log_likelihood(w_fit, feature_differences(phi[test]))) if test.any() else None
    train_nll = float(negative_log_likelihood(w_fit, feature_differences(phi[~test])))
    k = phi.shape[1] - 1
    weights = pd.DataFrame({
        "feature": list(FEATURE_NAMES),
        "weight": result.weights,
        "normaliser": result.normaliser,
        "weight_original": result.weights_original,
        "identifiable": result.identifiable,
    })
    out_dir.mkdir(parents=True, exist_ok=True)
    write_table(weights, out_dir / "weights.parquet", contract="weights", version="1", params=params,
                inputs=[features_path])
    curve = pd.DataFrame({"iteration": np.arange(1, len(result.loss_history) + 1), "loss": result.loss_history})
    write_table(curve, out_dir / "learn_curve.parquet", contract="learn_curve", version="1", params=params,
                inputs=[features_path])
    tmp = out_dir / ".learn_curve.csv.tmp"
    curve.to_csv(tmp, index=False)  # for `dvc plots`, which reads CSV
    tmp.replace(out_dir / "learn_curve.csv")
    metrics = {
        "loss": result.loss, "iterations": result.n_iterations, "grad_norm": result.grad_norm,
        "converged": result.converged, "message": result.message, "temperature": result.temperature,
        "lam": result.lam, "demos_train": int((~test).sum()), "demos_heldout": int(test.sum()),
        "samples_per_demo": k, "train_nll": train_nll, "heldout_nll": heldout_nll,
        # the reference: w = 0 gives every sample, the demonstration included, the same probability
        "uniform_nll": float(np.log(k + 1)),
        "heldout_reaches": [int(r) for r in held],
        "identifiable": [n for n, ok in zip(FEATURE_NAMES, result.identifiable) if ok],
        "not_identifiable": [n for n, ok in zip(FEATURE_NAMES, result.identifiable) if not ok],
    }
    write_json_atomic(metrics, out_dir / "learn_metrics.json")
    return metrics


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("input", type=Path, help="sample output directory (features.parquet)")
    parser.add_argument("-o", "--output", type=Path, required=True, help="output directory")
    add_params_arguments(parser, DEFAULTS)


def run(args: argparse.Namespace) -> int:
    params = params_from_args(args, DEFAULTS, "learn")
    path = args.input / "features.parquet"
    if not path.exists():
        raise InputError(f"{path}: not found (run `mocap-ioc sample` first)")
    m = learn(path, args.output, params)
    top = ", ".join(f"{n} {w:.3f}" for n, w in sorted(
        zip(FEATURE_NAMES, read_table(args.output / "weights.parquet").column("weight").to_pylist()),
        key=lambda x: -x[1])[:5])
    print(f"learn: {m['demos_train']} demos, {m['iterations']} iterations, loss {m['loss']:.4g}, "
          f"held-out NLL {m['heldout_nll'] if m['heldout_nll'] is None else round(m['heldout_nll'], 4)} "
          f"(uniform {m['uniform_nll']:.4g}); top weights: {top}")
    return 0
