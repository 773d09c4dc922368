# Contract of the `evaluation_paths` table (written by `mocap-ioc evaluate`, shown by `mocap-ioc view`).
name: evaluation_paths
version: "1"
row: one waypoint of one trajectory (the person's, or one method's plan) of a held-out demonstration
fields:
  - {name: demo_id, type: int64, unit: null, meaning: the held-out demonstration}
  - {name: method, type: string, unit: null, meaning: "human, or the planning method"}
  - {name: i, type: int64, unit: null, meaning: waypoint index}
  - {name: pelvis_tx, type: double, unit: m, meaning: joint pelvis_tx of the 15-DoF model}
  - {name: pelvis_ty, type: double, unit: m, meaning: joint pelvis_ty of the 15-DoF model}
  - {name: pelvis_tz, type: double, unit: m, meaning: joint pelvis_tz of the 15-DoF model}
  - {name: pelvis_yaw, type: double, unit: rad, meaning: joint pelvis_yaw of the 15-DoF model}
  - {name: pelvis_pitch, type: double, unit: rad, meaning: joint pelvis_pitch of the 15-DoF model}
  - {name: pelvis_roll, type: double, unit: rad, meaning: joint pelvis_roll of the 15-DoF model}
  - {name: torso_flexion, type: double, unit: rad, meaning: joint torso_flexion of the 15-DoF model}
  - {name: torso_bend, type: double, unit: rad, meaning: joint torso_bend of the 15-DoF model}
  - {name: torso_rotation, type: double, unit: rad, meaning: joint torso_rotation of the 15-DoF model}
  - {name: shoulder_flexion, type: double, unit: rad, meaning: joint shoulder_flexion of the 15-DoF model}
  - {name: shoulder_abduction, type: double, unit: rad, meaning: joint shoulder_abduction of the 15-DoF model}
  - {name: shoulder_rotation, type: double, unit: rad, meaning: joint shoulder_rotation of the 15-DoF model}
  - {name: elbow_flexion, type: double, unit: rad, meaning: joint elbow_flexion of the 15-DoF model}
  - {name: wrist_flexion, type: double, unit: rad, meaning: joint wrist_flexion of the 15-DoF model}
  - {name: wrist_deviation, type: double, unit: rad, meaning: joint wrist_deviation of the 15-DoF model}
