"""`mocap-ioc learn DIR4 --segment DIR3 -o DIR5`: the `weights` table and metrics, by one of two learners.

Demonstrations are split by reach (sub-demonstrations of one reach are not independent): a fraction
``holdout`` of the reaches is held out, scored, and left for ``evaluate`` to replan; the weights are
learned on the rest. The split is drawn from ``seed`` alone. Both learners report weights on the
simplex over features normalised by the spread of their sampled differences (the `features` table).

* ``method: matching`` (default): trajectory matching on the segment output's whole training reaches
  (of the features it needs only the normaliser's moments, summed as it reads them take by take),
  ``pipeline.ioc.trajectory_matching.fit_matching``: a multi-start search of J, and of the minima
  within ``select_tolerance`` of the lowest J the one whose plans come closest to the training reaches
  (a race: a minimum whose plans are ``select_race_z`` standard errors worse is planned no more).
  With ``bootstrap: B`` > 0, J is minimised again on B resamples of the training reaches (of the people
  when there are ≥ 3), each from the chosen minimum: the weights table gets the percentile interval
  ``weight_lo``/``weight_hi`` at ``bootstrap_level`` (``pipeline.ioc.bootstrap``).
* ``method: pi_irl``: PI-IRL on the sampled features (``pipeline.ioc.pi_irl``), fitted on their ΔΦ written
  take by take to files and memory-mapped (``heldout_differences``); it needs demonstrations stationary to
  ~0.01°, which retargeted ones are not (README, results).

The science is imported when the stage runs, so ``mocap-ioc learn --help`` starts at once.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Protocol, TypeVar

import numpy as np

from pipeline.errors import InputError
from pipeline.io.params_spec import check_section, stage_defaults
from pipeline.planning.settings import PLANNER_DEFAULTS
from pipeline.stages.params import add_params_arguments, params_from_args

if TYPE_CHECKING:
    from pipeline.ioc import DifferenceMoments

#: learn's section and the shared planner section (the selection's plans), as pipeline.io.params_spec states them
DEFAULTS = stage_defaults("learn")
METHODS = ("matching", "pi_irl")
PLANNER_KEYS = tuple(PLANNER_DEFAULTS)


def split_reaches(reach_ids: np.ndarray, holdout: float, seed: int) -> np.ndarray:
    """The held-out reach ids: a seeded random fraction ``holdout`` of the distinct reaches (at least one
    when there are two or more, none when there is one)."""
    reaches = np.unique(reach_ids)
    if not 0.0 <= holdout < 1.0:
        raise InputError(f"learn.holdout: expected a fraction in [0, 1), got {holdout}")
    n_out = round(holdout * len(reaches))
    if holdout > 0 and len(reaches) >= 2:
        n_out = min(max(n_out, 1), len(reaches) - 1)
    rng = np.random.default_rng(seed)
    return np.sort(rng.choice(reaches, size=n_out, replace=False)) if n_out else np.array([], dtype=reaches.dtype)


def learn(
    features_path: Path, out_dir: Path, params: dict, segment_dir: Path | None = None, progress: bool = False
) -> dict:
    """Read the tables, learn by ``params["method"]``, then publish weights, curve and metrics together."""
    from pipeline.io.lineage import check_made_from
    from pipeline.io.store import column_values, publishing, read_table

    params = {**params, **check_section("learn", params)}  # also when called with a hand-made mapping
    method = params["method"]
    inputs = [features_path]
    if method == "matching":
        if segment_dir is None:
            raise InputError("learn.method matching needs the segment output (--segment DIR)")
        inputs += [segment_dir / f"{name}.parquet" for name in ("demos", "contexts", "reaches")]
    for p in inputs:
        if not p.exists():
            raise InputError(f"{p}: not found (run `mocap-ioc {'sample' if p == features_path else 'segment'}` first)")
    held = split_reaches(
        np.asarray(column_values(features_path, "reach_id"), dtype=np.int64),
        float(params["holdout"]),
        int(params["seed"]),
    )
    with publishing(out_dir, params, inputs) as pub:
        if method == "pi_irl":
            # its likelihood sums over every ΔΦ at each evaluation: they wait memory-mapped in the staging area,
            # which a killed run's next one removes
            with pub.scratch() as scratch:
                split = heldout_differences(features_path, held, scratch)
                try:
                    weights, curve, metrics = _pi_irl(split, params)
                except InputError as exc:  # what in the differences is wrong: name the table they came from
                    raise InputError(f"{features_path}: {exc}") from exc
        else:
            moments = training_moments(features_path, held)
            tables = {
                name: read_table(segment_dir / f"{name}.parquet", contract=name).to_pandas()
                for name in ("demos", "contexts", "reaches")
            }
            segment = [segment_dir / "demos.parquet", segment_dir / "contexts.parquet"]
            check_made_from(features_path, segment, made="sampled", role="SAMPLE_DIR")
            weights, curve, metrics = _matching(moments, held, tables, segment_dir, params, progress)
        metrics |= {
            "method": method,
            "heldout_reaches": [int(r) for r in held],
            "identifiable": [n for n, ok in zip(weights["feature"], weights["identifiable"]) if ok],
            "not_identifiable": [n for n, ok in zip(weights["feature"], weights["identifiable"]) if not ok],
        }
        pub.table("weights", weights)
        pub.table("learn_curve", curve)
        pub.file("learn_curve.csv", curve)  # for `dvc plots`, which reads CSV
        pub.file("learn_metrics.json", metrics)
    return metrics


class _Blocks(Protocol):
    def add(self, reach: np.ndarray, phi: np.ndarray) -> None: ...


_B = TypeVar("_B", bound=_Blocks)


def demos_in_order(features_path: Path, start: Callable[[], _B]) -> _B:
    """Give the features table's demonstrations, in its demo id order, to ``add(reach, phi)`` of ``start()``, one
    take at a time (reach ids (D,), Φ (D, K+1, F)), and return that ``start()``. A table whose takes' demo ids
    interleave, or that has no take, is read whole, and given to a fresh ``start()`` in one block."""
    from pipeline.io.store import column_values, read_table, read_take, record_table
    from pipeline.ioc.sampling import features_array

    record_table(features_path)
    blocks, first, last = start(), None, None
    for take in column_values(features_path, "take"):
        table = read_take(features_path, take, contract="features").to_pandas()
        ids, reach, phi = features_array(table, f"{features_path} (take {take})")
        if last is not None and ids[0] <= last:
            break
        if first is not None and phi.shape[1] != first[1]:
            raise InputError(f"{features_path}: demo {ids[0]} has {phi.shape[1]} samples, demo {first[0]} {first[1]}")
        first, last = first or (ids[0], phi.shape[1]), ids[-1]
        blocks.add(reach, phi)
    else:
        if last is not None:
            return blocks
    _, reach, phi = features_array(read_table(features_path, contract="features").to_pandas(), str(features_path))
    blocks = start()
    blocks.add(reach, phi)
    return blocks


class _TrainingMoments:
    def __init__(self, held: np.ndarray) -> None:
        self.held, self.moments = held, None

    def add(self, reach: np.ndarray, phi: np.ndarray) -> None:
        from pipeline.ioc import difference_moments

        train = ~np.isin(reach, self.held)
        if train.any():
            self.moments = difference_moments(phi[train], self.moments)


def training_moments(features_path: Path, held: np.ndarray) -> DifferenceMoments:
    """The :class:`~pipeline.ioc.DifferenceMoments` of the features table's training demonstrations (those of
    the reaches not ``held``), read one take at a time (:func:`demos_in_order`): in demo id order, the whole
    table's, the sums are its bits."""
    moments = demos_in_order(features_path, lambda: _TrainingMoments(held)).moments
    if moments is None:
        raise InputError(f"{features_path}: no demonstration left to learn from")
    return moments


class _SplitDifferences:
    """ΔΦ of the training and of the held-out demonstrations, each in its own file: the split then copies no
    more than a take (``phi[train]`` of the whole table would be a copy of it)."""

    def __init__(self, held: np.ndarray, folder: Path) -> None:
        from pipeline.ioc.difference_file import DifferenceFile

        self.held = held
        self.train, self.heldout = DifferenceFile(folder), DifferenceFile(folder)

    def add(self, reach: np.ndarray, phi: np.ndarray) -> None:
        out = np.isin(reach, self.held)
        self.train.add(phi[~out])
        self.heldout.add(phi[out])


def heldout_differences(features_path: Path, held: np.ndarray, folder: Path) -> _SplitDifferences:
    """The features table's ΔΦ, split into the training demonstrations and those of the ``held`` reaches, read
    one take at a time (:func:`demos_in_order`) into files in ``folder``: in demo id order, the bytes of the
    whole table's."""
    split = demos_in_order(features_path, lambda: _SplitDifferences(held, folder))
    if not split.train.demos:
        raise InputError(f"{features_path}: no demonstration left to learn from")
    return split


def _pi_irl(split: _SplitDifferences, params: dict) -> tuple:
    import pandas as pd

    from pipeline.features import FEATURE_NAMES
    from pipeline.ioc import negative_log_likelihood, pi_irl_from_differences

    train, heldout = split.train.array(), split.heldout.array()
    assert train is not None  # heldout_differences refuses a split without training demonstrations
    result = pi_irl_from_differences(
        train, lam=float(params["lam"]), max_iter=int(params["max_iter"]), magnitude=split.train.magnitude()
    )
    w_fit = result.temperature * result.weights_original  # the fitted w in the features' own units
    heldout_nll = None if heldout is None else float(negative_log_likelihood(w_fit, heldout))
    k = train.shape[1]
    weights = pd.DataFrame(
        {
            "feature": list(FEATURE_NAMES),
            "weight": result.weights,
            "normaliser": result.normaliser,
            "weight_original": result.weights_original,
            "identifiable": result.identifiable,
            # no bootstrap for PI-IRL (it needs demonstrations stationary to ~0.01°, see the README)
            "weight_lo": np.nan,
            "weight_hi": np.nan,
        }
    )
    curve = pd.DataFrame({"iteration": np.arange(1, len(result.loss_history) + 1), "loss": result.loss_history})
    metrics = {
        "loss": result.loss,
        "iterations": result.n_iterations,
        "grad_norm": result.grad_norm,
        "converged": result.converged,
        "message": result.message,
        "temperature": result.temperature,
        "lam": result.lam,
        "demos_train": len(train),
        "demos_heldout": 0 if heldout is None else len(heldout),
        "samples_per_demo": k,
        "train_nll": float(negative_log_likelihood(w_fit, train)),
        "heldout_nll": heldout_nll,
        # the reference: w = 0 gives every sample, the demonstration included, the same probability
        "uniform_nll": float(np.log(k + 1)),
    }
    return weights, curve, metrics


def _matching(
    moments: DifferenceMoments, held: np.ndarray, tables: dict, segment_dir: Path, params: dict, progress: bool
) -> tuple:
    import sys

    import pandas as pd
    from tqdm import tqdm

    from pipeline.features import FEATURE_NAMES
    from pipeline.ioc.trajectory_matching import (
        MatchingSettings,
        fit_matching,
        whole_reaches,
    )

    train, heldout = whole_reaches(
        tables["demos"],
        tables["contexts"],
        tables["reaches"],
        held,
        tuple(str(segment_dir / f"{n}.parquet") for n in ("demos", "contexts", "reaches")),
    )
    settings = MatchingSettings(
        trim=tuple(int(t) for t in params["trim"]),
        offset_std_deg=float(params["offset_std_deg"]),
        noise_floor_deg=float(params["noise_floor_deg"]),
        kink_step=float(params["kink_step"]),
        iterations=int(params["matching_iterations"]),
        select_tolerance=float(params["select_tolerance"]),
        select_max_reaches=int(params["select_max_reaches"]),
        select_min_reaches=int(params["select_min_reaches"]),
        select_race_z=float(params["select_race_z"]),
        start_reaches=int(params["start_reaches"]),
        workers=int(params["workers"]),
        executor=str(params["executor"]),
        scheduler=str(params["scheduler"] or ""),
        seed=int(params["seed"]),
        planner={k: params[k] for k in PLANNER_KEYS},
        bootstrap=int(params["bootstrap"]),
        bootstrap_level=float(params["bootstrap_level"]),
        bootstrap_unit=str(params["bootstrap_unit"]),
        refine=str(params["refine"]),
        refine_iterations=int(params["refine_iterations"]),
        refine_boundary_iterations=int(params["refine_boundary_iterations"]),
        refine_boundary=str(params["refine_boundary"]),
        refine_polish=int(params["refine_polish"]),
        refine_max_reaches=int(params["refine_max_reaches"]),
    )
    bars = []

    def bar(stage: str, total: int):
        bars.append(tqdm(total=total, desc=f"learn: matching {stage}", file=sys.stderr, disable=not progress))
        return lambda _: bars[-1].update(1)

    try:
        result = fit_matching(moments, train, heldout, settings, progress=bar)
    finally:
        for b in bars:
            b.close()
    features = np.flatnonzero(result.identifiable)
    weights = pd.DataFrame(
        {
            "feature": list(FEATURE_NAMES),
            "weight": result.weights,
            "normaliser": result.normaliser,
            "weight_original": result.weights / result.normaliser,
            "identifiable": result.identifiable,
            "weight_lo": result.weight_lo if result.weight_lo is not None else np.nan,
            "weight_hi": result.weight_hi if result.weight_hi is not None else np.nan,
        }
    )
    run = result.run
    curve = pd.DataFrame({"iteration": np.arange(1, len(run.history) + 1), "loss": run.history})
    metrics = {
        "loss": result.loss,
        "iterations": len(run.history),
        "grad_norm": run.grad_norm,
        "converged": run.converged,
        "demos_train": result.n_train,
        "demos_heldout": result.n_heldout,
        "train_nll": result.train_nll,
        "heldout_nll": result.heldout_nll,
        # the reference: equal weights on the learnt features
        "uniform_nll": result.uniform_nll,
        "noise_std_deg": [float(x) for x in np.rad2deg(result.noise_std)],
        "bootstrap": {
            "resamples": int(params["bootstrap"]),
            "level": float(params["bootstrap_level"]),
            "unit": result.bootstrap_unit,
            "iterations": [len(r.history) for r in result.bootstrap_runs or []],
            "converged": sum(r.converged for r in result.bootstrap_runs or []),
        },
        "refine": None
        if result.refinement is None
        else {
            "start_loss": result.refinement.start_loss,
            "loss": result.refinement.loss,
            "steps": [
                {
                    "boundary": st.boundary,
                    "iteration": st.iteration,
                    "fraction": st.fraction,
                    "loss": st.loss,
                    "accepted": st.accepted,
                }
                for st in result.refinement.steps
            ],
        },
        "offsets_deg": {
            f"{take}/{active}": [float(x) for x in np.rad2deg(o)]
            for (take, active), o in zip(result.subjects, result.offsets)
        },
        "starts": [
            {
                "start": r.start,
                "loss": r.loss / (r.n_values or result.n_values),
                "planned_dtw_m": result.planned_dtw.get(r.start),
                "planned_reaches": result.planned_reaches.get(r.start, 0),
                "chosen": r.start == result.chosen,
                "weights": {FEATURE_NAMES[f]: float(x) for f, x in zip(features, r.weights)},
            }
            for r in result.runs
        ],
    }
    return weights, curve, metrics


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("input", type=Path, help="sample output directory (features.parquet)")
    parser.add_argument(
        "--segment",
        type=Path,
        default=None,
        help="segment output directory (demos, contexts, reaches): needed by method matching",
    )
    parser.add_argument("-o", "--output", type=Path, required=True, help="output directory")
    parser.add_argument("--quiet", action="store_true", help="no progress bars")
    add_params_arguments(parser, DEFAULTS, "learn")


def _number(value, digits: str = ".4g") -> str:
    """A metric for the summary line; "n/a" when there was nothing to score (no held-out reach)."""
    return "n/a" if value is None else format(value, digits)


def run(args: argparse.Namespace) -> int:
    from pipeline.io.store import check_output_dir, read_table

    params = params_from_args(args, DEFAULTS, "learn")
    check_output_dir(args.output)  # refuse an unusable -o before the work, not after it
    m = learn(args.input / "features.parquet", args.output, params, segment_dir=args.segment, progress=not args.quiet)

    weights = read_table(args.output / "weights.parquet").to_pydict()
    print(summary(m, dict(zip(weights["feature"], weights["weight"]))))
    return 0


def summary(m: dict, weights: dict[str, float]) -> str:
    """The one line ``run`` prints: the metrics and the five largest weights."""
    top = ", ".join(f"{n} {w:.3f}" for n, w in sorted(weights.items(), key=lambda x: -x[1])[:5])
    return (
        f"learn ({m['method']}): {m['demos_train']} demos, {m['iterations']} iterations, loss {_number(m['loss'])}, "
        f"held-out NLL {_number(m['heldout_nll'])} (uniform {_number(m['uniform_nll'])}); top weights: {top}"
    )
