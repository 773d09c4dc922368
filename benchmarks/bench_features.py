"""Features throughput on one core: FK plus all 34 features, batch path against a per-waypoint loop.

The scene is the sampling stage's: K perturbed copies of one reach past a partner standing 0.9 m
in front (N waypoints each). The batch path is ``waypoint_features`` (the fused kernel) on all of
them at once; the loop runs, waypoint by waypoint, pinocchio's framesForwardKinematics and the
features of that waypoint in numpy. Both are timed in this process; the loop is first checked to
compute the same numbers. CPU time (time.process_time) is reported beside wall time because the
machine may be shared: CPU time is what one core delivers when it runs this process.

    uv run python benchmarks/bench_features.py [--trajectories 300] [--waypoints 100]
"""

from __future__ import annotations

import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")  # one core, before numba is imported

import argparse  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402

from pipeline.features import FEATURE_NAMES, Context, distance, effort, visibility, waypoint_features  # noqa: E402
from pipeline.features.smoothness import JOINT_SCALE  # noqa: E402
from pipeline.human.body import COM_FRACTIONS, DEFAULT_BODY  # noqa: E402
from pipeline.human.joints import BODY_JOINTS, JOINT_INDEX, LOWER, MOTION_RANGE, REST, UPPER  # noqa: E402
from pipeline.human.model import build_model  # noqa: E402

TARGET_RATE = 3e6
TARGET_RATIO = 30.0
DT = 0.01


def perturbed_reaches(rng: np.random.Generator, k: int, n: int) -> np.ndarray:
    """K copies of a minimum-jerk reach from rest to a forward reach, with smooth noise that
    vanishes at both ends (the sampling stage's shape of input)."""
    goal = REST.copy()
    for name, value in (
        ("shoulder_flexion", 1.2),
        ("shoulder_abduction", 0.3),
        ("elbow_flexion", 0.6),
        ("torso_flexion", 0.2),
        ("torso_rotation", 0.3),
    ):
        goal[JOINT_INDEX[name]] = value
    s = np.linspace(0.0, 1.0, n)[:, None]
    reach = REST + (goal - REST) * (10 * s**3 - 15 * s**4 + 6 * s**5)
    bumps = np.sin(np.pi * np.arange(1, 4)[None, :] * s)  # (n, 3) smooth, zero at the ends
    noise = np.einsum("nb,kbj->knj", bumps, rng.normal(0.0, 0.05, (k, 3, 15))) * MOTION_RANGE
    noise[..., :6] = 0.0
    return np.clip(reach + noise, LOWER, UPPER)


class PinocchioLoop:
    """The baseline: per waypoint, framesForwardKinematics and that waypoint's 34 features in numpy."""

    def __init__(self, ctx: Context):
        self.model = build_model(ctx.active_body)
        self.data = self.model.createData()
        fid = self.model.getFrameId
        self.ids = {
            name: fid(name)
            for name in ("pelvis", "shoulder_r", "shoulder_l", "elbow_r", "elbow_l", "wrist_r", "wrist_l")
        }
        self.ctx = ctx
        self.passive = ctx.passive_points[distance.POINT_IDS]
        self.mg2 = effort.segment_weights(ctx.active_body) ** 2
        self.frac = np.array([COM_FRACTIONS[s] for s, _, _ in effort.SEGMENTS])
        # the arm's centres of mass at rest, in the pelvis frame
        rest = REST.copy()
        rest[:6] = 0.0
        pin.framesForwardKinematics(self.model, self.data, rest)
        self.rest_com = self._coms()

    def _coms(self) -> np.ndarray:
        o = self.data.oMf
        s, e, w = (o[self.ids[p]].translation for p in ("shoulder_r", "elbow_r", "wrist_r"))
        return np.array([s + self.frac[0] * (e - s), e + self.frac[1] * (w - e)])

    def trajectory(self, q: np.ndarray) -> np.ndarray:
        n = q.shape[0]
        phi = np.zeros((n, 34))
        wrist = np.empty((n, 3))
        o = self.data.oMf
        head, gaze = self.ctx.passive_head, self.ctx.passive_gaze
        lo, hi = LOWER[BODY_JOINTS], UPPER[BODY_JOINTS]
        for i in range(n):
            pin.framesForwardKinematics(self.model, self.data, q[i])
            x = {name: o[fid].translation for name, fid in self.ids.items()}
            wrist[i] = x["wrist_r"]
            active = np.array([x["pelvis"], x["wrist_r"], x["elbow_r"], x["shoulder_r"]])
            d = np.linalg.norm(active[:, None, :] - self.passive[None, :, :], axis=-1)
            phi[i, :16] = distance.proximity(d).ravel()
            seen = np.array([x[p] for p in visibility.POINTS])
            phi[i, 16:23] = visibility.off_gaze(seen, head, gaze)
            qb = q[i, BODY_JOINTS]
            phi[i, 23] = effort.displacement(q[i])
            pelvis = o[self.ids["pelvis"]]
            rest_z = pelvis.translation[2] + self.rest_com @ pelvis.rotation[2]
            phi[i, 24] = ((self._coms()[:, 2] - rest_z) ** 2) @ self.mg2
            r = hi - lo
            phi[i, 25] = (effort.limit_discomfort((hi - qb) / r) + effort.limit_discomfort((qb - lo) / r)).sum()
        for col, path in ((26, q * JOINT_SCALE), (30, wrist)):
            for i in range(n):
                if i + 1 < n:
                    speed = np.linalg.norm(path[i + 1] - path[i]) / DT
                    phi[i, col : col + 2] = speed, speed**2
                if 1 <= i < n - 1:
                    phi[i, col + 2] = np.sum(((path[i + 1] - 2 * path[i] + path[i - 1]) / DT**2) ** 2)
                if 1 <= i < n - 2:
                    jerk = (path[i + 2] - 3 * path[i + 1] + 3 * path[i] - path[i - 1]) / DT**3
                    phi[i, col + 3] = np.sum(jerk**2)
        return phi


def cpu_description() -> str:
    """Model name, family and model from /proc/cpuinfo (where available): the figures depend on it."""
    try:
        text = open("/proc/cpuinfo").read()
    except OSError:
        return "unknown cpu"
    fields = dict(line.split(":", 1) for line in text.splitlines() if ":" in line)
    fields = {k.strip(): v.strip() for k, v in fields.items()}
    return f"{fields.get('model name', '?')} (family {fields.get('cpu family', '?')}, model {fields.get('model', '?')})"


def timed(fn, repeats: int) -> tuple[float, float]:
    """Best wall and CPU seconds of ``repeats`` calls."""
    wall, cpu = [], []
    for _ in range(repeats):
        w0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall.append(time.perf_counter() - w0)
        cpu.append(time.process_time() - c0)
    return min(wall), min(cpu)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trajectories", type=int, default=300, help="K perturbed reaches (batch path)")
    parser.add_argument("--waypoints", type=int, default=100, help="N waypoints per reach")
    parser.add_argument("--loop-trajectories", type=int, default=10, help="reaches through the pinocchio loop")
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()

    passive = REST.copy()
    passive[0], passive[3] = 0.9, np.pi  # facing the active person across the table
    ctx = Context(passive, active_body=DEFAULT_BODY)
    q = perturbed_reaches(np.random.default_rng(0), args.trajectories, args.waypoints)
    n_batch = q.shape[0] * q.shape[1]

    loop = PinocchioLoop(ctx)
    sub = q[: args.loop_trajectories]
    reference = waypoint_features(sub, ctx, DT)  # also compiles / loads the kernel
    looped = np.stack([loop.trajectory(t) for t in sub])
    scale = np.abs(reference).reshape(-1, 34).max(axis=0)
    bad = [
        name
        for k, name in enumerate(FEATURE_NAMES)
        if not np.allclose(looped[..., k], reference[..., k], rtol=1e-8, atol=1e-9 * scale[k])
    ]
    if bad:
        raise SystemExit(f"the pinocchio loop and the batch path disagree on {bad}")

    batch_wall, batch_cpu = timed(lambda: waypoint_features(q, ctx, DT), args.repeats)
    loop_wall, loop_cpu = timed(lambda: [loop.trajectory(t) for t in sub], max(1, args.repeats // 3))
    n_loop = sub.shape[0] * sub.shape[1]

    rate = {"batch": (n_batch / batch_wall, n_batch / batch_cpu), "loop": (n_loop / loop_wall, n_loop / loop_cpu)}
    print(
        f"FK + 34 features, one core, {args.trajectories} x {args.waypoints} configurations "
        f"(loop on {args.loop_trajectories} x {args.waypoints}); the loop agrees with the batch path"
    )
    print(f"{'path':<8}{'configs/s (wall)':>20}{'configs/s (CPU)':>20}")
    for name, (wall, cpu) in rate.items():
        print(f"{name:<8}{wall:>20,.0f}{cpu:>20,.0f}")
    ratio_wall = rate["batch"][0] / rate["loop"][0]
    ratio_cpu = rate["batch"][1] / rate["loop"][1]
    print(f"ratio batch/loop: {ratio_wall:,.0f}x wall, {ratio_cpu:,.0f}x CPU  (target >= {TARGET_RATIO:.0f}x)")
    best = max(rate["batch"])
    verdict = "met" if best >= TARGET_RATE else "MISSED"
    print(
        f"batch rate: {rate['batch'][0] / 1e6:.2f} M/s wall, {rate['batch'][1] / 1e6:.2f} M/s CPU "
        f"(target >= {TARGET_RATE / 1e6:.0f} M/s: {verdict})"
    )
    print(f"cpu: {cpu_description()}; load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")


if __name__ == "__main__":
    main()
