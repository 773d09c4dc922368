"""`mocap-ioc sample DIR3 -o DIR4`: K smooth perturbations per demonstration → the `features` table.

Reads ``demos.parquet`` and ``contexts.parquet`` (segment's output); writes ``features.parquet``
(demo_id, reach_id, take, sample, one column per feature; sample 0 is the demonstration) streamed in row
groups (with ``partitioned``: a dataset folder with one file per take, which ``pipeline.io.store.read_table``
reads back in one call; a rerun samples only the takes whose demos or contexts changed, and keeps the others'
files as they are), and ``samples_view.parquet`` with the sampled trajectories of a few demos for Rerun.
Demos are sampled chunk by chunk in take order on the executor (``pipeline.parallel``: worker processes, or a Dask
cluster); each demo draws from its own generator seeded by (seed, demo_id), so the table does not depend on
the number of workers or where they run.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from pipeline.errors import InputError
from pipeline.io.params_spec import defaults
from pipeline.stages.params import add_params_arguments, params_from_args

if TYPE_CHECKING:
    import pandas as pd
    import pyarrow as pa

CONTRACT = "features"
DEFAULTS = defaults("sample")  # pipeline.io.params_spec states them


def _sample_chunk(task):
    from pipeline.ioc.sampling import perturbation_features

    ids, q, dt, contexts, k, sigma, noise, seed, view = task
    phis, kept = [], {}
    for demo_id, demo, step, ctx in zip(ids, q, dt, contexts):
        rng = np.random.default_rng([seed, int(demo_id)])
        phi, samples = perturbation_features(demo, ctx, float(step), k, sigma, rng, noise, keep_samples=demo_id in view)
        phis.append(phi)
        if samples is not None:
            kept[int(demo_id)] = samples
    return np.stack(phis), kept


def _features_batch(ids, reach, take, phi) -> pa.RecordBatch:
    import pyarrow as pa

    from pipeline.features import FEATURE_NAMES

    d, s, f = phi.shape
    columns = {
        "demo_id": pa.array(np.repeat(ids, s).astype(np.int64)),
        "reach_id": pa.array(np.repeat(reach, s).astype(np.int64)),
        "take": pa.array(np.repeat(take, s).astype(str), pa.string()),
        "sample": pa.array(np.tile(np.arange(s, dtype=np.int64), d)),
    }
    flat = phi.reshape(d * s, f)
    columns.update({name: pa.array(flat[:, j]) for j, name in enumerate(FEATURE_NAMES)})
    return pa.RecordBatch.from_pydict(columns)


def sample(
    demos_path: Path, contexts_path: Path, reaches_path: Path | None, out_dir: Path, params: dict, progress: bool = True
) -> dict:
    from contextlib import closing

    from tqdm import tqdm

    from pipeline.features import FEATURE_NAMES, PARTNER_FEATURES
    from pipeline.human.joints import MOTION_RANGE
    from pipeline.io.store import combine_digests, current_partitions, partition_digests, publishing, read_table
    from pipeline.ioc.sampling import PerturbationNoise
    from pipeline.parallel import Executor, parallel_map
    from pipeline.segment.context_table import contexts_by_demo
    from pipeline.segment.tables import demo_arrays

    demos = read_table(demos_path).to_pandas()
    contexts = read_table(contexts_path).to_pandas()
    ids, reach, q, dt = demo_arrays(demos, str(demos_path))
    ctx = contexts_by_demo(contexts, str(contexts_path))
    missing = [i for i in ids if int(i) not in ctx]
    if missing:
        raise InputError(f"{contexts_path}: no context for demo {missing[0]} (and {len(missing) - 1} more)")
    take_of_reach = {}
    if reaches_path is not None and reaches_path.exists():
        reaches = read_table(reaches_path).to_pandas()
        take_of_reach = dict(zip(reaches["reach_id"], reaches["take"].astype(str)))
    take = np.array([take_of_reach.get(r, "") for r in reach], dtype=object)
    alone = int(sum(not ctx[int(i)].has_partner for i in ids))
    order = np.lexsort((ids, take))  # take by take, as the partition of a larger run would be
    ids, reach, q, dt, take = ids[order], reach[order], q[order], dt[order], take[order]
    digests, keep = None, set()
    if params["partitioned"]:  # the takes whose published partition these inputs would make again are kept
        take_of_demo = dict(zip(ids.tolist(), take))
        digests = combine_digests(
            partition_digests(demos, demos["demo_id"].map(take_of_demo)),
            partition_digests(contexts, contexts["demo_id"].map(take_of_demo)),
        )
        keep = current_partitions(out_dir / f"{CONTRACT}.parquet", CONTRACT, params, digests)

    k, chunk = int(params["k"]), int(params["chunk"])
    sigma = float(params["sigma"]) * MOTION_RANGE
    if params["joints"] == "body":
        sigma[:6] = 0.0
    elif params["joints"] != "all":
        raise InputError(f"sample.joints: expected 'body' or 'all', got {params['joints']!r}")
    try:
        noise = PerturbationNoise(q.shape[1], n_modes=params["n_modes"], held=params["held"])
    except InputError as exc:
        raise InputError(f"sample.{exc}") from exc
    view = {int(i) for i in ids[: int(params["view_demos"])]}
    # the demos of the takes not kept, and the viewed ones (their trajectories are not stored in the features)
    todo = np.flatnonzero(~np.isin(take, sorted(keep)) | np.isin(ids, sorted(view)))
    starts = range(0, len(todo), chunk)
    tasks = [
        (
            ids[todo[s : s + chunk]],
            q[todo[s : s + chunk]],
            dt[todo[s : s + chunk]],
            [ctx[int(i)] for i in ids[todo[s : s + chunk]]],
            k,
            sigma,
            noise,
            int(params["seed"]),
            view,
        )
        for s in starts
    ]

    schema = _features_batch(ids[:1], reach[:1], take[:1], np.zeros((1, k + 1, len(FEATURE_NAMES)))).schema
    kept: dict[int, np.ndarray] = {}
    bar = tqdm(total=len(todo), desc="sample", unit="demo", file=sys.stderr, disable=not progress)
    # closing: a failed run cancels the tasks not yet run instead of leaving the workers to finish the queue
    results = closing(parallel_map(_sample_chunk, [(t,) for t in tasks], Executor.from_params(params)))
    try:
        with publishing(out_dir, params, [demos_path, contexts_path]) as pub, results as chunks:
            if params["partitioned"]:
                stream = pub.stream_dataset(CONTRACT, schema, digests=digests, keep=keep)
            else:
                stream = pub.stream(CONTRACT, schema)
            with stream as write:
                for start, (phi, view_samples) in zip(starts, chunks):  # in order, row group by row group
                    part = todo[start : start + len(phi)]
                    new = ~np.isin(take[part], sorted(keep))
                    if new.any():
                        write(_features_batch(ids[part][new], reach[part][new], take[part][new], phi[new]))
                    kept.update(view_samples)
                    bar.update(len(phi))
            pub.table("samples_view", view_table(kept))
    finally:
        bar.close()
    return {
        "demos": len(ids),
        "kept_takes": sorted(keep),
        "without_partner": alone,
        "k": k,
        "rows": len(ids) * (k + 1),
        "not_identifiable": list(PARTNER_FEATURES) if alone == len(ids) else [],
    }


def view_table(kept: dict[int, np.ndarray], max_samples: int | None = None) -> pd.DataFrame:
    import pandas as pd

    from pipeline.human.joints import JOINT_NAMES

    rows = []
    for demo_id, samples in sorted(kept.items()):
        s, n, _ = samples.shape
        frame = pd.DataFrame(samples.reshape(s * n, -1), columns=list(JOINT_NAMES))
        frame.insert(0, "i", np.tile(np.arange(n), s))
        frame.insert(0, "sample", np.repeat(np.arange(s), n))
        frame.insert(0, "demo_id", demo_id)
        rows.append(frame)
    if not rows:
        return pd.DataFrame(
            {
                "demo_id": pd.Series(dtype="int64"),
                "sample": pd.Series(dtype="int64"),
                "i": pd.Series(dtype="int64"),
                **{j: pd.Series(dtype=float) for j in JOINT_NAMES},
            }
        )
    return pd.concat(rows, ignore_index=True)


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("input", type=Path, help="segment output directory (demos.parquet, contexts.parquet)")
    parser.add_argument("-o", "--output", type=Path, required=True, help="output directory")
    add_params_arguments(parser, DEFAULTS)


def run(args: argparse.Namespace) -> int:
    params = params_from_args(args, DEFAULTS, "sample")
    demos, contexts = args.input / "demos.parquet", args.input / "contexts.parquet"
    for p in (demos, contexts):
        if not p.exists():
            raise InputError(f"{p}: not found (run `mocap-ioc segment` first)")
    from pipeline.io.store import prepare_output_dir

    prepare_output_dir(args.output)  # refuse an unusable -o before the work, not after it
    summary = sample(demos, contexts, args.input / "reaches.parquet", args.output, params)
    print(
        f"sample: {summary['demos']} demos × {summary['k'] + 1} samples → {args.output / 'features.parquet'}"
        + (
            f" ({len(summary['kept_takes'])} takes kept as they were: their inputs did not change)"
            if summary["kept_takes"]
            else ""
        )
        + (
            f" ({summary['without_partner']} demos without a partner: their distance and visibility features "
            "are not identifiable and read 0)"
            if summary["without_partner"]
            else ""
        )
    )
    return 0
