"""The paper's cost-recovery experiment (Mainprice et al. 2014, Figures 2 and 3).

A reach past a passive person is planned by STOMP under a user-given weight vector w_u on the
distance and smoothness features; that plan is the demonstration. PI-IRL recovers ŵ from K
perturbations of it; the reach is planned again under ŵ, and the *gap* is
``C_u(τ_ŵ) − C_u(τ_demo)`` with ``C_u(τ) = w_uᵀΦ(τ)`` on normalised features. A random weight
vector drawn from the same simplex gives the reference gap, and replanning under w_u itself gives
the planner's own floor.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pipeline.features import FEATURE_NAMES, Context, trajectory_features, waypoint_cost
from pipeline.features.normaliser import random_configuration_normaliser
from pipeline.human import MOTION_RANGE, REST, forward_kinematics
from pipeline.human.joints import LOWER, UPPER
from pipeline.human.kinematics import POINT_INDEX
from pipeline.human.reach_goal import reach_configuration
from pipeline.ioc import pi_irl
from pipeline.planning import SmoothNoise, StompSettings, stomp
from pipeline.planning.polish import polish

KS = (10, 20, 50, 100, 200, 500, 1000)

#: the experiment's feature families, as in the paper's Section 3.
FAMILIES = ("distance/", "smoothness/")


def experiment_features() -> np.ndarray:
    """Indices of the distance and smoothness features in FEATURE_NAMES."""
    return np.array([i for i, n in enumerate(FEATURE_NAMES) if n.startswith(FAMILIES)])


def default_user_weights() -> np.ndarray:
    """w_u on the simplex of the experiment features: keep the wrist and elbow away from the partner, move smoothly."""
    w = np.zeros(len(FEATURE_NAMES))
    prefer = {
        "distance/wrist-wrist": 2.0,
        "distance/wrist-elbow": 2.0,
        "distance/wrist-shoulder": 1.0,
        "distance/elbow-wrist": 1.0,
        "distance/wrist-pelvis": 1.0,
        "smoothness/joint-acceleration": 1.0,
        "smoothness/wrist-velocity": 1.0,
    }
    for name, value in prefer.items():
        w[FEATURE_NAMES.index(name)] = value
    return w / w.sum()


@dataclass
class Scene:
    """One reach past a passive person: context, start and goal configurations."""

    context: Context
    start: np.ndarray
    goal: np.ndarray
    dt: float


def reach_past_partner(rng: np.random.Generator | None = None) -> Scene:
    """The active person at the origin facing +x reaches to the front right; the partner stands beside the path.

    With ``rng`` the partner's place and posture and the target are jittered (±10 cm, ±0.2 rad), for
    sets of demonstrations in varied contexts.
    """
    u = (lambda lo, hi: rng.uniform(lo, hi)) if rng is not None else (lambda lo, hi: 0.0)
    start = REST.copy()
    passive = REST.copy()
    passive[:2] = (0.70 + u(-0.1, 0.1), -0.60 + u(-0.1, 0.1))
    passive[3] = np.arctan2(0.60, -0.70) - 0.6 + u(-0.2, 0.2)  # facing the active person, looking across the table
    passive[9] = 0.5 + u(-0.2, 0.2)  # the partner's arm half raised towards the table
    passive[12] = 1.2 + u(-0.2, 0.2)
    target = np.array([0.50 + u(-0.1, 0.1), -0.30 + u(-0.1, 0.1), 1.00 + u(-0.1, 0.1)])
    goal, err = reach_configuration(target, start)
    if err > 1e-3:
        raise RuntimeError(f"the reach target is out of reach ({err:.3f} m)")
    return Scene(Context(passive_q=passive, objects=target[None, :]), start, goal, dt=1.5 / 99)


@dataclass
class RecoverySettings:
    ks: tuple[int, ...] = KS
    runs: int = 10
    seed: int = 0
    n_waypoints: int = 100
    #: sampling σ_j = sigma · range_j. Small enough that each feature's first-order change dominates
    #: (DESIGN "What makes PI-IRL work"; the authors used 1e-4/3): see the sweep in the README.
    sigma: float = 1e-5
    #: the planner: STOMP exploring with σ_j = 0.05 · range_j, then ``polish`` to a stationary point
    stomp: StompSettings = field(default_factory=lambda: StompSettings(sigma=0.05 * MOTION_RANGE))
    polish_iterations: int = 300


def straight_line(start: np.ndarray, goal: np.ndarray, n: int) -> np.ndarray:
    s = np.linspace(0.0, 1.0, n)[:, None]
    return (1 - s) * start + s * goal


def user_cost(traj: np.ndarray, w: np.ndarray, scene: Scene, normaliser: np.ndarray) -> np.ndarray:
    """C(τ) = wᵀΦ(τ) on normalised features, for one trajectory (N, 15) or many (T, N, 15)."""
    traj = np.asarray(traj)
    phi = trajectory_features(traj.reshape(-1, *traj.shape[-2:]), scene.context, scene.dt) / normaliser
    return (phi @ w).reshape(traj.shape[:-2])


def plan(
    w: np.ndarray, scene: Scene, normaliser: np.ndarray, settings: RecoverySettings, rng: np.random.Generator
) -> np.ndarray:
    theta0 = straight_line(scene.start, scene.goal, settings.n_waypoints)
    cost = waypoint_cost(w / normaliser, scene.context, scene.dt)
    explored = stomp(theta0, cost, settings.stomp, rng, lower=LOWER, upper=UPPER).trajectory
    return polish(explored, cost, scale=MOTION_RANGE, max_iter=settings.polish_iterations).trajectory


def recover(
    demo: np.ndarray, k: int, scene: Scene, normaliser: np.ndarray, settings: RecoverySettings, rng: np.random.Generator
) -> np.ndarray:
    """ŵ in the user's normalised units from K perturbations ε ~ N(0, σ²R⁻¹) of one demonstration."""
    idx = experiment_features()
    eps = SmoothNoise(len(demo)).sample(rng, k, settings.sigma * MOTION_RANGE)
    samples = np.concatenate([demo[None], demo[None] + eps])
    phi = trajectory_features(samples, scene.context, scene.dt) / normaliser
    result = pi_irl(phi[None, :, idx])
    w = np.zeros(len(FEATURE_NAMES))
    w[idx] = result.weights_original
    return w / max(w.sum(), 1e-300)


def wrist_path(traj: np.ndarray) -> np.ndarray:
    return forward_kinematics(traj)[0][..., POINT_INDEX["wrist_r"], :]


def run(settings: RecoverySettings, progress=None):
    """Returns (rows, trajectories): rows of (k, run, gap_recovered, gap_random, gap_floor); the first run's wrist paths."""
    scene = reach_past_partner()
    normaliser = random_configuration_normaliser(scene.context, np.random.default_rng(settings.seed))
    w_user = default_user_weights()
    idx = experiment_features()
    rows = []
    paths = {}
    for run_i in range(settings.runs):
        rng = np.random.default_rng([settings.seed, run_i])
        demo = plan(w_user, scene, normaliser, settings, rng)
        c_demo = float(user_cost(demo, w_user, scene, normaliser))
        floor = float(user_cost(plan(w_user, scene, normaliser, settings, rng), w_user, scene, normaliser)) - c_demo
        w_rand = np.zeros_like(w_user)
        w_rand[idx] = rng.dirichlet(np.ones(len(idx)))
        random_traj = plan(w_rand, scene, normaliser, settings, rng)
        gap_random = float(user_cost(random_traj, w_user, scene, normaliser)) - c_demo
        for k in settings.ks:
            w_hat = recover(demo, k, scene, normaliser, settings, rng)
            replanned = plan(w_hat, scene, normaliser, settings, rng)
            gap = float(user_cost(replanned, w_user, scene, normaliser)) - c_demo
            rows.append(
                {
                    "k": k,
                    "run": run_i,
                    "gap_recovered": gap,
                    "gap_random": gap_random,
                    "gap_floor": floor,
                    "cosine": float(w_hat @ w_user / np.linalg.norm(w_hat) / np.linalg.norm(w_user)),
                }
            )
            if run_i == 0 and k == max(settings.ks):
                paths = {
                    "user": wrist_path(demo),
                    "recovered": wrist_path(replanned),
                    "random": wrist_path(random_traj),
                }
            if progress is not None:
                progress.update(1)
    return rows, paths, scene
