"""Retarget IK throughput: frames per second for one subject with 20 markers, against a pinocchio loop.

A synthetic take of minimum-jerk reaches between random reaching postures (120 Hz, Plug-in-Gait upper body,
20 markers, 5 mm noise). Timed in the same process:

* the project's solver, ``pipeline.retarget.marker_ik.solve_ik`` (numba, frames warm-started in sequence, the take
  split in chunks over the threads);
* a plain per-frame Gauss–Newton loop in Python on the pinocchio model with one operational frame per
  marker: per iteration ``framesForwardKinematics`` and ``computeFrameJacobian`` for each marker, the same
  weights, posture prior, warm start, joint-limit clipping and stopping tolerance.

Both are checked against the true configurations (RMS joint error) so the speed is not bought with accuracy.
Targets: ≥ 20,000 frames/s and ≥ 5× the loop.

Then, when the shared UE ADL recordings are there (``<repo>/../shared/data/real/ue_adl_reaching``, or
``--ue-adl DIR``), retarget with clusters on its 60 reaches (the ``ue_adl`` set, calibrated on each person's static
trial): ``retarget_take`` per reach, its time split into the static calibration (once per take, as the stage runs
it), the CAST rebuild of the joint centres and the motion IK. The motion figure (rebuild + IK) is the one the
20,000 frames/s target is for; it is also given as a ratio to the synthetic solve above, in the same process.

    uv run python benchmarks/bench_retarget.py [--frames N] [--loop-frames N] [--threads T] [--ue-adl DIR]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

from pipeline.human import DEFAULT_BODY, LOWER, NQ, UPPER
from pipeline.human.markersets import load_markerset
from pipeline.human.model import build_model
from pipeline.retarget.frames import frame_points
from pipeline.retarget.marker_ik import IK_LOWER, IK_UPPER, IKParams, solve_ik
from pipeline.retarget.virtual_markers import point_model


def reaching_take(frames: int, rng: np.random.Generator) -> np.ndarray:
    lo, hi = LOWER.copy(), UPPER.copy()
    lo[:3], hi[:3] = [-0.3, -0.3, 0.85], [0.3, 0.3, 0.95]
    lo[3], hi[3] = -1.0, 1.0
    lo[4:9], hi[4:9] = 0.3 * LOWER[4:9], 0.3 * UPPER[4:9]
    lo[9:13], hi[9:13] = np.deg2rad([-20, -10, -40, 5]), np.deg2rad([120, 60, 50, 130])
    per = 120
    way = rng.uniform(lo, hi, (frames // per + 2, NQ))
    s = np.linspace(0, 1, per, endpoint=False)[:, None]
    s = 10 * s**3 - 15 * s**4 + 6 * s**5
    return np.concatenate([way[k] + s * (way[k + 1] - way[k]) for k in range(len(way) - 1)])[:frames]


def pinocchio_loop(x, weights, frames, offsets, q0, params: IKParams) -> np.ndarray:
    """Per-frame Gauss–Newton in Python on pinocchio (the baseline)."""
    model = build_model(DEFAULT_BODY)
    ids = [
        model.addFrame(pin.Frame(f"m{i}", int(f) + 1, pin.SE3(np.eye(3), o), pin.FrameType.OP_FRAME))
        for i, (f, o) in enumerate(zip(frames, offsets))
    ]
    data = model.createData()
    W = np.repeat(weights, 3)
    prior = np.full(NQ, params.prior_weight)
    q = q0.copy()
    out = np.empty((len(x), NQ))
    for i in range(len(x)):
        q_ref = q.copy()
        target = x[i].ravel()
        for _ in range(params.max_iterations):
            pin.framesForwardKinematics(model, data, q)
            r = np.concatenate([data.oMf[k].translation for k in ids]) - target
            J = np.vstack([pin.computeFrameJacobian(model, data, q, k, pin.LOCAL_WORLD_ALIGNED)[:3] for k in ids])
            H = J.T @ (W[:, None] * J) + np.diag(prior)
            g = J.T @ (W * r) + prior * (q - q_ref)
            step = np.linalg.solve(H, -g)
            q = np.clip(q + step, IK_LOWER, IK_UPPER)
            if np.abs(step).max() < params.tolerance:
                break
        out[i] = q
    return out


def rms_deg(q, q_true) -> float:
    d = (q[:, 3:] - q_true[:, 3:] + np.pi) % (2 * np.pi) - np.pi
    return float(np.rad2deg(np.sqrt(np.mean(d**2))))


def _nexus_markers(path: Path, take: str):
    import pandas as pd

    from pipeline.io.nexus_csv import parse_trajectories

    traj = parse_trajectories(path.read_text(encoding="utf-8-sig"), str(path))
    t = np.round((traj.frames - traj.frames[0]) * 1e9 / traj.rate_hz).astype(np.int64)
    n, m = traj.xyz.shape[:2]
    subject, names = zip(*(label.split(":", 1) for label in traj.labels))
    xyz = traj.xyz * {"mm": 1e-3, "m": 1.0}[traj.units]
    return pd.DataFrame(
        {
            "take": take,
            "time_ns": np.repeat(t, m),
            "frame": np.repeat(traj.frames, m),
            "subject": np.tile(subject, n),
            "marker": np.tile(names, n),
            "x": xyz[..., 0].ravel(),
            "y": xyz[..., 1].ravel(),
            "z": xyz[..., 2].ravel(),
            "occluded": ~np.isfinite(xyz).all(axis=-1).ravel(),
        }
    ), n


def bench_clusters(root: Path, threads: int, synthetic_fps: float) -> None:
    """Retarget with clusters on the 60 UE ADL reaches, timing calibration, CAST rebuild and motion IK apart."""
    import pandas as pd

    import pipeline.retarget.take as take_module
    from pipeline.retarget.take import RetargetParams, SubjectSpec, retarget_take

    spent = {"calibrate": 0.0, "joint_centre_tracks": 0.0, "solve_ik": 0.0}
    cpu = dict.fromkeys(spent, 0.0)

    def timed(name, fn):
        def wrapper(*a, **k):
            t0, c0 = time.perf_counter(), time.process_time()
            try:
                return fn(*a, **k)
            finally:
                spent[name] += time.perf_counter() - t0
                cpu[name] += time.process_time() - c0

        return wrapper

    originals = {name: getattr(take_module, name) for name in spent}
    for name, fn in originals.items():
        setattr(take_module, name, timed(name, fn))
    no_bodies = pd.DataFrame(columns=["take", "time_ns", "subject", "body", "x", "y", "z", "qx", "qy", "qz", "qw"])
    params = RetargetParams(ik=IKParams(threads=threads))
    people = sorted(p.name for p in root.iterdir() if p.is_dir())
    trials = [(p, f) for p in people for f in sorted((root / p).glob(f"{p}[FA][LR][0-9].csv"))]
    frames = 0
    total = 0.0
    try:
        for person, path in trials:
            static, _ = _nexus_markers(root / person / f"{person}_static.csv", path.stem)
            markers, n = _nexus_markers(path, path.stem)
            t0 = time.perf_counter()
            retarget_take(markers, no_bodies, {person: SubjectSpec(person, markerset="ue_adl")}, params, static=static)
            total += time.perf_counter() - t0
            frames += n
    finally:
        for name, fn in originals.items():
            setattr(take_module, name, fn)
    motion = spent["joint_centre_tracks"] + spent["solve_ik"]
    motion_cpu = cpu["joint_centre_tracks"] + cpu["solve_ik"]
    print(
        f"retarget with clusters (ue_adl, CAST on the static trial), {len(trials)} reaches, {frames} frames, "
        f"{threads} threads"
    )
    print(
        f"  motion (CAST rebuild + IK): {frames / motion:10,.0f} frames/s  [{frames / motion_cpu:10,.0f} per CPU-second]  "
        f"({frames / spent['joint_centre_tracks']:,.0f} rebuild, {frames / spent['solve_ik']:,.0f} IK); "
        f"{frames / motion / synthetic_fps:.2f}x the synthetic solve   (target: >= 20,000 frames/s)"
    )
    print(
        f"  whole retarget_take        : {frames / total:10,.0f} frames/s, of which the static calibration "
        f"{spent['calibrate'] / len(trials) * 1e3:.0f} ms per take ({spent['calibrate'] / total:.0%})"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=60_000)
    parser.add_argument("--loop-frames", type=int, default=1_000)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument(
        "--ue-adl",
        type=Path,
        default=Path(__file__).resolve().parents[2] / "shared" / "data" / "real" / "ue_adl_reaching",
    )
    args = parser.parse_args()

    rng = np.random.default_rng(0)
    pm = point_model(load_markerset("plug_in_gait_upper"))
    offsets = pm.default_offsets(DEFAULT_BODY)
    q_true = reaching_take(args.frames, rng)
    x = frame_points(q_true, DEFAULT_BODY, pm.frames, offsets) + rng.normal(0, 0.005, (len(q_true), len(pm.names), 3))
    params = IKParams(threads=args.threads, chunk_frames=max(1, -(-args.frames // args.threads)))

    solve_ik(x[:200], pm.weights, DEFAULT_BODY, pm.frames, offsets, params=params)  # compile / load the cache
    wall, cpu = [], []
    for _ in range(3):
        w0, c0 = time.perf_counter(), time.process_time()
        ours = solve_ik(x, pm.weights, DEFAULT_BODY, pm.frames, offsets, params=params)
        wall.append(time.perf_counter() - w0)
        cpu.append(time.process_time() - c0)
    ours_wall, ours_cpu = args.frames / min(wall), args.frames / min(cpu)

    n = args.loop_frames
    q0 = ours.q[0]  # both loops start from the same first-frame solution
    w0, c0 = time.perf_counter(), time.process_time()
    loop_q = pinocchio_loop(x[:n], pm.weights, pm.frames, offsets, q0, params)
    loop_wall, loop_cpu = n / (time.perf_counter() - w0), n / (time.process_time() - c0)

    print(
        f"retarget IK, one subject, {len(pm.names)} markers, 5 mm noise, {args.threads} threads "
        "(frames/s by wall clock; by CPU time, the fairer figure on a shared machine, in brackets)"
    )
    print(
        f"  project solver   : {ours_wall:10,.0f} frames/s  [{ours_cpu:10,.0f} per CPU-second]  over {args.frames} "
        f"frames, mean {ours.iterations.mean():.1f} iterations, RMS joint error {rms_deg(ours.q, q_true):.2f} deg"
    )
    print(
        f"  pinocchio GN loop: {loop_wall:10,.0f} frames/s  [{loop_cpu:10,.0f} per CPU-second]  over {n} frames, "
        f"RMS joint error {rms_deg(loop_q, q_true[:n]):.2f} deg (project on the same frames "
        f"{rms_deg(ours.q[:n], q_true[:n]):.2f} deg)"
    )
    print(
        f"  ratio            : {ours_wall / loop_wall:10.1f}x wall   [{ours_cpu / loop_cpu:.1f}x CPU]   "
        "(targets: >= 20,000 frames/s and >= 5x)"
    )
    if args.ue_adl.is_dir():
        bench_clusters(args.ue_adl, args.threads, ours_wall)
    else:
        print(f"retarget with clusters: skipped, no UE ADL recordings at {args.ue_adl} (give --ue-adl DIR)")


if __name__ == "__main__":
    main()
