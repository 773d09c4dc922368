# Contract of the `evaluation` table (written by `mocap-ioc evaluate`).
name: evaluation
version: "1"
row: one held-out demonstration replanned by one method
fields:
  - {name: demo_id, type: int64, unit: null, meaning: the held-out demonstration (cut 0 of its reach)}
  - {name: reach_id, type: int64, unit: null, meaning: its reach}
  - {name: method, type: string, unit: null, meaning: "learned (the learned weights) | uniform (equal weights, identifiable features) | distance (distance family only) | zero (no feature: minimum joint acceleration, the control cost alone) | smoothness_only (learned weights on the smoothness family, renormalised) | straight (straight line in joint space) | min_jerk_joint (5th-order rest-to-rest polynomial in joint space) | min_jerk_hand (straight minimum-jerk wrist path through the IK)"}
  - {name: dtw_m, type: double, unit: m, meaning: "DTW distance between the joint-centre paths (pelvis, torso, shoulder, elbow, wrist) of the plan and the person, mean per matched frame"}
  - {name: wrist_error_m, type: double, unit: m, meaning: mean distance between planned and human wrist at equal waypoints}
  - {name: goal_error_m, type: double, unit: m, meaning: distance between planned and human wrist at the grasp}
