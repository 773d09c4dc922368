# Contract of the `evaluation` table (written by `mocap-ioc evaluate`).
name: evaluation
version: "1"
row: one held-out demonstration replanned by one method
fields:
  - {name: demo_id, type: int64, unit: null, meaning: the held-out demonstration (cut 0 of its reach)}
  - {name: reach_id, type: int64, unit: null, meaning: its reach}
  - {name: method, type: string, unit: null, meaning: "learned | uniform | distance | zero | straight"}
  - {name: dtw_m, type: double, unit: m, meaning: "DTW distance between the joint-centre paths (pelvis, torso, shoulder, elbow, wrist) of the plan and the person, mean per matched frame"}
  - {name: wrist_error_m, type: double, unit: m, meaning: mean distance between planned and human wrist at equal waypoints}
  - {name: goal_error_m, type: double, unit: m, meaning: distance between planned and human wrist at the grasp}
