"""Sample stage at scale: 1,000 demonstrations × K = 300 × 100 waypoints, time and peak memory.

Targets (issue 4): ≤ 60 s and ≤ 2 GB on a 2-core machine. The baseline, run in the same process, is
the same stage with one worker on a tenth of the demos; the ratio is the parallel throughput gain.
Peak memory is the largest resident set of this process and of any one worker (ru_maxrss).

    uv run python benchmarks/bench_sample.py [--demos 1000] [--k 300]
"""

from __future__ import annotations

import argparse
import resource
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq

from pipeline.human import DEFAULT_BODY, REST
from pipeline.human.joints import JOINT_NAMES
from pipeline.io.store import write_table
from pipeline.segment.context_table import context_row
from pipeline.stages.sample import DEFAULTS, sample


def make_inputs(directory: Path, n_demos: int, n_waypoints: int = 100) -> None:
    rng = np.random.default_rng(0)
    s = np.linspace(0, 1, n_waypoints)[:, None]
    rows, contexts = [], []
    for d in range(n_demos):
        goal = REST.copy()
        goal[9:13] += rng.uniform([0.3, 0.0, -0.3, 0.3], [1.2, 0.4, 0.3, 1.2])
        q = REST + (3 * s**2 - 2 * s**3) * (goal - REST)
        frame = pd.DataFrame(q, columns=list(JOINT_NAMES))
        frame.insert(0, "time_ns", (np.arange(n_waypoints) * 10_000_000).astype(np.int64))
        frame.insert(0, "i", np.arange(n_waypoints))
        frame.insert(0, "cut", 0)
        frame.insert(0, "reach_id", d // 5)
        frame.insert(0, "demo_id", d)
        rows.append(frame)
        passive = REST.copy()
        passive[0], passive[3] = 1.1 + rng.uniform(-0.1, 0.1), np.pi
        ctx_row = context_row(passive, np.array([[0.5, -0.2, 0.9]]), ["cup"], DEFAULT_BODY, DEFAULT_BODY)
        contexts.append({"demo_id": d, "reach_id": d // 5, "time_ns": 0, "mirrored": False, **ctx_row})
    write_table(pd.concat(rows, ignore_index=True), directory / "demos.parquet", contract="demos", params={}, inputs=[])
    write_table(pd.DataFrame(contexts), directory / "contexts.parquet", contract="contexts", params={}, inputs=[])


def run(n_demos: int, k: int) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        make_inputs(tmp, n_demos)
        base = {**DEFAULTS, "k": k, "workers": 1}
        small = tmp / "small"
        make_inputs(small.mkdir() or small, max(n_demos // 10, 1))
        warm = {**base, "k": 2}  # compile the numba kernels outside the timings
        sample(small / "demos.parquet", small / "contexts.parquet", None, tmp / "warm", warm, progress=False)
        sample(
            small / "demos.parquet",
            small / "contexts.parquet",
            None,
            tmp / "warm",
            {**warm, "workers": 2},
            progress=False,
        )
        t0 = time.perf_counter()
        sample(small / "demos.parquet", small / "contexts.parquet", None, tmp / "out_small", base, progress=False)
        t_base = time.perf_counter() - t0
        rate_base = max(n_demos // 10, 1) / t_base

        t0 = time.perf_counter()
        summary = sample(
            tmp / "demos.parquet", tmp / "contexts.parquet", None, tmp / "out", {**base, "workers": 2}, progress=False
        )
        elapsed = time.perf_counter() - t0
        rows = pq.ParquetFile(tmp / "out" / "features.parquet").metadata
        peak_self = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        peak_child = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
        configs = n_demos * (k + 1) * 100
        print(f"sample: {n_demos} demos × K={k} × 100 waypoints = {configs / 1e6:.1f} M configurations")
        print(
            f"  2 workers: {elapsed:.1f} s ({n_demos / elapsed:.1f} demos/s, {configs / elapsed / 1e6:.2f} M configs/s), "
            f"{rows.num_rows} rows in {rows.num_row_groups} row groups (target ≤ 60 s)"
        )
        print(
            f"  baseline 1 worker on {max(n_demos // 10, 1)} demos: {rate_base:.1f} demos/s; "
            f"parallel speed-up {n_demos / elapsed / rate_base:.2f}×"
        )
        print(f"  peak resident memory: main {peak_self:.0f} MB, largest worker {peak_child:.0f} MB (target ≤ 2048 MB)")
        assert summary["demos"] == n_demos


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--demos", type=int, default=1000)
    parser.add_argument("--k", type=int, default=300)
    a = parser.parse_args()
    run(a.demos, a.k)
