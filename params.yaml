# Parameters of every stage; each stage reads its own section (`mocap-ioc <stage> ... --params params.yaml`).
# DVC tracks each section as that stage's parameters: change one and `dvc repro` reruns that stage and
# the ones after it.
ingest: {}
retarget:
  max_gap_s: 0.1       # marker gaps up to this long are bridged; longer ones make frames invalid
  max_rms_m: 0.05      # frames with a larger IK marker residual are invalid
  min_valid_fraction: 0.8  # a subject with fewer valid frames fails the stage (lower it to accept the subject)
  window_s: 0.5        # calibration window length
  workers: 2           # takes retargeted in parallel worker processes
segment:
  step: 10             # frames between receding-horizon starts
  min_remaining: 80    # a later start needs at least this many frames before the grasp
  n_waypoints: 100     # waypoints per demonstration
sample:
  k: 300               # perturbations per demonstration
  sigma: 1.0e-5        # sampling sigma as a fraction of each joint's range
  n_modes: 10          # perturb in the 10 smoothest modes (null: all); see pipeline/ioc/sampling.py
  held: 2              # waypoints held fixed at each end (the end and its neighbour)
  joints: body         # perturb torso and arm ("body") or "all"
  seed: 0
  workers: 2
learn:
  method: matching     # trajectory matching on the whole reaches ("pi_irl": PI-IRL on the sampled features)
  holdout: 0.25        # fraction of reaches held out for NLL and evaluation
  seed: 0
  lam: 1.0e-4          # pi_irl: L1 weight as a fraction of lambda_max
  trim: [2, 6]         # matching: waypoints dropped at a reach's start and end (speed boundaries run into the hold)
  offset_std_deg: 5.0  # matching: prior std of a subject's constant joint offset (retargeting calibration bias)
  select_tolerance: 0.02  # matching: local minima within 2 % of the lowest J are compared by their plans
  start_reaches: 20    # matching: with more training reaches, the starts search a seeded 20 first (see README)
  bootstrap: 20        # matching: resamples for the weights' 90 % intervals (weight_lo, weight_hi; 0: off)
  bootstrap_level: 0.9
  bootstrap_unit: auto # resample reaches, or people when there are >= 3 ("reach", "person")
  workers: 2
evaluate:
  seed: 0
  stomp_iterations: 100
  polish_iterations: 200
