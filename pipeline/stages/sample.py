"""`mocap-ioc sample DIR3 -o DIR4`: K smooth perturbations per demonstration → the `features` table.

Reads ``demos.parquet`` and ``contexts.parquet`` (segment's output); writes ``features.parquet``
(demo_id, reach_id, take, sample, one column per feature; sample 0 is the demonstration) streamed in row
groups, and ``samples_view.parquet`` with the sampled trajectories of a few demos for Rerun. Demos are
sampled in worker processes, chunk by chunk in take order; each demo draws from its own generator
seeded by (seed, demo_id), so the table does not depend on the number of workers.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

import pipeline
from pipeline.errors import InputError
from pipeline.stages.params import add_params_arguments, params_from_args

if TYPE_CHECKING:
    import pandas as pd
    import pyarrow as pa

    from pipeline.features import Context

CONTRACT, VERSION = "features", "1"
DEFAULTS = {
    "k": 300,  # perturbations per demonstration
    "sigma": 1e-5,  # σ_j = sigma · range_j (see the recovery experiment's sweep)
    "n_modes": 10,  # perturb in the n smoothest modes of R⁻¹ (pipeline.ioc.sampling); null: all of them
    "held": 2,  # waypoints held fixed at each end (2: the end and its neighbour; see pipeline.ioc.sampling)
    "joints": "body",  # perturb the torso and arm only ("body"; people reach without stepping) or "all"
    "seed": 0,
    "workers": 2,
    "chunk": 32,  # demos per task and per Parquet row group
    "view_demos": 3,  # demos whose sampled trajectories are kept for viewing
    "view_samples": 30,
}


def demo_arrays(demos: pd.DataFrame, source: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """demo ids (D,), reach ids (D,), trajectories (D, N, 15) and time steps (D,) from the demos table."""
    from pipeline.human.joints import JOINT_NAMES

    missing = [c for c in ("demo_id", "reach_id", "i", "time_ns", *JOINT_NAMES) if c not in demos.columns]
    if missing:
        raise InputError(f"{source}: missing column(s) {', '.join(missing)}")
    demos = demos.sort_values(["demo_id", "i"])
    ids, counts = np.unique(demos["demo_id"].to_numpy(), return_counts=True)
    if len(ids) == 0:
        raise InputError(f"{source}: no demonstrations")
    if np.any(counts != counts[0]):
        raise InputError(f"{source}: demo {ids[np.argmax(counts != counts[0])]} has {counts[counts != counts[0]][0]} "
                         f"waypoints, others {counts[0]}")
    n = int(counts[0])
    q = demos[list(JOINT_NAMES)].to_numpy(dtype=float).reshape(len(ids), n, len(JOINT_NAMES))
    if not np.isfinite(q).all():
        bad = ids[~np.isfinite(q).all(axis=(1, 2))][0]
        raise InputError(f"{source}: demo {bad} has non-finite joint values")
    t = demos["time_ns"].to_numpy(dtype=np.int64).reshape(len(ids), n)
    dt = (t[:, -1] - t[:, 0]) / (n - 1) * 1e-9
    if np.any(dt <= 0):
        raise InputError(f"{source}: demo {ids[np.argmax(dt <= 0)]} does not advance in time")
    reach = demos["reach_id"].to_numpy().reshape(len(ids), n)[:, 0]
    return ids, reach, q, dt


def contexts_by_demo(contexts: pd.DataFrame, source: str) -> dict[int, Context | None]:
    """Context per demo id; None for a demo without a partner (it teaches nothing about the partner)."""
    from pipeline.features import Context
    from pipeline.segment.context import body_from_lengths, context_objects, context_passive

    if "demo_id" not in contexts.columns:
        raise InputError(f"{source}: missing column demo_id")
    out: dict[int, Context | None] = {}
    for _, row in contexts.iterrows():
        passive_q, passive_body = context_passive(row)
        if passive_body is None or not np.isfinite(passive_q).all():
            out[int(row["demo_id"])] = None
            continue
        _, objects = context_objects(row)
        out[int(row["demo_id"])] = Context(passive_q=passive_q, objects=objects,
                                           active_body=body_from_lengths(row, "active_body_"),
                                           passive_body=passive_body)
    return out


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


def sample(demos_path: Path, contexts_path: Path, reaches_path: Path | None, out_dir: Path, params: dict,
           progress: bool = True) -> dict:
    from concurrent.futures import ProcessPoolExecutor

    import pyarrow as pa
    import pyarrow.parquet as pq
    from tqdm import tqdm

    from pipeline.features import FEATURE_NAMES
    from pipeline.human.joints import MOTION_RANGE
    from pipeline.io.store import (
        METADATA_KEY,
        _atomic_target,
        contract_check,
        file_sha256,
        params_sha256,
        read_table,
        write_table,
    )
    from pipeline.ioc.sampling import PerturbationNoise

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
    keep = np.array([ctx[int(i)] is not None for i in ids])
    skipped = int((~keep).sum())
    ids, reach, q, dt, take = ids[keep], reach[keep], q[keep], dt[keep], take[keep]
    if len(ids) == 0:
        raise InputError(f"{contexts_path}: no demonstration has a partner in its context")
    order = np.lexsort((ids, take))  # take by take, as the partition of a larger run would be
    ids, reach, q, dt, take = ids[order], reach[order], q[order], dt[order], take[order]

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
    view = set(int(i) for i in ids[: int(params["view_demos"])])
    starts = range(0, len(ids), chunk)
    tasks = [(ids[s:s + chunk], q[s:s + chunk], dt[s:s + chunk], [ctx[int(i)] for i in ids[s:s + chunk]],
              k, sigma, noise, int(params["seed"]), view) for s in starts]

    out_dir.mkdir(parents=True, exist_ok=True)
    features_path = out_dir / "features.parquet"
    provenance = {"contract": CONTRACT, "version": VERSION, "params": params, "params_sha256": params_sha256(params),
                  "inputs": {str(p): file_sha256(p) for p in (demos_path, contexts_path)},
                  "package_version": pipeline.__version__}
    schema = _features_batch(ids[:1], reach[:1], take[:1], np.zeros((1, k + 1, len(FEATURE_NAMES)))).schema
    schema = schema.with_metadata({METADATA_KEY: json.dumps(provenance, default=str).encode()})
    tmp = _atomic_target(features_path)
    kept: dict[int, np.ndarray] = {}
    workers = max(1, int(params["workers"]))
    bar = tqdm(total=len(ids), desc="sample", unit="demo", file=sys.stderr, disable=not progress)
    try:
        with pq.ParquetWriter(tmp, schema) as writer:
            pool = ProcessPoolExecutor(max_workers=workers) if workers > 1 else None
            try:
                results = pool.map(_sample_chunk, tasks) if pool else map(_sample_chunk, tasks)
                for start, (phi, view_samples) in zip(starts, results):  # in order, row group by row group
                    part = slice(start, start + len(phi))
                    batch = _features_batch(ids[part], reach[part], take[part], phi)
                    writer.write_table(pa.Table.from_batches([batch]).cast(schema))
                    kept.update(view_samples)
                    bar.update(len(phi))
            finally:
                if pool:
                    pool.shutdown()
        contract_check(pq.read_table(tmp, columns=None).slice(0, 0), CONTRACT, str(features_path))
        os.replace(tmp, features_path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    finally:
        bar.close()
    write_table(view_table(kept), out_dir / "samples_view.parquet", contract="samples_view", version="1",
                params=params, inputs=[demos_path, contexts_path])
    return {"demos": len(ids), "skipped_without_partner": skipped, "k": k, "rows": len(ids) * (k + 1)}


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
        return pd.DataFrame({"demo_id": pd.Series(dtype="int64"), "sample": pd.Series(dtype="int64"),
                             "i": pd.Series(dtype="int64"), **{j: pd.Series(dtype=float) for j in JOINT_NAMES}})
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
    summary = sample(demos, contexts, args.input / "reaches.parquet", args.output, params)
    print(f"sample: {summary['demos']} demos × {summary['k'] + 1} samples → {args.output / 'features.parquet'}"
          + (f" ({summary['skipped_without_partner']} demos without a partner skipped)" if summary["skipped_without_partner"] else ""))
    return 0
