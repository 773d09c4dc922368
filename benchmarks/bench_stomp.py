"""Wall time of one STOMP plan: a 100-waypoint, 15-joint reach with the default settings.

Prints the median plan time, the share spent inside the cost, STOMP's own overhead per plan
(target ≤ 15 ms) and what a plan would take with the real human-aware cost at ~3M configurations/s
(target ≤ 0.1 s). Each figure is given as wall time and as this process's CPU time: on a shared
machine the CPU time is the one that does not depend on the neighbours' load. The cost is an
argument so the real one can be plugged in:

    uv run python benchmarks/bench_stomp.py
    python -c "from benchmarks.bench_stomp import run; run(cost=my_cost, theta0=my_line)"
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from pipeline.planning import StompSettings, rest_to_rest, stomp

N_WAYPOINTS, N_JOINTS = 100, 15
REAL_COST_THROUGHPUT = 3e6  # configurations per second, the human-aware cost's expected rate
LINK = 0.12  # m
AXES = np.arange(N_JOINTS) % 3  # revolute joints about z, y, x in turn
OBSTACLE, CLEARANCE = np.array([0.9, 0.5, 0.3]), 0.35  # m


def _rotations(angles: np.ndarray, axis: int) -> np.ndarray:
    c, s = np.cos(angles), np.sin(angles)
    out = np.zeros(angles.shape + (3, 3))
    i, j = [(0, 1), (2, 0), (1, 2)][axis]
    out[..., 3 - i - j, 3 - i - j] = 1.0
    out[..., i, i] = c
    out[..., j, j] = c
    out[..., i, j] = -s
    out[..., j, i] = s
    return out


def chain_cost(trajectories: np.ndarray) -> np.ndarray:
    """A smooth synthetic cost as heavy as 15-joint forward kinematics: every link's origin is
    charged ½ (clearance − distance)² when it comes within ``CLEARANCE`` of a spherical obstacle."""
    q = trajectories.reshape(-1, N_JOINTS)
    frame = np.broadcast_to(np.eye(3), (q.shape[0], 3, 3))
    position = np.zeros((q.shape[0], 3))
    cost = np.zeros(q.shape[0])
    for joint in range(N_JOINTS):  # along the chain, vectorised over all configurations
        frame = frame @ _rotations(q[:, joint], AXES[joint])
        position = position + LINK * frame[:, :, 0]
        gap = CLEARANCE - np.linalg.norm(position - OBSTACLE, axis=1)
        cost += 0.5 * np.square(np.maximum(gap, 0.0))
    return 100.0 * cost.reshape(trajectories.shape[:2])


def default_reach() -> np.ndarray:
    """A reach whose joint-space line sweeps the chain through the obstacle."""
    start = np.zeros(N_JOINTS)
    goal = np.tile([0.35, -0.2, 0.1], N_JOINTS // 3)
    return rest_to_rest(start, goal, N_WAYPOINTS)


def _reference_cpu_s(repeats: int = 5) -> float:
    """CPU time of drawing 10⁶ standard normals: the machine's speed at STOMP's commonest work."""
    rng = np.random.default_rng(0)
    times = []
    for _ in range(repeats):
        t0 = time.process_time()
        rng.standard_normal(1_000_000)
        times.append(time.process_time() - t0)
    return float(np.median(times))


def run(
    cost: Callable[[np.ndarray], np.ndarray] | None = None,
    theta0: np.ndarray | None = None,
    settings: StompSettings | None = None,
    repeats: int = 7,
) -> dict[str, float]:
    cost = chain_cost if cost is None else cost
    theta0 = default_reach() if theta0 is None else theta0
    settings = StompSettings() if settings is None else settings
    inside = {"wall": 0.0, "cpu": 0.0, "configurations": 0}

    def timed_cost(trajectories: np.ndarray) -> np.ndarray:
        wall, cpu = time.perf_counter(), time.process_time()
        out = cost(trajectories)
        inside["wall"] += time.perf_counter() - wall
        inside["cpu"] += time.process_time() - cpu
        inside["configurations"] += trajectories.shape[0] * trajectories.shape[1]
        return out

    stomp(theta0, cost, settings, np.random.default_rng(0))  # compile and warm caches
    rows = []
    for seed in range(repeats):
        inside.update(wall=0.0, cpu=0.0, configurations=0)
        wall, cpu = time.perf_counter(), time.process_time()
        result = stomp(theta0, timed_cost, settings, np.random.default_rng(seed))
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
        rows.append(
            (
                wall,
                cpu,
                inside["wall"],
                inside["cpu"],
                inside["configurations"],
                result.n_iterations,
                1.0 - result.cost / result.initial_cost,
            )
        )
    wall, cpu, cost_wall, cost_cpu, n_configurations, iterations, reduction = np.median(np.array(rows), axis=0)
    reference = _reference_cpu_s()
    overhead_wall, overhead_cpu = wall - cost_wall, cpu - cost_cpu
    figures = {
        "plan_s": wall,
        "plan_cpu_s": cpu,
        "cost_s": cost_wall,
        "overhead_s": overhead_wall,
        "overhead_cpu_s": overhead_cpu,
        "overhead_fraction": overhead_wall / wall,
        "configurations": n_configurations,
        "iterations": iterations,
        "cost_reduction": reduction,
        "projected_real_plan_s": overhead_cpu + n_configurations / REAL_COST_THROUGHPUT,
        "overhead_in_reference_units": overhead_cpu / reference,
    }
    print(f"STOMP plan, N={theta0.shape[0]} waypoints, D={theta0.shape[1]} joints, {settings}")
    print(f"                          wall (ms)   CPU (ms)   medians over {repeats} seeds")
    print(f"  plan                   {wall * 1e3:9.1f} {cpu * 1e3:10.1f}")
    print(
        f"  inside the cost        {cost_wall * 1e3:9.1f} {cost_cpu * 1e3:10.1f}"
        f"   {n_configurations / cost_wall / 1e6:.2f} M configurations/s (wall)"
    )
    print(
        f"  STOMP's own overhead   {overhead_wall * 1e3:9.1f} {overhead_cpu * 1e3:10.1f}"
        f"   {overhead_wall / wall:.0%} of the plan, {overhead_wall / cost_wall:.2f} × the cost (target ≤ 15 ms)"
    )
    print(
        f"  machine reference: 10⁶ standard normals take {reference * 1e3:.1f} ms CPU here; "
        f"STOMP's overhead = {overhead_cpu / reference:.1f} × that"
    )
    print(
        f"  iterations {iterations:.0f}, configurations evaluated {n_configurations:.0f}, "
        f"cost reduced by {reduction:.1%}"
    )
    print(
        f"  projected with the real cost at {REAL_COST_THROUGHPUT / 1e6:.0f} M configurations/s: "
        f"{figures['projected_real_plan_s'] * 1e3:.1f} ms (CPU overhead + evaluations; target ≤ 100 ms)"
    )
    return figures


def human_aware_reach() -> tuple[Callable[[np.ndarray], np.ndarray], np.ndarray, StompSettings]:
    """The recovery experiment's reach past a partner under its user weights: the real cost of a plan."""
    from pipeline.experiments import recovery
    from pipeline.features import waypoint_cost
    from pipeline.features.normaliser import random_configuration_normaliser

    scene = recovery.reach_past_partner()
    normaliser = random_configuration_normaliser(scene.context, np.random.default_rng(0))
    cost = waypoint_cost(recovery.default_user_weights() / normaliser, scene.context, scene.dt)
    return cost, recovery.straight_line(scene.start, scene.goal, N_WAYPOINTS), recovery.RecoverySettings().stomp


if __name__ == "__main__":
    print("== synthetic chain cost")
    run()
    print("\n== the human-aware cost (34 features, FK of both people), the recovery experiment's reach")
    real_cost, real_line, real_settings = human_aware_reach()
    run(cost=real_cost, theta0=real_line, settings=real_settings)
