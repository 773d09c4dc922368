"""Ingest throughput: markers per second from a mocap4r2 Markers log, against a bare ``iter_messages`` pass.

Makes a log of 2 persons × 25 markers × 20,000 frames (120 Hz, 5 % occlusions) in a temp dir, then times
(best of 3): mcap's ``make_reader(f).iter_messages()`` doing nothing with the messages; the project's
reader alone (``read_log``); and the whole ``ingest`` stage (read, assign, sort, dense tables). Target:
≥ 1 million markers/s for ingest.

    uv run python benchmarks/bench_ingest.py [--frames N]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
from mcap.reader import make_reader

from pipeline.io.lab_recording import MarkerStream, Recording
from pipeline.io.log_ingest import ingest
from pipeline.io.manifest import manifest_from_dict
from pipeline.io.mcap_reader import read_log
from pipeline.io.mcap_writer import write_recording


def make_log(path: Path, frames: int, persons: int = 2, markers: int = 25) -> int:
    rng = np.random.default_rng(0)
    t = np.arange(frames, dtype=np.int64) * 8_333_333
    streams = []
    for k in range(persons):
        xyz = rng.normal(scale=0.3, size=(frames, markers, 3)) + [k, 0.0, 1.0]
        xyz[rng.random((frames, markers)) < 0.05] = np.nan
        streams.append(MarkerStream(f"p{k}", [f"M{i:02d}" for i in range(markers)], t, xyz))
    write_recording(Recording("bench", markers=streams), path, start_ns=1_700_000_000 * 10**9)
    return frames * persons * markers


def best_of(n: int, fn) -> tuple[float, float]:
    """Best wall-clock and best CPU time of ``n`` runs (CPU time is the fairer figure on a shared machine)."""
    wall, cpu = [], []
    for _ in range(n):
        w0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall.append(time.perf_counter() - w0)
        cpu.append(time.process_time() - c0)
    return min(wall), min(cpu)


def bare_pass(path: Path) -> None:
    with open(path, "rb") as f:
        for _ in make_reader(f).iter_messages():
            pass


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=20_000)
    args = parser.parse_args()
    manifest = manifest_from_dict(
        {"subjects": [{"name": "p0", "role": "object"}, {"name": "p1", "role": "object"}]}, "bench"
    )
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench.mcap"
        t0 = time.perf_counter()
        slots = make_log(path, args.frames)
        made = time.perf_counter() - t0
        result = ingest([path], manifest)
        occluded = int(np.asarray(result.markers["occluded"]).sum())
        print(
            f"log: {args.frames} frames, {slots} marker slots ({occluded} occluded), "
            f"{path.stat().st_size / 1e6:.1f} MB, written in {made:.2f} s"
        )
        t_bare = best_of(3, lambda: bare_pass(path))
        t_read = best_of(3, lambda: read_log(path))
        t_ingest = best_of(3, lambda: ingest([path], manifest))
    print(f"{'':26s} {'wall s':>7s} {'M markers/s':>12s} {'cpu s':>7s} {'M markers/s':>12s}")
    for label, (wall, cpu) in (
        ("bare iter_messages pass", t_bare),
        ("read_log", t_read),
        ("ingest (tables)", t_ingest),
    ):
        print(f"{label:26s} {wall:7.3f} {slots / wall / 1e6:12.2f} {cpu:7.3f} {slots / cpu / 1e6:12.2f}")
    print(
        f"ingest speed / bare pass speed: {t_bare[0] / t_ingest[0]:.2f}× wall, {t_bare[1] / t_ingest[1]:.2f}× cpu"
        "  (target: ingest >= 1 M markers/s)"
    )


if __name__ == "__main__":
    main()
