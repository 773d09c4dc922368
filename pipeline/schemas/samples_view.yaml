# Contract of the `samples_view` table (written by `mocap-ioc sample`, for `mocap-ioc view`).
name: samples_view
version: "1"
row: one waypoint of one sampled trajectory of one of the few demos kept for viewing
fields:
  - {name: demo_id, type: int64, unit: null, meaning: the demonstration}
  - {name: sample, type: int64, unit: null, meaning: "0 = the demonstration, 1..K its perturbations"}
  - {name: i, type: int64, unit: null, meaning: waypoint index}
