"""Vicon Nexus CSV import throughput on the shared UE ADL set: all 60 reach trials (and the 3 static trials).

Reports frames/s of ``read_nexus_csv`` (the parser: text → metres, names, occlusions) and of the whole import
(``import_nexus_folder`` of the three people's folders: parse, roles, manifest, static trial, MCAP written), each as a ratio against a baseline run in
the same process on the same files: ``pandas.read_csv`` of the data rows alone (C parser, no header handling, no
checks), the floor a CSV reader could reach. CPU time (time.process_time) beside wall time, since the machine is
shared.

    uv run python benchmarks/bench_import.py [--shared ../shared] [--repeat 3]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import pandas as pd

from pipeline.io.lab_import import import_nexus_folder
from pipeline.io.nexus_csv import read_nexus_csv

HERE = Path(__file__).resolve().parent


def _timed(fn, repeat: int) -> tuple[float, float]:
    best_wall, best_cpu = float("inf"), float("inf")
    for _ in range(repeat):
        wall, cpu = time.perf_counter(), time.process_time()
        fn()
        best_wall, best_cpu = min(best_wall, time.perf_counter() - wall), min(best_cpu, time.process_time() - cpu)
    return best_wall, best_cpu


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--shared", type=Path, default=Path(os.environ.get("MOCAP_IOC_SHARED", HERE.parents[1] / "shared"))
    )
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    folder = args.shared / "data" / "real" / "ue_adl_reaching"
    trials = sorted(
        p for p in folder.glob("ADL*/ADL*.csv") if not p.stem.endswith("angles") and "_static" not in p.stem
    )
    if len(trials) != 60:
        raise SystemExit(f"{folder}: expected 60 reach trials, found {len(trials)}")
    frames = sum(len(read_nexus_csv(t).markers[0].time_ns) for t in trials)

    def baseline():
        for t in trials:
            pd.read_csv(t, skiprows=5, header=None)

    def parse():
        for t in trials:
            read_nexus_csv(t)

    with tempfile.TemporaryDirectory() as tmp:

        def whole():
            for person in sorted({t.parent for t in trials}):
                import_nexus_folder(person, Path(tmp), up_axis="z")

        rows = [
            ("pandas.read_csv (baseline)", *_timed(baseline, args.repeat)),
            ("read_nexus_csv", *_timed(parse, args.repeat)),
            ("import of the 3 folders (+ static, MCAP)", *_timed(whole, args.repeat)),
        ]
    base_wall, base_cpu = rows[0][1], rows[0][2]
    print(f"{len(trials)} trials, {frames} frames, 49 markers each")
    for name, wall, cpu in rows:
        print(
            f"  {name:38s} {frames / wall:9.0f} frames/s wall ({wall:6.2f} s), {frames / cpu:9.0f} frames/s CPU; "
            f"{wall / base_wall:5.2f}x the baseline's wall time, {cpu / base_cpu:5.2f}x its CPU time"
        )


if __name__ == "__main__":
    main()
