"""`mocap-ioc learn DIR4 --segment DIR3 -o DIR5`: the `weights` table and metrics, by one of two learners.

Demonstrations are split by reach (sub-demonstrations of one reach are not independent): a fraction
``holdout`` of the reaches is held out, scored, and left for ``evaluate`` to replan; the weights are
learned on the rest. The split is drawn from ``seed`` alone. Both learners report weights on the
simplex over features normalised by the spread of their sampled differences (the `features` table).

* ``method: matching`` (default): trajectory matching (``pipeline.ioc.matching``) on the segment
  output's whole training reaches. J has local minima within ~0.3 % of each other, some of them far
  from the demonstrators' weights (joint jerk alone); of the minima within ``select_tolerance`` of the
  lowest J, the one whose plans (``pipeline.planning.reach``, the planner ``evaluate`` uses) come
  closest to the training reaches (mean DTW) is kept. Held-out NLL: the Gaussian error model's, per
  joint value, of the held-out whole reaches.
* ``method: pi_irl``: PI-IRL on the sampled features; it needs demonstrations stationary to ~0.01°,
  which retargeted ones are not (README, results).
"""

from __future__ import annotations

import argparse
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd
from tqdm import tqdm

from pipeline.errors import InputError
from pipeline.evaluation import reach_errors
from pipeline.features import FEATURE_NAMES
from pipeline.io.store import read_table, write_json_atomic, write_table
from pipeline.ioc import feature_differences, negative_log_likelihood, pi_irl
from pipeline.ioc.matching import MatchingRun, build_demo, fit_matching, freeze_pelvis, matching_loss, noise_std
from pipeline.ioc.normalise import difference_normaliser
from pipeline.planning.reach import PLANNER_DEFAULTS, plan_reach
from pipeline.stages.params import add_params_arguments, params_from_args
from pipeline.stages.sample import contexts_by_demo, demo_arrays

DEFAULTS = {
    "method": "matching",  # "matching" or "pi_irl"
    "holdout": 0.25,  # fraction of reaches held out
    "seed": 0,
    "lam": 1e-4,  # pi_irl: λ as a fraction of λ_max (pipeline.ioc.pi_irl.DEFAULT_LAM)
    "max_iter": 1000,  # pi_irl: L-BFGS iterations
    "trim": [2, 6],  # matching: waypoints dropped at the start and the end of a reach (see below)
    "offset_std_deg": 5.0,  # matching: prior std of a subject's constant joint offset
    "noise_floor_deg": 0.01,  # matching: least per-joint error std, the model's own resolution
    "kink_step": 0.01,  # matching: rad, width of the differences modelling displacement and discomfort
    "matching_iterations": 150,  # matching: L-BFGS iterations per start
    "select_tolerance": 0.02,  # matching: minima with J within this fraction of the lowest are compared by plans
    "select_max_reaches": 20,  # matching: training reaches planned per compared minimum
    "workers": 2,  # matching: processes for the starts and the plans
    **PLANNER_DEFAULTS,  # matching: the planner of the comparison
}
METHODS = ("matching", "pi_irl")
#: the starts of the multi-start search: uniform weights and each smoothness feature (nearly) alone
START_FEATURES = tuple(name for name in FEATURE_NAMES if name.startswith("smoothness/"))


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


def learn(features_path: Path, out_dir: Path, params: dict, segment_dir: Path | None = None,
          progress: bool = False) -> dict:
    method = params["method"]
    if method not in METHODS:
        raise InputError(f"learn.method: expected one of {', '.join(METHODS)}, got {method!r}")
    inputs = [features_path]
    if method == "matching":
        check_matching_params(params)
        if segment_dir is None:
            raise InputError("learn.method matching needs the segment output (--segment DIR)")
        inputs += [segment_dir / f"{name}.parquet" for name in ("demos", "contexts", "reaches")]
    for p in inputs:
        if not p.exists():
            raise InputError(f"{p}: not found (run `mocap-ioc {'sample' if p == features_path else 'segment'}` first)")
    ids, reach, phi = features_array(read_table(features_path, contract="features").to_pandas(), str(features_path))
    held = split_reaches(reach, float(params["holdout"]), int(params["seed"]))
    test = np.isin(reach, held)
    if not (~test).any():
        raise InputError(f"{features_path}: no demonstration left to learn from")
    if method == "pi_irl":
        weights, curve, metrics = _pi_irl(phi, test, params)
    else:
        weights, curve, metrics = _matching(phi[~test], held, segment_dir, params, progress)
    metrics |= {"method": method, "heldout_reaches": [int(r) for r in held],
                "identifiable": [n for n, ok in zip(FEATURE_NAMES, weights["identifiable"]) if ok],
                "not_identifiable": [n for n, ok in zip(FEATURE_NAMES, weights["identifiable"]) if not ok]}
    out_dir.mkdir(parents=True, exist_ok=True)
    write_table(weights, out_dir / "weights.parquet", contract="weights", version="1", params=params, inputs=inputs)
    write_table(curve, out_dir / "learn_curve.parquet", contract="learn_curve", version="1", params=params,
                inputs=inputs)
    tmp = out_dir / ".learn_curve.csv.tmp"
    curve.to_csv(tmp, index=False)  # for `dvc plots`, which reads CSV
    tmp.replace(out_dir / "learn_curve.csv")
    write_json_atomic(metrics, out_dir / "learn_metrics.json")
    return metrics


def check_matching_params(params: dict) -> None:
    """Refuse matching parameters out of their range, naming the parameter, before any work."""
    trim = params["trim"]
    if not (isinstance(trim, (list, tuple)) and len(trim) == 2 and all(isinstance(t, int) and t >= 0 for t in trim)):
        raise InputError(f"learn.trim: expected two waypoint counts ≥ 0, e.g. [2, 6], got {trim!r}")
    for key, low, strict in (("offset_std_deg", 0, True), ("noise_floor_deg", 0, True), ("kink_step", 0, True),
                             ("select_tolerance", 0, False), ("matching_iterations", 1, False),
                             ("select_max_reaches", 1, False), ("workers", 1, False)):
        value = params[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)) or value < low or (strict and value == low):
            raise InputError(f"learn.{key}: expected a number {'>' if strict else '≥'} {low}, got {value!r}")


def _pi_irl(phi: np.ndarray, test: np.ndarray, params: dict) -> tuple[pd.DataFrame, pd.DataFrame, dict]:
    result = pi_irl(phi[~test], lam=float(params["lam"]), max_iter=int(params["max_iter"]))
    w_fit = result.temperature * result.weights_original  # the fitted w in the features' own units
    heldout_nll = float(negative_log_likelihood(w_fit, feature_differences(phi[test]))) if test.any() else None
    k = phi.shape[1] - 1
    weights = pd.DataFrame({"feature": list(FEATURE_NAMES), "weight": result.weights, "normaliser": result.normaliser,
                            "weight_original": result.weights_original, "identifiable": result.identifiable})
    curve = pd.DataFrame({"iteration": np.arange(1, len(result.loss_history) + 1), "loss": result.loss_history})
    metrics = {
        "loss": result.loss, "iterations": result.n_iterations, "grad_norm": result.grad_norm,
        "converged": result.converged, "message": result.message, "temperature": result.temperature,
        "lam": result.lam, "demos_train": int((~test).sum()), "demos_heldout": int(test.sum()),
        "samples_per_demo": k, "train_nll": float(negative_log_likelihood(w_fit, feature_differences(phi[~test]))),
        "heldout_nll": heldout_nll,
        # the reference: w = 0 gives every sample, the demonstration included, the same probability
        "uniform_nll": float(np.log(k + 1)),
    }
    return weights, curve, metrics


def _whole_reaches(segment_dir: Path, held: np.ndarray) -> dict:
    """The segment output's whole reaches (cut 0) with a partner, split into training and held out."""
    demos_path, contexts_path = segment_dir / "demos.parquet", segment_dir / "contexts.parquet"
    demos = read_table(demos_path, contract="demos").to_pandas()
    demos = demos[demos["cut"] == 0]
    if demos.empty:
        raise InputError(f"{demos_path}: no whole reach (cut 0) to learn from")
    contexts = contexts_by_demo(read_table(contexts_path, contract="contexts").to_pandas(), str(contexts_path))
    reaches = read_table(segment_dir / "reaches.parquet", contract="reaches").to_pandas().set_index("reach_id")
    ids, reach, q, dt = demo_arrays(demos, str(demos_path))
    ok = np.array([contexts.get(int(i)) is not None for i in ids])
    unknown = sorted(set(map(int, reach)) - set(reaches.index))
    if unknown:
        raise InputError(f"{segment_dir / 'reaches.parquet'}: no row for reach_id {unknown[:5]} of {demos_path}")
    subject = [(reaches.loc[int(r), "take"], reaches.loc[int(r), "active"]) for r in reach]
    out = {}
    for name, mask in (("train", ok & ~np.isin(reach, held)), ("heldout", ok & np.isin(reach, held))):
        idx = np.flatnonzero(mask)
        out[name] = {"q": q[idx], "dt": dt[idx], "ctx": [contexts[int(ids[i])] for i in idx],
                     "subject": [subject[i] for i in idx]}
    if not len(out["train"]["q"]):
        raise InputError(f"{demos_path}: no whole training reach with a partner to learn from")
    return out


def _matching(phi_train: np.ndarray, held: np.ndarray, segment_dir: Path, params: dict,
              progress: bool) -> tuple[pd.DataFrame, pd.DataFrame, dict]:
    # the same normaliser and identifiable features as PI-IRL's, from the sampled differences
    normaliser, identifiable = difference_normaliser(
        feature_differences(phi_train), magnitude=np.sqrt(np.mean(phi_train.reshape(-1, phi_train.shape[-1]) ** 2, axis=0)))
    features = np.flatnonzero(identifiable)
    data = _whole_reaches(segment_dir, held)
    trim = tuple(int(t) for t in params["trim"])
    windows = {name: [freeze_pelvis(x[trim[0]: x.shape[0] - trim[1]]) for x in part["q"]] for name, part in data.items()}
    # below the floor, the error is the model's (resampling, one Newton step), not the demonstrations'
    noise_var = np.maximum(noise_std(windows["train"]), np.deg2rad(float(params["noise_floor_deg"]))) ** 2
    subjects = sorted(set(data["train"]["subject"]))
    offset_std = np.deg2rad(float(params["offset_std_deg"]))

    def models(name):
        part = data[name]
        return [build_demo(x, c, float(dt), features, normaliser[features], subjects.index(s), noise_var,
                           kink_step=float(params["kink_step"]))
                for x, c, dt, s in tqdm(zip(windows[name], part["ctx"], part["dt"], part["subject"]),
                                        total=len(windows[name]), desc=f"learn: models ({name})", unit="reach",
                                        file=sys.stderr, disable=not progress) if s in subjects]

    train = models("train")
    starts = {"uniform": np.ones(len(features))}
    starts |= {name: np.eye(len(features))[list(features).index(FEATURE_NAMES.index(name))] + 1e-2
               for name in START_FEATURES if FEATURE_NAMES.index(name) in features}
    with tqdm(total=len(starts), desc="learn: matching starts", unit="start", file=sys.stderr,
              disable=not progress) as bar:
        runs = fit_matching(train, noise_var, len(subjects), starts, max_iter=int(params["matching_iterations"]),
                            offset_std=offset_std, workers=int(params["workers"]), progress=lambda run: bar.update(1))
    dtw = _planned_dtw(runs, data["train"], normaliser, features, params, progress)
    chosen = min(dtw, key=dtw.get)
    run = next(r for r in runs if r.start == chosen)

    weight = np.zeros(len(FEATURE_NAMES))
    weight[features] = run.weights
    weights = pd.DataFrame({"feature": list(FEATURE_NAMES), "weight": weight, "normaliser": normaliser,
                            "weight_original": weight / normaliser, "identifiable": identifiable})
    curve = pd.DataFrame({"iteration": np.arange(1, len(run.history) + 1), "loss": run.history})
    n_train = sum(d.y.size for d in train)
    _, _, offsets = matching_loss(run.weights, train, noise_var, len(subjects), offset_std)
    const = 0.5 * float(np.mean(np.log(2 * np.pi * noise_var)))  # the Gaussian's normalising term per value

    def nll(v, demos):  # per joint value, at the training offsets
        if not demos:
            return None
        loss, _, _ = matching_loss(v, demos, noise_var, len(subjects), offset_std, offsets=offsets)
        return 0.5 * (loss - float(np.sum(offsets**2)) / offset_std**2) / sum(d.y.size for d in demos) + const

    heldout = models("heldout")
    metrics = {
        "loss": run.loss / n_train, "iterations": len(run.history), "grad_norm": run.grad_norm,
        "converged": run.converged, "demos_train": len(train), "demos_heldout": len(heldout),
        "train_nll": nll(run.weights, train), "heldout_nll": nll(run.weights, heldout),
        # the reference: equal weights on the learnt features
        "uniform_nll": nll(np.full(len(features), 1.0 / len(features)), heldout),
        "noise_std_deg": [float(x) for x in np.rad2deg(np.sqrt(noise_var))],
        "offsets_deg": {f"{take}/{active}": [float(x) for x in np.rad2deg(o)] for (take, active), o in zip(subjects, offsets)},
        "starts": [{"start": r.start, "loss": r.loss / n_train, "planned_dtw_m": dtw.get(r.start),
                    "chosen": r.start == chosen,
                    "weights": {FEATURE_NAMES[f]: float(x) for f, x in zip(features, r.weights)}} for r in runs],
    }
    return weights, curve, metrics


def _plan_dtw(q, w, normaliser, ctx, dt, params, seed) -> float:
    plan = plan_reach(q, w, normaliser, ctx, dt, params, np.random.default_rng(seed))
    return reach_errors(plan, q, ctx.active_body)["dtw_m"]


def compared_minima(runs: list[MatchingRun], tolerance: float) -> list[MatchingRun]:
    """The runs whose J is within ``tolerance`` (a fraction) of the lowest, lowest J first, one per
    minimum: a run whose weights coincide with a lower one's (cosine > 0.999) reached the same minimum."""
    lowest = min(r.loss for r in runs)
    compared: list[MatchingRun] = []
    for r in sorted(runs, key=lambda r: r.loss):
        same = any(r.weights @ c.weights / np.linalg.norm(r.weights) / np.linalg.norm(c.weights) > 0.999
                   for c in compared)
        if r.loss <= lowest + tolerance * abs(lowest) and not same:
            compared.append(r)
    return compared


def _planned_dtw(runs, train: dict, normaliser: np.ndarray, features: np.ndarray, params: dict,
                 progress: bool) -> dict[str, float]:
    """Mean DTW (m) between the training reaches and their plans, for each of the ``compared_minima``."""
    compared = compared_minima(runs, float(params["select_tolerance"]))
    n = min(len(train["q"]), int(params["select_max_reaches"]))
    planner = {k: params[k] for k in PLANNER_DEFAULTS}
    jobs = []
    for r in compared:
        w = np.zeros(len(FEATURE_NAMES))
        w[features] = r.weights
        jobs += [(r.start, (train["q"][i], w, normaliser, train["ctx"][i], float(train["dt"][i]), planner,
                            [int(params["seed"]), i])) for i in range(n)]
    results: dict[str, list[float]] = {r.start: [] for r in compared}
    bar = tqdm(total=len(jobs), desc="learn: plans of the minima", unit="plan", file=sys.stderr, disable=not progress)
    workers = int(params["workers"])
    if workers > 1 and len(jobs) > 1:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            for (start, _), value in zip(jobs, pool.map(_plan_dtw, *zip(*(a for _, a in jobs)))):
                results[start].append(value)
                bar.update(1)
    else:
        for start, a in jobs:
            results[start].append(_plan_dtw(*a))
            bar.update(1)
    bar.close()
    return {start: float(np.mean(v)) for start, v in results.items()}


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("input", type=Path, help="sample output directory (features.parquet)")
    parser.add_argument("--segment", type=Path, default=None,
                        help="segment output directory (demos, contexts, reaches): needed by method matching")
    parser.add_argument("-o", "--output", type=Path, required=True, help="output directory")
    parser.add_argument("--quiet", action="store_true", help="no progress bars")
    add_params_arguments(parser, DEFAULTS)


def run(args: argparse.Namespace) -> int:
    params = params_from_args(args, DEFAULTS, "learn")
    path = args.input / "features.parquet"
    m = learn(path, args.output, params, segment_dir=args.segment, progress=not args.quiet)
    top = ", ".join(f"{n} {w:.3f}" for n, w in sorted(
        zip(FEATURE_NAMES, read_table(args.output / "weights.parquet").column("weight").to_pylist()),
        key=lambda x: -x[1])[:5])
    nll = m["heldout_nll"]
    print(f"learn ({m['method']}): {m['demos_train']} demos, {m['iterations']} iterations, loss {m['loss']:.4g}, "
          f"held-out NLL {nll if nll is None else round(nll, 4)} (uniform {m['uniform_nll']:.4g}); top weights: {top}")
    return 0
