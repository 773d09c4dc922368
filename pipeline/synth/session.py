"""A synthetic two-person session across a table, with its ground truth.

Two people stand facing each other across a table with 3–5 objects on it and take turns: the
*active* one reaches from rest to an object, holds it briefly, retreats to a (new) rest posture and
rests; then the other. Every reach is planned by STOMP, then polished to a stationary point, under a known weight vector w on the features
the pipeline learns (``pipeline.features.waypoint_cost``), from the person's rest configuration to
the damped-least-squares IK goal that puts the hand on the object, in the context the pipeline will
see: the partner's configuration at the reach's start and the objects. The passive person sways
(small smooth random joint motion) and changes rest posture between turns, so contexts vary.
Markers ride the model's segments as a marker set places them, with Gaussian noise and a few
occlusions; the objects are rigid bodies.

Everything is drawn from one ``numpy.random.Generator``, so a session is a function of its seed.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace

import numpy as np
import pandas as pd
from scipy.interpolate import CubicSpline
from scipy.spatial.transform import Rotation

from pipeline.errors import InputError
from pipeline.evaluation.truth import family_shares, normalised_truth
from pipeline.features import FAMILIES, FEATURE_NAMES, Context, waypoint_cost
from pipeline.human.body import Body
from pipeline.human.joints import BODY_JOINTS, JOINT_INDEX, JOINT_NAMES, LOWER, MOTION_RANGE, REST, UPPER
from pipeline.human.kinematics import POINT_INDEX, forward_kinematics
from pipeline.human.markersets import MarkerSet
from pipeline.human.reach_goal import reach_configuration
from pipeline.io.lab_recording import MarkerStream, PoseStream, Recording
from pipeline.planning import StompSettings, stomp
from pipeline.planning.polish import polish
from pipeline.retarget.frames import frame_points, frame_poses
from pipeline.synth.ablation import human_aware_shift
from pipeline.synth.reference_units import plan_normaliser

#: the true cost: weights on FEATURE_NAMES in the units of ``waypoint_cost`` (features as defined,
#: not normalised): keep the arm away from the partner's hand and body and in their view, little effort,
#: clear of the joint limits (the visibility terms alone would swing the arm back past them), smooth joint
#: and wrist motion. Chosen so that the human-aware terms shape the reaches: in the truth's
#: units (``pipeline.synth.reference_units``) distance and visibility carry over 30 % of the weight, and
#: the reaches planned without them lie over 2 cm (median DTW) from these (``pipeline.synth.ablation``;
#: datasets/fixtures/README.md has the figures).
TRUE_WEIGHTS: dict[str, float] = {
    "distance/wrist-wrist": 3000.0,
    "distance/wrist-pelvis": 1800.0,
    "distance/elbow-wrist": 1350.0,
    "visibility/wrist_r": 70.0,
    "visibility/elbow_r": 105.0,
    "effort/displacement": 0.04,
    "effort/potential": 0.06,
    "effort/discomfort": 20.0,
    "smoothness/joint-acceleration": 0.008,
    "smoothness/wrist-acceleration": 0.008,
}

#: joints that idle sway and rest-posture changes move, and how far (rad): torso and shoulder.
_SWAY = {
    "torso_flexion": 0.008,
    "torso_bend": 0.005,
    "torso_rotation": 0.008,
    "shoulder_flexion": 0.01,
    "shoulder_abduction": 0.006,
    "elbow_flexion": 0.01,
}
#: people lean over the table (torso flexion 17–26°), so each looks down at it: the partner's view then covers
#: the table, and the visibility terms draw the reaching arm over it rather than back along the body
_REST_VARIATION = {
    "torso_flexion": (0.3, 0.45),
    "torso_bend": (-0.05, 0.05),
    "torso_rotation": (-0.15, 0.15),
    "shoulder_flexion": (0.0, 0.08),
    "shoulder_abduction": (0.0, 0.06),
    "elbow_flexion": (0.2, 0.4),
}


@dataclass(frozen=True)
class SessionSettings:
    """What a session looks like; every range is drawn uniformly per session, person or reach."""

    n_reaches: int = 12
    rate_hz: float = 120.0
    n_waypoints: int = 100
    separation_m: tuple[float, float] = (1.0, 1.4)  # pelvis to pelvis, across the table
    n_objects: tuple[int, int] = (3, 5)
    #: the right hand reaches only objects at most this far to the person's left of their pelvis (None: any
    #: object); people take what lies on their left with their left hand, a reach the model does not plan
    max_cross_body_m: float | None = None
    stature_m: tuple[float, float] = (1.6, 1.9)
    table_height_m: float = 0.72
    object_height_m: float = 0.05  # the grasp point above the table top
    reach_s: tuple[float, float] = (1.0, 1.5)
    hold_s: tuple[float, float] = (0.3, 0.6)
    retreat_s: tuple[float, float] = (0.8, 1.1)
    dwell_s: tuple[float, float] = (0.4, 0.9)
    lead_s: float = 1.0  # rest before the first and after the last movement
    sway_hz: float = 0.25  # idle sway's bandwidth
    marker_noise_m: float = 0.002
    n_occlusions: int = 6
    occlusion_s: tuple[float, float] = (0.05, 0.3)
    stomp: StompSettings = field(default_factory=lambda: StompSettings(n_iterations=60, n_rollouts=15))
    stomp_sigma: float = 0.05  # STOMP noise as a fraction of each body joint's range
    polish_iterations: int = 300  # L-BFGS iterations of pipeline.planning.polish after STOMP (0: none)
    ablation: bool = True  # replan every reach without the human-aware weights (pipeline.synth.ablation)
    reference_k: int = 100  # perturbations per plan of the truth's normaliser (pipeline.synth.reference_units)
    weights: tuple[tuple[str, float], ...] = tuple(TRUE_WEIGHTS.items())

    def weight_vector(self) -> np.ndarray:
        unknown = [n for n, _ in self.weights if n not in FEATURE_NAMES]
        if unknown:
            raise ValueError(f"weights name unknown features {unknown}")
        w = np.zeros(len(FEATURE_NAMES))
        for name, value in self.weights:
            w[FEATURE_NAMES.index(name)] = value
        return w


@dataclass
class TrueReach:
    """One planned reach: who, to what, its frames (inclusive) and the STOMP result."""

    active: str
    passive: str
    object: str
    frame_start: int
    frame_end: int
    ik_error_m: float
    cost: float  #: Σ wᵀφ δt of the plan
    initial_cost: float  #: of the straight-line start STOMP set out from
    grad_norm: float  #: largest first-order change left after the polish (whitened coordinates)
    limit_excess: float  #: largest excursion of a body joint past its limits (rad; ≤ 0 inside)
    shift_without_human_aware_m: float  #: DTW to the same reach planned without distance and visibility


@dataclass
class Session:
    """A generated session: per-person configurations at every frame, objects, reaches, markers."""

    take: str
    seed: int
    settings: SessionSettings
    time_ns: np.ndarray  # (F,) int64
    bodies: dict[str, Body]
    q: dict[str, np.ndarray]  # person -> (F, 15)
    objects: dict[str, np.ndarray]  # object -> (3,)
    reaches: list[TrueReach]
    retreats: list[tuple[str, int, int]]  # (person, frame_start, frame_end)
    markers: dict[str, tuple[tuple[str, ...], np.ndarray]]  # person -> (names, (F, M, 3) with NaN)
    tracked: dict[str, dict[str, tuple[np.ndarray, np.ndarray]]]  # person -> body -> ((F, 3), (F, 4) xyzw)
    markerset: str
    plans: list[np.ndarray]  #: each reach as planned, (N, 15) waypoints over its frames' span
    normaliser: np.ndarray  #: (F,) the truth's units: the sample stage's spread over the exact plans
    identifiable: np.ndarray  #: (F,) bool, the features the plans' perturbations change

    def recording(self) -> Recording:
        """The session as the neutral recording the MCAP writer takes (markers noisy, objects rigid)."""
        streams = [MarkerStream(p, list(names), self.time_ns, xyz) for p, (names, xyz) in self.markers.items()]
        identity = np.tile([0.0, 0.0, 0.0, 1.0], (len(self.time_ns), 1))
        poses = [
            PoseStream(o, o, self.time_ns, np.tile(xyz, (len(self.time_ns), 1)), identity)
            for o, xyz in self.objects.items()
        ]
        poses += [
            PoseStream(p, b, self.time_ns, xyz, quat)
            for p, tracked in self.tracked.items()
            for b, (xyz, quat) in tracked.items()
        ]
        return Recording(
            source=f"synth:{self.take}",
            markers=streams,
            poses=poses,
            metadata={"generator": "mocap-ioc synth", "seed": str(self.seed), "rate_hz": f"{self.settings.rate_hz:g}"},
        )

    def manifest(self) -> dict:
        people = [{"name": p, "role": "person", "markerset": self.markerset} for p in self.q]
        return {
            "take": self.take,
            "units": "m",
            "up_axis": "z",
            "subjects": people + [{"name": o, "role": "object"} for o in self.objects],
        }

    def joints_table(self) -> pd.DataFrame:
        """The true configurations in the layout of the ``joints`` table (exact: ik_rms_m 0, all valid)."""
        blocks = []
        for p, q in self.q.items():
            block = pd.DataFrame(q, columns=list(JOINT_NAMES))
            block.insert(0, "subject", p)
            block.insert(0, "frame", np.arange(len(q), dtype=np.int64))
            block.insert(0, "time_ns", self.time_ns)
            block.insert(0, "take", self.take)
            block["ik_rms_m"] = 0.0
            block["valid"] = True
            blocks.append(block)
        return pd.concat(blocks, ignore_index=True)

    def plans_table(self) -> pd.DataFrame:
        """Each reach as planned: ``reach`` (index into ``reaches``), ``i``, ``time_ns`` and the 15 joints of its
        N waypoints, equally spaced from the reach's first to its last frame."""
        blocks = []
        for k, (r, theta) in enumerate(zip(self.reaches, self.plans)):
            block = pd.DataFrame(theta, columns=list(JOINT_NAMES))
            t = np.linspace(self.time_ns[r.frame_start], self.time_ns[r.frame_end], len(theta))
            block.insert(0, "time_ns", np.round(t).astype(np.int64))
            block.insert(0, "i", np.arange(len(theta), dtype=np.int64))
            block.insert(0, "reach", np.int64(k))
            blocks.append(block)
        return pd.concat(blocks, ignore_index=True)

    def subjects_table(self) -> pd.DataFrame:
        """Each person's true segment lengths in the layout of the ``subjects`` table."""
        return pd.DataFrame([{"take": self.take, "subject": p, **b.as_dict()} for p, b in self.bodies.items()])

    def bodies_table(self) -> pd.DataFrame:
        """The objects' exact poses in the layout of the ``bodies`` table (one row per object and frame)."""
        n = len(self.time_ns)
        return pd.DataFrame(
            {
                "take": self.take,
                "time_ns": np.tile(self.time_ns, len(self.objects)),
                "subject": np.repeat(list(self.objects), n),
                "body": np.repeat(list(self.objects), n),
                **{a: np.repeat([xyz[k] for xyz in self.objects.values()], n) for k, a in enumerate("xyz")},
                "qx": 0.0,
                "qy": 0.0,
                "qz": 0.0,
                "qw": 1.0,
            }
        )

    def truth(self) -> dict:
        """Ground truth as plain JSON types: weights, bodies, objects, reach boundaries (frames and ns)."""
        ns = self.time_ns
        w = self.settings.weight_vector()
        normalised = normalised_truth(w, self.normaliser, self.identifiable)
        shift = [r.shift_without_human_aware_m for r in self.reaches]
        return {
            "take": self.take,
            "seed": self.seed,
            "rate_hz": self.settings.rate_hz,
            "n_frames": int(len(ns)),
            "weights": {name: float(v) for name, v in zip(FEATURE_NAMES, w)},
            "weights_units": "raw features of pipeline.features.waypoint_cost (not normalised)",
            "normaliser": {
                name: float(n) if ok else None for name, n, ok in zip(FEATURE_NAMES, self.normaliser, self.identifiable)
            },
            "normaliser_definition": (
                "pipeline.synth.reference_units.plan_normaliser over the exact plans: RMS of the feature "
                f"differences of K = {self.settings.reference_k} perturbations per plan (sigma 1e-5 of each "
                "body joint's range, 10 smoothest modes, 2 waypoints held at each end); null: not changed"
            ),
            "normaliser_samples": len(self.reaches) * self.settings.reference_k,
            "family_shares": family_shares(normalised, FAMILIES),
            "human_aware_shift_median_m": float(np.median(shift)) if self.settings.ablation else None,
            "planner": {
                "n_waypoints": self.settings.n_waypoints,
                "stomp": _plain(asdict(self.settings.stomp)),
                "stomp_sigma_fraction_of_range": self.settings.stomp_sigma,
                "polish_iterations": self.settings.polish_iterations,
                "moving_joints": "torso and arm (pelvis fixed during a reach)",
                "cost": "sum over waypoints of w . phi_i * dt, dt = reach duration / (N - 1)",
            },
            "subjects": {p: b.as_dict() for p, b in self.bodies.items()},
            "objects": {o: [float(v) for v in xyz] for o, xyz in self.objects.items()},
            "max_cross_body_m": self.settings.max_cross_body_m,
            "markerset": self.markerset,
            "marker_noise_m": self.settings.marker_noise_m,
            "reaches": [
                {**asdict(r), "t_start_ns": int(ns[r.frame_start]), "t_end_ns": int(ns[r.frame_end])}
                for r in self.reaches
            ],
            "retreats": [
                {"person": p, "frame_start": s, "frame_end": e, "t_start_ns": int(ns[s]), "t_end_ns": int(ns[e])}
                for p, s, e in self.retreats
            ],
            "configurations": "the .truth.parquet beside this file: take, time_ns, frame, subject, 15 joints",
            "plans": "the .plans.parquet beside this file: reach, i, time_ns, 15 joints (the planned waypoints)",
        }


def _plain(d: dict) -> dict:
    return {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in d.items()}


def ease(n: int) -> np.ndarray:
    """Minimum-acceleration progress ``3s² − 2s³`` at n equally spaced s in [0, 1]."""
    s = np.linspace(0.0, 1.0, n)
    return 3 * s**2 - 2 * s**3


def _smooth_noise(rng: np.random.Generator, n: int, dt: float, bandwidth_hz: float) -> np.ndarray:
    """Unit-std noise ``(n,)`` low-passed to ``bandwidth_hz`` (Gaussian kernel in the frequency domain)."""
    white = rng.standard_normal(n)
    f = np.fft.rfftfreq(n, dt)
    smooth = np.fft.irfft(np.fft.rfft(white) * np.exp(-0.5 * (f / bandwidth_hz) ** 2), n)
    return smooth / max(smooth.std(), 1e-12)


def _rest_posture(rng: np.random.Generator, base: np.ndarray) -> np.ndarray:
    q = base.copy()
    for name, (lo, hi) in _REST_VARIATION.items():
        q[JOINT_INDEX[name]] = rng.uniform(lo, hi)
    return q


def _place_objects(
    rng: np.random.Generator,
    n: int,
    height: float,
    keep_away: np.ndarray,
    min_gap: float = 0.2,
    clearance: float = 0.35,
) -> np.ndarray:
    """n object grasp points on the table top (x ∈ ±0.2 m, y ∈ ±0.4 m), at least ``min_gap`` apart and
    ``clearance`` from every point of ``keep_away`` (the hands at rest, so a reach starts away from objects)."""
    points: list[np.ndarray] = []
    while len(points) < n:
        p = np.array([rng.uniform(-0.2, 0.2), rng.uniform(-0.4, 0.4), height])
        if all(np.linalg.norm(p[:2] - o[:2]) >= min_gap for o in points) and np.all(
            np.linalg.norm(keep_away - p, axis=-1) >= clearance
        ):
            points.append(p)
    return np.array(points)


def _segment(q0: np.ndarray, q1: np.ndarray, n_frames: int) -> np.ndarray:
    return q0 + ease(n_frames)[:, None] * (q1 - q0)


def _to_frames(theta: np.ndarray, n_frames: int) -> np.ndarray:
    """A waypoint trajectory ``(N, 15)`` at ``n_frames`` equally spaced times over the same span."""
    s = np.linspace(0.0, 1.0, len(theta))
    return CubicSpline(s, theta, axis=0)(np.linspace(0.0, 1.0, n_frames))


def plan_reach(
    q_start: np.ndarray,
    goal: np.ndarray,
    ctx: Context,
    duration_s: float,
    w: np.ndarray,
    settings: SessionSettings,
    rng: np.random.Generator,
) -> tuple[np.ndarray, float, float, float]:
    """STOMP from ``q_start`` to ``goal`` under the cost wᵀφ in ``ctx``, then ``polish`` to a stationary point.

    Returns ``(theta (N, 15), cost, cost of the straight start, largest remaining gradient)``. The pelvis
    stays where it is (no noise, not polished), so the person reaches without stepping; PI-IRL reads the
    weights from first-order changes around a demonstration, hence the polish.
    """
    n = settings.n_waypoints
    theta0 = _segment(q_start, goal, n)
    sigma = settings.stomp_sigma * MOTION_RANGE
    sigma[:6] = 0.0
    cost = waypoint_cost(w, ctx, duration_s / (n - 1))
    lower, upper = LOWER.copy(), UPPER.copy()
    lower[3], upper[3] = q_start[3] - np.pi, q_start[3] + np.pi  # yaw π (facing −x) is not a limit
    explored = stomp(theta0, cost, replace(settings.stomp, sigma=sigma), rng, lower=lower, upper=upper)
    if settings.polish_iterations == 0:
        return explored.trajectory, explored.cost, explored.initial_cost, np.nan
    body = np.zeros(len(q_start), dtype=bool)
    body[BODY_JOINTS] = True
    polished = polish(explored.trajectory, cost, scale=MOTION_RANGE, active=body, max_iter=settings.polish_iterations)
    return polished.trajectory, polished.cost, explored.initial_cost, polished.grad_norm


@dataclass
class _Turn:
    active: str
    passive: str
    target: int
    q_start: np.ndarray
    goal: np.ndarray
    ik_error: float
    start: int  # frame of the reach's first (rest) configuration
    n_reach: int
    n_hold: int
    n_retreat: int


def _people(rng: np.random.Generator, settings: SessionSettings) -> tuple[dict[str, Body], dict[str, np.ndarray]]:
    """Two people across the table: alice at −x facing +x, bob at +x facing −x (yaw π)."""
    separation = rng.uniform(*settings.separation_m)
    bodies, base = {}, {}
    for k, person in enumerate(("alice", "bob")):
        stature = rng.uniform(*settings.stature_m)
        bodies[person] = Body.from_stature(stature, mass=rng.uniform(55, 95))
        q = REST.copy()
        q[0] = (-0.5 if k == 0 else 0.5) * separation
        q[1] = rng.uniform(-0.1, 0.1)
        q[2] = 0.53 * stature  # hip height in Body.from_stature's proportions
        q[3] = 0.0 if k == 0 else np.pi
        base[person] = q
    return bodies, base


def _on_reaching_side(target: np.ndarray, base: np.ndarray, settings: SessionSettings) -> bool:
    """Whether the right hand of a person standing at ``base`` (pelvis x, y, yaw) reaches for ``target``:
    it lies at most ``settings.max_cross_body_m`` to their left (any target when that is None)."""
    if settings.max_cross_body_m is None:
        return True
    left = np.array([-np.sin(base[3]), np.cos(base[3])])
    return float((target[:2] - base[:2]) @ left) <= settings.max_cross_body_m


def _schedule(rng, settings, bodies, base, objects) -> tuple[list[_Turn], dict[str, np.ndarray], int]:
    """Draw who reaches for what and when, and lay down each person's configurations with the reaches
    as straight-line placeholders (STOMP fills them in once the partner's sway is known)."""
    rate = settings.rate_hz
    names = tuple(bodies)
    rest = {p: _rest_posture(rng, base[p]) for p in names}
    lead = int(round(settings.lead_s * rate))
    pieces = {p: [np.repeat(rest[p][None], lead, axis=0)] for p in names}
    turns, frame = [], lead
    last_object = {p: -1 for p in names}
    for k in range(settings.n_reaches):
        active, passive = names[k % 2], names[(k + 1) % 2]
        q_start = rest[active]
        goal, target, ik_err = None, -1, np.inf
        order = [j for j in rng.permutation(len(objects)) if j != last_object[active]] + [last_object[active]]
        order = [j for j in order[: len(objects)] if _on_reaching_side(objects[j], base[active], settings)]
        for j in order:
            q_goal, err = reach_configuration(objects[j], q_start, bodies[active])
            if err < 0.005:
                goal, target, ik_err = q_goal, int(j), err
                break
        if goal is None:
            bound = settings.max_cross_body_m
            side = "" if bound is None else f" at most {bound} m to their left (max_cross_body_m)"
            # with a side bound a user's setting can leave nothing to reach: bad input, not an internal error
            error = RuntimeError if bound is None else InputError
            raise error(f"{active} can reach none of the objects {objects.tolist()}{side}")
        last_object[active] = target
        n_reach = int(round(rng.uniform(*settings.reach_s) * rate)) + 1
        n_hold = int(round(rng.uniform(*settings.hold_s) * rate))
        n_retreat = int(round(rng.uniform(*settings.retreat_s) * rate)) + 1
        n_dwell = int(round(rng.uniform(*settings.dwell_s) * rate))
        new_rest = _rest_posture(rng, base[active])
        block = np.concatenate(
            [
                _segment(q_start, goal, n_reach)[1:],  # the first frame is the rest frame already laid down
                np.repeat(goal[None], n_hold, axis=0),
                _segment(goal, new_rest, n_retreat)[1:],
                np.repeat(new_rest[None], n_dwell, axis=0),
            ]
        )
        turns.append(
            _Turn(active, passive, target, q_start, goal, float(ik_err), frame - 1, n_reach, n_hold, n_retreat)
        )
        pieces[active].append(block)
        pieces[passive].append(np.repeat(pieces[passive][-1][-1][None], len(block), axis=0))
        rest[active] = new_rest
        frame += len(block)
    for p in names:
        pieces[p].append(np.repeat(pieces[p][-1][-1][None], lead, axis=0))
    return turns, {p: np.concatenate(pieces[p]) for p in names}, frame + lead


def _add_sway(rng, settings, q: np.ndarray, busy: list[tuple[int, int]]) -> None:
    """Idle sway: smooth noise on torso and shoulder joints, faded out around the person's own movements
    (``busy`` frame ranges) so the planned reaches stay exactly as planned."""
    n, rate = len(q), settings.rate_hz
    fade = int(round(0.3 * rate))
    envelope = np.ones(n)
    for s, e in busy:
        envelope[max(s - fade, 0) : e + fade + 1] = 0.0
    kernel = np.hanning(2 * fade + 1)
    envelope = np.minimum(envelope, np.convolve(envelope, kernel / kernel.sum(), mode="same"))
    for name, amplitude in _SWAY.items():
        q[:, JOINT_INDEX[name]] += amplitude * envelope * _smooth_noise(rng, n, 1.0 / rate, settings.sway_hz)


#: positions are rounded to multiples of 2⁻¹³ m (0.12 mm, far below the marker noise): the low mantissa bits
#: become zero, which lets the MCAP's zstd chunks compress the logs to about half.
QUANTUM_M = 2.0**-13


def _quantise(x: np.ndarray) -> np.ndarray:
    return np.round(x / QUANTUM_M) * QUANTUM_M


def _markers(rng, settings, q, bodies, markerset: MarkerSet):
    """Marker positions on the model's segments with Gaussian noise and a few occlusions (NaN), and the
    poses of the set's tracked rigid bodies (origin with the same noise; axes those of their segment)."""
    frames_idx = np.array([m.frame for m in markerset.markers], dtype=np.int64)
    markers: dict[str, tuple] = {}  # person → (marker names, (T, M, 3))
    tracked: dict[str, dict[str, tuple[np.ndarray, np.ndarray]]] = {}  # person → body → (origin, quaternion)
    for p in q:
        offsets = np.array([m.offset(bodies[p]) for m in markerset.markers]).reshape(-1, 3)
        xyz = frame_points(q[p], bodies[p], frames_idx, offsets)
        markers[p] = (markerset.marker_names, _quantise(xyz + rng.normal(0.0, settings.marker_noise_m, xyz.shape)))
        rotations, origins = frame_poses(q[p], bodies[p])
        tracked[p] = {}
        for spec in markerset.bodies:
            R = rotations[:, spec.frame]
            origin = origins[:, spec.frame] + R @ spec.offset(bodies[p])
            origin = _quantise(origin + rng.normal(0.0, settings.marker_noise_m, origin.shape))
            tracked[p][spec.name] = (origin, Rotation.from_matrix(R).as_quat())
    names, n = tuple(q), len(next(iter(q.values())))
    if markerset.markers:
        for _ in range(settings.n_occlusions):
            p = names[int(rng.integers(len(names)))]
            m = int(rng.integers(len(markerset.markers)))
            length = int(round(rng.uniform(*settings.occlusion_s) * settings.rate_hz))
            s = int(rng.integers(0, n - length))
            markers[p][1][s : s + length, m] = np.nan
    return markers, tracked


def generate_session(seed: int, settings: SessionSettings, markerset: MarkerSet, take: str | None = None) -> Session:
    """A session drawn from ``seed``: see the module docstring."""
    rng = np.random.default_rng(seed)
    w = settings.weight_vector()
    bodies, base = _people(rng, settings)
    n_objects = int(rng.integers(settings.n_objects[0], settings.n_objects[1] + 1))
    hands = np.array([forward_kinematics(base[p], bodies[p])[0][POINT_INDEX["hand_r"]] for p in bodies])
    objects = _place_objects(rng, n_objects, settings.table_height_m + settings.object_height_m, hands)
    object_names = [f"object_{k}" for k in range(n_objects)]
    turns, q, n_frames = _schedule(rng, settings, bodies, base, objects)
    for p in q:
        _add_sway(
            rng,
            settings,
            q[p],
            [(t.start, t.start + t.n_reach + t.n_hold + t.n_retreat) for t in turns if t.active == p],
        )
    reaches, retreats, plans, contexts, durations = [], [], [], [], []
    for t in turns:
        ctx = Context(
            passive_q=q[t.passive][t.start],
            objects=objects,
            active_body=bodies[t.active],
            passive_body=bodies[t.passive],
        )
        duration = (t.n_reach - 1) / settings.rate_hz
        theta, cost, cost0, grad = plan_reach(t.q_start, t.goal, ctx, duration, w, settings, rng)
        plans.append(theta)
        contexts.append(ctx)
        durations.append(duration)
        end = t.start + t.n_reach - 1
        q[t.active][t.start : end + 1] = _to_frames(theta, t.n_reach)
        reaches.append(
            TrueReach(
                t.active,
                t.passive,
                object_names[t.target],
                t.start,
                end,
                t.ik_error,
                cost,
                cost0,
                grad,
                float(np.maximum(LOWER[6:] - theta[:, 6:], theta[:, 6:] - UPPER[6:]).max()),
                np.nan,
            )
        )
        retreats.append((t.active, end + t.n_hold, end + t.n_hold + t.n_retreat - 1))
    if settings.ablation:

        def planner(q_start, goal, ctx, duration, w_plan, plan_rng):
            return plan_reach(q_start, goal, ctx, duration, w_plan, settings, plan_rng)[0]

        for r, d in zip(reaches, human_aware_shift(plans, contexts, durations, w, planner, seed)):
            r.shift_without_human_aware_m = float(d)
    dts = [d / (settings.n_waypoints - 1) for d in durations]
    normaliser, identifiable = plan_normaliser(plans, contexts, dts, k=settings.reference_k, seed=seed)
    time_ns = np.round(np.arange(n_frames) * 1e9 / settings.rate_hz).astype(np.int64)
    markers, tracked = _markers(rng, settings, q, bodies, markerset)
    return Session(
        take=take or f"synth_{seed}",
        seed=seed,
        settings=settings,
        time_ns=time_ns,
        bodies=bodies,
        q=q,
        objects=dict(zip(object_names, objects)),
        reaches=reaches,
        retreats=retreats,
        markers=markers,
        tracked=tracked,
        markerset=markerset.name,
        plans=plans,
        normaliser=normaliser,
        identifiable=identifiable,
    )


__all__ = ["TRUE_WEIGHTS", "Session", "SessionSettings", "TrueReach", "generate_session", "plan_reach"]
