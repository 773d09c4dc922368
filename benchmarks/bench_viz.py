"""Rerun logging throughput: a long take's markers and skeletons, against per-frame ``rec.log`` in a loop.

Two persons × 20,000 frames (120 Hz, almost 3 min): 25 markers each (5 % occluded) and the 15-DoF
skeleton. Times (best of 3, to an .rrd in a temp dir) the project's ``log_markers`` and ``log_joints``
(``send_columns`` with Arrow arrays built in numpy) and, as the baseline, the same entities logged frame by
frame with ``set_time`` + ``log`` on the first 2,000 frames, scaled up. Prints seconds and the ratio.

    uv run python benchmarks/bench_viz.py [--frames N]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd
import rerun as rr

from pipeline.human import JOINT_NAMES, REST, forward_kinematics
from pipeline.viz import log, new_recording


def make_tables(frames: int, markers: int = 25) -> tuple[pd.DataFrame, pd.DataFrame]:
    rng = np.random.default_rng(0)
    t = np.arange(frames, dtype=np.int64) * 8_333_333
    mk, jt = [], []
    for k, subject in enumerate(("alice", "bob")):
        xyz = rng.normal(scale=0.3, size=(frames, markers, 3)) + [k, 0.0, 1.0]
        occluded = rng.random((frames, markers)) < 0.05
        xyz[occluded] = np.nan
        mk.append(
            pd.DataFrame(
                dict(
                    take="bench",
                    time_ns=np.repeat(t, markers),
                    frame=np.repeat(np.arange(frames), markers),
                    subject=subject,
                    marker=np.tile([f"M{i:02d}" for i in range(markers)], frames),
                    x=xyz[..., 0].ravel(),
                    y=xyz[..., 1].ravel(),
                    z=xyz[..., 2].ravel(),
                    occluded=occluded.ravel(),
                )
            )
        )
        q = REST + rng.normal(scale=0.1, size=(frames, len(REST)))
        jt.append(
            pd.DataFrame(
                dict(
                    take="bench",
                    time_ns=t,
                    frame=np.arange(frames),
                    subject=subject,
                    **{n: q[:, j] for j, n in enumerate(JOINT_NAMES)},
                    ik_rms_m=0.01,
                    valid=True,
                )
            )
        )
    return pd.concat(mk, ignore_index=True), pd.concat(jt, ignore_index=True)


def per_frame_baseline(rec: rr.RecordingStream, markers: pd.DataFrame, joints: pd.DataFrame, frames: int) -> None:
    """What logging looks like without columns: one set_time + log per entity and frame."""
    for (subject, g), (_, j) in zip(
        markers[markers.frame < frames].groupby("subject"), joints[joints.frame < frames].groupby("subject")
    ):
        points, _ = forward_kinematics(j[list(JOINT_NAMES)].to_numpy())
        for f, frame in g.groupby("frame"):
            rec.set_time("time", duration=np.timedelta64(int(frame.time_ns.iloc[0]), "ns"))
            seen = frame[~frame.occluded]
            rec.log(f"/world/bench/{subject}/markers", rr.Points3D(seen[["x", "y", "z"]].to_numpy()))
            p = points[f]
            rec.log(
                f"/world/bench/{subject}/skeleton",
                rr.LineStrips3D([p[[log.POINT_INDEX[n] for n in strip]] for strip in log.SKELETON]),
            )
        rec.reset_time()


def best_of(n: int, fn) -> float:
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def timed_to_rrd(tmp: Path, fn) -> float:
    def once() -> None:
        rec = new_recording()
        rec.save(tmp / "bench.rrd")
        fn(rec)
        rec.disconnect()

    return best_of(3, once)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=20_000)
    args = parser.parse_args()
    markers, joints = make_tables(args.frames)
    log.log_joints(new_recording(), joints.head(10))  # compile the FK kernel outside the timing
    baseline_frames = min(args.frames, 2_000)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        t_markers = timed_to_rrd(tmp, lambda rec: log.log_markers(rec, markers))
        t_joints = timed_to_rrd(tmp, lambda rec: log.log_joints(rec, joints))
        t_loop = timed_to_rrd(tmp, lambda rec: per_frame_baseline(rec, markers, joints, baseline_frames))
    t_loop *= args.frames / baseline_frames
    ours = t_markers + t_joints
    print(f"2 persons x {args.frames} frames: {len(markers)} marker rows, {len(joints)} joint rows")
    print(f"log_markers           {t_markers:7.3f} s  ({len(markers) / t_markers / 1e6:.1f} M marker rows/s)")
    print(f"log_joints (FK+lines) {t_joints:7.3f} s  ({len(joints) / t_joints / 1e3:.0f} k skeletons/s)")
    print(f"per-frame rec.log     {t_loop:7.3f} s  (measured on {baseline_frames} frames, scaled)")
    print(f"ratio per-frame / columns: {t_loop / ours:.1f}x")


if __name__ == "__main__":
    main()
