# Every parameter of every stage, at its default (pipeline/io/params_spec.py states each kind, range and default;
# tests/io/test_params_spec.py keeps this file equal to it). Each stage reads its own section
# (`mocap-ioc <stage> ... --params params.yaml`, `--set key=value` for one run); learn and evaluate also read
# `planner`. DVC tracks the sections a stage reads as its parameters: change one and `dvc repro` reruns that
# stage and the ones after it.
# Where the parallel stages (retarget, sample, learn, evaluate, predict) run their tasks (README "On a cluster"); a
# stage's own section or its `--set executor=...` overrides it. executor and scheduler are not DVC parameters
# (the tables are the same); partitioned is one of retarget, segment, sample and evaluate, whose outputs it lays out.
parallel:
  executor: local          # local: a pool of each stage's `workers` processes; dask: a dask.distributed cluster
  scheduler: ""            # dask: the scheduler's address (tcp://HOST:8786); empty: a LocalCluster of `workers`
  partitioned: false       # true: the per-take tables as folders of one file per take (README "On a cluster")
ingest: {}
retarget:
  max_gap_s: 0.1           # marker gaps up to this long (s) are bridged; longer ones make frames invalid
  min_seen_fraction: 0.5   # a frame is valid only with this fraction of the marker set's weight seen
  max_rms_m: 0.05          # frames with a larger IK marker residual (m) are invalid
  min_valid_fraction: 0.8  # a subject with fewer valid frames fails the stage (lower it to accept the subject)
  length_tolerance: 0.25   # fitted segments beyond the expected length × (1 ± this) fail the stage
  overfit_ratio: 10.0      # motion RMS above this × the calibration RMS (and above 1 cm) is flagged
  window_s: 0.5            # calibration window length (s)
  length_prior: 0.03       # λ (m): a 10 % departure from body proportions costs as 3 mm of marker error
  lumbar_prior: 0.3        # λ of the lumbar length, which only the thorax markers' heights tell from the trunk
  move_markers: true       # calibration places each real marker where it is seen on its segment
  prior_weight: 1.0e-4     # IK: weight W of the posture prior ‖q − q_ref‖²_W (m² per rad²)
  restart_rms: 0.015       # IK: frames left with a larger RMS residual (m) are solved again from other seeds …
  restart_factor: 2.0      # … if it is also this many times the take's median residual
  threads: 2               # IK threads inside each take
  workers: 2               # takes retargeted in parallel worker processes
segment:
  speed_on: 0.2            # m/s: a movement is under way once the speed exceeds this
  speed_off: 0.05          # m/s: a movement lasts until the speed falls below this
  speed_rest: 0.02         # m/s: below this the hand is at rest (boundaries are not sought further)
  dwell_s: 0.2             # rest between two movements; a shorter pause continues the movement
  min_duration_s: 0.25     # shorter movements are jitter, not reaches
  near_m: 0.2              # a hand this close to a target is at it (grasp, or still holding)
  still_m: 0.002           # boundaries are refined to where the hand is within this of its rest / hold place
  cutoff_hz: 7.0           # low-pass cut-off applied to positions before differentiation
  relative_threshold: 0.0  # > 0: boundaries at this fraction of each movement's peak speed
  step: 10                 # frames between receding-horizon starts
  min_remaining: 80        # a later start needs at least this many frames before the grasp
  n_waypoints: 100         # waypoints per demonstration
  speed_point: wrist_r     # the model point whose speed says when a reach starts and ends
  grasp_point: hand_r      # the model point that must be near the object at the grasp
  speed_marker: ""         # a marker that says it instead (e.g. RFTP, the fingertip a lab cuts by); "": none
sample:
  k: 300                   # perturbations per demonstration
  sigma: 1.0e-5            # sampling sigma as a fraction of each joint's range
  n_modes: 10              # perturb in the 10 smoothest modes (null: all); see pipeline/ioc/sampling.py
  held: 2                  # waypoints held fixed at each end (the end and its neighbour)
  joints: body             # perturb torso and arm ("body") or "all"
  seed: 0
  workers: 2
  chunk: 32                # demos per task and per Parquet row group
  view_demos: 3            # demos whose sampled trajectories are kept for viewing
  view_samples: 30         # sampled trajectories kept per viewed demo
learn:
  method: matching         # trajectory matching on the whole reaches ("pi_irl": PI-IRL on the sampled features)
  holdout: 0.25            # fraction of reaches held out for NLL and evaluation
  seed: 0
  lam: 1.0e-4              # pi_irl: L1 weight as a fraction of lambda_max
  max_iter: 1000           # pi_irl: L-BFGS iterations
  trim: [2, 6]             # matching: waypoints dropped at a reach's start and end (speed boundaries run into the hold)
  offset_std_deg: 5.0      # matching: prior std of a subject's constant joint offset (retargeting calibration bias)
  noise_floor_deg: 0.01    # matching: least per-joint error std, the model's own resolution
  kink_step: 0.01          # matching: rad, width of the differences modelling displacement and discomfort
  matching_iterations: 150 # matching: L-BFGS iterations per start
  select_tolerance: 0.02   # matching: local minima within 2 % of the lowest J are compared by their plans
  select_max_reaches: 20   # matching: training reaches planned per compared minimum
  select_min_reaches: 4    # matching: ... and at least, before a minimum can drop out of the race
  select_race_z: 3.0       # matching: a minimum drops out when its plans are this many standard errors worse
  start_reaches: 20        # matching: with more training reaches, the starts search a seeded 20 first (see README)
  bootstrap: 20            # matching: resamples for the weights' 90 % intervals (weight_lo, weight_hi; 0: off)
  bootstrap_level: 0.9     # matching: the intervals' level
  bootstrap_unit: auto     # matching: resample "reach", "person", or "auto" (people when there are >= 3)
  refine: auto             # matching: "plans": refine the chosen minimum by Gauss-Newton on the planner's plans (pipeline/ioc/plan_refinement.py); auto: when a partner feature is identifiable
  refine_iterations: 2     # matching: ... steps of the first stage, with the planner's boundary
  refine_boundary_iterations: 6   # matching: ... steps of the second stage: it starts where the first's linearisation stops holding (README)
  refine_boundary: ends    # matching: ... the second stage's boundary (ends: end velocities free, as the cost sets them)
  refine_polish: 60        # matching: ... polish iterations of its plans (instead of the planner's)
  refine_max_reaches: 60   # matching: ... training reaches it plans at most (a seeded subset spread over the people)
  workers: 2               # matching: processes for the models, the starts and the plans
planner:                   # learn's selection plans and evaluate's replanning: STOMP, then polish
  stomp_iterations: 100
  stomp_rollouts: 15
  stomp_sigma: 0.05        # exploration noise as a fraction of each joint's range
  control_weight: 1.0e-6   # ½ w ‖Aθ‖², so that "zero" weights still plan the smoothest reach
  polish_iterations: 200   # L-BFGS iterations of pipeline.planning.polish after STOMP
  boundary: fit            # what every plan keeps of the person's ends: positions (ends), or velocities too (demo: as recorded; fit: see below)
  boundary_window_s: 0.15  # fit: each end's state from a least-squares quadratic over this span (s); pipeline/planning/boundary.py
evaluate:
  seed: 0
  max_demos: 50            # held-out reaches replanned at most
  workers: 2               # reaches replanned in parallel processes
predict:
  seed: 0
  every_s: 0.1             # replan every 0.1 s of observed motion (10 Hz)
  state_window_s: 0.2      # the current position and velocity: a quadratic fit to the last 0.2 s observed
  methods: learned,uniform,distance,zero,smoothness_only,constant_velocity,min_jerk
  stomp_iterations: 20     # per replan, warm-started from the previous one; with 5 polish iterations ~75 ms CPU
  stomp_rollouts: 15
  stomp_sigma: 0.05
  control_weight: 1.0e-6
  polish_iterations: 5     # (benchmarks/bench_replan.py); 10 predicted a little better (0.28 cm) but took ~120 ms
  max_reaches: 50          # evaluated reaches predicted at most
  goal: known              # known: the demonstrated end; inferred: the MAP goal among the context's objects
  goal_temperature: 6.3    # T of P(g) ∝ exp(-regret_g / T), fitted on two synthetic sessions that are not the fixtures
  goal_iterations: 50      # polish iterations of V_g(ξ_0) and of the first update
  goal_warm_iterations: 3  # of each later update, warm-started from the previous one (benchmarks/bench_goal.py)
  workers: 2               # reaches predicted in parallel processes
